// Rock-mass modulus of a cube with one persistent regular joint set (examples/rock_mass) against the
// equivalent continuum, 1/E_beta = 1/E + cos^2 b (cos^2 b/(kn s) + sin^2 b/(ks s)), b the angle between the
// load and the joints' normal, for b = 0, 30, 60, 90 degrees and s = 0.5, 1 m. The analytic values are
// computed from each run's resolved.toml.
#include <gtest/gtest.h>
#include <toml++/toml.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <sstream>
#include <string>

#include "support/cli_support.hpp"

namespace dlsm {
namespace {

using namespace dlsm::testing;

struct Measured {
  double modulus = 0;             // p (L - d) / (u_bottom - u_top)
  double gauge = 1;               // L / (L - d)
  double added_compliance_z = 0;  // summary.json crack_tensors: Oda's added compliance along z, 1/Pa
  double E = 0, kn = 0, ks = 0;
  int steps = 0;
  double seconds = 0;
};

Measured run_cube(const std::string& sets, const std::string& name,
                  const std::string& case_file = "rock_mass/rock_mass.toml") {
  const auto dir = temp_dir("rock_mass_" + name);
  const auto r = run_dlsm(
      "run " + example(case_file) + " -q --threads 2 --out '" + dir.string() + "' " + sets, dir / "log.txt");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  const auto in = toml::parse_file((dir / "resolved.toml").string());
  Measured m;
  m.E = toml_number(in["materials"]["rock"]["E"]);
  const double d = toml_number(in["lattice"]["particle_size"]);
  const double p = toml_number(in["stages"][0]["pressure"][0]["value"]);
  const double L =
      toml_number(in["bodies"][0]["box"]["max"][2]) - toml_number(in["bodies"][0]["box"]["min"][2]);
  if (in["joints"].as_array() && !in["joints"].as_array()->empty()) {
    m.kn = toml_number(in["joints"][0]["kn"]);
    m.ks = toml_number(in["joints"][0]["ks"]);
  }
  const auto s = summary(dir);
  const double shortening =
      s["monitors"]["bottom"]["uz"].get<double>() - s["monitors"]["top"]["uz"].get<double>();
  m.modulus = p * (L - d) / shortening;
  m.gauge = L / (L - d);
  if (s["crack_tensors"].is_object()) m.added_compliance_z = s["crack_tensors"]["added_compliance"][2];
  m.steps = s["steps"].get<int>();
  m.seconds = s["wall_seconds"].get<double>();
  std::filesystem::remove_all(dir);
  return m;
}

// The equivalent-continuum modulus of rock of modulus E with the set (kn, ks, s) at angle beta.
double equivalent_modulus(double E, double kn, double ks, double s, double beta_deg) {
  const double b = beta_deg * std::numbers::pi / 180.0, c2 = std::cos(b) * std::cos(b), s2 = 1.0 - c2;
  return 1.0 / (1.0 / E + c2 * (c2 / (kn * s) + s2 / (ks * s)));
}

// Reduced in CI: 21 particles across (d = 0.1 m), a few seconds a run, kn = 4 GPa/m, ks = 2 GPa/m at both
// spacings. What the lattice gives, measured and explained in docs/VERIFICATION.md "Rock mass":
//  - its free lateral faces make the whole cube about 0.67/n = 3 % soft ("Where the uniaxial error comes
//    from"), so the closed form is evaluated with the intact cube's modulus measured on the same lattice;
//  - a joint bond replaces the rock spring across one particle gap d, so each joint plane adds its own
//    error: at beta = 0 it removes d/E of rock compliance (the closed form is then missed by +17 % at
//    s = 0.5 m, +7.7 % at d = 0.05 m), a joint parallel to the load softens the cube like a partial free
//    surface (-5.5 % at beta = 90); the example removes the rock's rotation from the joint bonds
//    (solver.joint_rotation = "removed"): with the paper's whole relative displacement the free cube's
//    blocks turn to relieve the inclined joints' shear springs and beta = 30-60 come out about 8 % soft at
//    any particle size. The 3 % of the issue is reached at beta = 60 only (at 30 the beta = 0 error of the
//    normal part remains, +7 %). What is asserted is what the lattice must
//    satisfy:
//    (1) at beta = 0 the lattice's own closed form, 1/E_0 = 1/E_i + (1/kn - d/E_i)/s (the column of n - 1
//        gaps of which (L - d)/s are joints), to the 3 %;
//    (2) at every angle the error is a compliance per joint plane: the excess compliance over the closed form
//        at s = 0.5 m (twice the planes) is twice that at s = 1 m, to 10 % (the excess is 3 to 15 % of the
//        compliance, so the relaxation to until_ratio = 1e-6 enters it tenfold, and the mean number of planes
//        a vertical line crosses differs from (L - d) cos(beta)/s by up to 1.7 % at beta = 30, computed from
//        the lattice's positions);
//    (3) at beta = 60 (shear-dominated, where the rotation mattered) the closed form itself to the issue's
//        3 % at both spacings (-2.1 % and -1.2 % measured).
TEST(ExampleRockMass, ModulusAgainstTheEquivalentContinuum) {
  const Measured intact = run_cube("--set 'joints=[]'", "intact");
  std::printf("rock mass intact: E %.6g Pa, input %.6g Pa, error %+.4f, %d steps, %.1f s\n", intact.modulus,
              intact.E, intact.modulus / intact.E - 1, intact.steps, intact.seconds);
  const double d = 0.1;  // lattice.particle_size of the example
  for (double beta : {0.0, 30.0, 60.0, 90.0}) {
    double excess[2] = {0, 0};  // measured minus closed-form compliance at s = 0.5, 1 m
    for (int k = 0; k < 2; ++k) {
      const double s = k == 0 ? 0.5 : 1.0;
      std::ostringstream sets;
      sets << "--set joints.0.set.dip=" << beta << " --set joints.0.set.spacing=" << s;
      const Measured m = run_cube(sets.str(), "jointed");
      const double lattice_ref = equivalent_modulus(intact.modulus, m.kn, m.ks, s, beta);
      const double input_ref = equivalent_modulus(m.E, m.kn, m.ks, s, beta);
      excess[k] = 1.0 / m.modulus - 1.0 / lattice_ref;
      std::printf(
          "rock mass s = %.2f m, beta = %2.0f: E %.6g Pa; closed form with the measured intact E %.6g Pa "
          "(error %+.4f), with the input E %.6g Pa (error %+.4f); %d steps, %.1f s\n",
          s, beta, m.modulus, lattice_ref, m.modulus / lattice_ref - 1, input_ref, m.modulus / input_ref - 1,
          m.steps, m.seconds);
      if (beta == 0.0) {
        const double gaps = 1.0 / (1.0 / intact.modulus + (1.0 / m.kn - d / intact.modulus) / s);
        std::printf("rock mass s = %.2f m, beta = 0: lattice form %.6g Pa, error %+.4f\n", s, gaps,
                    m.modulus / gaps - 1);
        EXPECT_NEAR(m.modulus / gaps, 1.0, 0.03) << "s = " << s;  // (1)
      }
      if (beta == 60.0) {
        EXPECT_NEAR(m.modulus / lattice_ref, 1.0, 0.03) << "s = " << s;  // (3)
      }
    }
    std::printf("rock mass beta = %2.0f: excess compliance per plane, s = 0.5 / s = 1: %.4f\n", beta,
                excess[0] / excess[1]);
    EXPECT_NEAR(excess[0] / excess[1], 2.0, 0.2) << "beta = " << beta;  // (2)
  }
}

// examples/rock_mass/rock_mass_dfn.toml, one realisation (seed 1) of its two-set fracture network: the
// cube's modulus against Oda's non-interacting crack estimate from its crack tensor (summary.json),
// 1/E_oda = 1/E_i + (L / (L - d)) dS_z (the tensor is per model volume L^3, the gauge spans L - d; with the
// intact cube's E_i measured on the same lattice). The network softens the cube, and less than Oda's estimate
// says: the fractures end inside the rock, whose bridges the estimate leaves out, and each cut bond
// replaces one particle gap of rock (the persistent set's +17 % above). Measured over 10 realisations,
// +9.0 % (sd 1.7 %) above the estimate at d = 0.1 m (docs/VERIFICATION.md "Rock mass",
// scripts/dfn_modulus.py).
TEST(ExampleRockMass, DfnCubeIsSofterThanIntactAndStifferThanOdasEstimate) {
  const Measured intact = run_cube("--set 'joints=[]'", "dfn_intact", "rock_mass/rock_mass_dfn.toml");
  const Measured m = run_cube("", "dfn", "rock_mass/rock_mass_dfn.toml");
  ASSERT_GT(m.added_compliance_z, 0.0);
  const double oda = 1.0 / (1.0 / intact.modulus + m.gauge * m.added_compliance_z);
  std::printf("rock mass DFN seed 1: E_z %.6g Pa, Oda %.6g Pa (%+.4f), intact %.6g Pa; %d steps\n", m.modulus,
              oda, m.modulus / oda - 1, intact.modulus, m.steps);
  EXPECT_LT(m.modulus, intact.modulus);
  EXPECT_GT(m.modulus, oda);
}

}  // namespace
}  // namespace dlsm
