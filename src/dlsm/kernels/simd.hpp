// Eight-lane double vectors (GCC/Clang vector extensions) and the loads and stores that turn 8 consecutive
// particles' Vec3 (stride 3, shuffled) or SymField tensors (six component arrays, plain loads) into one
// vector per component and back. Used by the lane-block kernels, whose particles are 8 consecutive indices
// (model/bonds.hpp, kBlockLanes). No intrinsics: the same code is correct on any target. Below AVX-512 the
// 8-lane type is named halves of native vectors with the same operators (Halves, DLSM_SIMD_HALVES), which
// GCC compiles far better there than a 64-byte vector type.
//
// A per-target header (Highway's convention, kernels/targets.cpp): it has no include guard of its own and is
// compiled once per dispatched target, in namespace dlsm::HWY_NAMESPACE::simd, inside Highway's target
// pragmas, so that the same 8-lane code becomes SSE2, AVX2 or AVX-512 instructions. Every target computes
// the same 8 lanes in the same order with the same IEEE operations (no contraction: -ffp-contract=off), so
// the results are bitwise the same on every target. Outside kernels/targets.cpp (a test) it is compiled
// once, for the build's baseline target.
#if defined(DLSM_KERNELS_SIMD_INL_) == defined(HWY_TARGET_TOGGLE)
#ifdef DLSM_KERNELS_SIMD_INL_
#undef DLSM_KERNELS_SIMD_INL_
#else
#define DLSM_KERNELS_SIMD_INL_
#endif

#include <hwy/highway.h>

#include <cstring>
#include <type_traits>
#include <utility>

#include "dlsm/core/types.hpp"
#include "dlsm/model/bonds.hpp"

