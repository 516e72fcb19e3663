#include "dlsm/run/runner.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "dlsm/core/atomic_file.hpp"
#include "dlsm/core/error.hpp"
#include "dlsm/core/log.hpp"
#include "dlsm/core/ranks.hpp"
#include "dlsm/kernels/dispatch.hpp"
#include "dlsm/model/crack_tensor.hpp"
#include "dlsm/run/diagnostics.hpp"
#include "dlsm/run/monitors.hpp"
#include "dlsm/run/output_dir.hpp"
#include "dlsm/run/outputs.hpp"
#include "dlsm/run/stages.hpp"

namespace dlsm {

namespace fs = std::filesystem;
using io::CaseSpec;
using io::StageSpec;

std::string to_string(RunStatus s) {
  switch (s) {
    case RunStatus::kCompleted:
      return "completed";
    case RunStatus::kUnstable:
      return "unstable";
    case RunStatus::kInterrupted:
      return "interrupted";
    case RunStatus::kStopped:
      return "stopped";
  }
  return "?";
}

Model build_case_model(const CaseSpec& c) {
  Model m = build_model(c.lattice, c.materials, c.bodies, c.joints);
  if (c.contact) enable_contacts(m, *c.contact);
  log::info(
      "model: {} particles, {} continuum bonds in {} slabs ({:.1f} % in lane blocks), {} joint bonds, {} "
      "bodies, {} joints",
      m.particles.size(), m.bonds.size(), m.bonds.slabs.count(),
      m.bonds.size() ? 100.0 * double(m.bonds.slabs.in_blocks()) / double(m.bonds.size()) : 0.0,
      m.joint_bond_count(), m.bodies.size(), m.joints.size());
  return m;
}

io::CaseSpec resume_case(const io::CheckpointHeader& header, const std::vector<std::string>& overrides,
                         const std::string& checkpoint_name) {
  toml::table original;
  try {
    original = toml::parse(header.case_text);
  } catch (const toml::parse_error& e) {
    throw InputError(
        fmt::format("checkpoint '{}' holds an unreadable case: {}", checkpoint_name, e.description()));
  }
  toml::table input = original;
  for (const auto& o : overrides) io::apply_override(input, o);
  auto text = [](const toml::node* n) {
    std::ostringstream os;
    if (n) n->visit([&](auto&& v) { os << v; });
    return os.str();
  };
  for (const char* key : {"lattice", "materials", "bodies", "joints", "seed", "solver", "contact"})
    if (text(original.get(key)) != text(input.get(key)))
      throw InputError(
          fmt::format("--set changes '{}', which defines the model saved in checkpoint '{}'; a resumed run "
                      "can change only stages from the resumed one on and outputs",
                      key, checkpoint_name));
  const auto* so = original["stages"].as_array();
  const auto* si = input["stages"].as_array();
  if (!so || !si || so->size() != si->size())
    throw InputError(fmt::format("--set changes the number of stages of checkpoint '{}'", checkpoint_name));
  const std::size_t started =
      static_cast<std::size_t>(header.clock.stage_index) + (header.clock.stage_step > 0 ? 1 : 0);
  for (std::size_t k = 0; k < std::min(started, so->size()); ++k)
    if (text(so->get(k)) != text(si->get(k)))
      throw InputError(
          fmt::format("--set changes stage {} ('stages[{}]'), which checkpoint '{}' has already {}", k + 1, k,
                      checkpoint_name, k + 1 == started && header.clock.stage_step > 0 ? "started" : "run"));
  io::CaseSpec c = io::parse_case(std::move(input), header.base_dir);
  // The model of the checkpoint, with the correction it was written with (a checkpoint older than the key
  // was written without it, whatever the key's default is now).
  c.lattice.surface_correction = header.surface_correction;
  return c;
}

void validate_selections(const Model& model, const CaseSpec& c) {
  (void)resolve_monitors(model, c);
  StageConditions s;
  for (const auto& st : c.stages) {
    s.inherit(st);
    (void)make_conditions(model, s);
  }
}

TimeStep choose_time_step(const Model& model, const CaseSpec& c) {
  if (model.bonds.size() == 0 && model.joint_bond_count() == 0)
    throw InputError(
        fmt::format("the model has no bonds ({} particles, lattice.particle_size = {}): no stable time "
                    "step can be computed (expected bodies at least two particles thick)",
                    model.particles.size(), model.lattice.d));
  TimeStep t;
  t.stable = stable_time_step(model, c.safety_factor);
  if (!std::isnormal(t.stable))
    throw InputError(
        fmt::format("the stable time step is {} s, not a normal floating-point number (expected material "
                    "and joint stiffnesses and densities of real rock)",
                    t.stable));
  t.dt = t.stable;
  if (c.time_step) {
    if (*c.time_step > t.stable / c.safety_factor)
      log::warn("solver.time_step = {} exceeds the stable estimate {}; the run may become unstable",
                *c.time_step, t.stable / c.safety_factor);
    t.dt = *c.time_step;
  }
  return t;
}

namespace {

void write_resolved(const fs::path& dir, const CaseSpec& c, const Model& model, const TimeStep& t) {
  toml::table resolved = c.input;
  resolved.insert_or_assign("derived", derived_table(model, c, t.dt, t.stable));
  std::ostringstream os;
  os << "# Resolved input of this run: the case file after --set overrides, with derived values.\n"
     << resolved << '\n';
  write_file_atomically(dir / "resolved.toml", os.str());
}

}  // namespace

// The state of a Run (runner.hpp): the model, the solver, the outputs and where the loop over the stages is.
class Run::Impl {
 public:
  Impl(CaseSpec c, RunOptions opt);

