// Checkpoints: the complete state of a run in one versioned HDF5 file, written atomically (temporary
// name, then rename). The model itself is rebuilt from the case text stored in the file (building is
// deterministic), then every per-particle and per-bond history array is restored.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "dlsm/core/ranks.hpp"
#include "dlsm/model/model.hpp"
#include "dlsm/solver/domain.hpp"
#include "dlsm/solver/solver.hpp"

namespace dlsm::io {

// 2: continuum bonds stored in lane-block order; 3: joint state per law group, datasets named by law and
// State member; 4: the datasets' checksum from hashes of blocks of values (computed in parallel by threads
// and ranks). Versions 3 and 4 are read.
inline constexpr int kCheckpointVersion = 4;
inline constexpr int kSequentialChecksumVersion = 3;  // the older version still read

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

// True when this dlsm is built with parallel HDF5 (libhdf5-openmpi-dev): every rank of a distributed run can
// write its rows of one checkpoint (write_checkpoint with RankRows).
bool parallel_checkpoints();

// A checkpoint written by every rank of a group: every rank's rows of the state arrays (Domain::rows), in
// rank order.
struct RankRows {
  ranks::Group group;
  std::span<const OwnedRows> all;
};

// Writes `file` atomically (core/atomic_file.hpp). Throws RuntimeError on any failure (the previous
// checkpoint stays intact and no temporary file is left). Without `mine` the caller writes the whole file.
// With it (parallel_checkpoints() only) every rank of mine->group calls it at the same point, each with the
// whole synchronized state (Solver::synchronize) and its own rows: the ranks write the per-particle and
// per-bond arrays through MPI-IO, each its rows, then rank 0 the header, the rest and the checksum, from
// its `header` (the others' is not read). The file is the one a single rank writes, value for value, and a
// failure on any rank throws the same RuntimeError on all of them.
void write_checkpoint(const std::filesystem::path& file, const CheckpointHeader& header, const Model& model,
                      const RankRows* mine = nullptr);

// Reads the header; throws InputError if the file is missing, truncated, corrupt or of another version.
CheckpointHeader read_checkpoint_header(const std::filesystem::path& file);

// Restores the state arrays into a model rebuilt from header.case_text; verifies sizes and the checksum.
void read_checkpoint_state(const std::filesystem::path& file, Model& model);

// 64-bit digest of the dynamic state (u, v, M^-1, bond states, pre-strains, every joint group's history), for
// bitwise comparisons.
std::uint64_t state_digest(const Model& model);

}  // namespace dlsm::io
