// Cutting of continuum bonds by joint triangles (paper section 2.2, Eqs. 12-23).
//
// For a bond AB and a triangle DEF, in this order:
//   n^D = DE x DF / |DE x DF|,  d^A = n^D . (A - D),  d^B = n^D . (B - D)     (Eqs. 12-14, dot products)
//   1. d^A = 0 and d^B = 0          -> the bond lies on the plane: not cut
//   2. d^A d^B > 0                  -> both ends on the same side: not cut
//   3. d^A d^B = 0 (one end on it)  -> d^M = n^D . (M - D) at the midpoint M; not cut if d^M < 0 (Eq. 15), so
//                                      that a plane through a layer of particles cuts only the bonds on its
//                                      positive side (the side n^D points to)
//   4. d^A d^B < 0                  -> crossing
//   C = A + AB d^A / (d^A - d^B)                                                     (Eq. 17)
//   outside iff S^DEC + S^EFC + S^FDC > S^DEF (1 + area_tolerance), Eq. 22: C on an edge or a vertex is
//   inside
// "= 0" means |d| <= zero_tolerance * |AB|. A bond is cut by at most one triangle: the first in (joint,
// triangle) order that cuts it, except a bond that cuts through the corner where two faces meet and whose
// ends are also bonded around that edge: it stays uncut (cutting.cpp, keep_bonds_around_edges). n^TC counts
// the bonds each triangle cuts and A^D = S^DEF / n^TC (Eq. 23), except on a surface where triangles narrower
// than the lattice that cut no bond hold more than 0.5 % of its area: there the area of its narrow triangles
// is spread evenly over the bonds they cut, so that a small disc or polygon keeps its whole area
// (representative_areas in cutting.cpp, docs/RELIABILITY.md item 8).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "dlsm/core/types.hpp"
#include "dlsm/joints/geometry.hpp"

namespace dlsm::joints {

struct CutOptions {
  int threads = 0;                // OpenMP threads, 0 = the OpenMP default; results do not depend on it
  bool use_spatial_index = true;  // false: every bond against every triangle (reference for tests)
  double zero_tolerance = 1e-9;   // |d| <= zero_tolerance * |AB| counts as on the plane
  double area_tolerance = 1e-9;   // relative tolerance of the inside test, Eq. 22
};

struct CutResult {
  std::vector<std::int32_t> joint;     // per bond: joint index, -1 if not cut
  std::vector<std::int32_t> triangle;  // per bond: triangle index within that joint, -1 if not cut
  std::vector<Vec3> normal;  // per bond: n^D oriented so that n^D . (x0[bj] - x0[bi]) > 0; zero if not cut
  std::vector<double> area;  // per bond: A^D, 0 if not cut
  // per bond: where it crosses its triangle's plane, as the fraction of the way from x0[bi] to x0[bj]
  // (in (0, 1)); 0 if not cut. The two ends' distances from the joint (contacts across it, issue 15).
  std::vector<double> crossing;
  struct JointReport {
    std::string name;
    std::size_t triangles = 0;  // triangles of the surface (degenerate ones included)
    std::size_t bonds_cut = 0;
    double represented_area = 0;           // sum of A^D over the bonds cut = triangle_area - lost_area
    double triangle_area = 0;              // area of all non-degenerate triangles of the surface
    std::size_t degenerate_triangles = 0;  // skipped (see is_degenerate)
    // Non-degenerate triangles that cut no bond. The area of a narrow one (inradius below half the mean bond
    // length) goes to its surface's other narrow triangles' bonds; a wide one lies where the model has no
    // particles, and its area is lost_area.
    std::size_t triangles_without_bonds = 0;
    std::size_t pooled_triangles = 0;  // narrow triangles whose area was spread over their surface's bonds
    double lost_area = 0;              // area of the triangles that no bond represents
    // Bonds across a corner of a block where two faces meet (they cross two triangles and their ends are
    // also bonded around the edge, see keep_bonds_around_edges in cutting.cpp): left uncut.
    std::size_t kept_around_edges = 0;
  };
  std::vector<JointReport> joints;
  std::vector<std::vector<std::int32_t>> bonds_per_triangle_count;  // n^TC per joint per triangle
  std::vector<std::string> warnings;                                // e.g. a joint that cuts no bond

  std::size_t bonds_cut() const;
};

// Cuts the bonds (bi[e], bj[e]) between reference positions x0 by the joints. Throws std::invalid_argument
// when bi and bj differ in size or an index is outside x0. Bonds with a non-finite end are never cut.
CutResult cut_bonds(const std::vector<Vec3>& x0, const std::vector<Index>& bi, const std::vector<Index>& bj,
                    const std::vector<JointSurface>& joints, const CutOptions& options = {});

// The branch of the algorithm a bond AB ends in against one triangle (exposed for tests and diagnostics).
enum class CutTest {
  kDegenerateTriangle,  // no normal (see is_degenerate)
  kNonFinite,           // a non-finite bond end
  kOnPlane,             // 1.
  kSameSide,            // 2.
  kMidpointNegative,    // 3., d^M < 0
  kOutside,             // crossing point outside the triangle
  kCut,
};
CutTest test_bond_triangle(const Vec3& a, const Vec3& b, const Triangle& t, const CutOptions& options = {});

}  // namespace dlsm::joints
