// Reduced versions of the wedge examples (paper 3.3 and 3.4, docs/VERIFICATION.md): the example case files
// on a coarser lattice (d = 0.2 m instead of 0.1 m) with fewer bisection steps, each critical friction angle
// compared with its analytic value computed here by the analytic library from the case's resolved input.
#include <gtest/gtest.h>
#include <toml++/toml.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "dlsm/analysis/wedge.hpp"
#include "dlsm/io/case.hpp"
#include "dlsm/model/joint_bonds.hpp"
#include "dlsm/run/runner.hpp"
#include "support/cli_support.hpp"

namespace dlsm {
namespace {

using namespace dlsm::testing;

struct SweepOutcome {
  double critical = NAN;          // smallest stable value found (the upper end of the last bracket)
  double largest_unstable = NAN;  // the lower end of the last bracket
  int bisection_runs = 0;
  toml::table resolved;  // base/resolved.toml: the case as run
};

SweepOutcome sweep(const std::string& case_rel, const std::string& args, const std::filesystem::path& dir) {
  const auto r =
      run_dlsm("sweep " + example(case_rel) +
                   " --parameter stages.1.joints.faces.friction --monitor wedge --criterion velocity"
                   " --threshold 1e-4 --no-plot --threads 2 --set lattice.particle_size=0.2 " +
                   args + " --out '" + dir.string() + "'",
               dir / "log");
  SweepOutcome o;
  EXPECT_EQ(r.exit_code, 0) << r.output;
  if (r.exit_code != 0) return o;
  const auto j = nlohmann::json::parse(read_file(dir / "sweep.json"));
  o.critical = j["critical"];
  o.largest_unstable = j["largest_unstable"];
  o.bisection_runs = j["bisection_runs"];
  o.resolved = toml::parse_file((dir / "base" / "resolved.toml").string());
  return o;
}

// 3.3: Hoek & Bray wedge of planes 40/130 and 60/220 under vertical gravity. At d = 0.2 m (1000 particles,
// 24 in the wedge) the bracket 32:35 is bisected to 0.375 deg (3 runs after its two ends).
// Tolerance: the paper's own error, 1.92 % of the analytic angle (0.64 deg). The bisection returns the final
// bracket [largest unstable, smallest stable] of width 0.375; both ends must lie within the bound, so the
// DLSM's critical angle does. Why it can: with c = 0 the critical angle depends only on the directions of
// the joint bonds' normals (the triangles' normals, exact) and of the weight, not on the wedge's shape; the
// lattice errors are the rotation of the discrete wedge on its springs (which spreads the mobilised friction
// over the bonds) and the velocity criterion (in the release with viscous damping c = 50 1/s an unstable
// wedge slides at its terminal velocity, 1e-4 m/s about 0.02 deg below the critical angle). Measured at
// d = 0.2 m: 33.125 deg unstable, 33.5 stable (the bisection's grid is 32 + k 0.375; docs/VERIFICATION.md).
TEST(WedgeExamples, SlopeWedgeCriticalAngleOnACoarseLattice) {
  const auto dir = temp_dir("wedge33");
  // The monitor leaves out the wedge's outer layer on the slope face and the crest (examples/wedge_slope):
  // at d = 0.2 those layers are y = 0.1 and z = 1.9.
  const SweepOutcome o = sweep("wedge_slope/wedge_slope.toml",
                               "--bisect 32:35 --tolerance 0.375"
                               " --set 'output.monitors.0.region.min=[0.0,0.15,0.0]'"
                               " --set 'output.monitors.0.region.max=[2.0,2.0,1.85]'",
                               dir);
  ASSERT_FALSE(std::isnan(o.critical));
  // The analytic reference from the case's own gravity (the planes are the mesh's, see the case file).
  const auto g = o.resolved["stages"][0]["gravity"];
  const Vec3 gravity(toml_number(g[0]), toml_number(g[1]), toml_number(g[2]));
  const double analytic = analysis::critical_friction_two_plane(40, 130, 60, 220, gravity);
  std::printf("3.3 at d = 0.2 m: critical in (%.3f, %.3f] deg, analytic %.3f deg, error %+.2f %%, %d runs\n",
              o.largest_unstable, o.critical, analytic, 100 * (o.critical - analytic) / analytic,
              o.bisection_runs);
  EXPECT_EQ(o.bisection_runs, 5);  // two ends, then 3 / 0.375 = 2^3: three halvings
  const double bound = 0.0192 * analytic;
  EXPECT_LT(std::abs(o.critical - analytic), bound);
  EXPECT_LT(std::abs(o.largest_unstable - analytic), bound);
  std::filesystem::remove_all(dir);
}

// 3.4: roof wedge, three joints dipping 60 toward 30, 150, 270, height 1 m, the case's in-situ stress tensor
// (horizontal -0.05 MPa, vertical 0) pre-loading the joints with its traction, shear included. Analytic:
// dlsm::analysis::roof_wedge_insitu with the case's density, gravity and stress (34.402 deg, the same as
// Eq. 47 with sigma_n = 0.05 MPa). At d = 0.2 m (70 particles in the wedge) the bracket 33:36.2 is bisected
// to 0.1 deg. Tolerance: the paper's error, 3.19 % (1.10 deg), for both ends of the final bracket. The
// lattice error left is the wedge's small rotation as it settles on its springs, which spreads the
// mobilised friction over the bonds, so some slip before the face average reaches its limit. (Before the
// bonds through the pyramid's edges from rock to rock were left intact, the in-situ forces, five times the
// weight, did not balance on the discrete wedge and the bracket was (35.2, 35.3].) Measured at d = 0.2 m:
// 34.7 deg unstable, 34.8 stable (+0.87 to +1.16 %; the grid is 33 + k 0.1); at d = 0.1 m see
// docs/VERIFICATION.md.
TEST(WedgeExamples, RoofWedgeCriticalAngleOnACoarseLattice) {
  const auto dir = temp_dir("wedge34");
  // The monitor leaves out the wedge's base layer (z = 0.1 at d = 0.2).
  const SweepOutcome o = sweep("roof_wedge/roof_wedge.toml",
                               "--bisect 33:36.2 --tolerance 0.1"
                               " --set 'output.monitors.0.region.min=[-1.0,-1.8,0.15]'",
                               dir);
  ASSERT_FALSE(std::isnan(o.critical));
  const auto& r = o.resolved;
  const double rho = toml_number(r["materials"]["rock"]["density"]);
  const double g = -toml_number(r["stages"][0]["gravity"][2]);
  const auto s = r["stages"][0]["initial_stress"]["stress"];
  // stress = [sxx, syy, szz, syz, sxz, sxy]
  Mat3 sigma;
  sigma << toml_number(s[0]), toml_number(s[5]), toml_number(s[4]), toml_number(s[5]), toml_number(s[1]),
      toml_number(s[3]), toml_number(s[4]), toml_number(s[3]), toml_number(s[2]);
  const double analytic =
      analysis::roof_wedge_insitu(60, {30, 150, 270}, 1.0, rho * g, sigma).critical_friction_deg;
  std::printf("3.4 at d = 0.2 m: critical in (%.3f, %.3f] deg, analytic %.3f deg, error %+.2f %%, %d runs\n",
              o.largest_unstable, o.critical, analytic, 100 * (o.critical - analytic) / analytic,
              o.bisection_runs);
  EXPECT_EQ(o.bisection_runs, 7);  // two ends, then 3.2 / 0.1 = 2^5: five halvings
  const double bound = 0.0319 * analytic;
  EXPECT_LT(std::abs(o.critical - analytic), bound);
  EXPECT_LT(std::abs(o.largest_unstable - analytic), bound);
  std::filesystem::remove_all(dir);
}

// 3.4 at the example's own d = 0.1 m: the in-situ pre-load of the joint bonds, A^D sigma . n^D each, sums on
// the discrete wedge to the traction of sigma over its three faces, which is zero for any uniform sigma
// whose traction on the (horizontal) roof vanishes: sum over a closed surface of sigma n A = 0, and
// sigma n_roof = 0 here (sigma_zz = sigma_xz = sigma_yz = 0). Before the bonds that cut through the
// pyramid's edges from rock to rock were left uncut (joints/cutting.cpp, keep_bonds_around_edges) 78 of
// the 1790 joint bonds joined two rock particles and took a share of their face's area, and the pre-load
// pushed the wedge sideways with 0.26 W and 0.12 W (docs/VERIFICATION.md). Bound: 1 % of the wedge's
// weight (the target); what is left is the faces' area that no bond represents (triangles of the
// mesh beyond the lattice), reported by the cut.
TEST(WedgeExamples, RoofWedgeInSituPreLoadBalancesOnTheDiscreteWedge) {
  const io::CaseSpec spec = io::load_case(example("roof_wedge/roof_wedge.toml"));
  const Model m = build_case_model(spec);
  ASSERT_TRUE(spec.stages.at(0).initial_stress.has_value());
  ASSERT_TRUE(spec.stages.at(0).gravity.has_value());
  const InitialStress& stress = *spec.stages[0].initial_stress;
  const auto& p = m.particles;
  std::size_t wedge = m.bodies.size();
  for (std::size_t b = 0; b < m.bodies.size(); ++b)
    if (m.bodies[b].name == "wedge") wedge = b;
  ASSERT_LT(wedge, m.bodies.size());
  double weight = 0;
  for (std::size_t i = 0; i < static_cast<std::size_t>(p.size()); ++i)
    if (p.body[i] == wedge) weight += p.mass[i] * spec.stages[0].gravity->norm();
  Vec3 force = Vec3::Zero();  // on the wedge: sigma n_out A^D per bond, n_out out of the wedge
  std::size_t bonds = 0, same_body = 0;
  for_each_group(m.joint_groups, [&](const auto& g) {
    for (std::size_t e = 0; e < g.size(); ++e) {
      const auto i = static_cast<std::size_t>(g.i[e]), j = static_cast<std::size_t>(g.j[e]);
      const bool wi = p.body[i] == wedge, wj = p.body[j] == wedge;
      ++bonds;
      if (wi == wj) {
        ++same_body;
        continue;
      }
      const Vec3 n_out = wi ? Vec3(g.normal[e]) : Vec3(-g.normal[e]);
      force += g.area[e] * (stress.at(0.5 * (p.x0[i].z() + p.x0[j].z())) * n_out);
    }
  });
  std::printf(
      "3.4 at d = 0.1 m: %zu joint bonds, %zu with both ends in one body; pre-load on the wedge "
      "(%.4f, %.4f, %.4f) W\n",
      bonds, same_body, force.x() / weight, force.y() / weight, force.z() / weight);
  EXPECT_EQ(same_body, 0u);
  EXPECT_LT(force.norm(), 0.01 * weight);
}

}  // namespace
}  // namespace dlsm
