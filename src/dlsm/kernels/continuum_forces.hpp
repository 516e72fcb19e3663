// Continuum bond forces (Eqs. 4-6, 24-25): one streaming sweep over the slab-partitioned bonds (see
// model/slab_loop.hpp), the lane blocks of a law with a linear intact regime as SIMD lanes, everything else
// through the law's respond(). The sweep is a template over the law (the law's code is inlined, no per-bond
// dispatch), compiled once per target (kernels/continuum_forces-inl.hpp) and called through the kernel
// table (kernels/dispatch.hpp). This header has the target-independent pieces.
#pragma once

#include <bit>
#include <cstring>
#include <vector>

#include "dlsm/kernels/dispatch.hpp"
#include "dlsm/kernels/large.hpp"
#include "dlsm/laws/continuum.hpp"
#include "dlsm/model/bonds.hpp"
#include "dlsm/model/particles.hpp"
#include "dlsm/model/slab_loop.hpp"

namespace dlsm {

// First particle of the chunk of kBlockLanes particles that holds particle i.
DLSM_INLINE std::size_t chunk_of(Index i) {
  return static_cast<std::size_t>(i) & ~(kBlockLanes - 1);
}

// A lane block (see BondSlabs) whose first stored bond is e: its lanes, bond count, first far end j0
// (lane 0's, whether or not lane 0 has a bond) and the lanes' states, byte l = lane l (0 where no bond).
struct LaneBlock {
  unsigned mask;
  std::size_t count;
  std::size_t j0;
  std::uint64_t states;
};

DLSM_INLINE LaneBlock lane_block(const ContinuumBonds& b, const LaneBlockInfo& info, std::size_t e) {
  const unsigned mask = info.mask;
  LaneBlock k{mask, static_cast<std::size_t>(std::popcount(mask)), std::size_t{info.i0} + info.off, 0};
  if (mask == 0xFF) {
    static_assert(kBlockLanes == sizeof(k.states));
    std::memcpy(&k.states, &b.state[e], sizeof(k.states));
  } else {
    for (unsigned l = 0, r = 0; l < kBlockLanes; ++l)
      if (mask & (1u << l)) k.states |= std::uint64_t{b.state[e + r++]} << (8 * l);
  }
  return k;
}

// Kinematics of bond e, with particle i's displacement and strain given (a loop over the bonds of one i
// reads them once).
DLSM_INLINE ContinuumKinematics kinematics(const Particles& p, const ContinuumBonds& b, std::size_t e,
                                           const Vec3& ui, const Sym3& strain_i) {
  const auto i = static_cast<std::size_t>(b.i[e]);
  const auto j = static_cast<std::size_t>(b.j[e]);
  const auto& g = b.directions[b.dir[e]];
  ContinuumKinematics k{p.u[j] - ui, g.n, g.l, mean(strain_i, p.strain[j])};
  if (!p.prestrain.empty()) {  // same for every bond of a run: perfectly predicted
    const Sym3 e0 = mean(p.prestrain[i], p.prestrain[j]);
    k.du += (e0 * g.n) * g.l;
    k.strain = Sym3{k.strain.xx + e0.xx, k.strain.yy + e0.yy, k.strain.zz + e0.zz,
                    k.strain.yz + e0.yz, k.strain.xz + e0.xz, k.strain.xy + e0.xy};
  }
  return k;
}

DLSM_INLINE ContinuumKinematics kinematics(const Particles& p, const ContinuumBonds& b, std::size_t e) {
  const auto i = static_cast<std::size_t>(b.i[e]);
  return kinematics(p, b, e, p.u[i], p.strain[i]);
}

// Sets p.f to the sum of continuum bond forces. Bonds whose state changes to broken are appended to
// newly_broken in increasing bond order. If magnitude is non-null, magnitude[i] receives sum |F| over
// the bonds of particle i (for the unbalanced-force ratio). f (and magnitude) are zeroed by the even
// slab that writes them first, inside the sweep. A law with a linear intact regime evaluates the slab's
// lane blocks as SIMD lanes; other laws, and in-situ prestrain, evaluate every bond with respond(). Runs
// the active kernel (kernels()), or the large-kinematics pass (kernels/large.hpp) when
// p.large_kinematics().
template <ContinuumLaw Law>
void compute_bond_forces(Particles& p, ContinuumBonds& b, const std::vector<Law>& laws,
                         std::vector<std::size_t>& newly_broken, std::vector<double>* magnitude) {
  if (p.large_kinematics()) return large_continuum_forces(p, b, laws, newly_broken, magnitude);
  std::get<ContinuumForcesFn<Law>>(kernels().continuum_forces)(p, b, laws, newly_broken, magnitude);
}

// compute_strain(p, b), then compute_bond_forces(p, b, laws, ...), bitwise the same, in one sweep over the
// slabs: a slab's particles and bonds are still in cache when its forces are computed (model/slab_loop.hpp
// for_slabs_fused). With then_integrate, also the integration of particles [0, then_integrate->n) with
// those forces (bitwise kernels().integrate after the sweep): for a step whose forces come from the
// continuum bonds alone (no joint bonds, no loads). In large kinematics: the large strain and force
// passes, then the integration, one after the other.
//
// With a window (a distributed step, solver/domain.hpp), the strain pass visits only window.strain's slabs
// and the force pass window.force's (small kinematics only).
template <ContinuumLaw Law>
void compute_strain_and_forces(Particles& p, ContinuumBonds& b, const std::vector<Law>& laws,
                               std::vector<std::size_t>& newly_broken, std::vector<double>* magnitude,
                               const IntegrationStep* then_integrate = nullptr,
                               const SlabWindow& window = {}) {
  if (p.large_kinematics()) {
    large_strain(p, b);
    large_continuum_forces(p, b, laws, newly_broken, magnitude);
    if (then_integrate) kernels().integrate(p, *then_integrate);
    return;
  }
  std::get<StepSweepFn<Law>>(kernels().strain_and_forces)(p, b, laws, newly_broken, magnitude, then_integrate,
                                                          window);
}

}  // namespace dlsm