  bool start_stage();
  bool step();
  void end_stage();
  RunResult finish();
  void stop_stage() {
    if (!ongoing_) return;
    ongoing_ = false;
    end_ = StageEnd::kScript;
  }
  void begin();
  void write_checkpoint() {
    begin();
    if (in_stage_)
      checkpoint(static_cast<int>(si_), k_);
    else
      checkpoint(static_cast<int>(next_), 0);
  }
  void set_pressure(std::size_t k, double value);

  double elapsed() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  }
  const io::CheckpointHeader* outputs_resume() const;
  void checkpoint(int stage_index, long long stage_step);
  void start_conditions(std::size_t si);
  long long resume_point(std::size_t si);
  bool step_once(std::size_t si, long long& k, const StagePlan& plan, StageEnd& end, double& ratio);
  void end_stage(std::size_t si, long long k, const StagePlan& plan, StageEnd end, double ratio);
  bool stalled(const StageSpec& st, long long k, double ratio);
  std::string instability_hint() const;
  // Recomputes the time step after a stage changed materials or joints (unless solver.time_step sets it).
  void update_time_step(const StageSpec& st);
  void halt(RunStatus status, std::string message);
  nlohmann::json summary() const;
  nlohmann::json contacts_json() const;
  nlohmann::json ranks_json() const;
  // How many ranks write each checkpoint: all of a distributed run's with parallel HDF5, else one.
  int checkpoint_writers() const {
    return solver_.domain().distributed() && io::parallel_checkpoints() ? solver_.domain().size : 1;
  }
  nlohmann::json crack_tensors_json() const;
  void progress(std::size_t si, long long k, long long planned, double ratio, bool done);

  const CaseSpec c_;
  const RunOptions opt_;
  const bool writer_ = !opt_.distributed || ranks::rank(opt_.group) == 0;  // writes the outputs
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
  std::optional<io::CheckpointHeader> resume_;
  std::optional<OutputDir> dir_;  // created, locked and owned before anything is written into it
  Model model_;
  TimeStep ts_;
  Solver solver_;
  std::optional<Outputs> out_;
  RunResult result_;
  nlohmann::json stages_json_ = nlohmann::json::array();
  StageConditions conditions_;
  Metrics last_{};
  double last_progress_ = -1.0;
  double blowup_ = 0;
  double next_checkpoint_time_ = kInf;
  int checkpoints_written_ = 0;
  double checkpoint_seconds_ = 0;  // writing them (after the state is made whole, sync_seconds)
  fs::path checkpoint_file_;
  std::string case_text_;
  bool halted_ = false;
  bool begun_ = false;     // the first history row is written
  bool finished_ = false;  // summary.json is written
  std::size_t first_stage_ = 0;
  // Where the loop is: the next stage to start, the current one (in_stage_) and its step, plan and end.
  std::size_t next_ = 0;
  std::size_t si_ = 0;
  bool in_stage_ = false;
  bool ongoing_ = false;  // the current stage has steps left
  long long k_ = 0;
  StagePlan plan_;
  StageEnd end_ = StageEnd::kMaxSteps;
  double ratio_ = 1.0;
  // The loads of the current stage's pressures at their case values (set_pressure scales them).
  std::vector<std::vector<Vec3>> pressure_forces_;
  // Stall detection of an until_ratio stage: the lowest ratio seen and the stage step it was reached at.
  double best_ratio_ = kInf;
  long long best_step_ = 0;
};

