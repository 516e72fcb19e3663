// Checkpoints: the complete state of a run in one versioned HDF5 file, written atomically (temporary
// name, then rename). The model itself is rebuilt from the case text stored in the file (building is
// deterministic), then every per-particle and per-bond history array is restored.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "dlsm/model/model.hpp"
#include "dlsm/solver/solver.hpp"

namespace dlsm::io {

// 2: continuum bonds stored in lane-block order; 3: joint state per law group, datasets named by law and
// State member
inline constexpr int kCheckpointVersion = 3;

struct SeriesEntry {
  double time;
  std::string file;
};

// Scalars of a run at a step boundary.
struct RunClock {
  int stage_index = 0;
  long long stage_step = 0;  // steps done in the current stage
  SolverClock solver;        // time, steps of the run, broken counts, last ratio
};

struct CheckpointHeader {
  int version = kCheckpointVersion;
  std::string case_text;  // the resolved case (TOML) the model is rebuilt from
  std::string base_dir;   // for relative paths in the case (meshes)
  RunClock clock;
  std::vector<SeriesEntry> particle_frames, bond_frames;  // the .pvd series written so far
  std::uint64_t run_id = 0;  // the run whose outputs this checkpoint continues (run/output_dir.hpp)
  // lattice.surface_correction of the model written (false in a checkpoint written before it existed): a
  // resumed run rebuilds its model with it (resume_case), whatever the key's default is now.
  bool surface_correction = false;
};

// Writes `file` atomically (core/atomic_file.hpp). Throws RuntimeError on any failure (the previous
// checkpoint stays intact and no temporary file is left).
void write_checkpoint(const std::filesystem::path& file, const CheckpointHeader& header, const Model& model);

// Reads the header; throws InputError if the file is missing, truncated, corrupt or of another version.
CheckpointHeader read_checkpoint_header(const std::filesystem::path& file);

// Restores the state arrays into a model rebuilt from header.case_text; verifies sizes and the checksum.
void read_checkpoint_state(const std::filesystem::path& file, Model& model);

// 64-bit digest of the dynamic state (u, v, M^-1, bond states, pre-strains, every joint group's history), for
// bitwise comparisons.
std::uint64_t state_digest(const Model& model);

}  // namespace dlsm::io
