#include "dlsm/run/bench.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <malloc.h>
#include <omp.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#include "dlsm/core/atomic_file.hpp"
#include "dlsm/core/error.hpp"
#include "dlsm/core/log.hpp"
#include "dlsm/core/memory.hpp"
#include "dlsm/core/ranks.hpp"
#include "dlsm/io/checkpoint.hpp"
#include "dlsm/joints/geometry.hpp"
#include "dlsm/kernels/dispatch.hpp"
#include "dlsm/model/model.hpp"
#include "dlsm/solver/solver.hpp"

namespace dlsm::bench {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// A "Key:  1234 kB" line of a /proc file, in bytes; -1 if absent.
long long proc_kb_line(const char* file, const char* key) {
  std::ifstream is(file);
  std::string line;
  const std::string prefix = std::string(key) + ":";
  while (std::getline(is, line)) {
    if (line.rfind(prefix, 0) != 0) continue;
    std::istringstream ss(line.substr(prefix.size()));
    long long kb = -1;
    ss >> kb;
    return kb >= 0 ? kb * 1024 : -1;
  }
  return -1;
}

// Resets VmHWM to the current resident set (Linux: /proc/self/clear_refs, "5"); no-op where unavailable.
void reset_peak_rss() {
  std::ofstream os("/proc/self/clear_refs");
  os << "5";
}

long long proc_status_bytes(const char* key) {
  return proc_kb_line("/proc/self/status", key);
}
long long meminfo_bytes(const char* key) {
  return proc_kb_line("/proc/meminfo", key);
}

Model build_block(const BenchOptions& o, int& planes) {
  LatticeSpec lattice;  // cubic II, d = 1
  lattice.surface_correction = o.surface_correction;
  Material rock;
  rock.name = "rock";
  rock.E = 1e9;
  rock.nu = 0.2;
  rock.density = 2450;
  Body block;
  block.name = "block";
  block.material = 0;
  // Particles sit at cell centres (i + 1/2) d: a box of n d holds n particles per side.
  const double side = o.n * lattice.d;
  block.shape.lo = Vec3::Zero();
  block.shape.hi = Vec3::Constant(side);
  std::vector<Joint> joints;
  planes = 0;
  if (o.joint_spacing > 0) {
    Joint jt;
    jt.name = "set";
    MohrCoulombJoint::Params p;
    p.kn = 1e9;  // Pa/m
    p.ks = 1e9;
    p.tensile_strength = 1e5;  // Pa
    p.cohesion = 1e5;
    p.friction_deg = 30;
    jt.params = p;
    try {
      jt.surfaces = joints::joint_set("set", 60.0, 30.0, Vec3::Constant(0.5 * side), o.joint_spacing,
                                      block.shape.lo, block.shape.hi);
    } catch (const std::invalid_argument& e) {
      throw InputError(fmt::format("--joints {}: {}", o.joint_spacing, e.what()));
    }
    planes = static_cast<int>(jt.surfaces.size());
    if (planes == 0)
      throw InputError(
          fmt::format("--joints {}: the joint set has no plane inside the block of side {} m "
                      "(expected a spacing smaller than the block)",
                      o.joint_spacing, side));
    joints.push_back(std::move(jt));
  }
  return build_model(lattice, {rock}, {block}, std::move(joints));
}

// The initial velocities: uniform in [-1e-3, 1e-3] m/s per component from mt19937_64(seed), regenerated for
// every run instead of kept as a copy (24 B a particle of peak memory). mt19937_64 is specified bit for bit;
// std::uniform_real_distribution is not (it differs between standard libraries), so the bench maps the top
// 53 bits to [0, 1) itself: the same velocities everywhere.
void initial_velocities(Model& m, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  auto uniform = [&rng] { return -1e-3 + 2e-3 * (double(rng() >> 11) * 0x1.0p-53); };
  for (auto& v : m.particles.v)
    for (int c = 0; c < 3; ++c) v[c] = uniform();
}

// Back to the initial state: no displacement, the initial velocities, every bond intact.
void reset(Model& m, std::uint64_t seed) {
  auto& p = m.particles;
  std::fill(p.u.begin(), p.u.end(), Vec3::Zero());
  std::fill(p.f.begin(), p.f.end(), Vec3::Zero());
  p.strain.zero();
  initial_velocities(m, seed);
  std::fill(m.bonds.state.begin(), m.bonds.state.end(), std::uint8_t{kIntact});
  for_each_group(m.joint_groups, [](auto& g) {
    std::fill(g.state.begin(), g.state.end(), typename std::decay_t<decltype(g)>::State{});
    std::fill(g.released.begin(), g.released.end(), std::uint8_t{0});
  });
  std::fill(m.bonds.released.begin(), m.bonds.released.end(), std::uint8_t{0});
  m.contacts.list.clear();
  m.contacts.rebuild_needed = true;
  m.contacts.builds = 0;
  m.contacts.build_seconds = 0;
}

}  // namespace

