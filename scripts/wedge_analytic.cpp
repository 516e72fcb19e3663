// Analytic references and model geometry for the wedge examples (examples/wedge_slope, examples/roof_wedge).
// Uses the project's analytic library (src/dlsm/analysis/wedge.hpp). Build and run (after the release build):
//   g++ -std=c++20 -O1 -I src -I /usr/include/eigen3 scripts/wedge_analytic.cpp \
//       build/release/src/dlsm/joints/libdlsm_joints.a -lfmt -o /tmp/wedge_analytic && /tmp/wedge_analytic
//   /tmp/wedge_analytic slope DIPA DDA DIPB DDB YT XT   # geometry of a two-plane wedge in a box (see below)
//   /tmp/wedge_analytic roof W SUM_A SIGMA_H            # roof wedge with a model's own weight and areas
//
// Two-plane wedge geometry used by the slope cases: the slope face is the vertical face y = 0 of the box
// (facing South, -y), the crest is the horizontal top face z = ZTOP. T = (XT, YT, ZTOP) is the point where
// the line of intersection of planes A and B meets the crest; the wedge is the tetrahedron above both planes,
// below the crest and north of the slope face: T, S (the line of intersection daylighting in the slope face),
// PA and PB (the traces of A and B on the crest meeting the slope face).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <numbers>
#include <string>
#include <vector>

#include "dlsm/analysis/wedge.hpp"

using dlsm::Vec3;
using namespace dlsm::analysis;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kZTop = 2.0;

void print_two_plane(const char* label, double dA, double aA, double dB, double aB) {
  const WedgeResult r = two_plane_wedge(dA, aA, dB, aB, 30.0);
  std::printf(
      "%s: A %g/%g, B %g/%g: mode %s, NA/W = %.4f, NB/W = %.4f, intersection plunge %.2f trend %.2f, "
      "phi_c = %.3f deg\n",
      label, dA, aA, dB, aB, to_string(r.mode).c_str(), r.NA_over_W, r.NB_over_W,
      r.intersection_orientation.plunge_deg, r.intersection_orientation.trend_deg, r.critical_friction_deg);
}

// Point on the plane (normal n through p) on the line {y = y0, z = z0}: solve for x.
double x_on_line(const Vec3& n, const Vec3& p, double y0, double z0) {
  return p.x() - (n.y() * (y0 - p.y()) + n.z() * (z0 - p.z())) / n.x();
}

void slope_geometry(double dA, double aA, double dB, double aB, double yT, double xT) {
  print_two_plane("wedge", dA, aA, dB, aB);
  const WedgeResult r = two_plane_wedge(dA, aA, dB, aB, 30.0);
  const Vec3 nA = plane_normal(dA, aA), nB = plane_normal(dB, aB);
  const Vec3 T(xT, yT, kZTop);
  const Vec3 i = r.intersection;  // downward
  if (!(i.y() < 0)) std::printf("warning: the line of intersection does not point to the slope face y = 0\n");
  const double t = yT / -i.y();
  const Vec3 S = T + t * i;
  const Vec3 PA(x_on_line(nA, T, 0.0, kZTop), 0.0, kZTop), PB(x_on_line(nB, T, 0.0, kZTop), 0.0, kZTop);
  const auto tri = [](const Vec3& a, const Vec3& b, const Vec3& c) {
    return 0.5 * (b - a).cross(c - a).norm();
  };
  const double volume = std::abs((PA - T).cross(PB - T).dot(S - T)) / 6.0;
  std::printf(
      "T  = [%.6f, %.6f, %.6f]\nS  = [%.6f, %.6f, %.6f]\nPA = [%.6f, %.6f, %.6f]\nPB = [%.6f, %.6f, %.6f]\n",
      T.x(), T.y(), T.z(), S.x(), S.y(), S.z(), PA.x(), PA.y(), PA.z(), PB.x(), PB.y(), PB.z());
  std::printf(
      "face A area %.4f m^2, face B area %.4f m^2, crest %.4f m^2, slope face %.4f m^2, volume %.4f m^3\n",
      tri(T, S, PA), tri(T, S, PB), tri(T, PA, PB), tri(S, PA, PB), volume);
  std::printf(
      "halfspace A: point T, normal -nA = [%.6f, %.6f, %.6f]\nhalfspace B: point T, normal -nB = [%.6f, "
      "%.6f, %.6f]\n",
      -nA.x(), -nA.y(), -nA.z(), -nB.x(), -nB.y(), -nB.z());
  const Vec3 c = (T + S + PA + PB) / 4.0;
  std::printf("centroid [%.4f, %.4f, %.4f]\n", c.x(), c.y(), c.z());
}

void roof(double W, double sumA, double sigma) {
  std::printf("roof wedge: W = %.1f N, sum A = %.5f m^2, sigma = %.0f Pa: phi_c = %.3f deg\n", W, sumA, sigma,
              roof_wedge_critical_friction(W, sigma, sumA, 60.0));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2 && std::strcmp(argv[1], "slope") == 0 && argc == 8) {
    slope_geometry(std::atof(argv[2]), std::atof(argv[3]), std::atof(argv[4]), std::atof(argv[5]),
                   std::atof(argv[6]), std::atof(argv[7]));
    return 0;
  }
  if (argc >= 2 && std::strcmp(argv[1], "roof") == 0 && argc == 5) {
    roof(std::atof(argv[2]), std::atof(argv[3]), std::atof(argv[4]));
    return 0;
  }
  print_two_plane("3.3", 40, 130, 60, 220);

  const Pyramid p = roof_pyramid(60.0, {30.0, 150.0, 270.0}, 1.0);
  const double W = p.volume * 2000.0 * 10.0;
  double sumA = 0;
  for (double a : p.face_areas) sumA += a;
  std::printf("3.4 pyramid: volume %.5f m^3, W = %.2f N, face area %.5f m^2 each, base area %.5f m^2\n",
              p.volume, W, p.face_area_each, p.base_area);
  for (const Vec3& v : p.apex_and_base) std::printf("  vertex [%.6f, %.6f, %.6f]\n", v.x(), v.y(), v.z());
  const double dip = 60.0 * kDeg;
  std::printf(
      "  normal stress on a 60 deg joint from horizontal sh, vertical sv: sn = sh sin^2(60) + sv cos^2(60);"
      " shear = (sh - sv) sin60 cos60\n");
  std::printf("  sh = 0.05 MPa, sv = 0: sn = %.5f MPa, tau = %.5f MPa\n", 0.05 * std::pow(std::sin(dip), 2),
              0.05 * std::sin(dip) * std::cos(dip));
  std::printf("  sh = sv = 0.05 MPa (isotropic): sn = 0.05 MPa, tau = 0\n");
  std::printf("  sh = %.5f MPa, sv = 0: sn = 0.05 MPa, tau = %.5f MPa\n", 0.05 / std::pow(std::sin(dip), 2),
              0.05 / std::pow(std::sin(dip), 2) * std::sin(dip) * std::cos(dip));
  for (double s : {0.05e6, 0.0375e6, 0.05e6 / 0.75}) roof(W, sumA, s);
  return 0;
}