Run::Impl::Impl(CaseSpec case_spec, RunOptions options)
    : c_(std::move(case_spec)),
      opt_(std::move(options)),
      resume_(opt_.resume ? std::optional(io::read_checkpoint_header(*opt_.resume)) : std::nullopt),
      model_(build_case_model(c_)),
      ts_(choose_time_step(model_, c_)),
      solver_(model_, ts_.dt, c_.kinematics, c_.joint_rotation) {
  if (opt_.distributed) solver_.distribute(opt_.group);
  // Every selection is resolved before anything is written, so bad input stops the run cleanly.
  validate_selections(model_, c_);
  std::vector<Monitor> monitors = resolve_monitors(model_, c_);
  if (resume_) {
    io::read_checkpoint_state(*opt_.resume, model_);
    if (resume_->clock.stage_index >= static_cast<int>(c_.stages.size()))
      throw InputError(fmt::format("checkpoint '{}' is at stage {}, but its case has {} stages",
                                   opt_.resume->string(), resume_->clock.stage_index + 1, c_.stages.size()));
    first_stage_ = static_cast<std::size_t>(resume_->clock.stage_index);
  }
  if (writer_) {
    if (outputs_resume())
      dir_.emplace(opt_.out_dir, OutputDir::Mode::kContinue, resume_->run_id, false);
    else
      dir_.emplace(opt_.out_dir, OutputDir::Mode::kFresh, OutputDir::new_run_id(), opt_.replace_outputs);
    write_resolved(opt_.out_dir, c_, model_, ts_);
  }
  if (solver_.domain().distributed()) {
    const auto& d = solver_.domain();
    std::size_t largest = 0, smallest = model_.particles.x0.size();
    for (const auto& sh : d.shares) {
      largest = std::max(largest, sh.owned.size());
      smallest = std::min(smallest, sh.owned.size());
    }
    log::info("{} MPI ranks: {} to {} particles each, in runs of {}-particle slabs", d.size, smallest,
              largest, model_.bonds.slabs.width);
  }
  log::info("time step {:.4g} s (safety factor {}), results in {}", ts_.dt, c_.safety_factor,
            opt_.out_dir.string());
  out_.emplace(opt_.out_dir, c_, model_, std::move(monitors), outputs_resume(), writer_);
  if (solver_.domain().distributed()) {
    std::vector<std::pair<std::size_t, std::size_t>> owned;
    for (const auto& sh : solver_.domain().shares) owned.emplace_back(sh.owned.first, sh.owned.last);
    const ranks::Group group = opt_.group;
    out_->partition(solver_.domain().rank, std::move(owned), [group] { (void)ranks::any(false, group); });
  }
  blowup_ = 10.0 * model_.diagonal();
  checkpoint_file_ = opt_.out_dir / "checkpoint.h5";
  std::ostringstream text;
  text << c_.input;
  case_text_ = text.str();
  if (opt_.checkpoint_every_time > 0) {
    next_checkpoint_time_ = opt_.checkpoint_every_time;
    if (resume_)
      next_checkpoint_time_ =
          (std::floor(resume_->clock.solver.time / opt_.checkpoint_every_time + 1e-9) + 1) *
          opt_.checkpoint_every_time;
  }
}

// What the outputs continue from: the checkpoint, unless the resumed run starts fresh outputs.
const io::CheckpointHeader* Run::Impl::outputs_resume() const {
  return resume_ && !opt_.fresh_outputs ? &*resume_ : nullptr;
}

