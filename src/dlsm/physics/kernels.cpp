#include "dlsm/physics/kernels.hpp"

#include <Eigen/LU>
#include <cmath>

namespace dlsm {

Sym3 invert_moment(const Mat3& m) {
  const double scale = m.trace() / 3.0;
  if (!(scale > 0.0)) return Sym3{};
  const double det = m.determinant();
  // A cluster whose bonds lie in a plane or on a line has no 3D least-squares strain.
  if (!(std::abs(det) > 1e-8 * scale * scale * scale)) return Sym3{};
  return Sym3::from(m.inverse());
}

void compute_moment_inverse(Particles& p, const ContinuumBonds& b) {
  const std::size_t n = p.x0.size();
#pragma omp parallel for schedule(static) if (n > kParallelMin)
  for (std::size_t i = 0; i < n; ++i) p.grad_accum[i].setZero();
  for_each_bond_by_color(b, [&](std::size_t e) {
    if (b.state[e] != kIntact) return;
    const auto& g = b.directions[b.dir[e]];
    const Vec3 dx = g.n * g.l;
    const Mat3 m = dx * dx.transpose();
    p.grad_accum[static_cast<std::size_t>(b.i[e])] += m;
    p.grad_accum[static_cast<std::size_t>(b.j[e])] += m;
  });
#pragma omp parallel for schedule(static) if (n > kParallelMin)
  for (std::size_t i = 0; i < n; ++i) p.moment_inv[i] = invert_moment(p.grad_accum[i]);
}

void remove_from_moment(Particles& p, const ContinuumBonds& b, std::size_t e) {
  const auto& g = b.directions[b.dir[e]];
  const Vec3 dx = g.n * g.l;
  for (Index k : {b.i[e], b.j[e]}) {
    auto& minv = p.moment_inv[static_cast<std::size_t>(k)];
    const Mat3 mi = minv.matrix();
    if (mi.isZero(0.0)) continue;  // already degenerate: removing bonds cannot restore rank
    const Mat3 m = mi.inverse() - dx * dx.transpose();
    minv = invert_moment(m);
  }
}

std::vector<Sym3> virial_to_stress(const Particles& p, const std::vector<Mat3>& acc) {
  std::vector<Sym3> s(acc.size());
#pragma omp parallel for schedule(static) if (s.size() > kParallelMin)
  for (std::size_t i = 0; i < s.size(); ++i) s[i] = Sym3::from(acc[i] / (2.0 * p.volume[i]));
  return s;
}

void compute_strain(Particles& p, const ContinuumBonds& b) {
  const std::size_t n = p.x0.size();
#pragma omp parallel for schedule(static) if (n > kParallelMin)
  for (std::size_t i = 0; i < n; ++i) p.grad_accum[i].setZero();
  for_each_bond_by_color(b, [&](std::size_t e) {
    if (b.state[e] != kIntact) return;
    const auto i = static_cast<std::size_t>(b.i[e]);
    const auto j = static_cast<std::size_t>(b.j[e]);
    const auto& g = b.directions[b.dir[e]];
    // du dx^T is the same seen from either end (both vectors change sign).
    const Mat3 m = (p.u[j] - p.u[i]) * (g.n * g.l).transpose();
    p.grad_accum[i] += m;
    p.grad_accum[j] += m;
  });
#pragma omp parallel for schedule(static) if (n > kParallelMin)
  for (std::size_t i = 0; i < n; ++i) p.strain[i] = Sym3::from(p.grad_accum[i] * p.moment_inv[i].matrix());
}

}  // namespace dlsm
