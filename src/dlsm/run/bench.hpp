// `dlsm bench`: a fixed benchmark of the full step (local strain, continuum normal and shear springs,
// joint springs, integration) on a cubic II block of n^3 particles, built with build_model directly (no
// case file). Reports throughput (particle-steps/s, bond-steps/s) per thread count and peak memory per
// particle. The library only measures; the application prints.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace dlsm::bench {

struct BenchOptions {
  int n = 40;                      // particles per side: n^3 particles
  int steps = 200;                 // timed steps (after one warm-up step)
  std::vector<int> threads{1, 2};  // one record per thread count (omp_set_num_threads)
  double joint_spacing = 0;  // > 0: cut the block by a joint set (dip 60, dip direction 30) of this spacing
  int repeat = 1;            // timed runs per thread count (state reset between them); the best is reported
  std::uint64_t seed = 42;   // initial velocities: uniform in [-1e-3, 1e-3] m/s per component
  std::string kernel;        // kernel to run (kernels/dispatch.hpp); empty: the active one
  std::string kinematics = "small";  // solver.kinematics: "small" or "large" (kernels/large.hpp)
  bool contacts = false;             // contact detection with the [contact] defaults (needs "large")
  bool surface_correction = false;   // lattice.surface_correction (model/surface.hpp)
};

struct BenchRecord {
  int n = 0;
  long long particles = 0;
  long long continuum_bonds = 0;
  long long block_bonds = 0;  // continuum bonds in lane blocks (SIMD kernel)
  long long lane_blocks = 0;  // number of lane blocks (12 bytes each)
  long long joint_bonds = 0;
  long long bonds = 0;                  // continuum + joint
  int joint_planes = 0;                 // planes of the joint set (0: no joints)
  int steps = 0;                        // timed steps
  int threads = 0;                      // omp_get_max_threads() during the run
  int ranks = 1;                        // MPI ranks stepping the block (mpirun; solver/domain.hpp)
  double exchange_seconds = 0;          // the slowest rank's time in the boundary exchange (timed steps)
  double exchange_fraction = 0;         // of the timed steps' wall time
  double bytes_sent_per_rank_step = 0;  // boundary messages, mean over the ranks
  double rank_compute_seconds_min = 0;  // the timed steps less the exchange, fastest and slowest rank
  double rank_compute_seconds_max = 0;
  int repeat = 0;
  bool contacts = false;
  long long contact_builds = 0;            // Verlet list builds in the timed steps (contacts)
  double contact_build_seconds = 0;        // their wall time
  double contact_first_build_seconds = 0;  // the first build's (in the warm-up step)
  long long touching_contacts = 0;         // at the end
  double dt = 0;                           // time step, s
  double build_seconds = 0;                // build_model wall time (once, shared by all records)
  double seconds = 0;                      // best wall time of the step loop alone
  double seconds_per_step = 0;
  double particle_steps_per_second = 0;
  double bond_steps_per_second = 0;
  // Bytes one step streams between the caches and memory per particle, from the data layout
  // (layout_bytes_per_particle_step, docs/PERFORMANCE.md "Bytes per particle-step"), and that traffic's rate
  // (small kinematics; 0 for large, whose passes the count does not describe).
  double bytes_per_particle_step = 0;
  double memory_gb_per_second = 0;
  std::string kernel;                   // the kernel that ran (kernels/dispatch.hpp)
  std::string kinematics;               // "small" or "large"
  double kinetic_energy = 0;            // after the timed steps: identical for every thread count (bitwise)
  std::uint64_t state_digest = 0;       // io::state_digest after the timed steps: the same on every kernel
  long long rss_after_build_bytes = 0;  // resident set right after the model build
  long long peak_rss_bytes = 0;         // peak resident set of the process so far (includes the build)
  double peak_bytes_per_particle = 0;
};

// Builds the block and runs the benchmark for every thread count. Throws InputError for bad options.
std::vector<BenchRecord> run_bench(const BenchOptions& options);

// The counts layout_bytes_per_particle_step needs.
struct BenchModelCounts {
  double particles = 0;
  double continuum_bonds = 0;
  double block_bonds = 0;
  double lane_blocks = 0;
  double bulk_particles = 0;  // Particles::moment_bulk set
  double joint_bonds = 0;
  double joint_bond_bytes = 0;  // bytes read and written per joint bond and step
};

// Bytes per particle that one Solver::step of the model moves between the caches and memory, counted from
// its arrays: every array a pass touches streams once per pass (the fused strain + force sweep once for
// both), a written array costs its read (write allocate) and its write-back; data reused within a sweep is
// counted once. An estimate of the compulsory traffic when the model does not fit in the caches.
double layout_bytes_per_particle_step(const BenchModelCounts& c);

// Resident set of this process: current (VmRSS) and peak (VmHWM, or getrusage ru_maxrss), bytes.
long long current_rss_bytes();
long long peak_rss_bytes();

nlohmann::ordered_json to_json(const std::vector<BenchRecord>& records);
// Writes to_json(records) to path (throws RuntimeError if it cannot be written).
void write_json(const std::filesystem::path& path, const std::vector<BenchRecord>& records);
// A human-readable report of the records (one line per thread count, plus the model's sizes).
std::string format_report(const std::vector<BenchRecord>& records);

}  // namespace dlsm::bench
