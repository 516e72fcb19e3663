// Explicit central-difference integration (Eqs. 1-2) with local and viscous damping, prescribed
// velocities, point loads and gravity. One Solver advances one Model.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "dlsm/core/ranks.hpp"
#include "dlsm/kernels/contact_forces.hpp"
#include "dlsm/kernels/joint_forces.hpp"
#include "dlsm/model/model.hpp"
#include "dlsm/solver/conditions.hpp"
#include "dlsm/solver/domain.hpp"
#include "dlsm/solver/settings.hpp"

namespace dlsm {

// Group of a broken bond: the continuum bonds, or joint group k (JointLaws order).
inline constexpr int kContinuumGroup = -1;

struct BrokenBond {
  std::int64_t step;
  double time;
  int group;         // kContinuumGroup, or the index of its joint group in JointLaws
  std::size_t bond;  // index in its group (Model::bonds or the joint group)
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
  std::size_t contacts = 0;          // touching contacts (issue 15; 0 without [contact])
  std::size_t sliding_contacts = 0;  // of them, at the Coulomb limit
  double max_overlap = 0;            // largest overlap of a touching contact now, m
  bool finite = true;
};

// The scalar state of a solver between two steps (restored from checkpoints as a whole).
struct SolverClock {
  double time = 0;
  double stage_time = 0;
  std::int64_t steps = 0;
  std::uint64_t broken_continuum = 0;  // continuum bonds broken so far
  std::uint64_t broken_joint = 0;      // joint bonds that lost sigma_t and c so far
  double last_ratio = 0;               // unbalanced ratio of the last measured step
};

// Largest stable step estimate: min over particles of sqrt(2 m / sum_b (kn + |ks|)) (Gershgorin bound
// on the highest eigenfrequency for pair springs), times the safety factor.
double stable_time_step(const Model& m, double safety);

class Solver {
 public:
  // Large kinematics sizes the model's Particles::gradient and rotation (kernels/large.hpp); small clears
  // them.
  // Small kinematics with joint bonds and JointRotation::kRemoved builds the model's rotation stencil and
  // sizes Particles::joint_rotation (model/joint_rotation.hpp).
  Solver(Model& model, double dt, Kinematics kinematics = Kinematics::kSmall,
         JointRotation joint_rotation = JointRotation::kKept);
  Kinematics kinematics() const { return kinematics_; }

  // Installs a stage's conditions; stage time restarts at zero.
  void set_conditions(Conditions c);
  const Conditions& conditions() const { return cond_; }
  // Between steps, a constraint's velocity and a load's forces may be changed here (not which particles they
  // hold: set_conditions computes the fixities from those).
  Conditions& conditions() { return cond_; }

  // Advances one step. With measure = true the unbalanced-force ratio is evaluated for this step.
  void step(bool measure = false);

  // Steps this model on every rank of the group from now on (solver/domain.hpp; all ranks of the MPI run
  // by default): each rank integrates its share and exchanges its boundary with its neighbours every step.
  // Every rank of the group must call it, and then call step() and synchronize() at the same points.
  // Throws InputError for what a distributed step does not support. On one rank it does nothing.
  void distribute(ranks::Group group = {});
  const Domain& domain() const { return domain_; }
  // Makes every rank's copy of the state the serial run's, before anything reads it: kMotion the
  // displacements, velocities, counters and the bonds broken since the last call (enough for
  // quick_metrics() and last_broken()), kWhole also the forces, strains, moments and every bond's state
  // (metrics(), outputs, checkpoints; metrics() and particle_stress() ask for it themselves). A collective
  // of a distributed run, a no-op once done since the last step; nothing on one rank.
  enum class Sync { kMotion, kWhole };
  void synchronize(Sync what = Sync::kWhole);
  // Seconds spent in the halo exchange and in synchronize() (a distributed run).
  double exchange_seconds() const { return exchange_seconds_; }
  double sync_seconds() const { return sync_seconds_; }
  std::size_t bytes_sent() const { return bytes_sent_; }

  // Energies and extremes at the current displacement (refreshes the local strains); the unbalanced
  // ratio is the one measured by the last step(measure = true).
  Metrics metrics();
  // Kinetic energy and extremes only (no bond pass): cheap enough for frequent stability checks.
  Metrics quick_metrics() const;

  // The solver's scalar state, for checkpoints (set_conditions() resets the stage time, so restore after it).
  SolverClock clock() const { return clock_; }
  void restore(const SolverClock& c) {
    clock_ = c;
    synced_clock_ = c;
    own_broken_continuum_ = own_broken_joint_ = 0;
  }

  double time() const { return clock_.time; }
  double stage_time() const { return clock_.stage_time; }
  std::int64_t steps() const { return clock_.steps; }
  double dt() const { return dt_; }
  void set_dt(double dt) { dt_ = dt; }
  std::size_t broken_count() const { return static_cast<std::size_t>(clock_.broken_continuum); }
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
  Kinematics kinematics_;
  SolverClock clock_;
  std::vector<std::size_t> newly_broken_;
  std::vector<JointEvent> joint_events_;
  std::vector<BrokenBond> last_broken_;
  std::vector<double> magnitude_;
  // A distributed run (domain_.distributed()): the bonds of this step's force window broken here, the
  // breaks of this rank's own bonds since the last synchronize(), and the counters of its own bonds.
  Domain domain_;
  ranks::Group group_;
  std::vector<BrokenBond> own_events_;
  std::uint64_t own_broken_continuum_ = 0, own_broken_joint_ = 0;
  SolverClock synced_clock_;
  double exchange_seconds_ = 0, sync_seconds_ = 0;
  bool synced_motion_ = true, synced_whole_ = true;  // since the last step
  std::size_t bytes_sent_ = 0;
  void exchange_boundary();
  void exchange_joint_couples();
  // One message to each rank whose ghosts this rank owns (make(rank, those ghosts) -> bytes) and one from
  // each whose particles it reads as ghosts (read(those particles, bytes)), in rank order.
  template <class Make, class Read>
  void halo_exchange(Make&& make, Read&& read);
  // Every rank's owned particles of a per-particle array (elements of `unit` bytes) to every rank.
  void gather_owned(void* data, std::size_t unit);
  // Contacts: detection when needed, then their forces.
  void add_contacts(std::vector<double>* magnitude);
  std::size_t releases_at_build_ = 0;
};

}  // namespace dlsm