double layout_bytes_per_particle_step(const BenchModelCounts& c) {
  if (c.particles <= 0) return 0;
  const double n = c.particles;
  const double vec = 24, sym = 48;
  // Fused strain + force sweep: u read; M^-1 read for the particles that are not bulk, one flag byte for
  // every particle; strain and f zeroed and accumulated (read for ownership + write-back); the block
  // descriptors (12 B) and the bond states (1 B a bond) once for both passes; the bonds outside blocks
  // (i, j 4 B each, dir 2, law 1, state 1) once.
  double sweep = vec + 1 + sym * (n - c.bulk_particles) / n + 2 * sym + 2 * vec + 12 * c.lane_blocks / n +
                 1 * c.continuum_bonds / n + 11 * (c.continuum_bonds - c.block_bonds) / n;
  // Joint groups: their bond data, u of both ends (from cache: not counted), f read and written again.
  double joints = c.joint_bonds > 0 ? c.joint_bond_bytes * c.joint_bonds / n + 2 * vec : 0;
  // Integration: mass 8, fixed 1, f read, v and u read and written; inside the sweep (no joint bonds) f and
  // u are still in cache: only u's write-back.
  double integrate = c.joint_bonds > 0 ? 8 + 1 + vec + 2 * vec + 2 * vec : 8 + 1 + 2 * vec + vec;
  return sweep + joints + integrate;
}

long long current_rss_bytes() {
  return proc_status_bytes("VmRSS");
}

long long peak_rss_bytes() {
  const long long hwm = proc_status_bytes("VmHWM");
  if (hwm >= 0) return hwm;
  rusage ru{};
  if (getrusage(RUSAGE_SELF, &ru) != 0) return -1;
  return static_cast<long long>(ru.ru_maxrss) * 1024;  // kB on Linux
}

