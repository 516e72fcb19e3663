// The central-difference update (Solver::step, Eqs. 1-2) of one target: a per-target header, compiled once
// per dispatched target by kernels/targets.cpp (see simd.hpp). Element-wise IEEE operations only (no
// reduction, no contraction), so auto-vectorisation at any width gives the same bits.
#if defined(DLSM_KERNELS_INTEGRATE_INL_) == defined(HWY_TARGET_TOGGLE)
#ifdef DLSM_KERNELS_INTEGRATE_INL_
#undef DLSM_KERNELS_INTEGRATE_INL_
#else
#define DLSM_KERNELS_INTEGRATE_INL_
#endif

#include <hwy/highway.h>

#include <algorithm>
#include <cmath>

#include "dlsm/core/parallel.hpp"
#include "dlsm/kernels/dispatch.hpp"

HWY_BEFORE_NAMESPACE();
namespace dlsm {
namespace HWY_NAMESPACE {

// Particles [first, last). Branch-free over the components (the loop vectorises); a fixed component keeps
// its prescribed velocity. Local damping opposes the velocity with a fraction of the unbalanced force
// (none at v = 0).
inline void integrate_range(Particles& p, const IntegrationStep& st, std::size_t first, std::size_t last) {
  const double alpha = st.local_damping, visc = st.viscous_damping, dt = st.dt;
  const double g[3] = {st.gravity.x(), st.gravity.y(), st.gravity.z()};
  double* V = p.v.data()->data();
  double* Ux = p.u.data()->data();
  const double* Fp = p.f.data()->data();
  const double* mass = p.mass.data();
  const std::uint8_t* fixed = p.fixed.data();
  for (std::size_t i = first; i < last; ++i) {
    const double m = mass[i];
    const double dt_m = dt / m;  // one division per particle, not one per component
    const unsigned fx = fixed[i];
    for (std::size_t c = 0; c < 3; ++c) {
      const double vc = V[3 * i + c];
      double Fc = Fp[3 * i + c] + m * g[c];
      const double sign = vc > 0.0 ? 1.0 : (vc < 0.0 ? -1.0 : 0.0);
      if (alpha > 0) Fc -= alpha * std::abs(Fc) * sign;
      Fc -= visc * m * vc;
      const double vn = (fx & (1u << c)) ? vc : vc + Fc * dt_m;
      V[3 * i + c] = vn;
      Ux[3 * i + c] += vn * dt;
    }
  }
}

// Particles [st.first, st.n), in parallel (element-wise: the same bits for any split).
inline void integrate(Particles& p, const IntegrationStep& st) {
  const std::size_t first = std::min(st.first, st.n), count = st.n - first;
  constexpr std::size_t kChunk = 4096;
  const std::size_t chunks = (count + kChunk - 1) / kChunk;
#pragma omp parallel for schedule(static) if (count > kParallelMin)
  for (std::size_t c = 0; c < chunks; ++c)
    integrate_range(p, st, first + c * kChunk, first + std::min(count, (c + 1) * kChunk));
}

}  // namespace HWY_NAMESPACE
}  // namespace dlsm
HWY_AFTER_NAMESPACE();

#endif  // per-target include guard
