// Paper example 3.5 continued past failure (examples/jointed_slope/collapse.toml): in large kinematics with
// new contacts the columns topple, the slope collapses onto its toe, and the debris comes to rest there
// without interpenetrating. CI runs a coarse version in-process and checks it from the run's history and
// the final particle positions.
//
// Coarse version (the overrides below): the case's d = 5 mm and joint spacing 10 mm doubled to d = 10 mm and
// 20 mm (two particles across a column, as at d = 5 mm), u_n* scaled with d (break strain 9e-5 kept), a slab
// of two particle layers (20 mm; plane strain: the large faces are fixed in y), 3 690 particles. To fit CI
// the ramp to 400 g takes 5 ms instead of 20 (80 g per ms; at d = 10 mm both ramps reach 400 g without a
// runaway and collapse under the held gravity, docs/VERIFICATION.md "3.5 past failure"), the held stage
// lasts 16 ms (the crest passes the criterion below at about 19 ms) and the rest stage 0.1 ms: the debris
// does not come to rest in CI (the full case lets it settle).
#include <gtest/gtest.h>
#include <omp.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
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

TEST(ExampleJointedSlopeCollapse, ColumnsToppleOntoTheToeWithoutInterpenetrationOrEnergyGain) {
  const auto dir = temp_dir("jointed_slope_collapse");
  const std::vector<std::string> overrides = {"lattice.particle_size=0.01",
                                              "materials.rock.un_star=9e-7",
                                              "joints.0.set.spacing=0.02",
                                              "bodies.0.box.max=[0.65,0.02,0.06]",
                                              "bodies.1.box.max=[0.65,0.02,0.39]",
                                              "stages.0.duration=0.005",
                                              "stages.0.gravity_ramp.duration=0.005",
                                              "stages.1.duration=0.016",
                                              "stages.2.duration=0.0001",
                                              "output.vtk=false",
                                              "output.history_every=100"};
  RunOptions opt;
  opt.out_dir = dir;
  // One thread, as the other slow tests run (ctest -j2 runs two tests side by side on CI's two cores).
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  dlsm::Run run(io::load_case(example("jointed_slope/collapse.toml"), overrides), opt);
  const RunResult r = run.execute();
  omp_set_num_threads(threads);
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
  const double t_hold = toml_number(in["stages"][0]["duration"]);  // the gravity is held after

  // 1. Collapse: the crest point A has dropped by more than a tenth of the slope's height (33 mm, 100 times
  //    the slope's elastic deformation scale rho g H^2 / E = 0.34 mm at 400 g: not a deformation, the crest
  //    has fallen), moving out of the slope. The gravity at that time is the gravity of collapse.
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

  // 2. No interpenetration: no pair of touching particles passed more than half a particle size into each
  //    other (the bound of the block-drop tests; d / 2 would put one into the other's lattice cell). A pair
  //    that faces one joint from its two sides is measured across the joint's faces, the others between
  //    centres (max_interpenetration, kernels/contact_forces.cpp): particles lie within a few hundredths of
  //    d of an oblique joint, and two of them sliding past each other along it come closer than d while
  //    their joint bonds hold the faces apart. Also bounded, by the same d / 2: how far a contact was pushed
  //    in from where it started touching (a pair handed over from a bond starts where the bond left it).
  //    The closest approach of any two centres (max_centre_overlap, d minus the distance) is printed.
  const double pushed = m.contacts.max_push / d, deepest = m.contacts.max_overlap / d,
               centres = m.contacts.max_centre_overlap / d;
  EXPECT_LT(deepest, 0.5);
  EXPECT_LT(pushed, 0.5);

  // 3. Nothing fell into the base: every particle of the slope above the toe's footprint stays above the
  //    toe's top layer of particles. (Fragments thrown beyond the model's end, x > 0.65 m, fall freely: the
  //    model has no container wall above the toe; they are counted and printed.)
  double toe_top = -1e300, slope_low = 1e300, x_end = -1e300;
  for (std::size_t i = 0; i < p.x0.size(); ++i) x_end = std::max(x_end, p.x0[i].x());
  std::size_t beyond = 0, slope_n = 0, thrown = 0;
  double mass_slope = 0, mass_toe = 0, m_slope = -1, m_toe = -1;
  bool equal_masses = true;  // the mean displacement of a body (its monitor) times its mass is then exact
  const std::uint16_t toe_body = 0, slope_body = 1;
  for (std::size_t i = 0; i < p.x0.size(); ++i) {
    double& mb = p.body[i] == slope_body ? m_slope : m_toe;
    if (mb < 0) mb = p.mass[i];
    equal_masses = equal_masses && std::abs(p.mass[i] - mb) <= 1e-12 * mb;
    (p.body[i] == slope_body ? mass_slope : mass_toe) += p.mass[i];
    if (p.body[i] == toe_body) toe_top = std::max(toe_top, p.x0[i].z());
    if (p.body[i] != slope_body) continue;
    ++slope_n;
    const double x = p.x0[i].x() + p.u[i].x();
    if (x > x_end + 0.5 * d) {
      ++thrown;
      continue;
    }
    slope_low = std::min(slope_low, p.x0[i].z() + p.u[i].z());
    if (x > x_foot) ++beyond;
  }
  EXPECT_GT(slope_low, toe_top);
  ASSERT_TRUE(equal_masses);

  // 4. No energy from nowhere: under the held gravity g (after the ramp) the kinetic plus stored energy
  //    (bonds, joints and contacts) can grow only by the potential energy the fall releases, g times the
  //    masses times the bodies' mean drop (the fixed particles do no work; damping, friction and breaking
  //    bonds only take energy away). The explosion this test found (a facing contact that started 0.6 d
  //    deep, kernels/contact_forces.cpp) created 100 J in 10 steps when 13 J had been released. Slack: 1e-4
  //    of the whole model's weight times the slope's height (about 1.3 J): the energies are sums of the
  //    particles' and bonds' values measured at history rows (the kinetic energy of the central-difference
  //    scheme oscillates with its highest modes), far below what the explosion made.
  const double g_held = gravity_at(in, t_hold * 1.5);
  std::size_t k0 = 0;
  while (k0 < h.rows() && h.at(k0, "time") < t_hold) ++k0;
  ASSERT_LT(k0, last);
  const auto energy = [&](std::size_t k) { return h.at(k, "kinetic_energy") + h.at(k, "strain_energy"); };
  const auto potential = [&](std::size_t k) {
    return g_held * (mass_slope * h.at(k, "slope.uz") + mass_toe * h.at(k, "base.uz"));
  };
  double worst = -1e300;  // largest (energy gained) - (potential energy released)
  for (std::size_t k = k0; k <= last; ++k)
    worst = std::max(worst, (energy(k) - energy(k0)) - (potential(k0) - potential(k)));
  const double released = potential(k0) - potential(last);
  EXPECT_GT(released, 0.0);
  EXPECT_LT(worst, 1e-4 * (mass_slope + mass_toe) * g_held * height);

  std::printf(
      "jointed slope collapse d=%.3f: %lld steps, %.1f s; collapse (A down > H/10) at t = %.2f ms, %.1f g "
      "(gravity held from %.1f ms); end t = %.2f ms: A ux %.4g m uz %.4g m; interpenetration %.3f d, "
      "deepest push %.3f d, closest centres d - %.3f d; contacts %g; slope particles beyond the foot %zu of "
      "%zu, thrown past the model's end "
      "%zu; lowest slope particle over the toe %.4g m, toe's top layer %.4g m; potential energy released "
      "since the hold %.4g J, kinetic + stored "
      "energy gained %.4g J (largest excess over the released %.3g J); list builds %llu (%llu on release), "
      "%.3g s; contact forces %.3g s\n",
      d, r.steps, r.wall_seconds, 1e3 * t_c, gravity_at(in, t_c) / kG, 1e3 * t_hold, 1e3 * h.at(last, "time"),
      h.at(last, "A.ux"), h.at(last, "A.uz"), deepest, pushed, centres, h.at(last, "contacts"), beyond,
      slope_n, thrown, slope_low, toe_top, released, energy(last) - energy(k0), worst, r.contact_builds,
      r.contact_builds_on_release, r.contact_build_seconds, r.contact_force_seconds);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace dlsm
