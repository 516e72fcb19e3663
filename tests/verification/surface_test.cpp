// The surface correction of the free faces' springs (lattice.surface_correction, model/surface.hpp, issue
// 14): the factors against their closed form, the bulk untouched, the face layer carrying the bulk's load,
// rigid motion force-free.
#include <gtest/gtest.h>

#include <cmath>

#include "dlsm/kernels/kernels.hpp"
#include "dlsm/laws/stiffness.hpp"
#include "support/test_support.hpp"

namespace dlsm {
namespace {

Model block(double nu, bool corrected) {
  LatticeSpec lat;
  lat.d = 1.0;
  lat.surface_correction = corrected;
  return build_model(lat, {testing::rock_material(1e9, nu)}, {testing::box_body(Vec3(6, 6, 6))});
}

// The law of the bond from the particle at a to the one at b (reference positions).
const ElastoBrittle& law_between(const Model& m, const Vec3& a, const Vec3& b) {
  const auto& x0 = m.particles.x0;
  for (std::size_t e = 0; e < m.bonds.size(); ++e) {
    const Vec3 xi = x0[static_cast<std::size_t>(m.bonds.i[e])],
               xj = x0[static_cast<std::size_t>(m.bonds.j[e])];
    if (((xi - a).norm() < 1e-9 && (xj - b).norm() < 1e-9) ||
        ((xi - b).norm() < 1e-9 && (xj - a).norm() < 1e-9))
      return m.continuum_laws<ElastoBrittle>()[m.bonds.law[e]];
  }
  ADD_FAILURE() << "no bond";
  return m.continuum_laws<ElastoBrittle>()[0];
}

// Closed form (docs/CONVENTIONS.md, "Surface correction"): under uniaxial stress along z (lateral strains
// -nu), per kn d e, a face bond along z carries 1 and an edge bond (+-1, 0, 1) carries F_e = ((1 - nu) + r (1
// + nu)) / 2, r = ks / kn. A particle on the x- face misses (-1, 0, 1) and has three in-face bonds across a
// z-plane, (0, 0, 1) and (0, +-1, 1): h = 1 + F_e / (1 + 2 F_e). A particle on the edge of the x- and y-
// faces misses (-1, 0, 1) and (0, -1, 1) and has one, (0, 0, 1): h = 1 + 2 F_e. kn' = h kn, ks' = h ks.
TEST(SurfaceCorrection, FaceAndEdgeFactorsMakeUpForTheMissingBonds) {
  for (double nu : {0.1, 0.2, 0.25}) {
    const Model plain = block(nu, false), m = block(nu, true);
    ASSERT_EQ(plain.law_pairs.size(), 1u);
    const auto& bulk = plain.continuum_laws<ElastoBrittle>()[0];
    const double r = bulk.ks / bulk.kn, Fe = ((1 - nu) + r * (1 + nu)) / 2;
    const double h_face = 1 + Fe / (1 + 2 * Fe), h_edge = 1 + 2 * Fe;
    // The factors are rounded to 1/1024 (kSurfaceFactorGrid): within half a step.
    const double grid = 0.5 / 1024 + 1e-12;
    const auto& face = law_between(m, Vec3(0.5, 2.5, 2.5), Vec3(0.5, 2.5, 3.5));
    EXPECT_NEAR(face.kn / bulk.kn, h_face, grid) << "nu " << nu;
    EXPECT_NEAR(face.ks / bulk.kn, h_face * r, grid) << "nu " << nu;
    const auto& edge = law_between(m, Vec3(0.5, 0.5, 2.5), Vec3(0.5, 0.5, 3.5));
    EXPECT_NEAR(edge.kn / bulk.kn, h_edge, grid) << "nu " << nu;
    EXPECT_NEAR(edge.ks / bulk.kn, h_edge * r, grid) << "nu " << nu;
    // A bond from the face into the body, and one in the bulk, keep the bulk springs bit for bit.
    for (const auto* l : {&law_between(m, Vec3(0.5, 2.5, 2.5), Vec3(1.5, 2.5, 3.5)),
                          &law_between(m, Vec3(2.5, 2.5, 2.5), Vec3(2.5, 3.5, 3.5))}) {
      EXPECT_EQ(l->kn, bulk.kn);
      EXPECT_EQ(l->ks, bulk.ks);
    }
    // Off, the model is the plain one (the same bonds, one law).
    EXPECT_EQ(plain.bonds.law, block(nu, false).bonds.law);
  }
}

// Uniaxial stress along z, eps = e diag(-nu, -nu, 1) (zero traction on the four lateral faces). The force
// that the lower half exerts on the upper half is sigma_zz times the box's cross-section, 36 d^2, with the
// correction (to the factors' 1/1024 grid: each face column's in-face share, 2/3, times half a step, over 20
// of the 36 columns: 2e-4; bound 5e-4); plain, 4 x 6 bonds are missing (the 1/6 share of one each: -11 %).
// The particles of the x- face away from its edges stay in equilibrium; rigid rotation gives no force.
TEST(SurfaceCorrection, FaceLayerCarriesTheBulkLoadAndRigidMotionNoForce) {
  for (double nu : {0.1, 0.2, 0.25}) {
    for (bool corrected : {false, true}) {
      Model m = block(nu, corrected);
      auto& p = m.particles;
      const double e = 1e-4, E = 1e9;
      const Sym3 eps{-nu * e, -nu * e, e, 0, 0, 0};
      for (std::size_t i = 0; i < p.x0.size(); ++i) p.u[i] = eps * p.x0[i];
      compute_strain(p, m.bonds);
      std::vector<std::size_t> broken;
      compute_bond_forces(p, m.bonds, m.continuum_laws<ElastoBrittle>(), broken, nullptr);
      double fz = 0;
      for (std::size_t i = 0; i < p.x0.size(); ++i)
        if (p.x0[i].z() > 3.0) fz += p.f[i].z();
      const double expected = -E * e * 36.0;
      std::printf("nu %.2f %s: force across z = 3 %.6e N, sigma A %.6e N (%+.2e)\n", nu,
                  corrected ? "corrected" : "plain", fz, expected, fz / expected - 1);
      if (corrected) {
        EXPECT_NEAR(fz / expected, 1.0, 5e-4) << "nu " << nu;
        const double scale = m.continuum_laws<ElastoBrittle>()[0].kn * e;
        for (std::size_t i = 0; i < p.x0.size(); ++i) {
          const Vec3& x = p.x0[i];
          if (x.x() < 1 && x.y() > 2 && x.y() < 4 && x.z() > 2 && x.z() < 4) {
            EXPECT_LT(p.f[i].norm(), 1e-10 * scale) << "face particle " << i << " nu " << nu;
          }
        }
        // Rigid (linearised) rotation: no force anywhere.
        const Vec3 w = 1e-3 * Vec3(1, 2, 3).normalized();
        for (std::size_t i = 0; i < p.x0.size(); ++i) p.u[i] = w.cross(p.x0[i] - Vec3(3, 3, 3));
        compute_strain(p, m.bonds);
        compute_bond_forces(p, m.bonds, m.continuum_laws<ElastoBrittle>(), broken, nullptr);
        for (std::size_t i = 0; i < p.x0.size(); ++i) EXPECT_LT(p.f[i].norm(), 1e-12 * scale);
      } else {
        EXPECT_LT(fz / expected, 0.95) << "nu " << nu;
      }
    }
  }
}

}  // namespace
}  // namespace dlsm
