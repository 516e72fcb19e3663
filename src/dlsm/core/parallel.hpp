// Helpers for thread-count-independent parallel loops. Reductions are summed in fixed-size chunks
// whose partial sums are added in chunk order, so the result is the same for any thread count.
#pragma once

#include <omp.h>

#include <cstddef>
#include <vector>

namespace dlsm {

inline constexpr std::size_t kReduceChunk = 4096;
// Below this many items a loop runs on one thread: the fork/join would cost more than the work.
inline constexpr std::size_t kParallelMin = 2048;

// Deterministic sum of term(i) for i in [0, n).
template <class Term>
double deterministic_sum(std::size_t n, Term term) {
  const std::size_t chunks = (n + kReduceChunk - 1) / kReduceChunk;
  std::vector<double> partial(chunks, 0.0);
#pragma omp parallel for schedule(static) if (chunks > 1)
  for (std::size_t c = 0; c < chunks; ++c) {
    const std::size_t end = (c + 1) * kReduceChunk < n ? (c + 1) * kReduceChunk : n;
    double s = 0.0;
    for (std::size_t i = c * kReduceChunk; i < end; ++i) s += term(i);
    partial[c] = s;
  }
  double total = 0.0;
  for (double p : partial) total += p;
  return total;
}

// Deterministic maximum (max is order independent, but keep one helper for both).
template <class Term>
double parallel_max(std::size_t n, Term term) {
  double m = 0.0;
#pragma omp parallel for reduction(max : m) schedule(static) if (n > kParallelMin)
  for (std::size_t i = 0; i < n; ++i) {
    const double t = term(i);
    if (t > m) m = t;
  }
  return m;
}

}  // namespace dlsm