void Run::Impl::checkpoint(int stage_index, long long stage_step) {
  solver_.synchronize();  // the whole state (a no-op on one rank)
  out_->flush();
  io::CheckpointHeader h;
  h.case_text = case_text_;
  h.base_dir = c_.base_dir.string();
  h.clock = {stage_index, stage_step, solver_.clock()};
  h.particle_frames = out_->particle_frames();
  h.bond_frames = out_->bond_frames();
  if (writer_) h.run_id = dir_->run_id();
  const auto t0 = std::chrono::steady_clock::now();
  // Under mpirun both ways are collectives of the group: a failure is every rank's error, and the other ranks
  // may read the file as soon as this returns (a sweep resumes from it).
  if (checkpoint_writers() > 1) {
    // Every rank writes its own rows of the large arrays (parallel HDF5), rank 0 the rest.
    const io::RankRows rows{opt_.group, solver_.domain().rows};
    io::write_checkpoint(checkpoint_file_, h, model_, &rows);
  } else if (opt_.distributed) {
    ranks::collective(
        [&] {
          if (writer_) io::write_checkpoint(checkpoint_file_, h, model_);
        },
        opt_.group);
  } else {
    io::write_checkpoint(checkpoint_file_, h, model_);
  }
  ++checkpoints_written_;
  checkpoint_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  result_.checkpoint = checkpoint_file_;
}

void Run::Impl::halt(RunStatus status, std::string message) {
  result_.status = status;
  result_.message = std::move(message);
  halted_ = status != RunStatus::kUnstable;
}

void Run::Impl::progress(std::size_t si, long long k, long long planned, double ratio, bool done) {
  if (!opt_.progress) return;
  const auto& st = c_.stages[si];
  opt_.progress({st.name, int(si), int(c_.stages.size()), k, planned, ratio, st.until_ratio.value_or(0.0),
                 solver_.time(), elapsed(), done});
}

// The next stage to run: its inheritance and changes (and those of the stages a resumed run skips), its
// conditions; false when every stage has run or the run has halted.
// The first history row (of the initial state, or of a resumed one with fresh outputs), once.
void Run::Impl::begin() {
  if (begun_) return;
  begun_ = true;
  if (!resume_ || opt_.fresh_outputs) {
    if (resume_) {
      SolverClock clock = resume_->clock.solver;
      clock.stage_time = 0;
      solver_.restore(clock);
    }
    out_->history_row(solver_, c_.stages[first_stage_].name, solver_.metrics());
  }
}

bool Run::Impl::start_stage() {
  if (in_stage_) end_stage();
  begin();
  if (halted_ || result_.status != RunStatus::kCompleted || finished_) return false;
  while (next_ < c_.stages.size()) {
    const std::size_t si = next_;
    const StageSpec& st = c_.stages[si];
    conditions_.inherit(st);
    if (static_cast<int>(si) == opt_.stop_before_stage && !(resume_ && si == first_stage_)) {
      checkpoint(static_cast<int>(si), 0);
      halt(
          RunStatus::kStopped,
          fmt::format("stopped before stage '{}' at step {} (t = {:.6g} s); checkpoint written. Resume with: "
                      "dlsm run --resume {}",
                      st.name, solver_.steps(), solver_.time(), checkpoint_file_.string()));
      return false;
    }
    ++next_;
    apply_stage_changes(model_, st);
    // New stiffnesses or densities give a new stable time step (the same on a resumed run: its stages'
    // changes are applied again in this loop).
    if (!st.material_changes.empty() || !st.joint_changes.empty()) update_time_step(st);
    if (si < first_stage_) {
      stages_json_.push_back({{"name", st.name}, {"end", "before resume"}});
      continue;
    }
    start_conditions(si);
    si_ = si;
    in_stage_ = true;
    plan_ = plan_stage(st, ts_.dt);
    end_ = plan_.end;
    k_ = resume_point(si);
    ratio_ = 1.0;
    best_ratio_ = kInf;
    best_step_ = k_;
    ongoing_ = k_ < plan_.limit;
    return true;
  }
  return false;
}

bool Run::Impl::step() {
  if (!ongoing_ || halted_) return false;
  ongoing_ = step_once(si_, k_, plan_, end_, ratio_) && k_ < plan_.limit;
  return ongoing_;
}

void Run::Impl::end_stage() {
  if (!in_stage_) return;
  in_stage_ = false;
  ongoing_ = false;
  if (!halted_) end_stage(si_, k_, plan_, end_, ratio_);
}

