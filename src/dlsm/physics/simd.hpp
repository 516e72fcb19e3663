// Eight-lane double vectors (GCC/Clang vector extensions: AVX-512 registers with -march=native, pairs of
// narrower registers otherwise) and the loads and stores that turn 8 consecutive particles' Vec3 (stride
// 3) or Sym3 (stride 6) into one vector per component and back. Used by the lane-block kernels, whose
// particles are 8 consecutive indices (model/bonds.hpp, kBlockLanes). No intrinsics: the same code is
// correct on any target; only its speed depends on the instruction set.
#pragma once

#include <cstring>

#include "dlsm/core/types.hpp"
#include "dlsm/model/bonds.hpp"

// The vectors are passed and returned only between always-inline functions, so GCC's ABI note for 64-byte
// vectors on targets without AVX-512 (-Wpsabi, off in CMakeLists.txt) does not apply.
namespace dlsm::simd {

using v8d = double __attribute__((vector_size(64)));
using v8l = long long __attribute__((vector_size(64)));
static_assert(kBlockLanes == 8);

DLSM_INLINE v8d load(const double* p) {
  v8d v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

DLSM_INLINE void store(double* p, v8d v) {
  std::memcpy(p, &v, sizeof v);
}

DLSM_INLINE v8d broadcast(double a) {
  return v8d{a, a, a, a, a, a, a, a};
}

// True when any lane of a comparison result is set.
DLSM_INLINE bool any(v8l m) {
  long long a[8];
  std::memcpy(a, &m, sizeof a);
  return (a[0] | a[1] | a[2] | a[3] | a[4] | a[5] | a[6] | a[7]) != 0;
}

struct V3 {
  v8d x, y, z;
};

// 8 consecutive Vec3 (x0 y0 z0 x1 ... z7) as lanes.
DLSM_INLINE V3 load3(const double* p) {
  const v8d a = load(p), b = load(p + 8), c = load(p + 16);
  // a = x0 y0 z0 x1 y1 z1 x2 y2, b = z2 x3 y3 z3 x4 y4 z4 x5, c = y5 z5 x6 y6 z6 x7 y7 z7
  const v8d xab = __builtin_shufflevector(a, b, 0, 3, 6, 9, 12, 15, 0, 0);
  const v8d yab = __builtin_shufflevector(a, b, 1, 4, 7, 10, 13, 0, 0, 0);
  const v8d zab = __builtin_shufflevector(a, b, 2, 5, 8, 11, 14, 0, 0, 0);
  return {__builtin_shufflevector(xab, c, 0, 1, 2, 3, 4, 5, 10, 13),
          __builtin_shufflevector(yab, c, 0, 1, 2, 3, 4, 8, 11, 14),
          __builtin_shufflevector(zab, c, 0, 1, 2, 3, 4, 9, 12, 15)};
}

// The inverse of load3: the three memory vectors of 8 interleaved Vec3.
DLSM_INLINE void interleave3(const V3& v, v8d& a, v8d& b, v8d& c) {
  const v8d ta = __builtin_shufflevector(v.x, v.y, 0, 8, 0, 1, 9, 0, 2, 10);
  const v8d tb = __builtin_shufflevector(v.x, v.y, 0, 3, 11, 0, 4, 12, 0, 5);
  const v8d tc = __builtin_shufflevector(v.x, v.y, 13, 0, 6, 14, 0, 7, 15, 0);
  a = __builtin_shufflevector(ta, v.z, 0, 1, 8, 3, 4, 9, 6, 7);
  b = __builtin_shufflevector(tb, v.z, 10, 1, 2, 11, 4, 5, 12, 7);
  c = __builtin_shufflevector(tc, v.z, 0, 13, 2, 3, 14, 5, 6, 15);
}

// p[k] += v for 8 consecutive Vec3.
DLSM_INLINE void add3(double* p, const V3& v) {
  v8d a, b, c;
  interleave3(v, a, b, c);
  store(p, load(p) + a);
  store(p + 8, load(p + 8) + b);
  store(p + 16, load(p + 16) + c);
}

struct S6 {
  v8d xx, yy, zz, yz, xz, xy;
};

// 8 consecutive Sym3 (xx yy zz yz xz xy each): 16 consecutive triples, (xx yy zz) and (yz xz xy) in turn.
DLSM_INLINE S6 load_sym(const double* p) {
  const V3 t1 = load3(p), t2 = load3(p + 24);
  return {__builtin_shufflevector(t1.x, t2.x, 0, 2, 4, 6, 8, 10, 12, 14),
          __builtin_shufflevector(t1.y, t2.y, 0, 2, 4, 6, 8, 10, 12, 14),
          __builtin_shufflevector(t1.z, t2.z, 0, 2, 4, 6, 8, 10, 12, 14),
          __builtin_shufflevector(t1.x, t2.x, 1, 3, 5, 7, 9, 11, 13, 15),
          __builtin_shufflevector(t1.y, t2.y, 1, 3, 5, 7, 9, 11, 13, 15),
          __builtin_shufflevector(t1.z, t2.z, 1, 3, 5, 7, 9, 11, 13, 15)};
}

// p[k] += s for 8 consecutive Sym3.
DLSM_INLINE void add_sym(double* p, const S6& s) {
  const V3 t1{__builtin_shufflevector(s.xx, s.yz, 0, 8, 1, 9, 2, 10, 3, 11),
              __builtin_shufflevector(s.yy, s.xz, 0, 8, 1, 9, 2, 10, 3, 11),
              __builtin_shufflevector(s.zz, s.xy, 0, 8, 1, 9, 2, 10, 3, 11)};
  const V3 t2{__builtin_shufflevector(s.xx, s.yz, 4, 12, 5, 13, 6, 14, 7, 15),
              __builtin_shufflevector(s.yy, s.xz, 4, 12, 5, 13, 6, 14, 7, 15),
              __builtin_shufflevector(s.zz, s.xy, 4, 12, 5, 13, 6, 14, 7, 15)};
  add3(p, t1);
  add3(p + 24, t2);
}

}  // namespace dlsm::simd
