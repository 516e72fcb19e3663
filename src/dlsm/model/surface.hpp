// The surface correction of the continuum springs (issue 14, lattice.surface_correction): a particle on a
// free face misses the bonds that would cross to the outside, so a body is too compliant by about 0.67/n (nu
// = 0.2) for n particles across. The springs of the bonds that lie in a free face get added kn and ks so that
// the face layer carries, for every strain a free face allows, the in-plane stress of the missing bonds
// (docs/CONVENTIONS.md, "Surface correction"). Bonds off the faces keep their springs exactly.
#pragma once

#include <vector>

namespace dlsm {

struct Model;

// Grid on which a bond's factors are rounded (1/1024), so that equal faces share a law and the factors do not
// depend on rounding in their computation.
inline constexpr double kSurfaceFactorGrid = 1024.0;

// The springs of a corrected bond: kn' = kn_factor kn, ks' = ks + ks_added kn (kn, ks the bond's bulk
// springs).
struct SurfaceFactor {
  double kn = 1.0;
  double ks = 0.0;
};

// The correction of every continuum bond of m (in bond order), from the reference geometry: the particles'
// present continuum and joint bonds (a bond cut by a joint is present: its joint bond carries the load), the
// materials' E and nu (at build) and the lattice's spring weights. {1, 0} for a bond off the free faces.
std::vector<SurfaceFactor> surface_factors(const Model& m);

// Gives every corrected continuum bond a law of its own (its material pair and spring weight with its
// factors: Model::law_pairs[k].kn_factor, ks_added). Throws InputError when the laws would exceed the 8-bit
// law index.
void apply_surface_correction(Model& m);

}  // namespace dlsm