RunResult Run::Impl::finish() {
  if (finished_) return result_;
  begin();
  if (in_stage_) {
    if (ongoing_) stop_stage();
    end_stage();
  }
  finished_ = true;
  if (result_.status == RunStatus::kCompleted && next_ < c_.stages.size()) {
    result_.status = RunStatus::kStopped;
    result_.message = fmt::format("stopped by the caller before stage '{}' at step {} (t = {:.6g} s)",
                                  c_.stages[next_].name, solver_.steps(), solver_.time());
  }
  out_->flush();
  if (halted_) last_ = solver_.metrics();
  result_.steps = solver_.steps();
  result_.time = solver_.time();
  result_.wall_seconds = elapsed();
  if (const auto& c = model_.contacts; c.enabled) {
    result_.contacts = true;
    result_.contact_builds = c.builds;
    result_.contact_builds_on_release = c.builds_on_release;
    result_.contact_build_seconds = c.build_seconds;
    result_.contact_check_seconds = c.check_seconds;
    result_.contact_force_seconds = c.force_seconds;
  }
  solver_.synchronize();  // the monitors and the state digest of the whole state (a no-op on one rank)
  for (const auto& mon : out_->monitors()) result_.monitors[mon.name] = monitor_values(model_.particles, mon);
  if (writer_) write_summary(opt_.out_dir, summary());
  return result_;
}

void Run::Impl::set_pressure(std::size_t k, double value) {
  auto& loads = solver_.conditions().loads;
  if (!in_stage_ || k >= loads.size() || k >= conditions_.pressures.size())
    throw InputError(
        fmt::format("pressure {}: the current stage has {} pressures (expected an index below it)", k,
                    in_stage_ ? loads.size() : 0));
  if (!std::isfinite(value))
    throw InputError(fmt::format("pressure {} = {}: expected a finite value in Pa", k, value));
  const double base = conditions_.pressures[k].value;
  if (base == 0)
    throw InputError(
        fmt::format("pressure {}: its case value is 0 Pa, so it has no direction to scale (expected "
                    "a stage pressure with a non-zero value)",
                    k));
  const double factor = value / base;
  for (std::size_t i = 0; i < loads[k].force.size(); ++i) loads[k].force[i] = factor * pressure_forces_[k][i];
}

// The step of stage si to start from: 0, or the checkpoint's step when the run resumes inside it.
long long Run::Impl::resume_point(std::size_t si) {
  if (!resume_ || si != first_stage_) return 0;
  const auto& rc = resume_->clock;
  solver_.restore(rc.solver);
  log::info("resumed from '{}' at step {} (stage '{}', step {} of it, t = {:.6g} s)", opt_.resume->string(),
            rc.solver.steps, c_.stages[si].name, rc.stage_step, rc.solver.time);
  return rc.stage_step;
}

void Run::Impl::start_conditions(std::size_t si) {
  const StageSpec& st = c_.stages[si];
  const bool mid_stage_resume = resume_ && si == first_stage_ && resume_->clock.stage_step > 0;
  if (st.initial_stress && !mid_stage_resume) {
    apply_initial_stress(model_, *st.initial_stress);
    log::info("stage '{}': initial stress applied (displacements restart from zero)", st.name);
  }
  solver_.set_conditions(make_conditions(model_, conditions_));
  pressure_forces_.clear();
  for (const auto& l : solver_.conditions().loads) pressure_forces_.push_back(l.force);
}

