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

namespace {

// s += sym(a w^T).
DLSM_INLINE void add_sym_outer(Sym3& s, const Vec3& a, const Vec3& w) {
  s.xx += a.x() * w.x();
  s.yy += a.y() * w.y();
  s.zz += a.z() * w.z();
  s.yz += 0.5 * (a.y() * w.z() + a.z() * w.y());
  s.xz += 0.5 * (a.x() * w.z() + a.z() * w.x());
  s.xy += 0.5 * (a.x() * w.y() + a.y() * w.x());
}

}  // namespace

void compute_moment_inverse(Particles& p, const ContinuumBonds& b) {
  // M = sum dx dx^T is symmetric: accumulated in moment_inv itself, then inverted in place (no scratch).
  const std::size_t n = p.x0.size();
  const auto& sl = b.slabs;
#pragma omp parallel if (b.size() > kParallelMin)
  for (std::size_t parity = 0; parity < 2; ++parity)
    for_slabs_of_parity(sl.count(), parity, [&](std::size_t s) {
      if (parity == 0) zero_even_slab(p.moment_inv, sl, s, Sym3{});
      for (std::size_t e = sl.begin[s], e1 = sl.begin[s + 1]; e < e1; ++e) {
        if (b.state[e] != kIntact) continue;
        const auto& g = b.directions[b.dir[e]];
        const Vec3 dx = g.n * g.l;
        add_sym_outer(p.moment_inv[static_cast<std::size_t>(b.i[e])], dx, dx);
        add_sym_outer(p.moment_inv[static_cast<std::size_t>(b.j[e])], dx, dx);
      }
    });
#pragma omp parallel for schedule(static) if (n > kParallelMin)
  for (std::size_t i = 0; i < n; ++i) p.moment_inv[i] = invert_moment(p.moment_inv[i].matrix());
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

// eps_i = sym(G_i M_i^-1) with G_i = sum_b du dx^T is linear in the bonds, and du dx^T M^-1 = du (M^-1 dx)^T
// (M^-1 symmetric): each bond adds sym(du w^T), w = M^-1 dx, to both its particles' strain directly. One
// sweep, no Mat3 scratch per particle, strain zeroed by the even slab that writes it first.
void compute_strain(Particles& p, const ContinuumBonds& b) {
  const auto& sl = b.slabs;
#pragma omp parallel if (b.size() > kParallelMin)
  for (std::size_t parity = 0; parity < 2; ++parity)
    for_slabs_of_parity(sl.count(), parity, [&](std::size_t s) {
      if (parity == 0) zero_even_slab(p.strain, sl, s, Sym3{});
      // Bonds are stored by i (then j): the run of bonds of one i reads u_i once and sums its share of
      // G_i in registers; sym(G M^-1) is added once at the end of the run.
      for (std::size_t e = sl.begin[s], e1 = sl.begin[s + 1]; e < e1;) {
        const Index bi = b.i[e];
        const auto i = static_cast<std::size_t>(bi);
        const Vec3 ui = p.u[i];
        Mat3 gi = Mat3::Zero();  // sum du dx^T of the run, times M_i^-1 once at its end
        for (; e < e1 && b.i[e] == bi; ++e) {
          if (b.state[e] != kIntact) continue;
          const auto j = static_cast<std::size_t>(b.j[e]);
          const auto& g = b.directions[b.dir[e]];
          // du dx^T is the same seen from either end (both vectors change sign).
          const Vec3 du = p.u[j] - ui;
          const Vec3 dx = g.n * g.l;
          gi.noalias() += du * dx.transpose();
          add_sym_outer(p.strain[j], du, p.moment_inv[j] * dx);
        }
        p.strain[i] += Sym3::from(gi * p.moment_inv[i].matrix());
      }
    });
}

}  // namespace dlsm