namespace {

// The options' ranges, and a model that fits in memory.
void check_options(const BenchOptions& o) {
  if (o.n < 2 || o.n > 1000)
    throw InputError(fmt::format("--n {}: expected particles per side in [2, 1000]", o.n));
  if (o.steps < 1) throw InputError(fmt::format("--steps {}: expected a positive number of steps", o.steps));
  if (o.repeat < 1)
    throw InputError(fmt::format("--repeat {}: expected a positive number of runs", o.repeat));
  if (o.threads.empty()) throw InputError("--threads: expected a list of thread counts, e.g. 1,2");
  for (int t : o.threads)
    if (t < 1 || t > 4096)
      throw InputError(fmt::format("--threads: {} is not a thread count (expected 1 or more)", t));
  if (!(o.joint_spacing >= 0) || !std::isfinite(o.joint_spacing))
    throw InputError(fmt::format("--joints {}: expected a positive joint spacing in m", o.joint_spacing));

  // Refuse a model that cannot fit rather than be killed by the OOM killer (~520 B a particle at the peak
  // of the build, docs/PERFORMANCE.md; a joint set adds more).
  const double need = 550.0 * double(o.n) * double(o.n) * double(o.n);
  const long long avail = meminfo_bytes("MemAvailable");
  if (avail > 0 && need > double(avail))
    throw InputError(
        fmt::format("--n {}: {} particles need about {:.1f} GB at the peak of the model build, but only "
                    "{:.1f} GB of memory is available",
                    o.n, static_cast<long long>(o.n) * o.n * o.n, need / 1e9, double(avail) / 1e9));
}

// What a record says of the model and of the run's rate (everything but the timing and the memory).
void describe(BenchRecord& r, const Model& m, const BenchOptions& o, Kinematics kinematics, int planes,
              double dt, double build_seconds) {
  r.kernel = std::string(kernel_name());
  r.kinematics = o.kinematics;
  r.contacts = o.contacts;
  r.n = o.n;
  r.particles = static_cast<long long>(m.particles.size());
  r.continuum_bonds = static_cast<long long>(m.bonds.size());
  r.block_bonds = static_cast<long long>(m.bonds.slabs.in_blocks());
  r.lane_blocks = static_cast<long long>(m.bonds.slabs.block_count());
  r.joint_bonds = static_cast<long long>(m.joint_bond_count());
  r.bonds = r.continuum_bonds + r.joint_bonds;
  r.joint_planes = planes;
  r.steps = o.steps;
  r.threads = omp_get_max_threads();
  r.ranks = ranks::size();
  r.repeat = o.repeat;
  r.dt = dt;
  r.build_seconds = build_seconds;
  r.seconds_per_step = r.seconds / o.steps;
  r.particle_steps_per_second = double(r.particles) * o.steps / r.seconds;
  r.exchange_fraction = r.seconds > 0 ? r.exchange_seconds / r.seconds : 0.0;
  r.bond_steps_per_second = double(r.bonds) * o.steps / r.seconds;
  {
    BenchModelCounts c;
    c.particles = double(r.particles);
    c.continuum_bonds = double(r.continuum_bonds);
    c.block_bonds = double(r.block_bonds);
    c.lane_blocks = double(r.lane_blocks);
    c.bulk_particles = double(std::count(m.particles.moment_bulk.begin(), m.particles.moment_bulk.end(), 1));
    c.joint_bonds = double(r.joint_bonds);
    // i, j, law, normal, area and the law's state (read and written).
    for_each_group(m.joint_groups, [&](const auto& g) {
      if (g.size() > 0)
        c.joint_bond_bytes = 4 + 4 + 2 + 24 + 8 + 2.0 * sizeof(typename std::decay_t<decltype(g)>::State);
    });
    // The layout count is the small path's (the large path's scalar passes move more, not counted).
    r.bytes_per_particle_step = kinematics == Kinematics::kSmall ? layout_bytes_per_particle_step(c) : 0.0;
    r.memory_gb_per_second = r.bytes_per_particle_step * r.particle_steps_per_second / 1e9;
  }
}

}  // namespace