// One step of stage si and everything that follows it (checks, histories, frames, progress, stop requests,
// checkpoints); false when the stage ends or the run halts before its limit.
bool Run::Impl::step_once(std::size_t si, long long& k, const StagePlan& plan, StageEnd& end, double& ratio) {
  const StageSpec& st = c_.stages[si];
  const long long history_every = c_.output.history_every;
  const bool check = ((k + 1) % st.check_every == 0) || ((solver_.steps() + 1) % history_every == 0);
  solver_.step(check);
  ++k;
  // A distributed run makes every rank's state whole before anything reads it: at the steps that measure,
  // write or may stop (the stop request is read there, the same on every rank).
  bool synced = !opt_.distributed;
  if (opt_.distributed) {
    const long long steps = solver_.steps();
    const bool snapshot_due = c_.output.snapshot_every > 0 && steps % c_.output.snapshot_every == 0;
    const bool stop_due = opt_.stop_after_steps > 0 && steps >= opt_.stop_after_steps;
    const bool checkpoint_due =
        (opt_.checkpoint_every_steps > 0 && steps % opt_.checkpoint_every_steps == 0) ||
        solver_.time() >= next_checkpoint_time_ - 1e-12 * ts_.dt;
    // A check needs the motion only (quick_metrics; a history row's metrics() takes the rest).
    if (snapshot_due || stop_due || checkpoint_due || k >= plan.limit) {
      solver_.synchronize();
      synced = true;
    } else if (check) {
      solver_.synchronize(Solver::Sync::kMotion);
      synced = true;
    }
  }
  out_->broken(solver_);
  if (check) {
    const bool history = solver_.steps() % history_every == 0;
    last_ = history ? solver_.metrics() : solver_.quick_metrics();
    ratio = last_.unbalanced_ratio;
    if (!last_.finite || !(last_.max_displacement < blowup_)) {
      halt(RunStatus::kUnstable,
           fmt::format("stage '{}' became unstable at step {} (t = {:.6g} s): {}; outputs up to this step "
                       "are kept. {}",
                       st.name, solver_.steps(), solver_.time(),
                       !last_.finite ? "non-finite energy (NaN)"
                                     : fmt::format("displacement {:.3g} m exceeds 10 x the model size",
                                                   last_.max_displacement),
                       instability_hint()));
      return false;
    }
    if (history) out_->history_row(solver_, st.name, last_);
    if (st.until_ratio && ratio < *st.until_ratio) {
      end = StageEnd::kUntilRatio;
      return false;
    }
    if (st.until_ratio && stalled(st, k, ratio)) {
      end = StageEnd::kStalled;
      return false;
    }
  }
  if (c_.output.snapshot_every > 0 && solver_.steps() % c_.output.snapshot_every == 0)
    out_->snapshot(solver_);
  if (opt_.progress && elapsed() - last_progress_ > 0.2) {
    last_progress_ = elapsed();
    progress(si, k, plan.planned, ratio, false);
  }
  bool interrupted = opt_.stop && opt_.stop->load();
  if (opt_.distributed) interrupted = synced && ranks::any(interrupted, opt_.group);
  const bool stop_here = opt_.stop_after_steps > 0 && solver_.steps() >= opt_.stop_after_steps;
  if (interrupted || stop_here) {
    checkpoint(static_cast<int>(si), k);
    halt(interrupted ? RunStatus::kInterrupted : RunStatus::kStopped,
         fmt::format(
             "{} in stage '{}' at step {} (t = {:.6g} s); checkpoint written. Resume with: dlsm run --resume "
             "{}",
             interrupted ? "interrupted" : "stopped", st.name, solver_.steps(), solver_.time(),
             checkpoint_file_.string()));
    return false;
  }
  const bool by_steps = opt_.checkpoint_every_steps > 0 && solver_.steps() % opt_.checkpoint_every_steps == 0;
  const bool by_time = solver_.time() >= next_checkpoint_time_ - 1e-12 * ts_.dt;
  if ((by_steps || by_time) && k < plan.limit) {
    checkpoint(static_cast<int>(si), k);
    while (next_checkpoint_time_ <= solver_.time() + 1e-12 * ts_.dt)
      next_checkpoint_time_ += opt_.checkpoint_every_time;
  }
  return true;
}

void Run::Impl::update_time_step(const StageSpec& st) {
  const TimeStep t = choose_time_step(model_, c_);
  if (t.dt != ts_.dt)
    log::info("stage '{}': time step {:.4g} s (was {:.4g} s) for the changed materials or joints", st.name,
              t.dt, ts_.dt);
  ts_ = t;
  solver_.set_dt(t.dt);
}

// What to change after an instability: the time step the case set, or the safety factor of the automatic one.
std::string Run::Impl::instability_hint() const {
  const double estimate = ts_.stable / c_.safety_factor;
  if (c_.time_step)
    return fmt::format(
        "Try a smaller solver.time_step (now {:.4g} s; the stable estimate is {:.4g} s) or remove it",
        *c_.time_step, estimate);
  return fmt::format("Try a smaller solver.safety_factor (now {}) or check the material and joint values",
                     c_.safety_factor);
}

// An until_ratio stage whose ratio has not fallen by 1 % for stall_steps steps will not reach its target.
bool Run::Impl::stalled(const StageSpec& st, long long k, double ratio) {
  if (ratio < 0.99 * best_ratio_) {
    best_ratio_ = ratio;
    best_step_ = k;
    return false;
  }
  return k - best_step_ >= st.stall_steps;
}

