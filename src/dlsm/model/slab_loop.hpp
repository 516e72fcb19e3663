// The traversal order of a slab-partitioned bond list (see BondSlabs in bonds.hpp): all even slabs in
// parallel, a barrier, all odd slabs. Bonds of different even (or odd) slabs share no particle, so a scatter
// over them needs no atomics, and each particle receives its contributions in an order fixed by the model,
// whatever the number of threads.
#pragma once

#include <omp.h>

#include <algorithm>
#include <cassert>
#include <cstddef>
#include <utility>
#include <vector>

#include "dlsm/core/parallel.hpp"
#include "dlsm/core/types.hpp"
#include "dlsm/model/bonds.hpp"

namespace dlsm {

// Calls task(s) for every slab s of the given parity (0: even, 1: odd) of nslabs, distributed over the
// threads of the enclosing parallel region (serially outside one); ends with the loop's barrier. Which
// thread runs a slab does not matter for the result. The schedule is static: thread t always gets the
// same contiguous run of slabs, in every pass and step, and so the same particles, roughly the ones the
// integration's static particle loop gives it; a particle's data then stays in one core's cache instead
// of moving between cores every pass (a dynamic schedule made two threads 30 % slower on 2 cores).
template <class Task>
void for_slabs_of_parity(std::size_t nslabs, std::size_t parity, Task&& task) {
  const std::size_t ntasks = nslabs > parity ? (nslabs - parity + 1) / 2 : 0;
#pragma omp for schedule(static)
  for (std::size_t k = 0; k < ntasks; ++k) task(parity + 2 * k);
}

// The same over the slabs [lo, hi) only (a distributed step's window, bonds.hpp SlabRange).
template <class Task>
void for_slabs_of_parity(std::size_t lo, std::size_t hi, std::size_t parity, Task&& task) {
  const std::size_t first = lo + ((lo % 2) != parity ? 1 : 0);
  const std::size_t ntasks = hi > first ? (hi - first + 1) / 2 : 0;
#pragma omp for schedule(static)
  for (std::size_t k = 0; k < ntasks; ++k) task(first + 2 * k);
}

// Particles [first, last) that the even slab s is the first to write: slabs s and s + 1 (the last even
// slab takes everything up to n). The even phase covers every particle exactly once.
inline std::pair<std::size_t, std::size_t> even_slab_particles(const BondSlabs& sl, std::size_t s,
                                                               std::size_t n) {
  const std::size_t first = std::min(n, s * sl.width);
  const std::size_t last = s + 2 >= sl.count() ? n : std::min(n, (s + 2) * sl.width);
  return {first, last};
}

// Sets the values of the particles the even slab s writes first (even_slab_particles) to `zero`: every
// per-particle sum is cleared by the slab that starts it, inside the sweep.
template <class T>
void zero_even_slab(std::vector<T>& values, const BondSlabs& sl, std::size_t s, const T& zero) {
  const auto [first, last] = even_slab_particles(sl, s, values.size());
  std::fill(values.begin() + static_cast<std::ptrdiff_t>(first),
            values.begin() + static_cast<std::ptrdiff_t>(last), zero);
}

inline void zero_even_slab(SymField& values, const BondSlabs& sl, std::size_t s) {
  const auto [first, last] = even_slab_particles(sl, s, values.size());
  values.zero(first, last);
}

// Slabs [lo, hi) in the order of the two-phase sweep as seen by each particle: every even slab before its
// odd neighbours (lo, then lo + 2, lo + 1, lo + 4, lo + 3, ...). fn(s) for each.
template <class Fn>
void for_slabs_even_first(std::size_t lo, std::size_t hi, Fn&& fn) {
  for (std::size_t e = lo & ~std::size_t{1}; e <= hi; e += 2) {
    if (e >= lo && e < hi) fn(e);
    if (e >= 1 && e - 1 >= lo && e - 1 < hi) fn(e - 1);
  }
}

// Two slab passes in one sweep, and optionally a third, inside a parallel region (every thread calls it).
// pass_b(s) (forces) reads what pass_a wrote for the particles of slabs s and s + 1 (strain), which is final
// once pass_a ran on slabs s - 1, s and s + 1. pass_c(s) (integration, if run_c) updates the particles of
// slab s, once pass_b ran on slabs s - 1 and s (the last to read or write them). Each thread takes a
// contiguous run of slab pairs and sweeps it once, pass_b trailing pass_a by two slabs and pass_c trailing
// pass_b, so a slab's particles are still in cache for the later passes (one stream over u, the strain, f
// and the bond data instead of two or three). Passes a and b keep the order in which every particle
// receives its contributions in for_slabs_of_parity (even slab, then odd), so the results are bitwise those
// of pass_a over all slabs, a barrier, pass_b, a barrier, pass_c, whatever the thread count. At a boundary
// bd between two threads' runs (bd even) the odd slab bd - 1 of pass_a, pass_b on slabs bd - 3 .. bd + 1
// (which need it, or must follow one that does) and pass_c on bd - 3 .. bd + 2 run after a barrier:
// pass_a, then pass_b on the even ones, then on the odd ones, then pass_c. With fewer than 3 pairs per
// thread it runs the passes one after the other.
//
// Over the slabs [lo, hi) (lo even): a distributed step's window (solver/domain.hpp); the passes themselves
// skip the slabs of the window they do not own.
template <class PassA, class PassB, class PassC>
void for_slabs_fused(std::size_t lo, std::size_t hi, PassA&& pass_a, PassB&& pass_b, PassC&& pass_c,
                     bool run_c) {
  if (hi <= lo) return;  // a rank without slabs
  assert(lo % 2 == 0);
  const auto nthreads = static_cast<std::size_t>(omp_get_num_threads());
  const auto me = static_cast<std::size_t>(omp_get_thread_num());
  const std::size_t nslabs = hi;
  const std::size_t pairs = (hi - lo) / 2;  // an odd last slab goes to the last thread
  if (pairs < 3 * nthreads) {
    for (std::size_t parity = 0; parity < 2; ++parity) for_slabs_of_parity(lo, hi, parity, pass_a);
    for (std::size_t parity = 0; parity < 2; ++parity) for_slabs_of_parity(lo, hi, parity, pass_b);
    if (run_c)
      for (std::size_t parity = 0; parity < 2; ++parity) for_slabs_of_parity(lo, hi, parity, pass_c);
    return;
  }
  auto first_slab = [&](std::size_t t) { return t >= nthreads ? nslabs : lo + 2 * (t * pairs / nthreads); };
  const std::size_t a = first_slab(me), b = first_slab(me + 1);
  const bool left = a > lo, right = b < nslabs;
  // pass_a on [a, b) but for slab b - 1 at a right boundary; pass_b on [a + 2, b - 3) and pass_c on
  // [a + 3, b - 3) (or to the ends of the slab range).
  const std::size_t a_end = right ? b - 1 : b;
  const std::size_t b_lo = left ? a + 2 : a, b_hi = right ? b - 3 : b;
  const std::size_t c_lo = left ? a + 3 : a, c_hi = right ? b - 3 : b;
  std::vector<char> done_a(b - a, 0), done_b(b - a, 0);  // pass_a, pass_b ran on slab a + k
  auto ran_a = [&](std::size_t s) { return s < a || s >= a_end || done_a[s - a]; };
  auto ran_b = [&](std::size_t s) { return s < b_lo || s >= b_hi || done_b[s - a]; };
  // pass_b's slabs in their order, pass_c's in any: each run as soon as what it needs has run.
  std::vector<std::size_t> queue_b;
  for_slabs_even_first(b_lo, b_hi, [&](std::size_t s) { queue_b.push_back(s); });
  std::size_t next_b = 0, next_c = c_lo;
  auto drain = [&] {
    for (; next_b < queue_b.size(); ++next_b) {
      const std::size_t s = queue_b[next_b];
      if (!(ran_a(s) && ran_a(s + 1) && (s == lo || ran_a(s - 1)))) break;
      pass_b(s);
      done_b[s - a] = 1;
    }
    if (run_c)
      for (; next_c < c_hi && ran_b(next_c) && (next_c == lo || ran_b(next_c - 1)); ++next_c) pass_c(next_c);
  };
  for_slabs_even_first(a, a_end, [&](std::size_t s) {
    pass_a(s);
    done_a[s - a] = 1;
    drain();
  });
  drain();
  assert(next_b == queue_b.size() && (!run_c || next_c == c_hi));
  // The boundaries between the runs.
  std::vector<std::size_t> deferred_a, deferred_even_b, deferred_odd_b, deferred_c;
  for (std::size_t t = 1; t < nthreads; ++t) {
    const std::size_t bd = first_slab(t);
    deferred_a.push_back(bd - 1);
    for (std::size_t s : {bd - 2, bd}) deferred_even_b.push_back(s);
    for (std::size_t s : {bd - 3, bd - 1, bd + 1})
      if (s < nslabs) deferred_odd_b.push_back(s);
    for (std::size_t s = bd - 3; s <= bd + 2; ++s)
      if (s < nslabs) deferred_c.push_back(s);
  }
#pragma omp barrier
#pragma omp for schedule(static)
  for (std::size_t k = 0; k < deferred_a.size(); ++k) pass_a(deferred_a[k]);
#pragma omp for schedule(static)
  for (std::size_t k = 0; k < deferred_even_b.size(); ++k) pass_b(deferred_even_b[k]);
#pragma omp for schedule(static)
  for (std::size_t k = 0; k < deferred_odd_b.size(); ++k) pass_b(deferred_odd_b[k]);
  if (run_c) {
#pragma omp for schedule(static)
    for (std::size_t k = 0; k < deferred_c.size(); ++k) pass_c(deferred_c[k]);
  }
}

// Calls fn(e) for every bond of b (continuum or joint bonds), slab by slab, in parallel over the slabs of
// one parity.
template <class Bonds, class Fn>
void for_each_bond_by_slab(const Bonds& b, Fn&& fn) {
  const auto& sl = b.slabs;
#pragma omp parallel if (b.size() > kParallelMin)
  for (std::size_t parity = 0; parity < 2; ++parity)
    for_slabs_of_parity(sl.count(), parity, [&](std::size_t s) {
      for (std::size_t e = sl.begin[s], e1 = sl.begin[s + 1]; e < e1; ++e) fn(e);
    });
}

}  // namespace dlsm
