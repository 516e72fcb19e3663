// Particles as a struct of arrays. Indices [0, n_owned) are owned by this process; [n_owned, size())
// are ghosts (copies of a neighbour rank's particles, for distributed runs). A serial run has no ghosts.
#pragma once

#include <cstdint>
#include <vector>

#include "dlsm/core/types.hpp"

namespace dlsm {

enum FixMask : std::uint8_t { kFixX = 1, kFixY = 2, kFixZ = 4 };

struct Particles {
  std::vector<GlobalId> gid;  // stable global id
  std::vector<Vec3> x0;       // reference position
  std::vector<Vec3> u;        // displacement
  std::vector<Vec3> v;        // velocity (at t - dt/2 between steps)
  std::vector<Vec3> f;        // internal + external force of the current step
  std::vector<double> mass;
  std::vector<double> volume;       // volume the particle represents (for stress)
  std::vector<std::uint16_t> body;  // index of the body it was generated in
  std::vector<std::uint8_t> fixed;  // FixMask: components whose velocity is prescribed
  SymField strain;                  // local strain [eps] (Eq. 5), from continuum bonds only
  SymField moment_inv;              // (sum dx dx^T)^-1 over intact continuum bonds; zero if singular
  // Bulk particles (model/moments.hpp update_moment_bulk): moment_bulk[i] = 1 only if moment_inv[i] is
  // bitwise moment_bulk_value, the inverse moment most particles share (a full, intact neighbourhood).
  // The strain kernel then uses the one value instead of streaming 48 bytes per particle.
  std::vector<std::uint8_t> moment_bulk;
  Sym3 moment_bulk_value;
  // In-situ pre-strain (empty unless a stage set an initial stress): the springs act on [eps] + eps0,
  // so the model carries the initial stress at zero displacement.
  std::vector<Sym3> prestrain;
  // Large kinematics (solver.kinematics = "large"; both empty in small kinematics, the default): the
  // least-squares deformation gradient F = I + (sum du dx^T) M^-1 of each particle, and the rotation R of
  // its polar decomposition F = R U as a unit quaternion (zero: unknown, a degenerate cluster without
  // rotated neighbours); strain then holds U - I, the strain with the rigid rotation removed
  // (kernels/large.hpp). Both are recomputed from u by every strain pass (nothing to checkpoint).
  std::vector<Mat3> gradient;
  std::vector<Eigen::Quaterniond> rotation;
  // Large kinematics: the block of each particle (the smallest particle index of its set of particles
  // joined by intact continuum bonds) and the rotation of every block as a body (index: that smallest
  // particle; the best-fit rotation of its particles' positions, zero where a block has none), which joint
  // bonds turn with (both empty in a model without joint bonds).
  std::vector<std::uint32_t> block_of;
  std::vector<Eigen::Quaterniond> block_rotation;
  // Small kinematics with joint bonds (solver.joint_rotation = "removed"; empty otherwise): the small
  // rotation vector of each particle that a joint bond joins (zero for the others), which the joint bonds
  // take out of their relative displacement (model/joint_rotation.hpp). Recomputed from u with the strain.
  std::vector<Vec3> joint_rotation;
  // With joint_rotation: dE/dw of each of those particles, the couple its joint bonds exert on its rotation
  // (set by the joint force sweep; model/joint_rotation.hpp).
  std::vector<Vec3> joint_couple;
  Index n_owned = 0;

  Index size() const { return static_cast<Index>(x0.size()); }
  bool large_kinematics() const { return !rotation.empty(); }

  void resize(Index n) {
    const auto s = static_cast<std::size_t>(n);
    gid.resize(s);
    x0.resize(s, Vec3::Zero());
    u.resize(s, Vec3::Zero());
    v.resize(s, Vec3::Zero());
    f.resize(s, Vec3::Zero());
    mass.resize(s, 0.0);
    volume.resize(s, 0.0);
    body.resize(s, 0);
    fixed.resize(s, 0);
    strain.resize(s);
    moment_inv.resize(s);
    moment_bulk.clear();  // set with the moments (update_moment_bulk); empty: no particle is flagged
    if (large_kinematics()) {
      gradient.resize(s, Mat3::Identity());
      rotation.resize(s, Eigen::Quaterniond::Identity());
      if (!block_rotation.empty()) {
        block_of.resize(s, 0);
        block_rotation.resize(s, Eigen::Quaterniond::Identity());
      }
    }
    n_owned = n;
  }
};

}  // namespace dlsm