void Run::Impl::end_stage(std::size_t si, long long k, const StagePlan& plan, StageEnd end, double ratio) {
  const StageSpec& st = c_.stages[si];
  if (end == StageEnd::kMaxSteps && st.until_ratio)
    log::warn("stage '{}' reached {} steps before the unbalanced ratio fell below {} (now {:.3g})", st.name,
              k, *st.until_ratio, ratio);
  if (end == StageEnd::kStalled)
    log::warn(
        "stage '{}' ended as stalled at step {}: the unbalanced ratio has not fallen by 1 % for {} steps "
        "(lowest {:.3g}, now {:.3g}, target {}); the model may not reach equilibrium (moving or unstable "
        "parts?); raise stall_steps to wait longer",
        st.name, k, st.stall_steps, best_ratio_, ratio, st.until_ratio.value_or(0.0));
  last_ = solver_.metrics();
  out_->history_row(solver_, st.name, last_);
  if (result_.status != RunStatus::kUnstable) out_->snapshot(solver_);
  out_->flush();
  progress(si, k, plan.planned, last_.unbalanced_ratio, true);
  stages_json_.push_back(
      {{"name", st.name},
       {"steps", k},
       {"end", result_.status == RunStatus::kCompleted ? to_string(end) : to_string(result_.status)},
       {"time", solver_.time()},
       {"time_step", ts_.dt},
       {"unbalanced_ratio", last_.unbalanced_ratio}});
}

// The contacts' part of summary.json (null without [contact]).
nlohmann::json Run::Impl::contacts_json() const {
  const auto& c = model_.contacts;
  if (!c.enabled) return nullptr;
  std::size_t released = 0;
  for (auto r : model_.bonds.released) released += r;
  std::size_t released_joint = 0;
  for_each_group(model_.joint_groups, [&](const auto& g) {
    for (auto r : g.released) released_joint += r;
  });
  return {{"touching", last_.contacts},
          {"sliding", last_.sliding_contacts},
          {"max_interpenetration", c.max_overlap},
          {"max_interpenetration_per_d", c.max_overlap / model_.lattice.d},
          {"max_centre_overlap", c.max_centre_overlap},
          {"max_centre_overlap_per_d", c.max_centre_overlap / model_.lattice.d},
          {"max_pushed_overlap", c.max_push},
          {"max_pushed_overlap_per_d", c.max_push / model_.lattice.d},
          {"released_continuum_bonds", released},
          {"released_joint_bonds", released_joint},
          {"list_builds", c.builds},
          {"list_builds_on_release", c.builds_on_release},
          {"list_build_seconds", c.build_seconds},
          {"rebuild_check_seconds", c.check_seconds},
          {"force_seconds", c.force_seconds}};
}

// A distributed run's ranks (null on one rank): their count and particles, and rank 0's time in the
// boundary exchange and in making the state whole, with the bytes it sent.
nlohmann::json Run::Impl::ranks_json() const {
  const auto& d = solver_.domain();
  if (!d.distributed()) return nullptr;
  nlohmann::json particles = nlohmann::json::array();
  for (const auto& sh : d.shares) particles.push_back(sh.owned.size());
  return {{"count", d.size},
          {"particles", particles},
          {"exchange_seconds", solver_.exchange_seconds()},
          {"sync_seconds", solver_.sync_seconds()},
          {"bytes_sent", solver_.bytes_sent()}};
}

// Oda's crack tensors of the joints (model/crack_tensor.hpp) and the compliance they add along the axes
// (null without joints).
nlohmann::json Run::Impl::crack_tensors_json() const {
  if (model_.joints.empty()) return nullptr;
  nlohmann::json joints = nlohmann::json::array();
  Vec3 total = Vec3::Zero();
  bool all = true;
  for (const auto& t : crack_tensors(model_)) {
    const Sym3& f = t.second;
    nlohmann::json j = {{"joint", t.joint},
                        {"p32", f.trace()},
                        {"second", {f.xx, f.yy, f.zz, f.yz, f.xz, f.xy}},
                        {"fourth_axes", {t.fourth_axes.x(), t.fourth_axes.y(), t.fourth_axes.z()}},
                        {"added_compliance", nullptr}};
    if (t.added_compliance) {
      const Vec3& c = *t.added_compliance;
      j["added_compliance"] = {c.x(), c.y(), c.z()};
      total += c;
    }
    all = all && t.added_compliance.has_value();
    joints.push_back(std::move(j));
  }
  return {{"joints", joints},
          {"added_compliance", all ? nlohmann::json{total.x(), total.y(), total.z()} : nlohmann::json()}};
}