std::vector<BenchRecord> run_bench(const BenchOptions& o) {
  check_options(o);
  const ChoiceParam& kin = SolverParams::kinematics_choice();
  const auto kinematics_index = kin.find(o.kinematics);
  if (!kinematics_index)
    throw InputError(
        fmt::format("--kinematics {}: expected one of {}", o.kinematics, fmt::join(kin.names(), ", ")));
  const auto kinematics = static_cast<Kinematics>(*kinematics_index);
  if (!o.kernel.empty()) select_kernel(o.kernel);
  // Large temporaries (the time step's stiffness sums, the state digest's copy) are mapped and go back to
  // the system when freed, instead of raising the resident set the peak is read from (glibc raises the
  // mapping threshold to the size of the largest block freed, up to 32 MB, by default).
  mallopt(M_MMAP_THRESHOLD, 1 << 20);
  const auto t_build = Clock::now();
  int planes = 0;
  Model m = build_block(o, planes);
  if (o.contacts) {
    if (kinematics != Kinematics::kLarge)
      throw InputError("--contacts: new contacts need --kinematics large");
    enable_contacts(m, ContactParams{});
  }
  const double build_seconds = seconds_since(t_build);
  const long long rss_build = current_rss_bytes();
  const auto np = static_cast<std::size_t>(m.particles.size());
  const double dt = stable_time_step(m, 0.5);
  log::info(
      "bench: {} particles, {} continuum bonds, {} joint bonds ({} planes), built in {:.2f} s, dt {:.4g} s",
      np, m.bonds.size(), m.joint_bond_count(), planes, build_seconds, dt);

  std::vector<BenchRecord> out;
  long long peak = 0;  // VmHWM before each state digest
  for (int t : o.threads) {
    omp_set_num_threads(t);
    BenchRecord r;
    r.seconds = kInf;
    for (int rep = 0; rep < o.repeat; ++rep) {
      reset(m, o.seed);
      Solver solver(m, dt, kinematics);
      solver.distribute();  // under mpirun: this rank's share of the block (solver/domain.hpp)
      solver.step();        // warm-up: first touch, thread pool start (and the first contact list)
      const auto builds0 = m.contacts.builds;
      const double build_s0 = m.contacts.build_seconds;
      const double exchange0 = solver.exchange_seconds();
      const std::size_t sent0 = solver.bytes_sent();
      r.contact_first_build_seconds = build_s0;  // the warm-up step's build: the cost of one
      (void)ranks::any(false);                   // the ranks start the timed steps together
      const auto t0 = Clock::now();
      for (int s = 0; s < o.steps; ++s) solver.step();
      // A distributed run takes as long as its slowest rank.
      const double local = seconds_since(t0);
      const double seconds = ranks::max(local);
      // Each rank's time outside the exchange: its share of the work (a spread is load imbalance).
      const double compute = local - (solver.exchange_seconds() - exchange0);
      const double compute_max = ranks::max(compute), compute_min = -ranks::max(-compute);
      if (seconds < r.seconds) {
        r.rank_compute_seconds_max = compute_max;
        r.rank_compute_seconds_min = compute_min;
        r.exchange_seconds = ranks::max(solver.exchange_seconds() - exchange0);
        r.bytes_sent_per_rank_step =
            double(ranks::sum(solver.bytes_sent() - sent0)) / double(ranks::size()) / double(o.steps);
      } else {
        (void)ranks::max(0.0);  // the same collectives on every rank
        (void)ranks::sum(0);
      }
      r.seconds = std::min(r.seconds, seconds);
      solver.synchronize();  // every rank's copy of the state is the serial run's
      r.contact_builds = static_cast<long long>(m.contacts.builds - builds0);
      r.contact_build_seconds = m.contacts.build_seconds - build_s0;
      r.touching_contacts = static_cast<long long>(solver.quick_metrics().contacts);
      // A broken continuum bond would change the strain moments; the reset does not restore them.
      DLSM_CHECK(solver.broken_count() == 0, "bench: a continuum bond broke (the velocities are too large)");
      r.kinetic_energy = solver.quick_metrics().kinetic_energy;
      // The digest copies the state (io::gather): keep that copy out of the reported peak.
      peak = std::max(peak, peak_rss_bytes());
      r.state_digest = io::state_digest(m);
      release_free_memory();  // the copy's pages, so that the reset below does not count them
      reset_peak_rss();
    }
    describe(r, m, o, kinematics, planes, dt, build_seconds);
    r.rss_after_build_bytes = rss_build;
    r.peak_rss_bytes = std::max(peak, peak_rss_bytes());
    r.peak_bytes_per_particle = double(r.peak_rss_bytes) / double(r.particles);
    out.push_back(r);
  }
  return out;
}

nlohmann::ordered_json to_json(const std::vector<BenchRecord>& records) {
  auto a = nlohmann::ordered_json::array();
  for (const auto& r : records)
    a.push_back({{"n", r.n},
                 {"particles", r.particles},
                 {"continuum_bonds", r.continuum_bonds},
                 {"block_bonds", r.block_bonds},
                 {"lane_blocks", r.lane_blocks},
                 {"joint_bonds", r.joint_bonds},
                 {"bonds", r.bonds},
                 {"joint_planes", r.joint_planes},
                 {"steps", r.steps},
                 {"threads", r.threads},
                 {"ranks", r.ranks},
                 {"exchange_seconds", r.exchange_seconds},
                 {"exchange_fraction", r.exchange_fraction},
                 {"bytes_sent_per_rank_step", r.bytes_sent_per_rank_step},
                 {"rank_compute_seconds_min", r.rank_compute_seconds_min},
                 {"rank_compute_seconds_max", r.rank_compute_seconds_max},
                 {"repeat", r.repeat},
                 {"contacts", r.contacts},
                 {"contact_builds", r.contact_builds},
                 {"contact_build_seconds", r.contact_build_seconds},
                 {"contact_first_build_seconds", r.contact_first_build_seconds},
                 {"touching_contacts", r.touching_contacts},
                 {"dt", r.dt},
                 {"build_seconds", r.build_seconds},
                 {"seconds", r.seconds},
                 {"seconds_per_step", r.seconds_per_step},
                 {"particle_steps_per_second", r.particle_steps_per_second},
                 {"bond_steps_per_second", r.bond_steps_per_second},
                 {"bytes_per_particle_step", r.bytes_per_particle_step},
                 {"memory_gb_per_second", r.memory_gb_per_second},
                 {"kernel", r.kernel},
                 {"kinematics", r.kinematics},
                 {"kinetic_energy", r.kinetic_energy},
                 {"state_digest", fmt::format("{:016x}", r.state_digest)},
                 {"rss_after_build_bytes", r.rss_after_build_bytes},
                 {"peak_rss_bytes", r.peak_rss_bytes},
                 {"peak_bytes_per_particle", r.peak_bytes_per_particle}});
  return a;
}

