// Tests of the bond-cutting algorithm (paper Eqs. 12-23): every branch, first-triangle assignment, A^D and
// the area represented by the cut bonds of a cubic II lattice.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <random>
#include <string>

#include "dlsm/joints/joints.hpp"
#include "support/lattice_helpers.hpp"

namespace dlsm::joints {
namespace {

std::string sci(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3e", v);
  return buf;
}

// Right triangle in z = 0, normal +z, S = 2: inside iff x >= 0, y >= 0, x + y <= 2.
const Triangle kTri{Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(0, 2, 0)};

CutTest vertical_bond(double x, double y, double z0, double z1, const Triangle& t = kTri) {
  return test_bond_triangle(Vec3(x, y, z0), Vec3(x, y, z1), t);
}

TEST(CutBranches, BondOnThePlaneIsNotCut) {
  EXPECT_EQ(test_bond_triangle(Vec3(0.2, 0.2, 0), Vec3(0.6, 0.3, 0), kTri), CutTest::kOnPlane);
  // Within the relative zero tolerance (1e-9 |AB|) is still "on the plane".
  EXPECT_EQ(test_bond_triangle(Vec3(0.2, 0.2, 1e-11), Vec3(0.6, 0.3, -1e-11), kTri), CutTest::kOnPlane);
}

TEST(CutBranches, BothEndsOnOneSideAreNotCut) {
  EXPECT_EQ(vertical_bond(0.5, 0.5, 0.1, 0.9), CutTest::kSameSide);
  EXPECT_EQ(vertical_bond(0.5, 0.5, -0.1, -0.9), CutTest::kSameSide);
}

TEST(CutBranches, OneEndOnThePlaneUsesTheMidpoint) {
  EXPECT_EQ(vertical_bond(0.5, 0.5, 0.0, 1.0), CutTest::kCut);                // d^M > 0
  EXPECT_EQ(vertical_bond(0.5, 0.5, 1.0, 0.0), CutTest::kCut);                // B on the plane
  EXPECT_EQ(vertical_bond(0.5, 0.5, 0.0, -1.0), CutTest::kMidpointNegative);  // d^M < 0
  EXPECT_EQ(vertical_bond(0.5, 0.5, -1.0, 0.0), CutTest::kMidpointNegative);
  // A tiny offset counts as zero: still the midpoint rule, not a crossing.
  EXPECT_EQ(vertical_bond(0.5, 0.5, -1e-12, 1.0), CutTest::kCut);
  EXPECT_EQ(vertical_bond(0.5, 0.5, 1e-12, -1.0), CutTest::kMidpointNegative);
  // The end on the plane but outside the triangle: not cut.
  EXPECT_EQ(vertical_bond(1.5, 1.5, 0.0, 1.0), CutTest::kOutside);
  // The midpoint rule follows the triangle's orientation: DFE points down.
  const Triangle flipped{kTri.a, kTri.c, kTri.b};
  EXPECT_EQ(vertical_bond(0.5, 0.5, 0.0, 1.0, flipped), CutTest::kMidpointNegative);
  EXPECT_EQ(vertical_bond(0.5, 0.5, 0.0, -1.0, flipped), CutTest::kCut);
}

TEST(CutBranches, CrossingInsideAndOutside) {
  EXPECT_EQ(vertical_bond(0.5, 0.5, -0.5, 0.5), CutTest::kCut);
  EXPECT_EQ(test_bond_triangle(Vec3(0.2, 0.3, -0.4), Vec3(0.9, 0.1, 0.7), kTri), CutTest::kCut);
  EXPECT_EQ(vertical_bond(1.5, 1.5, -0.5, 0.5), CutTest::kOutside);
  EXPECT_EQ(vertical_bond(-0.1, 0.5, -0.5, 0.5), CutTest::kOutside);
  EXPECT_EQ(vertical_bond(1.0 + 1e-6, 1.0, -0.5, 0.5), CutTest::kOutside);  // just beyond the hypotenuse
  // An oblique bond whose end points are above the triangle but whose crossing point is outside.
  EXPECT_EQ(test_bond_triangle(Vec3(0.5, 0.5, 0.5), Vec3(3.5, 0.5, -0.5), kTri), CutTest::kOutside);
}

TEST(CutBranches, CrossingOnAnEdgeOrAVertexIsCut) {
  EXPECT_EQ(vertical_bond(1.0, 1.0, -0.5, 0.5), CutTest::kCut);  // hypotenuse EF
  EXPECT_EQ(vertical_bond(1.0, 0.0, -0.5, 0.5), CutTest::kCut);  // DE
  EXPECT_EQ(vertical_bond(0.0, 0.7, -0.5, 0.5), CutTest::kCut);  // FD
  EXPECT_EQ(vertical_bond(0.0, 0.0, -0.5, 0.5), CutTest::kCut);  // D
  EXPECT_EQ(vertical_bond(2.0, 0.0, -0.5, 0.5), CutTest::kCut);  // E
  EXPECT_EQ(vertical_bond(0.0, 2.0, -0.5, 0.5), CutTest::kCut);  // F
  // Same on an inclined triangle far from the origin (relative tolerances).
  const Vec3 o(1e4, -2e4, 3e3);
  const Triangle t{o + Vec3(0, 0, 0), o + Vec3(2, 0, 1), o + Vec3(0, 2, 1)};
  const Vec3 on_edge = o + Vec3(1, 1, 1);  // midpoint of EF
  const Vec3 n = (t.b - t.a).cross(t.c - t.a).normalized();
  EXPECT_EQ(test_bond_triangle(on_edge - 0.3 * n, on_edge + 0.4 * n, t), CutTest::kCut);
  EXPECT_EQ(test_bond_triangle(t.b - 0.3 * n, t.b + 0.4 * n, t), CutTest::kCut);
}

TEST(CutBranches, DegenerateAndNonFinite) {
  const Triangle line{Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(2, 0, 0)};
  EXPECT_EQ(vertical_bond(0.5, 0.0, -1, 1, line), CutTest::kDegenerateTriangle);
  EXPECT_EQ(vertical_bond(0.5, std::nan(""), -1, 1), CutTest::kNonFinite);
}

// A bond going up from i to j and one going down, each crossing kTri.
TEST(CutBonds, NormalIsOrientedFromIToJ) {
  const std::vector<Vec3> x{Vec3(0.5, 0.5, -0.5), Vec3(0.5, 0.5, 0.5), Vec3(0.3, 0.3, 0.5),
                            Vec3(0.4, 0.3, -0.5)};
  const std::vector<Index> bi{0, 2}, bj{1, 3};
  const CutResult r = cut_bonds(x, bi, bj, {{"j", {kTri}}});
  ASSERT_EQ(r.bonds_cut(), 2u);
  EXPECT_TRUE(r.normal[0].isApprox(Vec3(0, 0, 1)));
  EXPECT_TRUE(r.normal[1].isApprox(Vec3(0, 0, -1)));
  for (int e = 0; e < 2; ++e) EXPECT_GT(r.normal[e].dot(x[bj[e]] - x[bi[e]]), 0);
  // Reversing the triangle's orientation does not change the oriented normals of crossing bonds.
  const CutResult f = cut_bonds(x, bi, bj, {{"j", {Triangle{kTri.a, kTri.c, kTri.b}}}});
  EXPECT_TRUE(f.normal[0].isApprox(r.normal[0]));
  EXPECT_TRUE(f.normal[1].isApprox(r.normal[1]));
}

TEST(CutBonds, ABondCrossedByTwoJointsGoesToTheFirst) {
  const std::vector<Vec3> x{Vec3(0.5, 0.5, -0.5), Vec3(0.5, 0.5, 0.5)};
  const Triangle upper{Vec3(0, 0, 0.2), Vec3(2, 0, 0.2), Vec3(0, 2, 0.2)};
  for (const bool index : {true, false}) {
    CutOptions o;
    o.use_spatial_index = index;
    const CutResult r = cut_bonds(x, {0}, {1}, {{"A", {kTri}}, {"B", {upper}}}, o);
    EXPECT_EQ(r.joint[0], 0);
    EXPECT_EQ(r.triangle[0], 0);
    EXPECT_EQ(r.joints[0].bonds_cut, 1u);
    EXPECT_EQ(r.joints[1].bonds_cut, 0u);
    EXPECT_EQ(r.bonds_per_triangle_count[1][0], 0);
    const CutResult s = cut_bonds(x, {0}, {1}, {{"B", {upper}}, {"A", {kTri}}}, o);
    EXPECT_EQ(s.joint[0], 0);
    EXPECT_EQ(s.joints[0].name, "B");
    EXPECT_EQ(s.joints[1].bonds_cut, 0u);
  }
}

TEST(CutBonds, SharedEdgeGoesToTheFirstTriangle) {
  // Square [0,2]^2 split along its diagonal into two triangles; a bond through the diagonal.
  const Triangle t0{Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(2, 2, 0)};
  const Triangle t1{Vec3(0, 0, 0), Vec3(2, 2, 0), Vec3(0, 2, 0)};
  const std::vector<Vec3> x{Vec3(1, 1, -0.5), Vec3(1, 1, 0.5)};
  EXPECT_EQ(cut_bonds(x, {0}, {1}, {{"j", {t0, t1}}}).triangle[0], 0);
  EXPECT_EQ(cut_bonds(x, {0}, {1}, {{"j", {t1, t0}}}).triangle[0], 0);
  const CutResult r = cut_bonds(x, {0}, {1}, {{"j", {t1, t0}}});
  EXPECT_EQ(r.bonds_per_triangle_count[0][0], 1);
  EXPECT_EQ(r.bonds_per_triangle_count[0][1], 0);
  EXPECT_EQ(r.joints[0].triangles_without_bonds, 1u);
}

// kTri (S = 2) is crossed by 4 bonds, a second triangle (S = 0.5) by 1, a third by none; the bonds are
// `length` long and cross the triangles' plane z = 0.
struct ThreeTriangles {
  std::vector<Vec3> x;
  std::vector<Index> bi, bj;
  CutResult r;
  explicit ThreeTriangles(double length) {
    auto bond = [&](Vec3 a, Vec3 b) {
      bi.push_back(static_cast<Index>(x.size()));
      x.push_back(a);
      bj.push_back(static_cast<Index>(x.size()));
      x.push_back(b);
    };
    const double h = 0.5 * length;
    for (const double s : {0.2, 0.4, 0.6, 0.8}) bond(Vec3(s, 0.3, -h), Vec3(s, 0.3, h));
    bond(Vec3(5.2, 0.2, -h), Vec3(5.2, 0.2, h));
    bond(Vec3(3, 3, -h), Vec3(3, 3, h));  // misses everything
    const Triangle small{Vec3(5, 0, 0), Vec3(6, 0, 0), Vec3(5, 1, 0)};
    const Triangle far{Vec3(9, 0, 0), Vec3(10, 0, 0), Vec3(9, 1, 0)};
    r = cut_bonds(x, bi, bj, {{"j", {kTri, small, far}}});
  }
};

// Bonds 0.4 long: every triangle is wider than the lattice (inradius 0.59, 0.29, 0.29 >= half a bond),
// so Eq. 23 holds triangle by triangle and the empty one's area is lost (it lies where no bond is).
TEST(CutBonds, RepresentativeAreaIsTriangleAreaOverBondCount) {
  const ThreeTriangles t(0.4);
  const CutResult& r = t.r;
  for (int e = 0; e < 4; ++e) EXPECT_DOUBLE_EQ(r.area[e], 0.5);
  EXPECT_DOUBLE_EQ(r.area[4], 0.5);
  EXPECT_EQ(r.joint[5], -1);
  EXPECT_EQ(r.triangle[5], -1);
  EXPECT_EQ(r.area[5], 0.0);
  EXPECT_TRUE(r.normal[5].isZero());
  EXPECT_EQ(r.bonds_per_triangle_count[0], (std::vector<std::int32_t>{4, 1, 0}));
  EXPECT_DOUBLE_EQ(r.joints[0].represented_area, 2.5);
  EXPECT_DOUBLE_EQ(r.joints[0].triangle_area, 3.0);
  EXPECT_DOUBLE_EQ(r.joints[0].lost_area, 0.5);
  EXPECT_EQ(r.joints[0].triangles_without_bonds, 1u);
  EXPECT_EQ(r.joints[0].pooled_triangles, 0u);
  EXPECT_EQ(r.joints[0].bonds_cut, 5u);
}

// Bonds 2 long: every triangle is narrower than the lattice (inradius below 1), and one cuts no bond: the
// surface's 3 m^2 are spread evenly over its 5 bonds, nothing is lost.
TEST(CutBonds, NarrowTrianglesPoolTheirAreaWhenOneCutsNoBond) {
  const ThreeTriangles t(2.0);
  const CutResult& r = t.r;
  for (int e = 0; e < 5; ++e) EXPECT_DOUBLE_EQ(r.area[e], 0.6);
  EXPECT_EQ(r.area[5], 0.0);
  EXPECT_DOUBLE_EQ(r.joints[0].represented_area, 3.0);
  EXPECT_DOUBLE_EQ(r.joints[0].lost_area, 0.0);
  EXPECT_EQ(r.joints[0].triangles_without_bonds, 1u);
  EXPECT_EQ(r.joints[0].pooled_triangles, 3u);
  // The same triangles all cut by a bond keep Eq. 23 triangle by triangle.
  std::vector<Vec3> x = t.x;
  x[10] = Vec3(9.2, 0.2, -1);
  x[11] = Vec3(9.2, 0.2, 1);
  const CutResult all = cut_bonds(x, t.bi, t.bj,
                                  {{"j",
                                    {kTri, Triangle{Vec3(5, 0, 0), Vec3(6, 0, 0), Vec3(5, 1, 0)},
                                     Triangle{Vec3(9, 0, 0), Vec3(10, 0, 0), Vec3(9, 1, 0)}}}});
  EXPECT_DOUBLE_EQ(all.area[0], 0.5);
  EXPECT_DOUBLE_EQ(all.area[4], 0.5);
  EXPECT_DOUBLE_EQ(all.area[5], 0.5);
  EXPECT_EQ(all.joints[0].pooled_triangles, 0u);
}

// A wide triangle with bonds keeps its S / n^TC and also receives the narrow triangles' pool when none of
// them cuts a bond (and they hold more than 0.5 % of the surface).
TEST(CutBonds, NarrowTrianglesWithoutBondsGiveTheirAreaToTheSurfacesBonds) {
  const Triangle wide{Vec3(0, 0, 0), Vec3(4, 0, 0), Vec3(0, 4, 0)};       // S = 8, inradius 1.17
  const Triangle sliver{Vec3(6, 0, 0), Vec3(10, 0, 0), Vec3(6, 0.1, 0)};  // S = 0.2, inradius 0.05
  std::vector<Vec3> x;
  std::vector<Index> bi, bj;
  for (const double s : {0.5, 1.0, 1.5, 2.0}) {
    bi.push_back(static_cast<Index>(x.size()));
    x.emplace_back(s, 0.5, -0.5);
    bj.push_back(static_cast<Index>(x.size()));
    x.emplace_back(s, 0.5, 0.5);
  }
  const CutResult r = cut_bonds(x, bi, bj, {{"j", {wide, sliver}}});
  for (int e = 0; e < 4; ++e) EXPECT_DOUBLE_EQ(r.area[e], 2.0 + 0.05);
  EXPECT_DOUBLE_EQ(r.joints[0].represented_area, 8.2);
  EXPECT_EQ(r.joints[0].pooled_triangles, 1u);
  // A sliver of 0.25 % of the surface (below the 0.5 % that Eq. 23 may lose) changes nothing.
  const Triangle thin{Vec3(6, 0, 0), Vec3(10, 0, 0), Vec3(6, 0.01, 0)};  // S = 0.02
  const CutResult t = cut_bonds(x, bi, bj, {{"j", {wide, thin}}});
  for (int e = 0; e < 4; ++e) EXPECT_DOUBLE_EQ(t.area[e], 2.0);
  EXPECT_EQ(t.joints[0].pooled_triangles, 0u);
  EXPECT_DOUBLE_EQ(t.joints[0].lost_area, 0.02);
}

TEST(CutBonds, DegenerateTrianglesAreSkippedAndReported) {
  const Triangle line{Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(2, 0, 0)};
  const std::vector<Vec3> x{Vec3(0.5, 0.5, -0.5), Vec3(0.5, 0.5, 0.5)};
  const CutResult r = cut_bonds(x, {0}, {1}, {{"j", {line, kTri}}, {"empty", {}}});
  EXPECT_EQ(r.triangle[0], 1);
  EXPECT_EQ(r.joints[0].degenerate_triangles, 1u);
  EXPECT_EQ(r.bonds_per_triangle_count[0], (std::vector<std::int32_t>{0, 1}));
  EXPECT_EQ(r.warnings.size(), 2u);  // one degenerate triangle, one joint that cuts nothing
}

TEST(CutBonds, RejectsBadInput) {
  const std::vector<Vec3> x{Vec3(0, 0, 0), Vec3(1, 0, 0)};
  EXPECT_THROW(cut_bonds(x, {0, 1}, {1}, {}), std::invalid_argument);
  EXPECT_THROW(cut_bonds(x, {0}, {2}, {}), std::invalid_argument);
  EXPECT_THROW(cut_bonds(x, {-1}, {1}, {}), std::invalid_argument);
  const CutResult r = cut_bonds({}, {}, {}, {{"j", {kTri}}});
  EXPECT_TRUE(r.joint.empty());
}

// ----------------------------------------------------------------------------------- lattice area sums

struct AreaCheck {
  double represented, inside, rel_error;
  std::size_t cut;
};

AreaCheck check_area(const test::Lattice& l, const std::vector<Triangle>& tris, const Vec3& lo,
                     const Vec3& hi) {
  const CutResult r = cut_bonds(l.x, l.bi, l.bj, {{"j", tris}});
  const double inside = area_inside_box(tris, lo, hi);
  const double sum = std::accumulate(r.area.begin(), r.area.end(), 0.0);
  EXPECT_NEAR(sum, r.joints[0].represented_area, 1e-9 * sum);
  return {sum, inside, std::abs(sum - inside) / inside, r.bonds_cut()};
}

TEST(LatticeArea, HorizontalPlaneBetweenLayers) {
  const int n = 10;
  const test::Lattice l = test::cubic_ii(n, n, n, 1.0);
  const Vec3 lo = Vec3::Zero(), hi = Vec3::Constant(n);
  const auto tris = plane_in_box(0, 0, Vec3(0, 0, 5), lo, hi);
  const AreaCheck a = check_area(l, tris, lo, hi);
  // Between two layers: 100 vertical bonds and 2 x 90 + 2 x 90 diagonal ones.
  EXPECT_EQ(a.cut, 460u);
  EXPECT_NEAR(a.inside, 100.0, 1e-9);
  // Eq. 23 distributes each triangle's area over its bonds: exact but for the rounding of the sums
  // (8.2e-15 measured): 1e-12.
  EXPECT_LT(a.rel_error, 1e-12);
  RecordProperty("rel_error", sci(a.rel_error));
}

TEST(LatticeArea, HorizontalPlaneThroughALayerCutsOnlyTheBondsAbove) {
  const int n = 8;
  const test::Lattice l = test::cubic_ii(n, n, n, 1.0);
  const Vec3 lo = Vec3::Zero(), hi = Vec3::Constant(n);
  const auto tris = plane_in_box(0, 0, Vec3(0, 0, 3.5), lo, hi);
  const CutResult r = cut_bonds(l.x, l.bi, l.bj, {{"j", tris}});
  // Bonds in the layer lie on the plane; those from the layer up have d^M > 0; those down are skipped.
  EXPECT_EQ(r.bonds_cut(), static_cast<std::size_t>(n * n + 4 * n * (n - 1)));
  for (std::size_t e = 0; e < l.bi.size(); ++e) {
    if (r.joint[e] < 0) continue;
    const double za = l.x[l.bi[e]].z(), zb = l.x[l.bj[e]].z();
    EXPECT_DOUBLE_EQ(std::min(za, zb), 3.5);
    EXPECT_DOUBLE_EQ(std::max(za, zb), 4.5);
  }
  EXPECT_NEAR(r.joints[0].represented_area, 64.0, 1e-9);
}

// Two vertical planes x = 4 and y = 4 through a cubic II lattice (8^3, d = 1, particles at half-integers).
// `block_faces`: each plane only where it bounds the block x > 4, y > 4 (the faces of a corner whose rock
// wraps around the edge, as a wedge's); otherwise both planes through the whole box (two persistent sets:
// four blocks meet at the line).
CutResult quadrant_cut(const test::Lattice& l, bool block_faces) {
  const Vec3 lo = Vec3::Zero(), hi = Vec3::Constant(8);
  const Vec3 mid(4, 4, 4);
  auto face_x = plane_in_box(90, 90, mid, block_faces ? Vec3(0, 4, 0) : lo, hi);
  auto face_y = plane_in_box(90, 0, mid, block_faces ? Vec3(4, 0, 0) : lo, hi);
  std::vector<Triangle> faces = face_x;
  faces.insert(faces.end(), face_y.begin(), face_y.end());
  return cut_bonds(l.x, l.bi, l.bj, {{"faces", faces}});
}

// Where the planes cross, every bond that crosses either one joins two different blocks: all stay cut (the
// diagonal ones from one block to the opposite one through the line included), none is kept.
TEST(CutCorners, CrossingPlanesCutEveryBondThatCrossesThem) {
  const test::Lattice l = test::cubic_ii(8, 8, 8, 1.0);
  const CutResult r = quadrant_cut(l, false);
  EXPECT_EQ(r.joints[0].kept_around_edges, 0u);
  std::size_t diagonal = 0;
  for (std::size_t e = 0; e < l.bi.size(); ++e) {
    const Vec3 &a = l.x[l.bi[e]], &b = l.x[l.bj[e]];
    const bool crosses_x = (a.x() - 4) * (b.x() - 4) < 0, crosses_y = (a.y() - 4) * (b.y() - 4) < 0;
    EXPECT_EQ(r.joint[e] >= 0, crosses_x || crosses_y) << e;
    diagonal += crosses_x && crosses_y;
  }
  EXPECT_EQ(diagonal, 2u * 8u);  // (3.5, 3.5) - (4.5, 4.5) and (3.5, 4.5) - (4.5, 3.5) on each of 8 layers
}

// Where the faces end at the edge, a bond from rock to rock through the edge line (its two crossings are
// the same point of two planes) is bonded around the edge, by (3.5, 3.5, z), and stays intact; every bond
// from the block to the rock is cut, and the faces' area goes to those bonds only.
TEST(CutCorners, BondsThroughACornerFromRockToRockStayIntact) {
  const test::Lattice l = test::cubic_ii(8, 8, 8, 1.0);
  const CutResult r = quadrant_cut(l, true);
  auto in_block = [](const Vec3& p) { return p.x() > 4 && p.y() > 4; };
  std::size_t rock_rock = 0;
  for (std::size_t e = 0; e < l.bi.size(); ++e) {
    const bool a = in_block(l.x[l.bi[e]]), b = in_block(l.x[l.bj[e]]);
    EXPECT_EQ(r.joint[e] >= 0, a != b) << e;
    const Vec3 &p = l.x[l.bi[e]], &q = l.x[l.bj[e]];
    rock_rock += !a && !b && (p.x() - 4) * (q.x() - 4) < 0 && (p.y() - 4) * (q.y() - 4) < 0;
  }
  EXPECT_EQ(rock_rock, 8u);  // (3.5, 4.5) - (4.5, 3.5) on each layer
  EXPECT_EQ(r.joints[0].kept_around_edges, rock_rock);
  // Each face is 4 x 8 in the box: 64 m^2 over the bonds that join the block to the rock, to rounding.
  EXPECT_NEAR(r.joints[0].represented_area, 64.0, 1e-9);
}

TEST(LatticeArea, InclinedPlaneThroughTheCentre) {
  const int n = 12;
  const test::Lattice l = test::cubic_ii(n, n, n, 1.0);
  const Vec3 lo = Vec3::Zero(), hi = Vec3::Constant(n);
  const auto tris = plane_in_box(40, 130, 0.5 * hi, lo, hi);
  const AreaCheck a = check_area(l, tris, lo, hi);
  EXPECT_LT(a.rel_error, 1e-12);  // rounding only: 5.4e-15 measured
  RecordProperty("rel_error", sci(a.rel_error));
  // A mesh refined to edges <= 3 d still has a bond in every triangle.
  const AreaCheck f = check_area(l, refine(tris, 3.0), lo, hi);
  EXPECT_LT(f.rel_error, 1e-12);  // 1.7e-15 measured
  EXPECT_EQ(f.cut, a.cut);
  RecordProperty("rel_error_refined_3d", sci(f.rel_error));
}

// Triangles much smaller than d can fall between the crossing points (and the strip within d/2 of the box
// faces has none): Eq. 23 alone would lose their area (> 5 % here). Their surface's area is spread over its
// bonds instead, and all of it is represented.
TEST(LatticeArea, FineMeshKeepsTheAreaOfItsEmptyTriangles) {
  const int n = 12;
  const test::Lattice l = test::cubic_ii(n, n, n, 1.0);
  const Vec3 lo = Vec3::Zero(), hi = Vec3::Constant(n);
  const auto tris = refine(plane_in_box(40, 130, 0.5 * hi, lo, hi), 1.0);
  const CutResult r = cut_bonds(l.x, l.bi, l.bj, {{"j", tris}});
  double with_bonds = 0;
  for (std::size_t k = 0; k < tris.size(); ++k)
    if (r.bonds_per_triangle_count[0][k] > 0) with_bonds += triangle_area(tris[k]);
  const CutResult::JointReport& rep = r.joints[0];
  EXPECT_GT(rep.triangles_without_bonds, 0u);
  EXPECT_EQ(rep.pooled_triangles, tris.size());
  EXPECT_NEAR(rep.triangle_area, area_inside_box(tris, lo, hi), 1e-9 * rep.triangle_area);
  EXPECT_GT(1 - with_bonds / rep.triangle_area, 0.05);  // what Eq. 23 alone would lose
  // Exact but for the rounding of two sums of ~10^3 terms.
  EXPECT_NEAR(rep.represented_area / rep.triangle_area, 1.0, 1e-12);
  EXPECT_EQ(rep.lost_area, 0.0);
  RecordProperty("area_loss_eq23", sci(1 - with_bonds / rep.triangle_area));
}

TEST(LatticeArea, DiscInsideTheLattice) {
  const int n = 12;
  const test::Lattice l = test::cubic_ii(n, n, n, 1.0);
  const Vec3 lo = Vec3::Zero(), hi = Vec3::Constant(n);
  const auto tris = disc(60, 220, Vec3(6.1, 5.9, 6.2), 4.0, lo, hi);
  const AreaCheck a = check_area(l, tris, lo, hi);
  EXPECT_LT(a.rel_error, 1e-12);  // rounding only: 1.4e-16 measured
  RecordProperty("rel_error", sci(a.rel_error));
}

// ------------------------------------------------------------------------------- small finite joints

// Sum of A^D of a finite joint against its area inside the box, and what Eq. 23 alone (A^D = S / n^TC per
// triangle) would give: the area of its triangles that cut a bond.
struct SmallJointArea {
  double now, eq23;
  std::size_t bonds;
};

SmallJointArea small_joint_area(const test::Lattice& l, const std::vector<Triangle>& tris, const Vec3& lo,
                                const Vec3& hi) {
  const CutResult r = cut_bonds(l.x, l.bi, l.bj, {{"j", tris}});
  const double inside = area_inside_box(tris, lo, hi);
  double eq23 = 0;
  for (std::size_t k = 0; k < tris.size(); ++k)
    if (r.bonds_per_triangle_count[0][k] > 0) eq23 += triangle_area(tris[k]);
  return {r.joints[0].represented_area / inside, eq23 / inside, r.bonds_cut()};
}

// Issue 12 item 8: discs (64 and 8 segments) and polygons of radius 1 to 5 particle sizes, at d = 0.1 m, in
// four orientations and three positions each: the cut bonds represent the joint's whole area. The table
// printed also gives what Eq. 23 alone kept (a 64-segment disc of radius 0.12 m: 9 % at worst, 25 % on
// average here; 39 % in the model) and the bonds cut (docs/RELIABILITY.md).
TEST(CuttingSmallJoints, RepresentedAreaOfDiscsAndPolygonsDownToOneParticleSize) {
  const int n = 14;
  const double d = 0.1;
  const test::Lattice l = test::cubic_ii(n, n, n, d);
  const Vec3 lo = Vec3::Zero(), hi = Vec3::Constant(n * d);
  const std::vector<std::pair<double, double>> orientations{{0, 0}, {35, 120}, {60, 220}, {90, 45}};
  const std::vector<Vec3> centres{Vec3(0.7, 0.7, 0.7), Vec3(0.663, 0.718, 0.741), Vec3(0.75, 0.65, 0.7)};
  std::printf(
      "CuttingSmallJoints: r/d  shape       sum A^D / area: min  max   Eq. 23 alone: min  mean  bonds\n");
  for (const double rd : {1.0, 1.2, 1.5, 2.0, 3.0, 5.0}) {
    for (const int shape : {64, 8, 3, -1}) {  // disc segments; 3: a triangle polygon; -1: an L-shaped one
      double lo_now = 2, hi_now = 0, lo_eq = 2, sum_eq = 0;
      std::size_t bonds = 0;
      int cases = 0;
      for (const auto& [dip, dd] : orientations)
        for (const Vec3& c : centres) {
          const double r = rd * d;
          std::vector<Triangle> tris;
          if (shape > 3) {
            tris = disc(dip, dd, c, r, lo, hi, shape);
          } else {
            // In the joint's plane: axes u, w from the orientation's normal.
            const Vec3 nrm = normal_from_dip(dip, dd);
            const Vec3 u = nrm.unitOrthogonal(), w = nrm.cross(u);
            std::vector<Vec3> v;
            if (shape == 3)
              for (int k = 0; k < 3; ++k)
                v.push_back(c + r * (std::cos(2.1 * k) * u + std::sin(2.1 * k) * w));
            else
              for (const auto& [a, b] :
                   std::vector<std::pair<double, double>>{{-1, -1}, {1, -1}, {1, 0}, {0, 0}, {0, 1}, {-1, 1}})
                v.push_back(c + r * (a * u + b * w));
            tris = polygon(v, lo, hi);
          }
          SCOPED_TRACE(::testing::Message() << "r/d " << rd << " shape " << shape << " dip " << dip);
          const SmallJointArea a = small_joint_area(l, tris, lo, hi);
          ASSERT_GT(a.bonds, 0u);  // a joint of radius >= d always cuts a bond (model.cpp size_advice)
          // Within 0.5 % by construction: Eq. 23 is kept where it loses less (cutting.cpp kPoolAbove).
          EXPECT_NEAR(a.now, 1.0, 0.005);
          lo_now = std::min(lo_now, a.now);
          hi_now = std::max(hi_now, a.now);
          lo_eq = std::min(lo_eq, a.eq23);
          sum_eq += a.eq23;
          bonds += a.bonds;
          ++cases;
        }
      const std::string name = shape > 3    ? "disc " + std::to_string(shape)
                               : shape == 3 ? "triangle"
                                            : "L polygon";
      std::printf("CuttingSmallJoints: %4.1f  %-10s  %.6f  %.6f  %5.1f %%  %5.1f %%  %5.1f\n", rd,
                  name.c_str(), lo_now, hi_now, 100 * lo_eq, 100 * sum_eq / cases,
                  static_cast<double>(bonds) / cases);
    }
  }
}

// The size advice of a joint that cuts no bond: a disc of radius d / sqrt(2) (nearly) in a layer of
// particles, centred between four of them, falls between the bonds; one of radius d never does (random
// placements).
TEST(CuttingSmallJoints, DiscOfOneParticleSizeAlwaysCutsABond) {
  const int n = 8;
  const test::Lattice l = test::cubic_ii(n, n, n, 1.0);
  const Vec3 lo = Vec3::Zero(), hi = Vec3::Constant(n);
  const auto between = disc(0, 0, Vec3(4, 4, 3.5), 0.7, lo, hi);
  EXPECT_EQ(cut_bonds(l.x, l.bi, l.bj, {{"j", between}}).bonds_cut(), 0u);
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> pos(3, 5), dip(0, 90), dd(0, 360);
  for (int k = 0; k < 300; ++k) {
    const Vec3 c(pos(rng), pos(rng), pos(rng));
    const double a = dip(rng), b = dd(rng);
    for (const int segments : {64, 8}) {
      const auto tris = disc(a, b, c, 1.0, lo, hi, segments);
      const CutResult r = cut_bonds(l.x, l.bi, l.bj, {{"j", tris}});
      ASSERT_GT(r.bonds_cut(), 0u) << "disc at " << c.transpose() << " dip " << a << " dd " << b;
      // Within 0.5 % by construction (cutting.cpp kPoolAbove).
      EXPECT_NEAR(r.joints[0].represented_area / total_area(tris), 1.0, 0.005);
    }
  }
}

// ------------------------------------------------------------------------- spatial index and threads

std::vector<JointSurface> random_joints(std::mt19937& rng, int joints, int per_joint, double box,
                                        double size) {
  std::uniform_real_distribution<double> u(0, box), s(-size, size);
  std::vector<JointSurface> out;
  for (int j = 0; j < joints; ++j) {
    // Not "r" + std::to_string(j): GCC 12 at -O3 warns (-Wrestrict, a false positive) on that operator+.
    JointSurface js{std::string("r").append(std::to_string(j)), {}};
    for (int k = 0; k < per_joint; ++k) {
      const Vec3 c(u(rng), u(rng), u(rng));
      js.triangles.push_back({c, c + Vec3(s(rng), s(rng), s(rng)), c + Vec3(s(rng), s(rng), s(rng))});
    }
    out.push_back(std::move(js));
  }
  return out;
}

void expect_same(const CutResult& a, const CutResult& b) {
  EXPECT_EQ(a.joint, b.joint);
  EXPECT_EQ(a.triangle, b.triangle);
  EXPECT_EQ(a.area, b.area);
  EXPECT_EQ(a.bonds_per_triangle_count, b.bonds_per_triangle_count);
  for (std::size_t e = 0; e < a.normal.size(); ++e) ASSERT_EQ(a.normal[e], b.normal[e]) << "bond " << e;
}

TEST(CutIndex, SameAsBruteForceAndIndependentOfThreads) {
  std::mt19937 rng(12345);
  const test::Lattice l = test::cubic_ii(10, 9, 8, 0.5);
  // Random triangles of all sizes, plus planes through particle layers and lattice-aligned edges (on-plane,
  // end-on-plane and on-edge cases in bulk).
  std::vector<JointSurface> joints = random_joints(rng, 5, 40, 5.0, 1.5);
  auto big = random_joints(rng, 1, 5, 5.0, 6.0);
  joints.insert(joints.end(), big.begin(), big.end());
  const Vec3 lo = Vec3::Zero(), hi(5, 4.5, 4);
  joints.push_back({"layer", plane_in_box(0, 0, Vec3(0, 0, 1.25), lo, hi)});
  joints.push_back({"vertical", refine(plane_in_box(90, 90, Vec3(2.5, 0, 0), lo, hi), 0.5)});
  joints.push_back({"set", {}});
  for (const auto& s : joint_set("s", 40, 130, 0.5 * hi, 0.7, lo, hi))
    joints.back().triangles.insert(joints.back().triangles.end(), s.triangles.begin(), s.triangles.end());

  CutOptions brute;
  brute.use_spatial_index = false;
  brute.threads = 1;
  const CutResult ref = cut_bonds(l.x, l.bi, l.bj, joints, brute);
  EXPECT_GT(ref.bonds_cut(), l.bi.size() / 4);
  for (const int t : {1, 2}) {
    CutOptions o;
    o.threads = t;
    expect_same(ref, cut_bonds(l.x, l.bi, l.bj, joints, o));
  }
  brute.threads = 2;
  expect_same(ref, cut_bonds(l.x, l.bi, l.bj, joints, brute));
}

// Not a benchmark: makes sure 10^5 bonds against 10^3 triangles run quickly with the spatial index.
TEST(CutIndex, HundredThousandBondsThousandTriangles) {
  const test::Lattice l = test::cubic_ii(24, 24, 22, 1.0);
  ASSERT_GE(l.bi.size(), 100'000u);
  const Vec3 lo = Vec3::Zero(), hi(24, 24, 22);
  std::vector<JointSurface> joints = joint_set("set", 40, 130, 0.5 * hi, 3.0, lo, hi);
  for (auto& j : joints) j.triangles = refine(j.triangles, 4.0);
  std::size_t ntri = 0;
  for (const auto& j : joints) ntri += j.triangles.size();
  ASSERT_GE(ntri, 1000u);
  const auto t0 = std::chrono::steady_clock::now();
  const CutResult r = cut_bonds(l.x, l.bi, l.bj, joints);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  RecordProperty("seconds", sci(seconds));
  RecordProperty("triangles", std::to_string(ntri));
  std::size_t counted = 0;
  for (const auto& j : r.bonds_per_triangle_count)
    for (const std::int32_t c : j) counted += static_cast<std::size_t>(c);
  EXPECT_EQ(counted, r.bonds_cut());
  EXPECT_GT(r.bonds_cut(), 0u);
  EXPECT_LT(seconds, 20.0);  // generous: only catches an accidental O(bonds x triangles)
}

}  // namespace
}  // namespace dlsm::joints
