// Explicit central-difference integration (Eqs. 1-2) with local and viscous damping, prescribed
// velocities, point loads and gravity. One Solver advances one Model.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "dlsm/model/model.hpp"
#include "dlsm/physics/kernels.hpp"

namespace dlsm {

// Scales a boundary value over the time since the stage started.
struct TimeFunction {
  enum class Kind { kConstant, kRamp, kSin2Pulse } kind = Kind::kConstant;
  double duration = 0;  // ramp: time to reach 1; pulse: length of the sin^2 pulse (then 0)
  double operator()(double t) const;
};

struct Damping {
  double local = 0;    // Cundall's local (non-viscous) damping coefficient, 0..1
  double viscous = 0;  // mass-proportional viscous damping, 1/s (force -c m v)
};

struct VelocityConstraint {
  std::vector<Index> particles;
  std::uint8_t mask = 0;  // FixMask of the constrained components
  Vec3 velocity = Vec3::Zero();
  TimeFunction scale;
};

struct PointLoads {
  std::vector<Index> particles;
  std::vector<Vec3> force;  // per particle, N
  TimeFunction scale;
};

struct Conditions {
  Vec3 gravity = Vec3::Zero();
  TimeFunction gravity_scale;
  Damping damping;
  std::vector<VelocityConstraint> constraints;
  std::vector<PointLoads> loads;
};

enum class BondKind : std::uint8_t { kContinuum, kJointMohrCoulomb, kJointURD };

struct BrokenBond {
  std::int64_t step;
  double time;
  BondKind kind;
  std::size_t bond;  // index in its group (Model::bonds, joint_mc or joint_urd)
  bool tension;      // failure mode: tension (true) or shear
};

struct Metrics {
  double kinetic_energy = 0;
  double strain_energy = 0;
  double unbalanced_ratio = 0;  // sum |unbalanced force| / sum (|bond forces| + |loads| + |weight|)
  double max_displacement = 0;
  double max_velocity = 0;
  std::size_t broken_bonds = 0;        // continuum bonds broken so far
  std::size_t broken_joint_bonds = 0;  // joint bonds that lost sigma_t and c
  std::size_t sliding_joint_bonds = 0;
  bool finite = true;
};

// Largest stable step estimate: min over particles of sqrt(2 m / sum_b (kn + |ks|)) (Gershgorin bound
// on the highest eigenfrequency for pair springs), times the safety factor.
double stable_time_step(const Model& m, double safety);

class Solver {
 public:
  Solver(Model& model, double dt);

  // Installs a stage's conditions; stage time restarts at zero.
  void set_conditions(Conditions c);
  const Conditions& conditions() const { return cond_; }

  // Advances one step. With measure = true the unbalanced-force ratio is evaluated for this step.
  void step(bool measure = false);

  // Energies and extremes at the current displacement (refreshes the local strains); the unbalanced
  // ratio is the one measured by the last step(measure = true).
  Metrics metrics();
  // Kinetic energy and extremes only (no bond pass): cheap enough for frequent stability checks.
  Metrics quick_metrics() const;

  // The solver's scalar state, for checkpoints (set_conditions() resets the stage time, so restore after it).
  struct Clock {
    double time = 0, stage_time = 0;
    std::int64_t steps = 0;
    std::size_t broken_continuum = 0, broken_joint = 0;
    double last_ratio = 0;
  };
  Clock clock() const { return {time_, stage_time_, steps_, broken_total_, broken_joints_, last_ratio_}; }
  void restore(const Clock& c) {
    time_ = c.time;
    stage_time_ = c.stage_time;
    steps_ = c.steps;
    broken_total_ = c.broken_continuum;
    broken_joints_ = c.broken_joint;
    last_ratio_ = c.last_ratio;
  }

  double time() const { return time_; }
  double stage_time() const { return stage_time_; }
  std::int64_t steps() const { return steps_; }
  double dt() const { return dt_; }
  void set_dt(double dt) { dt_ = dt; }
  std::size_t broken_count() const { return broken_total_; }
  // Virial stress of every particle (continuum and joint bonds), tension positive.
  std::vector<Sym3> particle_stress();
  // Bonds broken during the last step.
  const std::vector<BrokenBond>& last_broken() const { return last_broken_; }

  Model& model() { return model_; }
  const Model& model() const { return model_; }

 private:
  Model& model_;
  Conditions cond_;
  double dt_;
  double time_ = 0;
  double stage_time_ = 0;
  std::int64_t steps_ = 0;
  std::size_t broken_total_ = 0;
  std::size_t broken_joints_ = 0;
  std::vector<std::size_t> newly_broken_;
  std::vector<JointEvent> joint_events_;
  std::vector<BrokenBond> last_broken_;
  std::vector<double> magnitude_;
  double last_ratio_ = 0;
};

}  // namespace dlsm
