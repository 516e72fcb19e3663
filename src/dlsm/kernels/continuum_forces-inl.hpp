// The continuum bond force sweep (dlsm::compute_bond_forces, continuum_forces.hpp) of one target: a
// per-target header, compiled once per dispatched target by kernels/targets.cpp (see simd.hpp).
#if defined(DLSM_KERNELS_CONTINUUM_FORCES_INL_) == defined(HWY_TARGET_TOGGLE)
#ifdef DLSM_KERNELS_CONTINUUM_FORCES_INL_
#undef DLSM_KERNELS_CONTINUUM_FORCES_INL_
#else
#define DLSM_KERNELS_CONTINUUM_FORCES_INL_
#endif

#include <hwy/highway.h>
#include <omp.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <vector>

#include "dlsm/kernels/continuum_forces.hpp"
#include "dlsm/kernels/integrate-inl.hpp"
#include "dlsm/kernels/simd.hpp"
#include "dlsm/kernels/strain-inl.hpp"
#include "dlsm/model/slab_loop.hpp"

HWY_BEFORE_NAMESPACE();
namespace dlsm {
namespace HWY_NAMESPACE {

namespace detail {

// Evaluates bond e with the law's respond() (any state, prestrain), adding its force to fi and mag_i (on
// i) and to particle j, and updating its state.
template <ContinuumLaw Law>
DLSM_INLINE void bond_force_by_respond(Particles& p, ContinuumBonds& b, const std::vector<Law>& laws,
                                       std::size_t e, const Vec3& ui, const Sym3& si, Vec3& fi, double& mag_i,
                                       std::vector<std::size_t>& broken, std::vector<double>* magnitude) {
  const auto j = static_cast<std::size_t>(b.j[e]);
  assert(b.law[e] < laws.size());
  const BondResponse r = laws[b.law[e]].respond(kinematics(p, b, e, ui, si), b.state[e]);
  if (r.state != b.state[e]) {
    if (b.state[e] == kIntact) broken.push_back(e);
    b.state[e] = r.state;
  }
  fi += r.force;
  p.f[j] -= r.force;
  if (magnitude) {
    const double m = r.force.norm();
    mag_i += m;
    (*magnitude)[j] += m;
  }
}

// The lane blocks of slab s (see BondSlabs), for a law with a linear intact regime. Each block's kBlockLanes
// bonds are evaluated as SIMD lanes; a block with a bond that is not intact, or that leaves the regime
// this step, is evaluated again bond by bond with respond() (breaks are rare: at most once per bond).
// One function on purpose (~85 lines): the vector path and its scalar fall-back share the block's loaded
// lanes, and the hot loop stays free of calls the compiler might not inline per target.
template <LinearWhileIntact Law>
void block_forces(Particles& p, ContinuumBonds& b, const std::vector<Law>& laws, std::size_t s,
                  std::vector<std::size_t>& broken, std::vector<double>* magnitude) {
  using simd::v8d;
  constexpr std::size_t L = kBlockLanes;
  const auto& sl = b.slabs;
  const double* U = p.u.data()->data();
  const simd::ConstSymArrays S(p.strain);
  double* F = p.f.data()->data();
  double* M = magnitude ? magnitude->data() : nullptr;
  std::size_t e = sl.begin[s];
  const auto blocks = sl.slab_blocks(s);
  for (std::size_t k = 0, k1 = blocks.size(); k < k1;) {
    // One chunk of 8 particles i0..: u_i and eps_i loaded once, F_i summed over its blocks in lanes.
    const std::size_t i0 = blocks[k].i0;
    const simd::V3 ui = simd::load3(U + 3 * i0);
    const simd::S6 si = simd::load_sym(S, i0);
    // Half of eps_i, once per chunk: the mean strain of a lane is then one FMA per component.
    const simd::S6 hi{0.5 * si.xx, 0.5 * si.yy, 0.5 * si.zz, 0.5 * si.yz, 0.5 * si.xz, 0.5 * si.xy};
    simd::V3 fi{};
    v8d mi{};
    for (; k < k1 && blocks[k].i0 == i0; ++k) {
      const LaneBlock blk = lane_block(b, blocks[k], e);
      const std::size_t j0 = blk.j0;
      const auto& g = b.directions[blocks[k].dir];
      const double nx = g.n.x(), ny = g.n.y(), nz = g.n.z(), len = g.l;
      const LinearRegime r = laws[blocks[k].law].linear_regime();
      const simd::v8l on = simd::lane_mask(blk.mask);
      bool by_respond = blk.states != 0;
      simd::V3 f{};
      if (!by_respond) {
        const simd::V3 uj = simd::load3(U + 3 * j0);
        const simd::S6 sj = simd::load_sym(S, j0);
        const v8d ux = uj.x - ui.x, uy = uj.y - ui.y, uz = uj.z - ui.z;
        // Mean strain times n l: the shear deformation's source (Eq. 5).
        const v8d exx = hi.xx + 0.5 * sj.xx, eyy = hi.yy + 0.5 * sj.yy, ezz = hi.zz + 0.5 * sj.zz;
        const v8d eyz = hi.yz + 0.5 * sj.yz, exz = hi.xz + 0.5 * sj.xz, exy = hi.xy + 0.5 * sj.xy;
        simd::with_pattern(simd::nonzero_pattern(nx, ny, nz), [&](auto pattern) {
          constexpr unsigned NZ = decltype(pattern)::value;
          const v8d wx = simd::dot<NZ>(exx, exy, exz, nx, ny, nz) * len;
          const v8d wy = simd::dot<NZ>(exy, eyy, eyz, nx, ny, nz) * len;
          const v8d wz = simd::dot<NZ>(exz, eyz, ezz, nx, ny, nz) * len;
          const v8d wn = simd::dot<NZ>(wx, wy, wz, nx, ny, nz);
          const v8d sx = simd::minus_if<bool(NZ & 1u)>(wx, wn, nx);
          const v8d sy = simd::minus_if<bool(NZ & 2u)>(wy, wn, ny);
          const v8d sz = simd::minus_if<bool(NZ & 4u)>(wz, wn, nz);
          const v8d stretch = simd::dot<NZ>(ux, uy, uz, nx, ny, nz);
          const v8d us2 = sx * sx + sy * sy + sz * sz;
          // A bond that leaves the regime (or a NaN) is evaluated by respond(), which breaks it; lanes
          // without a bond are discarded.
          by_respond = simd::any(on & ~((stretch < r.un_star) & (us2 < r.us_star2)));
          const v8d a = r.kn * stretch;
          f = {simd::select(on, simd::minus_if<bool(NZ & 1u)>(r.ks * sx, a, -nx)),
               simd::select(on, simd::minus_if<bool(NZ & 2u)>(r.ks * sy, a, -ny)),
               simd::select(on, simd::minus_if<bool(NZ & 4u)>(r.ks * sz, a, -nz))};
        });
      }
      if (by_respond) {  // rare: a broken bond, or one that breaks now
        for (std::size_t l = 0, q = 0; l < L; ++l) {
          if (!(blk.mask & (1u << l))) continue;
          Vec3 fl = Vec3::Zero();
          double ml = 0;
          bond_force_by_respond(p, b, laws, e + q++, p.u[i0 + l], p.strain[i0 + l], fl, ml, broken,
                                magnitude);
          fi.x[l] += fl.x();
          fi.y[l] += fl.y();
          fi.z[l] += fl.z();
          mi[l] += ml;
        }
        e += blk.count;
        continue;
      }
      e += blk.count;
      fi.x += f.x;
      fi.y += f.y;
      fi.z += f.z;
      simd::add3(F + 3 * j0, {-f.x, -f.y, -f.z});
      if (M) {
        const v8d m2 = f.x * f.x + f.y * f.y + f.z * f.z;
        v8d m = m2;  // (initialised: GCC's -Wmaybe-uninitialized does not follow the lane loop)
        for (std::size_t l = 0; l < L; ++l) m[l] = std::sqrt(m2[l]);
        mi += m;
        simd::store(M + j0, simd::load(M + j0) + m);
      }
    }
    simd::add3(F + 3 * i0, fi);
    if (M) simd::store(M + i0, simd::load(M + i0) + mi);
  }
}

}  // namespace detail

// The forces of the bonds of slab s (zeroing the particles it writes first if s is even); bonds that break
// are appended to broken.
template <ContinuumLaw Law>
void force_slab(Particles& p, ContinuumBonds& b, const std::vector<Law>& laws, std::size_t s,
                std::vector<std::size_t>& broken, std::vector<double>* magnitude) {
  const auto& sl = b.slabs;
  if (s % 2 == 0) {
    zero_even_slab(p.f, sl, s, Vec3(Vec3::Zero()));
    if (magnitude) zero_even_slab(*magnitude, sl, s, 0.0);
  }
  std::size_t e = sl.begin[s];
  if constexpr (LinearWhileIntact<Law>) {
    if (p.prestrain.empty()) {
      detail::block_forces(p, b, laws, s, broken, magnitude);
      e = sl.tail_begin(s);
    }
  }
  // Bond by bond (the tail, or everything): the run of bonds of one i reads u_i and eps_i once and sums F_i
  // in registers, written once at the end of the run.
  for (const std::size_t e1 = sl.begin[s + 1]; e < e1;) {
    const Index bi = b.i[e];
    const auto i = static_cast<std::size_t>(bi);
    const Vec3 ui = p.u[i];
    const Sym3 si = p.strain[i];
    Vec3 fi = Vec3::Zero();
    double mag_i = 0;
    for (; e < e1 && b.i[e] == bi; ++e)
      detail::bond_force_by_respond(p, b, laws, e, ui, si, fi, mag_i, broken, magnitude);
    p.f[i] += fi;
    if (magnitude) (*magnitude)[i] += mag_i;
  }
}

// dlsm::compute_bond_forces (continuum_forces.hpp) for this target.
template <ContinuumLaw Law>
void continuum_forces(Particles& p, ContinuumBonds& b, const std::vector<Law>& laws,
                      std::vector<std::size_t>& newly_broken, std::vector<double>* magnitude) {
  if (magnitude) magnitude->resize(p.x0.size());
  std::vector<std::vector<std::size_t>> broken(static_cast<std::size_t>(omp_get_max_threads()));
#pragma omp parallel if (b.size() > kParallelMin)
  {
    auto& mine = broken[static_cast<std::size_t>(omp_get_thread_num())];
    for (std::size_t parity = 0; parity < 2; ++parity)
      for_slabs_of_parity(b.slabs.count(), parity,
                          [&](std::size_t s) { force_slab(p, b, laws, s, mine, magnitude); });
  }
  for (auto& v : broken) newly_broken.insert(newly_broken.end(), v.begin(), v.end());
  std::sort(newly_broken.begin(), newly_broken.end());
}

// dlsm::compute_strain_and_forces (continuum_forces.hpp) for this target: the strain and force passes, and
// the integration if given, in one sweep (for_slabs_fused, model/slab_loop.hpp), with the summation order
// of the separate passes.
template <ContinuumLaw Law>
void strain_and_forces(Particles& p, ContinuumBonds& b, const std::vector<Law>& laws,
                       std::vector<std::size_t>& newly_broken, std::vector<double>* magnitude,
                       const IntegrationStep* then_integrate, const SlabWindow& window) {
  if (magnitude) magnitude->resize(p.x0.size());
  std::vector<std::vector<std::size_t>> broken(static_cast<std::size_t>(omp_get_max_threads()));
  const auto& sl = b.slabs;
  const std::size_t n = then_integrate ? then_integrate->n : 0;
  const std::size_t first = then_integrate ? then_integrate->first : 0;
  const std::size_t lo = window.strain.lo, hi = std::min(sl.count(), window.strain.hi);
  const std::size_t force_lo = window.force.lo, force_hi = std::min(sl.count(), window.force.hi);
#pragma omp parallel if (b.size() > kParallelMin)
  {
    auto& mine = broken[static_cast<std::size_t>(omp_get_thread_num())];
    for_slabs_fused(
        lo, hi, [&](std::size_t s) { strain_slab(p, b, s); },
        [&](std::size_t s) {
          if (s >= force_lo && s < force_hi) force_slab(p, b, laws, s, mine, magnitude);
        },
        [&](std::size_t s) {
          const std::size_t from = std::max(first, std::min(n, s * sl.width));
          const std::size_t last = s + 1 == sl.count() ? n : std::min(n, (s + 1) * sl.width);
          if (from < last) integrate_range(p, *then_integrate, from, last);
        },
        then_integrate != nullptr);
  }
  for (auto& v : broken) newly_broken.insert(newly_broken.end(), v.begin(), v.end());
  std::sort(newly_broken.begin(), newly_broken.end());
}

}  // namespace HWY_NAMESPACE
}  // namespace dlsm
HWY_AFTER_NAMESPACE();

#endif  // per-target include guard
