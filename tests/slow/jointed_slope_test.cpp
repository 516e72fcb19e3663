// Paper example 3.5, the jointed slope (examples/jointed_slope): CI runs a coarse version and checks the
// failure mode from what the run wrote (history.csv, broken_bonds.csv, resolved.toml): the columns between
// the 80 deg joints topple, the blocks break in tension through the columns from their feet upward, and the
// crest moves outward.
//
// Coarse version: d = 5 mm (two particles across a 10 mm column), u_n* = 4.5e-7 m (the paper's break
// strain u_n*/d = 9e-5 kept), and a slab of two particle layers (10 mm) instead of 22 mm: the large faces are
// fixed in y and the geometry does not vary along y, so the motion is plane strain and the thickness only
// scales the particle count (14 772 particles). The gravity ramp keeps the case's rate (20 g per ms) and
// stops at 16 ms (320 g), well after the failure starts (near 90 g).
#include <gtest/gtest.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "support/cli_support.hpp"

namespace dlsm {
namespace {

using namespace dlsm::testing;

TEST(ExampleJointedSlope, ColumnsToppleBreakingFromTheirFeetUpAndTheCrestMovesOut) {
  const auto dir = temp_dir("jointed_slope");
  std::ostringstream args;
  args << "run " << example("jointed_slope/jointed_slope.toml") << " -q --threads 1 --out '" << dir.string()
       << "' --set lattice.particle_size=0.005 --set materials.rock.un_star=4.5e-7"
       << " --set 'bodies.0.box.max=[0.65,0.01,0.06]' --set 'bodies.1.box.max=[0.65,0.01,0.39]'"
       << " --set stages.0.duration=0.016 --set stages.0.gravity_ramp.duration=0.016"
       << " --set 'stages.0.gravity=[0.0,0.0,-3139.2]' --set output.vtk=false --set output.history_every=100";
  const auto r = run_dlsm(args.str(), dir / "log.txt");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto s = summary(dir);
  const auto in = toml::parse_file((dir / "resolved.toml").string());
  const double d = toml_number(in["lattice"]["particle_size"]);
  const double z_base =
      toml_number(in["bodies"][1]["box"]["min"][2]);  // foot of the columns (top of the toe)
  const double z_crest = toml_number(in["bodies"][1]["box"]["max"][2]);
  const double height = z_crest - z_base;  // slope height, 0.33 m

  const Csv h = read_csv(dir / "history.csv");
  ASSERT_GT(h.rows(), 10u);
  const std::size_t last = h.rows() - 1;
  const double ux_a = h.at(last, "A.ux"), ux_mid = h.at(last, "A_mid.ux"), ux_base = h.at(last, "A_base.ux");
  const double ux_b = h.at(last, "B.ux"), ux_toe = h.at(last, "toe.ux");

  // Gravity of the ramp at time t, and the first history row with a broken block bond.
  const double g_end = std::abs(toml_number(in["stages"][0]["gravity"][2]));
  const double ramp = toml_number(in["stages"][0]["gravity_ramp"]["duration"]);
  auto g_at = [&](double t) { return g_end * std::min(t / ramp, 1.0); };
  long first_break = -1;
  for (std::size_t k = 0; k < h.rows() && first_break < 0; ++k)
    if (h.at(k, "broken_continuum") > 0) first_break = static_cast<long>(k);

  const Csv b = read_csv(dir / "broken_bonds.csv");
  std::size_t continuum = 0, tension = 0, in_band = 0, upper = 0;
  // Band at the columns' bases: the lowest tenth of the slope's height (and the bonds that cross from the
  // columns into the toe, within d below it).
  const double band = 0.1 * height;
  for (std::size_t k = 0; k < b.rows(); ++k) {
    if (b.cell(k, "kind") != "continuum") continue;
    ++continuum;
    if (b.cell(k, "mode") == "tension") ++tension;
    const double z = b.at(k, "z");
    if (z >= z_base - d && z <= z_base + band) ++in_band;
    if (z > z_base + 0.5 * height) ++upper;
  }
  // The band's share of the slope's cross-section, a trapezoid from the back (x = 0) to the face, which
  // passes through the crest (x_c, z_crest) with outward normal (sin b, 0, cos b), b = 61 deg:
  // width(z) = x_c + (z_crest - z) tan b, so its area below z_base + dz is x_foot dz - dz^2 tan(b) / 2.
  const double x_c = toml_number(in["bodies"][1]["halfspaces"][0]["point"][0]);
  const double tan_b = toml_number(in["bodies"][1]["halfspaces"][0]["normal"][2]) /
                       toml_number(in["bodies"][1]["halfspaces"][0]["normal"][0]);  // 1 / tan(61 deg)
  const double x_foot = x_c + height * tan_b;
  auto area_below = [&](double dz) { return x_foot * dz - dz * dz * tan_b / 2; };
  const double band_share = area_below(band) / area_below(height);
  const double broken_share = continuum ? static_cast<double>(in_band) / static_cast<double>(continuum) : 0.0;

  std::printf(
      "jointed slope d=%.3f: %d steps, %.1f s; ux A %.4g m, A_mid %.4g, A_base %.4g, B %.4g, toe %.4g; "
      "broken continuum bonds %zu (tension %zu), in the base band %.3f (band's area share %.3f), in the "
      "upper "
      "half %zu\n",
      d, s["steps"].get<int>(), s["wall_seconds"].get<double>(), ux_a, ux_mid, ux_base, ux_b, ux_toe,
      continuum, tension, broken_share, band_share, upper);

  // 1. Normal failure only: the case sets u_n* and leaves u_s* infinite, so every block bond that broke
  //    broke in tension; and blocks did break (the failure is not joint slip alone).
  EXPECT_GT(continuum, 0u);
  EXPECT_EQ(tension, continuum);

  // 2. The crest moves outward (+x, out of the slope), by a displacement of the order of the slope's
  //    deformation scale rho g H^2 / E at the final gravity (0.34 mm at 320 g), not a numerical residue: at
  //    least half of it. And it moves more per unit gravity once the blocks break: elastic blocks on
  //    cohesionless frictional joints respond in proportion to gravity (the joints lose their 5 kPa
  //    cohesion at their first tension, sigma_t = 0, long before the blocks break), so without block failure
  //    ux/g would stay at its value when the first block bond breaks.
  ASSERT_GE(first_break, 0) << "no block bond broke";
  const double g_first = g_at(h.at(static_cast<std::size_t>(first_break), "time"));
  const double ux_first = h.at(static_cast<std::size_t>(first_break), "A.ux");
  const double rho = toml_number(in["materials"]["rock"]["density"]),
               E = toml_number(in["materials"]["rock"]["E"]);
  const double scale = rho * g_end * height * height / E;
  std::printf(
      "first block bond broke at %.1f g (crest ux %.4g m); end %.1f g; (ux/g)_end / (ux/g)_first = %.3f; "
      "crest ux / (rho g H^2 / E) = %.3f\n",
      g_first / 9.81, ux_first, g_end / 9.81, (ux_a / g_end) / (ux_first / g_first), ux_a / scale);
  EXPECT_GT(ux_a, 0.5 * scale);
  EXPECT_GT(ux_b, 0.5 * scale);
  EXPECT_GT(ux_first, 0.0);
  EXPECT_GT(ux_a / g_end, ux_first / g_first);

  // 3. Toppling, not sliding: along the column through the crest the outward displacement grows from its
  //    foot to its top (a rotation about the base; a slide of the upper slope would move the column's
  //    points alike), and the foot of the column and the foot of the face stay nearly still (< 20 % of the
  //    crest's motion: the slope does not translate as a whole on its base).
  EXPECT_GT(ux_a, ux_mid);
  EXPECT_GT(ux_mid, ux_base);
  EXPECT_LT(std::abs(ux_base), 0.2 * ux_a);
  EXPECT_LT(std::abs(ux_toe), 0.2 * ux_a);

  // 4. Where the blocks break: through the columns, from their feet up into the upper half of the slope.
  //    Both ends hold at every resolution (docs/VERIFICATION.md, "Jointed slope"), whereas how many of the
  //    broken bonds lie at the feet does not: 1.65 x the lowest tenth's area share at d = 5 mm (this slab),
  //    1.55 x for the full 22 mm slab at 5 mm, 1.50 x at 10/3 mm, but 0.47 x at the paper's d = 2 mm, where
  //    the cracks form a band that crosses the columns above their feet on its way from the toe to the crest.
  //    So: some block bonds broke in the lowest tenth (the columns' feet, where the toppling starts) and some
  //    in the upper half (the failure does not stay at the base).
  EXPECT_GT(in_band, 0u);
  EXPECT_GT(upper, 0u);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace dlsm