// The vectors are passed and returned only between always-inline functions, so GCC's ABI note for 64-byte
// vectors on targets without AVX-512 (-Wpsabi, off in CMakeLists.txt for GCC and Clang) does not apply.
HWY_BEFORE_NAMESPACE();
namespace dlsm {
namespace HWY_NAMESPACE {
namespace simd {

static_assert(kBlockLanes == 8);

// Below AVX-512 the 8 lanes are explicit halves of native vectors (below); on AVX-512 a vector is one
// register.
#undef DLSM_SIMD_HALVES
#define DLSM_SIMD_HALVES (HWY_TARGET > HWY_AVX3)

#if !DLSM_SIMD_HALVES
// The 8 lanes as one vector type: one register on AVX-512.
using v8d = double __attribute__((vector_size(64)));
using v8l = long long __attribute__((vector_size(64)));

DLSM_INLINE v8d broadcast(double a) {
  return v8d{a, a, a, a, a, a, a, a};
}

// True when any lane of a comparison result is set (an OR tree in the vector unit, one extraction).
DLSM_INLINE bool any(v8l m) {
  const v8l a = m | __builtin_shufflevector(m, m, 4, 5, 6, 7, 0, 1, 2, 3);
  const v8l b = a | __builtin_shufflevector(a, a, 2, 3, 0, 1, 2, 3, 0, 1);
  const v8l c = b | __builtin_shufflevector(b, b, 1, 0, 1, 0, 1, 0, 1, 0);
  return c[0] != 0;
}

// Lanes set in an 8-bit mask (bit l: lane l) as a comparison-style mask (all bits set or none).
DLSM_INLINE v8l lane_mask(unsigned mask) {
  const v8l bits{1, 2, 4, 8, 16, 32, 64, 128};
  const long long m = mask;
  return (v8l{m, m, m, m, m, m, m, m} & bits) != 0;
}

// v where m is set, +0.0 elsewhere.
DLSM_INLINE v8d select(v8l m, v8d v) {
  return (v8d)((v8l)v & m);
}
#else
// Narrower targets: the 8 lanes as two halves, each a native vector (AVX2: 4 lanes) or again two halves
// (SSE and others: 2 + 2 lanes). GCC's generic lowering of a 64-byte vector type kept most values in memory
// there (the AVX2 kernel ran 5 times slower than the AVX-512 one); with named halves every operation is a
// few native ones. Each lane computes the same IEEE operations in the same order as the 8-lane vectors:
// the same bits.
#if HWY_TARGET == HWY_AVX2
using vnd = double __attribute__((vector_size(32)));  // the native vector
using vnl = long long __attribute__((vector_size(32)));
#else
using vnd = double __attribute__((vector_size(16)));
using vnl = long long __attribute__((vector_size(16)));
#endif

template <class P>
struct Halves;
template <class P>
inline constexpr std::size_t kLanes = sizeof(P) / sizeof(double);

// One lane of a vector as an lvalue (the broken-bond paths add to single lanes).
template <class P>
struct LaneRef {
  Halves<P>* v;
  std::size_t l;
  operator double() const { return std::as_const(*v)[l]; }
  LaneRef& operator=(double a) {
    v->update(l, [a](double) { return a; });
    return *this;
  }
  LaneRef& operator+=(double a) {
    v->update(l, [a](double x) { return x + a; });
    return *this;
  }
};

template <class P>
struct Halves {
  P lo, hi;
  static constexpr std::size_t kHalf = kLanes<P>;
  double operator[](std::size_t l) const { return l < kHalf ? lo[l] : hi[l - kHalf]; }
  LaneRef<P> operator[](std::size_t l) { return {this, l}; }
  template <class F>
  void update(std::size_t l, F f) {
    if constexpr (std::is_same_v<P, vnd>) {
      if (l < kHalf)
        lo[l] = f(lo[l]);
      else
        hi[l - kHalf] = f(hi[l - kHalf]);
    } else {
      if (l < kHalf)
        lo.update(l, f);
      else
        hi.update(l - kHalf, f);
    }
  }
  Halves& operator+=(Halves b) {
    lo += b.lo;
    hi += b.hi;
    return *this;
  }
};

// Elementwise operators, half by half (native vectors have them built in).
template <class P>
DLSM_INLINE Halves<P> operator+(Halves<P> a, Halves<P> b) {
  return {a.lo + b.lo, a.hi + b.hi};
}
template <class P>
DLSM_INLINE Halves<P> operator-(Halves<P> a, Halves<P> b) {
  return {a.lo - b.lo, a.hi - b.hi};
}
template <class P>
DLSM_INLINE Halves<P> operator*(Halves<P> a, Halves<P> b) {
  return {a.lo * b.lo, a.hi * b.hi};
}
template <class P>
DLSM_INLINE Halves<P> operator*(Halves<P> a, double b) {
  return {a.lo * b, a.hi * b};
}
template <class P>
DLSM_INLINE Halves<P> operator*(double a, Halves<P> b) {
  return {a * b.lo, a * b.hi};
}
template <class P>
DLSM_INLINE Halves<P> operator-(Halves<P> a) {
  return {-a.lo, -a.hi};
}
template <class P>
DLSM_INLINE Halves<P> operator&(Halves<P> a, Halves<P> b) {
  return {a.lo & b.lo, a.hi & b.hi};
}
template <class P>
DLSM_INLINE Halves<P> operator~(Halves<P> a) {
  return {~a.lo, ~a.hi};
}

// The mask type of a lane vector, and the 8-lane types.
template <class P>
struct MaskOf;
template <>
struct MaskOf<vnd> {
  using type = vnl;
};
template <class P>
struct MaskOf<Halves<P> > {
  using type = Halves<typename MaskOf<P>::type>;
};
#if HWY_TARGET == HWY_AVX2
using v8d = Halves<vnd>;
#else
using v8d = Halves<Halves<vnd> >;
#endif
using v8l = MaskOf<v8d>::type;

// a < b per lane, as a mask.
DLSM_INLINE vnl less(vnd a, double b) {
  return (vnl)(a < b);
}
template <class P>
DLSM_INLINE typename MaskOf<Halves<P> >::type less(Halves<P> a, double b) {
  return {less(a.lo, b), less(a.hi, b)};
}
DLSM_INLINE v8l operator<(v8d a, double b) {
  return less(a, b);
}

// Every lane a (a native vector plus a scalar broadcasts it).
template <class P>
DLSM_INLINE P broadcast_as(double a) {
  if constexpr (std::is_same_v<P, vnd>)
    return vnd{} + a;
  else
    return {broadcast_as<decltype(P::lo)>(a), broadcast_as<decltype(P::lo)>(a)};
}
DLSM_INLINE v8d broadcast(double a) {
  return broadcast_as<v8d>(a);
}

// The lanes of a mask or'ed into one native vector.
DLSM_INLINE vnl fold(vnl m) {
  return m;
}
template <class P>
DLSM_INLINE vnl fold(Halves<P> m) {
  return fold(m.lo) | fold(m.hi);
}
DLSM_INLINE bool any(v8l m) {
  const vnl a = fold(m);
  long long r = 0;
  for (std::size_t l = 0; l < kLanes<vnl>; ++l) r |= a[l];
  return r != 0;
}

// Lanes first .. of an 8-bit mask as a comparison-style mask.
template <class M>
DLSM_INLINE M lane_mask_from(long long mask, std::size_t first) {
  if constexpr (std::is_same_v<M, vnl>) {
    vnl bits{};
    for (std::size_t l = 0; l < kLanes<vnl>; ++l) bits[l] = 1LL << (first + l);  // constants
    return (vnl)(((vnl{} + mask) & bits) != 0);
  } else {
    using H = decltype(M::lo);
    return {lane_mask_from<H>(mask, first), lane_mask_from<H>(mask, first + kLanes<H>)};
  }
}
DLSM_INLINE v8l lane_mask(unsigned mask) {
  return lane_mask_from<v8l>(mask, 0);
}

DLSM_INLINE vnd select(vnl m, vnd v) {
  return (vnd)((vnl)v & m);
}
template <class P, class M>
DLSM_INLINE Halves<P> select(Halves<M> m, Halves<P> v) {
  return {select(m.lo, v.lo), select(m.hi, v.hi)};
}

#endif
static_assert(sizeof(v8d) == 8 * sizeof(double));

// A vector from memory and back (no alignment assumed).
template <class V>
DLSM_INLINE V load_vector(const double* p) {
  V v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

template <class V>
DLSM_INLINE void store_vector(double* p, V v) {
  std::memcpy(p, &v, sizeof v);
}

#if !DLSM_SIMD_HALVES
DLSM_INLINE v8d load(const double* p) {
  return load_vector<v8d>(p);
}

DLSM_INLINE void store(double* p, v8d v) {
  store_vector(p, v);
}
#else
// Half by half: a memcpy of the whole struct was done in 16-byte pieces, whose stores the next 32-byte
// loads could not forward from.
template <class P>
DLSM_INLINE P load_as(const double* p) {
  if constexpr (std::is_same_v<P, vnd>)
    return load_vector<vnd>(p);
  else
    return {load_as<decltype(P::lo)>(p), load_as<decltype(P::lo)>(p + P::kHalf)};
}
template <class P>
DLSM_INLINE void store_as(double* p, P v) {
  if constexpr (std::is_same_v<P, vnd>) {
    store_vector(p, v);
  } else {
    store_as(p, v.lo);
    store_as(p + P::kHalf, v.hi);
  }
}
DLSM_INLINE v8d load(const double* p) {
  return load_as<v8d>(p);
}
DLSM_INLINE void store(double* p, v8d v) {
  store_as(p, v);
}
#endif

// Which components of a block's direction are non-zero: bit 0 x, bit 1 y, bit 2 z. Lattice directions
// have one (face bonds) or two (edge bonds) non-zero components; the block kernels are instantiated per
// pattern and leave out the products with the zero ones (a compiler may not drop x * 0.0 by itself).
DLSM_INLINE unsigned nonzero_pattern(double x, double y, double z) {
  return (x != 0.0 ? 1u : 0u) | (y != 0.0 ? 2u : 0u) | (z != 0.0 ? 4u : 0u);
}

// a x + b y + c z over the components that pattern NZ has.
template <unsigned NZ>
DLSM_INLINE v8d dot(v8d a, v8d b, v8d c, double x, double y, double z) {
  constexpr bool X = NZ & 1u, Y = NZ & 2u, Z = NZ & 4u;
  if constexpr (X && Y && Z)
    return a * x + b * y + c * z;
  else if constexpr (X && Y)
    return a * x + b * y;
  else if constexpr (X && Z)
    return a * x + c * z;
  else if constexpr (Y && Z)
    return b * y + c * z;
  else if constexpr (X)
    return a * x;
  else if constexpr (Y)
    return b * y;
  else if constexpr (Z)
    return c * z;
  else
    return v8d{};
}

// a - w n if the component is in the pattern, a otherwise.
template <bool On>
DLSM_INLINE v8d minus_if(v8d a, v8d w, double n) {
  if constexpr (On)
    return a - w * n;
  else
    return a;
}

// Calls fn(std::integral_constant<unsigned, NZ>{}) with the run-time pattern nz as a constant.
template <class Fn>
DLSM_INLINE void with_pattern(unsigned nz, Fn&& fn) {
  switch (nz) {
    case 1:
      return fn(std::integral_constant<unsigned, 1>{});
    case 2:
      return fn(std::integral_constant<unsigned, 2>{});
    case 3:
      return fn(std::integral_constant<unsigned, 3>{});
    case 4:
      return fn(std::integral_constant<unsigned, 4>{});
    case 5:
      return fn(std::integral_constant<unsigned, 5>{});
    case 6:
      return fn(std::integral_constant<unsigned, 6>{});
    default:
      return fn(std::integral_constant<unsigned, 7>{});
  }
}

struct V3 {
  v8d x, y, z;
};

#if !DLSM_SIMD_HALVES
// 8-lane shuffles: native on AVX-512 (vpermt2pd).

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
#else
// Narrower targets: the same lanes gathered and scattered native vector by native vector, with its
// two-vector shuffles (GCC scalarised the 8-lane ones).
template <class P>
struct Lanes3 {
  P x, y, z;
};
#if HWY_TARGET == HWY_AVX2
// 4 Vec3 (a = x0 y0 z0 x1, b = y1 z1 x2 y2, c = z2 x3 y3 z3) as 4 lanes, and back.
DLSM_INLINE Lanes3<vnd> gather3(vnd a, vnd b, vnd c) {
  return {__builtin_shufflevector(__builtin_shufflevector(a, b, 0, 3, 6, 6), c, 0, 1, 2, 5),
          __builtin_shufflevector(__builtin_shufflevector(a, b, 1, 4, 7, 7), c, 0, 1, 2, 6),
          __builtin_shufflevector(__builtin_shufflevector(a, b, 2, 5, 5, 5), c, 0, 1, 4, 7)};
}
DLSM_INLINE Lanes3<vnd> scatter3(vnd x, vnd y, vnd z) {
  return {__builtin_shufflevector(__builtin_shufflevector(x, y, 0, 4, 1, 1), z, 0, 1, 4, 2),
          __builtin_shufflevector(__builtin_shufflevector(y, z, 1, 5, 2, 2), x, 0, 1, 6, 2),
          __builtin_shufflevector(__builtin_shufflevector(z, x, 2, 7, 3, 3), y, 0, 1, 7, 2)};
}
#else
// 2 Vec3 (a = x0 y0, b = z0 x1, c = y1 z1) as 2 lanes, and back.
DLSM_INLINE Lanes3<vnd> gather3(vnd a, vnd b, vnd c) {
  return {__builtin_shufflevector(a, b, 0, 3), __builtin_shufflevector(a, c, 1, 2),
          __builtin_shufflevector(b, c, 0, 3)};
}
DLSM_INLINE Lanes3<vnd> scatter3(vnd x, vnd y, vnd z) {
  return {__builtin_shufflevector(x, y, 0, 2), __builtin_shufflevector(z, x, 0, 3),
          __builtin_shufflevector(y, z, 1, 3)};
}
#endif

// kLanes<P> consecutive Vec3 as lanes.
template <class P>
DLSM_INLINE Lanes3<P> load3_as(const double* p) {
  if constexpr (std::is_same_v<P, vnd>) {
    return gather3(load_vector<vnd>(p), load_vector<vnd>(p + kLanes<vnd>),
                   load_vector<vnd>(p + 2 * kLanes<vnd>));
  } else {
    using H = decltype(P::lo);
    const Lanes3<H> lo = load3_as<H>(p), hi = load3_as<H>(p + 3 * P::kHalf);
    return {{lo.x, hi.x}, {lo.y, hi.y}, {lo.z, hi.z}};
  }
}
// p[k] += (x, y, z)[k] for kLanes<P> consecutive Vec3.
template <class P>
DLSM_INLINE void add3_as(double* p, P x, P y, P z) {
  if constexpr (std::is_same_v<P, vnd>) {
    const Lanes3<vnd> m = scatter3(x, y, z);
    constexpr std::size_t n = kLanes<vnd>;
    store_vector(p, load_vector<vnd>(p) + m.x);
    store_vector(p + n, load_vector<vnd>(p + n) + m.y);
    store_vector(p + 2 * n, load_vector<vnd>(p + 2 * n) + m.z);
  } else {
    add3_as(p, x.lo, y.lo, z.lo);
    add3_as(p + 3 * P::kHalf, x.hi, y.hi, z.hi);
  }
}

// 8 consecutive Vec3 (x0 y0 z0 x1 ... z7) as lanes.
DLSM_INLINE V3 load3(const double* p) {
  const Lanes3<v8d> v = load3_as<v8d>(p);
  return {v.x, v.y, v.z};
}

// p[k] += v for 8 consecutive Vec3.
DLSM_INLINE void add3(double* p, const V3& v) {
  add3_as(p, v.x, v.y, v.z);
}
#endif

struct S6 {
  v8d xx, yy, zz, yz, xz, xy;
};

// The component arrays of a SymField (const or not), for lane loads and stores at any particle index.
template <class Field, class Scalar>
struct SymArraysOf {
  Scalar* c[6];
  explicit SymArraysOf(Field& f) {
    for (int k = 0; k < 6; ++k) c[k] = f.component(k);
  }
};
using SymArrays = SymArraysOf<SymField, double>;
using ConstSymArrays = SymArraysOf<const SymField, const double>;

// Tensors k .. k + 7 as lanes: six plain vector loads (struct of arrays, no shuffles).
template <class Field, class Scalar>
DLSM_INLINE S6 load_sym(const SymArraysOf<Field, Scalar>& a, std::size_t k) {
  return {load(a.c[0] + k), load(a.c[1] + k), load(a.c[2] + k),
          load(a.c[3] + k), load(a.c[4] + k), load(a.c[5] + k)};
}

// Tensors k .. k + 7 += s.
DLSM_INLINE void add_sym(const SymArrays& a, std::size_t k, const S6& s) {
  store(a.c[0] + k, load(a.c[0] + k) + s.xx);
  store(a.c[1] + k, load(a.c[1] + k) + s.yy);
  store(a.c[2] + k, load(a.c[2] + k) + s.zz);
  store(a.c[3] + k, load(a.c[3] + k) + s.yz);
  store(a.c[4] + k, load(a.c[4] + k) + s.xz);
  store(a.c[5] + k, load(a.c[5] + k) + s.xy);
}

}  // namespace simd
}  // namespace HWY_NAMESPACE
}  // namespace dlsm
HWY_AFTER_NAMESPACE();

#endif  // per-target include guard
