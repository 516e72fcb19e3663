// Runs a case: builds the model, runs its stages in sequence and writes every output (run/outputs.hpp).
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "dlsm/core/ranks.hpp"
#include "dlsm/io/case.hpp"
#include "dlsm/io/checkpoint.hpp"
#include "dlsm/run/monitors.hpp"
#include "dlsm/solver/solver.hpp"

namespace dlsm {

struct ProgressInfo {
  std::string stage;
  int stage_index = 0;  // 0-based
  int stage_count = 0;
  long long stage_step = 0;
  long long stage_steps_planned = -1;  // -1 when the stage ends on the unbalanced-force ratio
  double ratio = 0;
  double target_ratio = 0;
  double time = 0;
  double elapsed_seconds = 0;  // wall time since the run started
  bool stage_done = false;
};

struct RunOptions {
  std::filesystem::path out_dir = "results";
  std::function<void(const ProgressInfo&)> progress;  // called a few times per second at most
  const std::atomic<bool>* stop = nullptr;            // set asynchronously to stop after the current step
  long long checkpoint_every_steps = 0;               // 0: none
  double checkpoint_every_time = 0;                   // simulated seconds; 0: none
  long long stop_after_steps = 0;  // stop (with a checkpoint) once the run has done this many steps
  // Stop (with a checkpoint at the boundary) before this stage index starts; -1: never.
  int stop_before_stage = -1;
  // Resume from this checkpoint. The case must be its header's case_text, possibly with overrides of
  // later stages and outputs (resume_case).
  std::optional<std::filesystem::path> resume;
  bool fresh_outputs = false;  // on resume, start new histories and series instead of continuing them
  // New outputs into a directory that holds another run's results: replace them (--force) instead of
  // refusing.
  bool replace_outputs = false;
  // Step the model on the ranks of `group` (solver/domain.hpp; `mpirun -np P dlsm run`: all of them; a
  // sweep: its group for the value): every rank of it must make the Run with the same case and options;
  // the group's rank 0 writes the outputs, the others none.
  bool distributed = false;
  ranks::Group group;
};

enum class RunStatus {
  kCompleted,    // every stage ran to its end
  kUnstable,     // the run blew up (outputs up to that step kept)
  kInterrupted,  // stopped by a signal (RunOptions::stop), checkpoint written
  kStopped,      // stopped by stop_after_steps or stop_before_stage, checkpoint written
};
// "completed", "unstable", "interrupted", "stopped" (as in summary.json).
std::string to_string(RunStatus s);

struct RunResult {
  RunStatus status = RunStatus::kCompleted;
  std::string message;
  long long steps = 0;
  double time = 0;
  std::filesystem::path checkpoint;                       // the last checkpoint written, if any
  std::map<std::string, std::pair<Vec3, Vec3>> monitors;  // final (u, v) of every monitor
  double wall_seconds = 0;                                // of the whole run, model build included
  // With [contact]: the Verlet list's builds (and how many a bond's release asked for), their wall time,
  // the per-step rebuild test's and the contact force passes' (summary.json "contacts").
  bool contacts = false;
  unsigned long long contact_builds = 0, contact_builds_on_release = 0;
  double contact_build_seconds = 0, contact_check_seconds = 0, contact_force_seconds = 0;
};

// Parses a checkpoint's case with overrides and refuses overrides that would change the model
// (lattice, materials, bodies, joints, solver) or a stage that the checkpoint has already started.
io::CaseSpec resume_case(const io::CheckpointHeader& header, const std::vector<std::string>& overrides,
                         const std::string& checkpoint_name);

// Builds the model of a validated case (refusing non-physical geometry) and reports derived values.
Model build_case_model(const io::CaseSpec& c);

// The time step of a case: the stable estimate times the safety factor, or solver.time_step (a warning when
// it exceeds the estimate). Throws InputError for a model without bonds and for an estimate that is not a
// normal floating-point number.
struct TimeStep {
  double dt = 0;
  double stable = 0;  // safety x the estimate
};
TimeStep choose_time_step(const Model& model, const io::CaseSpec& c);

// Resolves every selection (boundary conditions, loads, monitors) of every stage on the model; throws
// InputError naming the first one that selects no particle. `dlsm check` and `run_case` both call it.
void validate_selections(const Model& model, const io::CaseSpec& c);

// Where a Run is between two calls.
struct RunState {
  int stage = -1;             // index of the current stage; -1 between stages
  long long stage_step = 0;   // steps done in it
  long long stage_limit = 0;  // the most it may take (its planned steps, or max_steps)
  bool ongoing = false;       // the current stage has steps left
  RunStatus status = RunStatus::kCompleted;
  bool halted = false;    // stopped, interrupted or unstable: no further stage starts
  bool finished = false;  // summary.json is written
  double ratio = 0;       // the last measured unbalanced ratio
  std::string message;    // why it halted
};

// One run of a case, one piece at a time: run_case is `execute()`; a script (the Python module) drives the
// same loop: start_stage(), step() until it returns false (or stop_stage()), end_stage(), ..., finish().
// The constructor builds the model, resolves every selection, takes the output directory and writes
// resolved.toml (InputError for bad input, before anything else is written); with options.resume it
// continues the checkpoint's run.
class Run {
 public:
  Run(io::CaseSpec c, RunOptions options);
  ~Run();
  Run(const Run&) = delete;
  Run& operator=(const Run&) = delete;

  // Starts the next stage (ending the current one first): its inherited conditions and changes; false when
  // every stage has run or the run has halted (stop_before_stage, instability).
  bool start_stage();
  // One step of the current stage with its checks, histories, frames and checkpoints; false when the stage
  // has reached its end (steps, duration, ratio, stall) or the run halted, and without stepping when it had.
  bool step();
  // Ends the current stage at this step (end "script" in summary.json); step() then returns false.
  void stop_stage();
  // The stage's end: its history row, frame and summary entry. start_stage() and finish() call it.
  void end_stage();
  // Ends the current stage if any and writes summary.json (once); status kStopped if stages are left.
  RunResult finish();
  // Every stage, then finish(): what `dlsm run` does.
  RunResult execute();

  // Writes the checkpoint of the current step (checkpoint_file()); between stages, of the next stage's start.
  // `dlsm run --resume` or a Run with options.resume continues it.
  void checkpoint();
  // Sets the current stage's pressure k (in the order of its `pressure` list) to `value` Pa: its forces are
  // scaled from the case value's (a servo); the next stage starts from its own case values again.
  void set_pressure(std::size_t k, double value);
  // Flushes history.csv and broken_bonds.csv (RuntimeError if they could not be written).
  void flush();

  const io::CaseSpec& spec() const;
  Model& model();
  // The solver; its conditions() may be changed between steps (velocities of constraints, load forces).
  Solver& solver();
  const std::vector<Monitor>& monitors() const;
  const std::filesystem::path& checkpoint_file() const;
  const TimeStep& time_step() const;
  RunState state() const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

// Runs every stage of the case. Throws InputError for bad input found while building (e.g. a
// selection with no particles) before any step runs; returns status kUnstable if the run blew up,
// after writing all outputs up to that point.
RunResult run_case(const io::CaseSpec& c, const RunOptions& options);

}  // namespace dlsm