void write_json(const std::filesystem::path& path, const std::vector<BenchRecord>& records) {
  write_file_atomically(path, to_json(records).dump(2) + "\n");
}

std::string format_report(const std::vector<BenchRecord>& records) {
  if (records.empty()) return "";
  const auto& f = records.front();
  std::string s = fmt::format(
      "dlsm bench: cubic II block n = {} ({} particles), {} bonds ({} continuum, {:.1f} % of them in lane "
      "blocks, {} joint in {} planes), {} steps (+1 warm-up), best of {}, dt = {:.4g} s, model build {:.2f} "
      "s\n"
      "kernel: {} (compiled: {}; this CPU: {}), kinematics: {}\n",
      f.n, f.particles, f.bonds, f.continuum_bonds,
      f.continuum_bonds ? 100.0 * double(f.block_bonds) / double(f.continuum_bonds) : 0.0, f.joint_bonds,
      f.joint_planes, f.steps, f.repeat, f.dt, f.build_seconds, f.kernel, fmt::join(compiled_kernels(), ", "),
      fmt::join(supported_kernels(), ", "), f.kinematics);
  s += fmt::format("{:>7} {:>10} {:>12} {:>18} {:>16} {:>11} {:>14}\n", "threads", "wall [s]", "step [ms]",
                   "particle-steps/s", "bond-steps/s", "peak [MB]", "peak [B/part]");
  for (const auto& r : records)
    s +=
        fmt::format("{:>7} {:>10.4f} {:>12.4f} {:>18.4e} {:>16.4e} {:>11.1f} {:>14.1f}\n", r.threads,
                    r.seconds, 1e3 * r.seconds_per_step, r.particle_steps_per_second, r.bond_steps_per_second,
                    double(r.peak_rss_bytes) / 1048576.0, r.peak_bytes_per_particle);
  s += fmt::format("kinetic energy after the steps: {:.17g}, state digest {:016x}\n", f.kinetic_energy,
                   f.state_digest);
  if (f.ranks > 1)
    for (const auto& r : records)
      s += fmt::format(
          "{} MPI ranks x {} threads: boundary exchange {:.4f} s ({:.1f} % of the steps, the rank that waits "
          "most), {:.0f} bytes sent per rank per step; the ranks' time outside it {:.4f} to {:.4f} s\n",
          r.ranks, r.threads, r.exchange_seconds, 100 * r.exchange_fraction, r.bytes_sent_per_rank_step,
          r.rank_compute_seconds_min, r.rank_compute_seconds_max);
  if (f.contacts)
    for (const auto& r : records)
      s += fmt::format(
          "contacts ({} threads): one list build {:.4f} s (in the warm-up step); {} builds in the timed "
          "steps "
          "({:.4f} s), {} touching\n",
          r.threads, r.contact_first_build_seconds, r.contact_builds, r.contact_build_seconds,
          r.touching_contacts);
  if (f.bytes_per_particle_step > 0) {
    s += fmt::format("data layout: {:.1f} B per particle-step moved to and from memory; at that rate",
                     f.bytes_per_particle_step);
    for (const auto& r : records)
      s += fmt::format(" {:.2f} GB/s ({} thr.)", r.memory_gb_per_second, r.threads);
    s += "\n";
  }
  s += fmt::format(
      "peak memory includes the model build (resident after the build: {:.1f} MB, {:.1f} B/particle)\n",
      double(f.rss_after_build_bytes) / 1048576.0, double(f.rss_after_build_bytes) / double(f.particles));
  return s;
}

}  // namespace dlsm::bench
