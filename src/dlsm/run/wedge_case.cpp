// The slope-wedge case builder (`dlsm wedge --make-case`); see the header.
#include "dlsm/run/wedge_case.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <string_view>
#include <system_error>
#include <tuple>

#include "dlsm/core/atomic_file.hpp"
#include "dlsm/core/error.hpp"
#include "dlsm/core/orientation.hpp"
#include "dlsm/lattice/lattice.hpp"

namespace dlsm {

namespace fs = std::filesystem;

namespace {

using D = WedgeCaseDefaults;
using L = WedgeCaseLimits;

// The protocol of examples/wedge_slope (each value explained in that case file): not options, so that every
// built wedge is judged the same way.
constexpr double kGravity = 9.81;  // m/s^2
// The consolidation ends when the unbalanced-force ratio is below 1e-5 and the release is stable when the
// monitor's velocity at its end is below 1e-4 m/s: written as text in the case and the sweep command.
constexpr long long kConsolidationMaxSteps = 400000;
constexpr double kConsolidationLocalDamping = 0.8;
// A wedge that turns on its springs as it settles can creep to rest for longer than this (the asymmetric
// example: ~0.4 s time constant, +4.4 % at 0.25 s, +1.3 % at 1.5 s; docs/VERIFICATION.md). Kept at 0.25 s
// for the cost of the sweeps: `--set stages.1.duration=...` lengthens one.
constexpr double kReleaseDuration = 0.25;        // s
constexpr double kReleaseViscousDamping = 50.0;  // 1/s
constexpr double kMonitorInset = 0.6;    // particle sizes: the monitor's bounds inside the face and crest
constexpr double kSweepTolerance = 0.2;  // deg
// The sweep bracket around the analytic angle phi_c: from lo = phi_c - max(1 deg, 3 %), rounded down to 0.1
// deg, over a width of 0.2 * 2^k deg (k halvings to the tolerance) that reaches phi_c + max(2 deg, 5 %). The
// critical angles measured on the example wedges lie from 1.7 % below (largest unstable of the lift-off
// wedge) to 4.4 % above (the asymmetric wedge) their analytic values (docs/VERIFICATION.md).
constexpr double kBracketBelowDeg = 1.0, kBracketBelowRel = 0.03;
constexpr double kBracketAboveDeg = 2.0, kBracketAboveRel = 0.05;
constexpr double kMaxFriction = 89.9;  // the case reader takes friction in [0, 90)

// Reasons of the limits of WedgeCaseLimits:
// - kMinPlaneAngle: the line of intersection of planes at an angle theta moves by about 1/sin(theta) deg
//   per degree of error in a dip, and the wedge between them is a sliver of a few particles' thickness.
// - kMinWedgeParticles: the coarsest wedge the suite verifies, 3.3 at d = 0.2 m, has 24 particles (its
//   bracket within 1.92 % of the analytic angle); nothing coarser has been checked.
// - kFewWedgeParticles: the paper's 3.3 wedge at d = 0.1 m has 202 particles.
// - kMinSlabThicknessInD: a fixed slab only anchors the joint bonds, which reach d sqrt(2) across a plane.

// A TOML float: the shortest text that reads back as v, with ".0" when fmt writes an integer; a number of
// 1e5 or more as MANTISSA.0eEXPONENT with an exponent that is a multiple of 3 (32.0e9) when that reads back
// as v.
std::string num(double v) {
  auto float_text = [](std::string s) {
    if (s.find_first_of(".eEni") == std::string::npos) s += ".0";
    return s;
  };
  if (std::isfinite(v) && std::abs(v) >= 1e5) {
    const int k = 3 * static_cast<int>(std::floor(std::log10(std::abs(v)) / 3));
    const std::string text = float_text(fmt::format("{}", v / std::pow(10.0, k))) + fmt::format("e{}", k);
    if (std::strtod(text.c_str(), nullptr) == v) return text;
  }
  return float_text(fmt::format("{}", v));
}

std::string vec(const Vec3& v) {
  return fmt::format("[{}, {}, {}]", num(v.x()), num(v.y()), num(v.z()));
}

// A number in a command line: the shortest text that reads back as v.
std::string arg(double v) {
  return fmt::format("{}", v);
}

// A word of a shell command, quoted when it holds anything but [A-Za-z0-9_./:=,+@%-].
std::string shell_word(const std::string& s) {
  const bool plain = !s.empty() && std::all_of(s.begin(), s.end(), [](char ch) {
    return std::isalnum(static_cast<unsigned char>(ch)) ||
           std::string_view("_./:=,+@%-").find(ch) != std::string_view::npos;
  });
  if (plain) return s;
  std::string q = "'";
  for (char ch : s) q += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return q + "'";
}

// `text` as comment lines of at most 110 characters (but for a single longer word): `first` before the
// first line, `rest` before the others.
std::string comment_lines(const std::string& text, const std::string& first = "#   ",
                          const std::string& rest = "#     ") {
  std::string out, line = first;
  bool empty = true;
  std::size_t pos = 0;
  while (pos < text.size()) {
    const std::size_t space = text.find(' ', pos);
    const std::string word = text.substr(pos, space == std::string::npos ? std::string::npos : space - pos);
    pos = space == std::string::npos ? text.size() : space + 1;
    if (word.empty()) continue;
    if (!empty && line.size() + 1 + word.size() > 110) {
      out += line + "\n";
      line = rest;
      empty = true;
    }
    line += (empty ? "" : " ") + word;
    empty = false;
  }
  return out + line + "\n";
}

// A paragraph of the header: "# TEXT" wrapped with "# " before every line.
std::string paragraph(const std::string& text) {
  return comment_lines(text, "# ", "# ");
}

// A bullet of the header: "# - TEXT" wrapped with "#   " before the following lines.
std::string bullet(const std::string& text) {
  return comment_lines(text, "# - ", "#   ");
}

std::string plane_text(double dip, double dd) {
  return fmt::format("{}/{}", dip, dd);
}

// The unit normal as the case reader makes it from the text it reads (io/case.cpp).
Vec3 as_read(const Vec3& n) {
  return (n / n.cwiseAbs().maxCoeff()).normalized();
}

void require(bool ok, const std::string& message) {
  if (!ok) throw InputError(message);
}

// Counts the lattice points of each body (the first body that contains a point gets it, as the model does)
// and of the monitor (body 0 within [mlo, mhi]), without storing the points.
struct Counts {
  std::vector<long> bodies;
  long monitor = 0;
};
Counts count_particles(double d, const Vec3& box, const std::vector<BodyShape>& shapes, const Vec3& mlo,
                       const Vec3& mhi) {
  LatticeSpec spec;
  spec.type = LatticeType::kCubic2;
  spec.d = d;
  Counts c;
  c.bodies.assign(shapes.size(), 0);
  const double tol = 1e-9 * d;  // as model.cpp
  // Row by row in z, so that no more than one layer of points is held.
  const long nz = std::lround(box.z() / d);
  for (long k = 0; k < nz; ++k) {
    const Vec3 lo(0, 0, double(k) * d), hi(box.x(), box.y(), double(k + 1) * d);
    for (const Vec3& x : lattice_points(spec, Vec3::Zero(), {{lo, hi}})) {
      if (!(x.z() >= double(k) * d && x.z() < double(k + 1) * d)) continue;  // each layer once
      for (std::size_t b = 0; b < shapes.size(); ++b) {
        if (!shapes[b].contains(x, tol)) continue;
        ++c.bodies[b];
        if (b == 0 && (x.array() >= mlo.array()).all() && (x.array() <= mhi.array()).all()) ++c.monitor;
        break;
      }
    }
  }
  return c;
}

}  // namespace

std::string describe_mode(const analysis::WedgeResult& r) {
  using Mode = analysis::WedgeResult::Mode;
  switch (r.mode) {
    case Mode::kBothPlanes:
      return "both planes, along their line of intersection";
    case Mode::kPlaneA:
      return "plane A alone, down its dip direction (plane B lifts off)";
    case Mode::kPlaneB:
      return "plane B alone, down its dip direction (plane A lifts off)";
    case Mode::kLiftOff:
      return "no plane (it falls free)";
  }
  return "unknown";
}

// The plan is made in steps, each checking what it reads (the options' values, the planes, the wedge's place
// in the box, the analytic answer, the particle counts) before the next uses it; then the texts.
namespace {

std::string planes_option(const WedgeCaseOptions& o) {
  return fmt::format("--plane {} --plane {}", plane_text(o.dip_a, o.dd_a), plane_text(o.dip_b, o.dd_b));
}

std::string box_option(const Vec3& box) {
  return fmt::format("--box {},{},{}", arg(box.x()), arg(box.y()), arg(box.z()));
}

// The monitor: the box without kMonitorInset particle sizes at the slope face and the crest.
std::pair<Vec3, Vec3> monitor_box(const WedgeCase& c) {
  const double d = c.particle_size;
  return {Vec3(0, kMonitorInset * d, 0), Vec3(c.box.x(), c.box.y(), c.box.z() - kMonitorInset * d)};
}

void plan_values(const WedgeCaseOptions& o, WedgeCase& c) {
  c.particle_size = o.particle_size.value_or(D::kParticleSize);
  const double d = c.particle_size;
  require(std::isfinite(d) && d > 0,
          fmt::format("--particle-size {}: expected a positive length in m, e.g. 0.1", arg(d)));
  auto positive = [](const std::optional<double>& v, double def, const char* option, const char* what) {
    const double x = v.value_or(def);
    require(std::isfinite(x) && x > 0,
            fmt::format("{} {}: expected {}: a positive number", option, arg(x), what));
    return x;
  };
  c.kn = positive(o.kn, D::kJointStiffness, "--kn", "the joint normal stiffness in Pa/m");
  c.ks = positive(o.ks, D::kJointStiffness, "--ks", "the joint shear stiffness in Pa/m");
  c.youngs_modulus =
      positive(o.youngs_modulus, D::kYoungsModulus, "--youngs-modulus", "Young's modulus in Pa");
  c.density = positive(o.density, D::kDensity, "--density", "the density in kg/m^3");
  c.poissons_ratio = o.poissons_ratio.value_or(D::kPoissonsRatio);
  require(c.poissons_ratio > -1 && c.poissons_ratio < 0.5,
          fmt::format("--poissons-ratio {}: expected Poisson's ratio: a number in (-1, 0.5)",
                      arg(c.poissons_ratio)));
  c.rock = o.rock.value_or(WedgeRock::kBlock);
  c.slab_thickness = o.slab_thickness.value_or(D::kSlabThicknessInD * d);
  if (o.slab_thickness && c.rock != WedgeRock::kFixed)
    throw InputError(
        fmt::format("--slab-thickness {}: only --rock fixed models slabs of rock (the rock is a "
                    "block by default)",
                    arg(*o.slab_thickness)));
  require(std::isfinite(c.slab_thickness) && c.slab_thickness >= L::kMinSlabThicknessInD * d,
          fmt::format(
              "--slab-thickness {}: expected at least {} particle sizes ({} m at --particle-size {}): the "
              "fixed slab anchors the joint bonds, which reach d sqrt(2) across a plane",
              arg(c.slab_thickness), L::kMinSlabThicknessInD, arg(L::kMinSlabThicknessInD * d), arg(d)));
}

void check_planes(const WedgeCaseOptions& o) {
  const std::string planes_opt = planes_option(o);
  for (const auto& [dip, dd, which] :
       {std::tuple{o.dip_a, o.dd_a, "first"}, std::tuple{o.dip_b, o.dd_b, "second"}})
    require(
        dip >= 0 && dip <= 90 && std::isfinite(dd),
        fmt::format("--plane {} (the {}): expected DIP/DIPDIR with the dip in [0, 90] degrees and a finite "
                    "dip direction in degrees, e.g. 40/130",
                    plane_text(dip, dd), which));
  const Vec3 nA = normal_from_dip(o.dip_a, o.dd_a), nB = normal_from_dip(o.dip_b, o.dd_b);
  const double plane_angle = std::asin(std::min(1.0, nA.cross(nB).norm())) * 180.0 / std::numbers::pi;
  require(plane_angle >= L::kMinPlaneAngle,
          fmt::format(
              "{}: the planes are nearly parallel, {:.3g} deg apart (at least {} deg expected: the line "
              "of intersection of nearly parallel planes is ill-defined and the wedge between them a sliver)",
              planes_opt, plane_angle, L::kMinPlaneAngle));
  const std::string problem = analysis::slope_wedge_problem(o.dip_a, o.dd_a, o.dip_b, o.dd_b);
  require(problem.empty(), fmt::format("{}: {}", planes_opt, problem));
}

void place_wedge(const WedgeCaseOptions& o, WedgeCase& c) {
  const double d = c.particle_size;
  const bool box_given = o.box.has_value();
  c.box = o.box.value_or(Vec3::Constant(D::kBoxSide));
  for (int k = 0; k < 3; ++k)
    require(std::isfinite(c.box[k]) && c.box[k] > 0,
            fmt::format("--box {},{},{}: expected three positive lengths LX,LY,LZ in m", arg(c.box.x()),
                        arg(c.box.y()), arg(c.box.z())));
  for (int k = 0; k < 3; ++k) {
    const double n = c.box[k] / d;
    if (std::abs(n - std::round(n)) <= 1e-9 * n) continue;  // as given (3.2 / 0.1 is 32 to round-off)
    require(
        !box_given,
        fmt::format("--box {},{},{} with --particle-size {}: {} m is {:.4g} particle sizes; expected whole "
                    "numbers of particle sizes, so that the slope face and the crest are lattice planes",
                    arg(c.box.x()), arg(c.box.y()), arg(c.box.z()), arg(d), arg(c.box[k]), n));
    c.box[k] = std::ceil(n) * d;
  }
  if (!box_given && c.box != Vec3::Constant(D::kBoxSide))
    c.warnings.push_back(
        fmt::format("the default box {} m is not a whole number of particle sizes {}: the box is "
                    "{} x {} x {} m",
                    arg(D::kBoxSide), arg(d), arg(c.box.x()), arg(c.box.y()), arg(c.box.z())));
  const std::string box_opt = box_option(c.box);
  const double top = c.box.z();
  // The wedge at unit depth (apex at x = 0, y = 1): every offset from the apex scales with its depth.
  const analysis::SlopeWedge unit = analysis::slope_wedge(o.dip_a, o.dd_a, o.dip_b, o.dd_b, Vec3(0, 1, top));
  Vec3 apex;
  if (o.crest_point) {
    const auto [x, y] = *o.crest_point;
    const std::string opt = fmt::format("--crest-point {},{}", arg(x), arg(y));
    require(
        std::isfinite(x) && std::isfinite(y) && y > 0 && y < c.box.y(),
        fmt::format("{}: expected X,Y on the crest with 0 < Y < LY = {} (Y is the wedge's depth behind the "
                    "slope face y = 0)",
                    opt, arg(c.box.y())));
    apex = Vec3(x, y, top);
    const analysis::SlopeWedge w = analysis::slope_wedge(o.dip_a, o.dd_a, o.dip_b, o.dd_b, apex);
    require(
        w.lo.x() >= 0 && w.hi.x() <= c.box.x() && w.daylight.z() > 0,
        fmt::format("{} with {}: the wedge spans x = {:.4g} to {:.4g} m and daylights at z = {:.4g} m; "
                    "expected it inside the box (0 <= x <= {}, z > 0): move the crest point, make the wedge "
                    "shallower (a smaller Y), widen the box, or omit --crest-point to fit it automatically",
                    opt, box_opt, w.lo.x(), w.hi.x(), w.daylight.z(), arg(c.box.x())));
  } else {
    const double margin = std::max(d, 0.05 * c.box.minCoeff());
    const double width = unit.hi.x() - unit.lo.x(), height = top - unit.daylight.z();
    const double depth =
        std::min({(c.box.x() - 2 * margin) / width, c.box.y() - margin, (top - margin) / height});
    require(depth > 0, fmt::format("{}: the box leaves no room for the wedge with a margin of {} m: widen it",
                                   box_opt, arg(margin)));
    // Centred across the slope face: the wedge's x range at this depth is depth * [lo, hi] + x.
    apex = Vec3(0.5 * c.box.x() - 0.5 * depth * (unit.lo.x() + unit.hi.x()), depth, top);
  }
  c.wedge = analysis::slope_wedge(o.dip_a, o.dd_a, o.dip_b, o.dd_b, apex);
}

void plan_analytic(const WedgeCaseOptions& o, WedgeCase& c) {
  const std::string planes_opt = planes_option(o);
  c.critical_friction = analysis::critical_friction_two_plane(o.dip_a, o.dd_a, o.dip_b, o.dd_b);
  {
    const analysis::WedgeResult r0 = analysis::two_plane_wedge(o.dip_a, o.dd_a, o.dip_b, o.dd_b, 0.0);
    require(
        r0.mode != analysis::WedgeResult::Mode::kLiftOff,
        fmt::format("{}: no plane carries the wedge (N_A/W = {:.4f}, N_B/W = {:.4f}): it falls free, so no "
                    "friction angle holds it and the consolidation cannot settle it",
                    planes_opt, r0.NA_over_W, r0.NB_over_W));
    if (r0.mode != analysis::WedgeResult::Mode::kBothPlanes) {
      const bool on_a = r0.mode == analysis::WedgeResult::Mode::kPlaneA;
      require(r0.sliding_direction.y() < 0,
              fmt::format(
                  "{}: plane {} lifts off and the wedge would slide down plane {} alone, toward {:.2f} deg, "
                  "which does not daylight in the slope face (facing South)",
                  planes_opt, on_a ? "B" : "A", on_a ? "A" : "B",
                  analysis::line_orientation(r0.sliding_direction).trend_deg));
      c.warnings.push_back(fmt::format(
          "plane {} lifts off: the two-plane solution needs N_{}/W = {:.4f} < 0 (the plane would have to "
          "pull), so "
          "the wedge slides on plane {} alone and its critical friction angle is the dip of {}, {} deg",
          on_a ? "B" : "A", on_a ? "B" : "A", on_a ? r0.NB_over_W : r0.NA_over_W, on_a ? "A" : "B",
          on_a ? "A" : "B", arg(on_a ? o.dip_a : o.dip_b)));
    }
  }
  const double phi = c.critical_friction;
  const long lo10 = std::max(
      0L, static_cast<long>(std::floor((phi - std::max(kBracketBelowDeg, kBracketBelowRel * phi)) * 10)));
  const double reach = phi + std::max(kBracketAboveDeg, kBracketAboveRel * phi);
  long width10 = static_cast<long>(std::lround(kSweepTolerance * 10));
  while (double(lo10 + width10) / 10 < reach) width10 *= 2;
  c.bracket_lo = double(lo10) / 10;
  c.bracket_hi = std::min(kMaxFriction, double(lo10 + width10) / 10);
  c.tolerance = kSweepTolerance;
  require(c.bracket_hi > phi,
          fmt::format("{}: the critical friction angle {:.3f} deg leaves no room below 90 deg for a sweep",
                      planes_opt, phi));
  c.consolidation_friction = o.consolidation_friction.value_or(D::kConsolidationFriction);
  require(c.consolidation_friction >= 0 && c.consolidation_friction < 90,
          fmt::format("--consolidation-friction {}: expected a friction angle in degrees in [0, 90)",
                      arg(c.consolidation_friction)));
  require(c.consolidation_friction > c.bracket_hi,
          fmt::format(
              "--consolidation-friction {}: expected more than {} deg, the upper end of the sweep bracket "
              "(the analytic critical angle is {:.3f} deg): at a lower friction the wedge may slide before "
              "the release",
              arg(c.consolidation_friction), arg(c.bracket_hi), phi));
  c.release_friction = o.release_friction.value_or(c.bracket_hi);
  require(c.release_friction >= 0 && c.release_friction < 90,
          fmt::format("--release-friction {}: expected a friction angle in degrees in [0, 90)",
                      arg(c.release_friction)));
  c.analytic = analysis::two_plane_wedge(o.dip_a, o.dd_a, o.dip_b, o.dd_b, c.release_friction);
}

void count_wedge_particles(const WedgeCaseOptions& o, WedgeCase& c) {
  const double d = c.particle_size;
  const Vec3 nA = normal_from_dip(o.dip_a, o.dd_a), nB = normal_from_dip(o.dip_b, o.dd_b);
  const analysis::SlopeWedge& w = c.wedge;
  const std::string box_opt = box_option(c.box);
  const Vec3 T = w.apex;
  std::vector<BodyShape> shapes;
  shapes.push_back({Vec3::Zero(), c.box, {{T, as_read(-nA)}, {T, as_read(-nB)}}});
  if (c.rock == WedgeRock::kBlock) {
    shapes.push_back({Vec3::Zero(), c.box, {}});
  } else {
    const double t = c.slab_thickness;
    shapes.push_back({Vec3::Zero(), c.box, {{T, as_read(nA)}, {T - t * nA, as_read(-nA)}}});
    shapes.push_back({Vec3::Zero(), c.box, {{T, as_read(nB)}, {T - t * nB, as_read(-nB)}}});
  }
  const auto [monitor_lo, monitor_hi] = monitor_box(c);
  const Counts counts = count_particles(d, c.box, shapes, monitor_lo, monitor_hi);
  c.wedge_particles = counts.bodies[0];
  c.monitored_particles = counts.monitor;
  c.model_particles = 0;
  for (long n : counts.bodies) c.model_particles += n;
  const double d_max = std::cbrt(w.volume / double(L::kMinWedgeParticles));
  require(c.wedge_particles >= L::kMinWedgeParticles && c.monitored_particles > 0,
          fmt::format(
              "--particle-size {}: the wedge ({:.4g} m^3) holds {} particles, {} of them inside its outer "
              "layers; expected at least {} (and one inside): use a particle size of at most about {:.3g} m, "
              "or a larger wedge (--box, --crest-point)",
              arg(d), w.volume, c.wedge_particles, c.monitored_particles, L::kMinWedgeParticles, d_max));
  if (c.wedge_particles < L::kFewWedgeParticles)
    c.warnings.push_back(
        fmt::format("the wedge holds only {} particles at --particle-size {} (the paper's 3.3 wedge has 202 "
                    "at d = 0.1 m): "
                    "expect the lattice's offset of the critical angle, a few percent (docs/VERIFICATION.md)",
                    c.wedge_particles, arg(d)));
  for (std::size_t b = 1; b < shapes.size(); ++b)
    require(counts.bodies[b] > 0,
            fmt::format("{}: the rock{} holds no particle at --particle-size {}: widen the box", box_opt,
                        shapes.size() == 2 ? "" : (b == 1 ? " under plane A" : " under plane B"), arg(d)));
}

void plan_names(const WedgeCaseOptions& o, WedgeCase& c) {
  const double d = c.particle_size;
  const std::string planes_opt = planes_option(o), box_opt = box_option(c.box);
  const bool box_given = o.box.has_value();
  fs::path dir = o.dir;
  if (dir.has_filename() == false) dir = dir.parent_path();  // "out/" -> "out"
  require(!dir.empty() && dir.filename() != "." && dir.filename() != "..",
          fmt::format("--make-case '{}': expected a directory whose last component names the case, e.g. "
                      "cases/my_wedge",
                      o.dir.string()));
  c.name = dir.filename().string();
  c.case_path = dir / (c.name + ".toml");
  c.mesh_path = dir / (c.name + "_faces.obj");
  c.options.dir = dir;

  std::string cmd = fmt::format("dlsm wedge {} --make-case {}", planes_opt, shell_word(dir.string()));
  auto add = [&](bool given, const std::string& text) {
    if (given) cmd += " " + text;
  };
  add(o.particle_size.has_value(), fmt::format("--particle-size {}", arg(d)));
  add(box_given, box_opt);
  if (o.crest_point)
    add(true, fmt::format("--crest-point {},{}", arg(o.crest_point->first), arg(o.crest_point->second)));
  add(o.rock.has_value(), fmt::format("--rock {}", c.rock == WedgeRock::kBlock ? "block" : "fixed"));
  add(o.slab_thickness.has_value(), fmt::format("--slab-thickness {}", arg(c.slab_thickness)));
  add(o.consolidation_friction.has_value(),
      fmt::format("--consolidation-friction {}", arg(c.consolidation_friction)));
  add(o.release_friction.has_value(), fmt::format("--release-friction {}", arg(c.release_friction)));
  add(o.kn.has_value(), fmt::format("--kn {}", arg(c.kn)));
  add(o.ks.has_value(), fmt::format("--ks {}", arg(c.ks)));
  add(o.youngs_modulus.has_value(), fmt::format("--youngs-modulus {}", arg(c.youngs_modulus)));
  add(o.poissons_ratio.has_value(), fmt::format("--poissons-ratio {}", arg(c.poissons_ratio)));
  add(o.density.has_value(), fmt::format("--density {}", arg(c.density)));
  c.command = cmd;
  c.sweep_command = fmt::format(
      "dlsm sweep {} --parameter stages.1.joints.faces.friction --bisect {}:{} --tolerance {} --monitor "
      "wedge "
      "--criterion velocity --threshold 1e-4",
      shell_word(c.case_path.string()), arg(c.bracket_lo), arg(c.bracket_hi), arg(c.tolerance));
}

void write_mesh_text(const WedgeCaseOptions& o, WedgeCase& c) {
  const analysis::SlopeWedge& w = c.wedge;
  const double top = c.box.z();
  const std::string mesh_name = c.mesh_path.filename().string();
  auto v = [](const Vec3& p) { return fmt::format("v {} {} {}\n", arg(p.x()), arg(p.y()), arg(p.z())); };
  c.mesh_text = paragraph(fmt::format(
                    "Faces of the slope wedge of {}.toml, written by `dlsm wedge --make-case` (the "
                    "command is in the header of that file): planes A {} and B {} (dip/dip direction). "
                    "T: where their line of intersection meets the crest z = {}; S: where it daylights "
                    "in the slope face y = 0; PA, PB: where the traces of A and B on the crest meet the "
                    "slope face.",
                    c.name, plane_text(o.dip_a, o.dd_a), plane_text(o.dip_b, o.dd_b), arg(top))) +
                v(w.apex) + v(w.daylight) + v(w.crest_a) + v(w.crest_b) +
                "# plane A: triangle T S PA\nf 1 2 3\n# plane B: triangle T S PB\nf 1 2 4\n";
}

// The case file's header: the command that wrote it, the analytic answer, the wedge and the sweep command
// (~80 lines of text in the order it is read).
std::string case_header(const WedgeCaseOptions& o, const WedgeCase& c) {
  const double d = c.particle_size, top = c.box.z();
  const std::string planes_opt = planes_option(o), mesh_name = c.mesh_path.filename().string();
  const analysis::SlopeWedge& w = c.wedge;
  const analysis::WedgeResult& r = c.analytic;
  auto p4 = [](const Vec3& p) { return fmt::format("({:.4f}, {:.4f}, {:.4f})", p.x(), p.y(), p.z()); };
  std::string h = paragraph(fmt::format("Slope wedge of planes A {} and B {} (dip/dip direction), written by",
                                        plane_text(o.dip_a, o.dd_a), plane_text(o.dip_b, o.dd_b)));
  h += "#   " + c.command + "\n#\n";
  h += paragraph(
      fmt::format("Analytic (Hoek & Bray, vector method: dlsm::analysis::two_plane_wedge; `dlsm wedge {}`):",
                  planes_opt));
  h += comment_lines(fmt::format("critical friction angle {:.3f} deg: the wedge slides on {}",
                                 c.critical_friction, describe_mode(r)));
  h += comment_lines(
      fmt::format("N_A/W = {:.4f}, N_B/W = {:.4f} (two-plane solution; negative: that plane would "
                  "have to pull)",
                  r.NA_over_W, r.NB_over_W));
  h +=
      comment_lines(fmt::format("line of intersection: plunge {:.2f} deg toward {:.2f} deg",
                                w.intersection_orientation.plunge_deg, w.intersection_orientation.trend_deg));
  for (const auto& warning : c.warnings) h += comment_lines("Note: " + warning);
  h += paragraph(fmt::format(
      "Wedge: faces A = T S PA and B = T S PB ({}); T where the line of intersection meets the crest, S "
      "where it "
      "daylights in the slope face, PA and PB where the traces of A and B on the crest meet the face:",
      mesh_name));
  h += fmt::format("#   T {}, S {},\n#   PA {}, PB {}\n", p4(w.apex), p4(w.daylight), p4(w.crest_a),
                   p4(w.crest_b));
  h += comment_lines(fmt::format(
      "volume {:.4g} m^3 (weight {:.4g} kN), face A {:.4g} m^2, face B {:.4g} m^2 "
      "(crest {:.4g} m^2, slope face {:.4g} m^2)",
      w.volume, w.volume * c.density * kGravity / 1000, w.area_a, w.area_b, w.area_crest, w.area_face));
  h += comment_lines(fmt::format("at d = {} m: {} particles in the wedge, {} of them monitored, {} in all",
                                 arg(d), c.wedge_particles, c.monitored_particles, c.model_particles));
  h += "#\n" +
       paragraph(
           "Critical angle by bisection; the bracket reaches max(1 deg, 3 %) below and max(2 deg, 5 %) "
           "above the analytic angle, for the lattice's offsets measured on the example wedges, -1.7 % to "
           "+4.4 % (docs/VERIFICATION.md):");
  h += "#   " + c.sweep_command + "\n#\n";
  h += paragraph(
      "Model: the protocol of examples/wedge_slope/wedge_slope.toml, where each choice is explained.");
  h += bullet(fmt::format(
      "x East, y North, z Up; box [0, {}] x [0, {}] x [0, {}] m. The slope face is its South face y = 0 and "
      "the "
      "crest its top z = {}, both free. Gravity {} m/s^2 down. Rock: E = {:g} Pa, nu = {}, rho = {} kg/m^3.",
      arg(c.box.x()), arg(c.box.y()), arg(top), arg(top), arg(kGravity), c.youngs_modulus,
      arg(c.poissons_ratio), arg(c.density)));
  h += bullet(
      fmt::format("Body \"wedge\" (first, so that its particles are not rock) is the box above both planes. "
                  "Joint \"faces\": "
                  "the two faces only ({}), URD law without dilation, kn = {:g} Pa/m, ks = {:g} Pa/m, c = 0.",
                  mesh_name, c.kn, c.ks));
  h += bullet(
      c.rock == WedgeRock::kBlock
          ? std::string("Rock: body \"rock\", the rest of the box; its West, East, North and bottom faces "
                        "are fixed in their normal direction (the paper's set-up).")
          : fmt::format("Rock: fixed, and only two slabs of it {:.4g} m thick under the planes are "
                        "modelled (bodies rockA and rockB; a fixed particle only anchors joint bonds, "
                        "which reach d sqrt(2) across a plane).",
                        c.slab_thickness));
  h +=
      bullet(fmt::format("Stage \"consolidate\": gravity at friction {} deg with local damping {}, until the "
                         "unbalanced-force ratio "
                         "is below 1e-5. Stage \"release\": friction {} deg (swept: --parameter "
                         "stages.1.joints.faces.friction) for "
                         "{} s with viscous damping {} 1/s and no local damping; stable when the monitor's "
                         "velocity at its end is "
                         "below 1e-4 m/s (--criterion velocity --threshold 1e-4).",
                         arg(c.consolidation_friction), arg(kConsolidationLocalDamping),
                         arg(c.release_friction), arg(kReleaseDuration), arg(kReleaseViscousDamping)));
  h += bullet(fmt::format(
      "Monitor \"wedge\": the mean over the wedge's particles except its outer layer on the slope face and "
      "the "
      "crest (with nu = 0.25 such surface particles have no stiffness normal to the surface and drift). Its "
      "bounds lie {} particle sizes inside the face and the crest: right for particle sizes from {:.3g} to "
      "{:.3g} "
      "m (--set lattice.particle_size=...).",
      arg(kMonitorInset), kMonitorInset * d / 1.5, kMonitorInset * d / 0.5));

  return h;
}

std::string case_tables(const WedgeCaseOptions& o, const WedgeCase& c) {
  const double d = c.particle_size;
  const Vec3 nA = normal_from_dip(o.dip_a, o.dd_a), nB = normal_from_dip(o.dip_b, o.dd_b);
  const Vec3 T = c.wedge.apex;
  const auto [monitor_lo, monitor_hi] = monitor_box(c);
  const std::string mesh_name = c.mesh_path.filename().string();
  std::string t;
  t += fmt::format("title = \"Slope wedge A {}, B {}\"\n\n", plane_text(o.dip_a, o.dd_a),
                   plane_text(o.dip_b, o.dd_b));
  t += fmt::format("[lattice]\ntype = \"cubic2\"\nparticle_size = {}\n\n", num(d));
  t += fmt::format("[materials.rock]\nE = {}\nnu = {}\ndensity = {}\n\n", num(c.youngs_modulus),
                   num(c.poissons_ratio), num(c.density));
  const std::string box = fmt::format("box = {{ min = {}, max = {} }}\n", vec(Vec3::Zero()), vec(c.box));
  auto halfspace = [](const Vec3& p, const Vec3& n, const std::string& note) {
    return fmt::format("  # {}\n  {{ point = {}, normal = {} }},\n", note, vec(p), vec(n));
  };
  t += "[[bodies]]\nname = \"wedge\"\nmaterial = \"rock\"\n" + box + "halfspaces = [\n" +
       halfspace(T, -nA, "above plane A (-nA points out of the wedge)") +
       halfspace(T, -nB, "above plane B (-nB points out of the wedge)") + "]\n\n";
  if (c.rock == WedgeRock::kBlock) {
    t += "[[bodies]]\nname = \"rock\"\nmaterial = \"rock\"\n" + box + "\n";
  } else {
    const double s = c.slab_thickness;
    t += "[[bodies]]\nname = \"rockA\"           # fixed slab of rock under plane A\nmaterial = \"rock\"\n" +
         box + "halfspaces = [\n" + halfspace(T, nA, "below plane A") +
         halfspace(T - s * nA, -nA, fmt::format("within {:.4g} m of it", s)) + "]\n\n";
    t += "[[bodies]]\nname = \"rockB\"           # fixed slab of rock under plane B\nmaterial = \"rock\"\n" +
         box + "halfspaces = [\n" + halfspace(T, nB, "below plane B") +
         halfspace(T - s * nB, -nB, fmt::format("within {:.4g} m of it", s)) + "]\n\n";
  }
  t += fmt::format(
      "[[joints]]\nname = \"faces\"\nlaw = \"urd\"\nkn = {:<20}# Pa/m\nks = {}\n"
      "friction = {:<14}# degrees; the stages set it\ncohesion = 0.0\ntensile_strength = 0.0\n"
      "dilation = 0.0\nmesh = {{ file = \"{}\" }}\n\n",
      num(c.kn), num(c.ks), num(c.consolidation_friction), mesh_name);
  t += "[output]\nhistory_every = 200\nvtk = false\n\n";
  t += fmt::format(
      "[[output.monitors]]\nname = \"wedge\"           # the wedge without its slope-face and crest layers\n"
      "region = {{ min = {}, max = {} }}\nbody = \"wedge\"\n\n",
      vec(monitor_lo), vec(monitor_hi));
  t += fmt::format(
      "[[stages]]\nname = \"consolidate\"\nuntil_ratio = 1e-5\nmax_steps = {}\ngravity = {}\n"
      "damping = {{ local = {} }}\n[stages.joints.faces]\nfriction = {}\n",
      kConsolidationMaxSteps, vec(Vec3(0, 0, -kGravity)), num(kConsolidationLocalDamping),
      num(c.consolidation_friction));
  auto fix = [](const char* selection, const char* body, const char* components) {
    return fmt::format("[[stages.fix]]\n{}\nbody = \"{}\"\ncomponents = \"{}\"\n", selection, body,
                       components);
  };
  if (c.rock == WedgeRock::kBlock)
    t += fix("face = \"x-\"", "rock", "x") + fix("face = \"x+\"", "rock", "x") +
         fix("face = \"y+\"", "rock", "y") + fix("face = \"z-\"", "rock", "z");
  else
    t += fix("all = true", "rockA", "xyz") + fix("all = true", "rockB", "xyz");
  t += fmt::format(
      "\n[[stages]]\nname = \"release\"\nduration = {}          # s\n"
      "damping = {{ local = 0.0, viscous = {} }}   # 1/s\n[stages.joints.faces]\n"
      "friction = {}          # swept: --parameter stages.1.joints.faces.friction\n",
      num(kReleaseDuration), num(kReleaseViscousDamping), num(c.release_friction));
  return t;
}

}  // namespace

WedgeCase plan_wedge_case(const WedgeCaseOptions& o) {
  WedgeCase c;
  c.options = o;
  plan_values(o, c);
  check_planes(o);
  place_wedge(o, c);
  plan_analytic(o, c);
  count_wedge_particles(o, c);
  plan_names(o, c);
  write_mesh_text(o, c);
  c.case_text = case_header(o, c) + case_tables(o, c);
  return c;
}

void write_wedge_case(const WedgeCase& c, bool force) {
  const fs::path& dir = c.options.dir;
  std::error_code ec;
  if (fs::exists(dir, ec)) {
    if (!fs::is_directory(dir, ec))
      throw InputError(fmt::format("--make-case {}: the path exists and is not a directory", dir.string()));
    if (!force && !fs::is_empty(dir, ec))
      throw InputError(fmt::format(
          "--make-case {}: the directory exists and is not empty; expected a new or empty directory (--force "
          "replaces {} and {} in it)",
          dir.string(), c.case_path.filename().string(), c.mesh_path.filename().string()));
  } else {
    fs::create_directories(dir, ec);
    if (ec)
      throw RuntimeError(
          fmt::format("--make-case {}: cannot create the directory: {}", dir.string(), ec.message()));
  }
  // The mesh first: a case file never names a mesh that is not there.
  write_file_atomically(c.mesh_path, c.mesh_text);
  write_file_atomically(c.case_path, c.case_text);
}

}  // namespace dlsm
