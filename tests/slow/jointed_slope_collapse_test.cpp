// Paper example 3.5 continued past failure (examples/jointed_slope/collapse.toml): in large kinematics with
// new contacts the columns topple, the slope collapses onto its toe, and the debris comes to rest there
// without interpenetrating. CI runs a coarse version in-process and checks it from the run's history and
// the final particle positions.
//
// Coarse version (CI_OVERRIDES below): the case's d = 5 mm and joint spacing 10 mm doubled to d = 10 mm and
// 20 mm (two particles across a column, as at d = 5 mm), u_n* scaled with d (break strain 9e-5 kept), a slab
// of two particle layers (20 mm; plane strain: the large faces are fixed in y), 3 690 particles.
#include <gtest/gtest.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "dlsm/io/case.hpp"
#include "dlsm/run/runner.hpp"
#include "support/cli_support.hpp"

namespace dlsm {
namespace {

using namespace dlsm::testing;

constexpr double kG = 9.81;

// The gravity (m/s^2) at time t of a run whose stages resolved.toml lists (each stage's |gravity| times its
// ramp, t counted from the stage's start; a stage's duration gives its end).
double gravity_at(const toml::table& in, double t) {
  double t0 = 0;
  double g = 0;
  for (const auto& node : *in["stages"].as_array()) {
    const auto& st = *node.as_table();
    const double dur = st["duration"].value_or(0.0);
    const auto* gv = st["gravity"].as_array();
    double mag = 0;
    if (gv)
      for (const auto& c : *gv) mag += c.value_or(0.0) * c.value_or(0.0);
    mag = std::sqrt(mag);
    const bool ramp = st["gravity_ramp"]["type"].value_or(std::string()) == "ramp";
    const double rd = st["gravity_ramp"]["duration"].value_or(0.0);
    g = ramp ? mag * std::min((t - t0) / rd, 1.0) : mag;
    if (t <= t0 + dur * (1 + 1e-12)) return g;
    t0 += dur;
  }
  return g;
}

TEST(ExampleJointedSlopeCollapse, ColumnsToppleAndTheDebrisComesToRestOnTheToeWithoutInterpenetration) {
  const auto dir = temp_dir("jointed_slope_collapse");
  const std::vector<std::string> overrides = {
      "lattice.particle_size=0.01",        "materials.rock.un_star=9e-7",       "joints.0.set.spacing=0.02",
      "bodies.0.box.max=[0.65,0.02,0.06]", "bodies.1.box.max=[0.65,0.02,0.39]", "output.vtk=false",
      "output.history_every=100"};
  RunOptions opt;
  opt.out_dir = dir;
  Run run(io::load_case(example("jointed_slope/collapse.toml"), overrides), opt);
  const RunResult r = run.execute();
  ASSERT_EQ(r.status, RunStatus::kCompleted) << r.message;
  const Model& m = run.model();
  const auto& p = m.particles;
  const double d = m.lattice.d;

  const auto in = toml::parse_file((dir / "resolved.toml").string());
  const double z_base = toml_number(in["bodies"][1]["box"]["min"][2]);  // top of the toe, foot of the columns
  const double z_crest = toml_number(in["bodies"][1]["box"]["max"][2]);
  const double height = z_crest - z_base;  // H = 0.33 m
  const double x_c = toml_number(in["bodies"][1]["halfspaces"][0]["point"][0]);
  const double tan_b = toml_number(in["bodies"][1]["halfspaces"][0]["normal"][2]) /
                       toml_number(in["bodies"][1]["halfspaces"][0]["normal"][0]);  // 1 / tan(61 deg)
  const double x_foot = x_c + height * tan_b;                                       // foot of the face

  // 1. Collapse: the crest point A has dropped by more than a tenth of the slope's height (33 mm, 100 times
  //    the slope's elastic deformation scale rho g H^2 / E = 0.34 mm at 400 g: not a deformation, the crest
  //    has fallen) and moved out of the slope. The gravity at that time is the gravity of collapse.
  const Csv h = read_csv(dir / "history.csv");
  ASSERT_GT(h.rows(), 10u);
  long collapse = -1;
  for (std::size_t k = 0; k < h.rows() && collapse < 0; ++k)
    if (-h.at(k, "A.uz") > 0.1 * height) collapse = static_cast<long>(k);
  ASSERT_GE(collapse, 0) << "the crest dropped at most " << -h.at(h.rows() - 1, "A.uz") << " m";
  const auto kc = static_cast<std::size_t>(collapse);
  const double t_c = h.at(kc, "time");
  EXPECT_GT(h.at(kc, "A.ux"), 0.0);
  const std::size_t last = h.rows() - 1;

  // 2. No interpenetration: the largest overlap of any contact over the run stays below half a particle
  //    size (the bound of the block-drop tests: two particles closer than d / 2 would have passed through
  //    each other's lattice cell).
  const double overlap = m.contacts.max_overlap / d;
  EXPECT_LT(overlap, 0.5);

  // 3. The debris lies on the toe: no particle of the slope below the toe's top layer of particles (nothing
  //    fell into or through the base), and part of the slope ended in front of the foot of the face, on the
  //    toe (x beyond the foot): it fell out of the slope onto the toe.
  double toe_top = -1e300, slope_low = 1e300;
  std::size_t beyond = 0, slope_n = 0;
  double released = 0;  // potential energy the slope released: sum m g (z0 - z) at the held gravity
  const double g_end = gravity_at(in, h.at(last, "time"));
  const std::size_t toe_body = 0, slope_body = 1;
  for (std::size_t i = 0; i < p.x0.size(); ++i) {
    const double z = p.x0[i].z() + p.u[i].z();
    if (p.body[i] == toe_body) toe_top = std::max(toe_top, p.x0[i].z());
    if (p.body[i] != slope_body) continue;
    ++slope_n;
    slope_low = std::min(slope_low, z);
    if (p.x0[i].x() + p.u[i].x() > x_foot) ++beyond;
    released += p.mass[i] * g_end * (-p.u[i].z());
  }
  EXPECT_GT(slope_low, toe_top);
  const double beyond_share = static_cast<double>(beyond) / static_cast<double>(slope_n);
  EXPECT_GT(beyond, 0u);

  // 4. At rest: the kinetic energy at the end is a small part (below 1 %) of the potential energy the
  //    collapse released (what the fall turned into motion and the contacts, joints and damping dissipated).
  const double ke = h.at(last, "kinetic_energy");
  ASSERT_GT(released, 0.0);
  EXPECT_LT(ke, 0.01 * released);

  std::printf(
      "jointed slope collapse d=%.3f: %lld steps, %.1f s; collapse (A down > H/10) at t = %.2f ms, %.1f g; "
      "end: A ux %.4g m uz %.4g m; max overlap %.3f d; contacts %g; slope particles beyond the foot %zu of "
      "%zu "
      "(%.3f); lowest slope particle %.4g m, toe's top layer %.4g m; kinetic energy %.3g J, released %.3g J; "
      "list builds %llu (%llu on release), %.3g s; contact forces %.3g s\n",
      d, r.steps, r.wall_seconds, 1e3 * t_c, gravity_at(in, t_c) / kG, h.at(last, "A.ux"), h.at(last, "A.uz"),
      overlap, h.at(last, "contacts"), beyond, slope_n, beyond_share, slope_low, toe_top, ke, released,
      r.contact_builds, r.contact_builds_on_release, r.contact_build_seconds, r.contact_force_seconds);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace dlsm