nlohmann::json Run::Impl::summary() const {
  nlohmann::json mons = nlohmann::json::object();
  for (const auto& mon : out_->monitors()) {
    const auto [u, v] = monitor_values(model_.particles, mon);
    const Vec3 f = monitor_force(model_.particles, mon);
    mons[mon.name] = {{"particles", mon.particles.size()},
                      {"position", {mon.position.x(), mon.position.y(), mon.position.z()}},
                      {"ux", u.x()},
                      {"uy", u.y()},
                      {"uz", u.z()},
                      {"vx", v.x()},
                      {"vy", v.y()},
                      {"vz", v.z()},
                      {"fx", f.x()},
                      {"fy", f.y()},
                      {"fz", f.z()},
                      {"u", u.norm()}};
  }
  return {{"title", c_.title},
          {"status", to_string(result_.status)},
          {"message", result_.message},
          {"particles", model_.particles.size()},
          {"continuum_bonds", model_.bonds.size()},
          {"time_step", ts_.dt},
          {"steps", result_.steps},
          {"time", result_.time},
          {"wall_seconds", elapsed()},
          {"checkpoints",
           {{"written", checkpoints_written_},
            {"seconds", checkpoint_seconds_},
            {"ranks_writing", checkpoint_writers()}}},
          {"stages", stages_json_},
          {"monitors", mons},
          {"global",
           {{"kinetic_energy", last_.kinetic_energy},
            {"strain_energy", last_.strain_energy},
            {"unbalanced_ratio", last_.unbalanced_ratio},
            {"broken_continuum_bonds", last_.broken_bonds},
            {"broken_joint_bonds", last_.broken_joint_bonds},
            {"sliding_joint_bonds", last_.sliding_joint_bonds},
            {"joint_bonds", model_.joint_bond_count()},
            {"max_displacement", last_.max_displacement}}},
          {"contacts", contacts_json()},
          {"crack_tensors", crack_tensors_json()},
          {"ranks", ranks_json()},
          {"state_digest", fmt::format("{:016x}", io::state_digest(model_))},
          {"kernel", std::string(kernel_name())}};
}

Run::Run(io::CaseSpec c, RunOptions opt) : impl_(std::make_unique<Impl>(std::move(c), std::move(opt))) {}
Run::~Run() = default;

bool Run::start_stage() {
  return impl_->start_stage();
}
bool Run::step() {
  return impl_->step();
}
void Run::stop_stage() {
  impl_->stop_stage();
}
void Run::end_stage() {
  impl_->end_stage();
}
RunResult Run::finish() {
  return impl_->finish();
}
RunResult Run::execute() {
  while (start_stage())
    while (step()) {
    }
  return finish();
}
void Run::checkpoint() {
  impl_->write_checkpoint();
}
void Run::set_pressure(std::size_t k, double value) {
  impl_->set_pressure(k, value);
}

void Run::flush() {
  impl_->out_->flush();
}

const io::CaseSpec& Run::spec() const {
  return impl_->c_;
}
Model& Run::model() {
  return impl_->model_;
}
Solver& Run::solver() {
  return impl_->solver_;
}
const std::vector<Monitor>& Run::monitors() const {
  return impl_->out_->monitors();
}
const std::filesystem::path& Run::checkpoint_file() const {
  return impl_->checkpoint_file_;
}
const TimeStep& Run::time_step() const {
  return impl_->ts_;
}
RunState Run::state() const {
  const Impl& r = *impl_;
  RunState s;
  s.stage = r.in_stage_ ? static_cast<int>(r.si_) : -1;
  s.stage_step = r.in_stage_ ? r.k_ : 0;
  s.stage_limit = r.in_stage_ ? r.plan_.limit : 0;
  s.ongoing = r.ongoing_;
  s.status = r.result_.status;
  s.halted = r.halted_ || r.result_.status != RunStatus::kCompleted;
  s.finished = r.finished_;
  s.ratio = r.ratio_;
  s.message = r.result_.message;
  return s;
}

RunResult run_case(const CaseSpec& c, const RunOptions& opt) {
  return Run(c, opt).execute();
}

}  // namespace dlsm
