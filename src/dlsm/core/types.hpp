// Basic numeric types shared by every part of dlsm.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <limits>

namespace dlsm {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Index = std::int32_t;     // local particle / bond index (owned + ghost)
using GlobalId = std::int64_t;  // stable id across runs and ranks

// Forces inlining of the small functions of the bond loops (GCC at -O2 does not always inline them).
#define DLSM_INLINE inline __attribute__((always_inline))

inline constexpr double kInf = std::numeric_limits<double>::infinity();

// Symmetric 3x3 tensor in Voigt order (xx, yy, zz, yz, xz, xy). 48 bytes instead of 72.
struct Sym3 {
  double xx = 0, yy = 0, zz = 0, yz = 0, xz = 0, xy = 0;

  static Sym3 from(const Mat3& m) {
    return {m(0, 0),
            m(1, 1),
            m(2, 2),
            0.5 * (m(1, 2) + m(2, 1)),
            0.5 * (m(0, 2) + m(2, 0)),
            0.5 * (m(0, 1) + m(1, 0))};
  }
  Mat3 matrix() const {
    Mat3 m;
    m << xx, xy, xz, xy, yy, yz, xz, yz, zz;
    return m;
  }
  DLSM_INLINE Vec3 operator*(const Vec3& v) const {
    return {xx * v.x() + xy * v.y() + xz * v.z(), xy * v.x() + yy * v.y() + yz * v.z(),
            xz * v.x() + yz * v.y() + zz * v.z()};
  }
  double trace() const { return xx + yy + zz; }
  DLSM_INLINE Sym3& operator+=(const Sym3& o) {
    xx += o.xx;
    yy += o.yy;
    zz += o.zz;
    yz += o.yz;
    xz += o.xz;
    xy += o.xy;
    return *this;
  }
};

DLSM_INLINE Sym3 mean(const Sym3& a, const Sym3& b) {
  return {0.5 * (a.xx + b.xx), 0.5 * (a.yy + b.yy), 0.5 * (a.zz + b.zz),
          0.5 * (a.yz + b.yz), 0.5 * (a.xz + b.xz), 0.5 * (a.xy + b.xy)};
}

}  // namespace dlsm
