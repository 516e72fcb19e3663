// Regular lattices (cubic II, bcc II) and body shapes: the geometry a model is built from. Each lattice type
// is one entry of lattice_kinds() (its name in the case file, its constants and its sublattices).
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "dlsm/core/types.hpp"

namespace dlsm {

// Index into lattice_kinds().
enum class LatticeType { kCubic2 = 0, kBcc = 1 };

struct LatticeSpec {
  LatticeType type = LatticeType::kCubic2;
  double d = 1.0;              // particle size
  double gap_threshold = 0.5;  // bond when |xB - xA| - d < gap_threshold * d
  // Stiffen the springs of the bonds that lie in a free face (model/surface.hpp, issue 14). Off here (a model
  // built in code is the paper's plain DLSM); the case key lattice.surface_correction has its own default.
  bool surface_correction = false;
};

// Lattice constants derived from the type and the particle size.
struct LatticeConstants {
  double alpha;       // sum w l^2 / V over bonds counted once (Eq. 28), per unit volume of bulk lattice, each
                      // bond weighted by the factor w on its springs (LatticeKind::spring_weight)
  double volume;      // volume per particle
  double face_area;   // area per particle on a face layer normal to an axis
  double face_layer;  // thickness within which particles count as on a face
  double bond_radius;  // centre distance below which two particles bond
};

// A simple cubic sublattice: points at offset + k * spacing on every axis.
struct Sublattice {
  double spacing;
  double offset;
};

struct LatticeKind {
  LatticeType type;
  std::string_view name;  // lattice.type in the case file
  std::string_view doc;   // one line for the docs
  LatticeConstants (*constants)(double d, double gap_threshold);
  std::vector<Sublattice> (*sublattices)(double d);  // all of the same spacing
  // The factor w on kn and ks (those of Eq. 26-28 with the lattice's alpha) of a bond of reference length l:
  // the weights that make the lattice isotropic under uniform strain (1 for every cubic II bond; bcc: 1 for
  // the nearest neighbours, 2/3 for the second ones, docs/CONVENTIONS.md "Lattices").
  double (*spring_weight)(double l, double d);
};

// Every lattice type, in LatticeType order.
const std::vector<LatticeKind>& lattice_kinds();
const LatticeKind& lattice_kind(LatticeType t);

LatticeConstants lattice_constants(const LatticeSpec& spec);
// LatticeKind::spring_weight of the spec's type for a bond of reference length l.
double spring_weight(const LatticeSpec& spec, double l);
std::string to_string(LatticeType t);

// A half-space (x - point) . normal <= 0; the normal points out of the body.
struct HalfSpace {
  Vec3 point;
  Vec3 normal;  // unit
};

// A body is a box intersected with any number of half-spaces.
struct BodyShape {
  Vec3 lo, hi;
  std::vector<HalfSpace> cuts;
  bool contains(const Vec3& x, double tol) const;
};

// Lattice points inside any of the boxes (lo, hi) of a lattice anchored at origin, in lattice order (z
// layers, then y rows, x fastest), each point once. The work is proportional to the points, not to the boxes'
// bounding box.
std::vector<Vec3> lattice_points(const LatticeSpec& spec, const Vec3& origin,
                                 const std::vector<std::pair<Vec3, Vec3>>& boxes);

}  // namespace dlsm
