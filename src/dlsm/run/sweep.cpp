#include "dlsm/run/sweep.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "dlsm/core/atomic_file.hpp"
#include "dlsm/core/error.hpp"
#include "dlsm/core/log.hpp"
#include "dlsm/core/ranks.hpp"

namespace dlsm {

namespace fs = std::filesystem;

namespace {

std::string value_dir(const std::string& parameter, double v) {
  std::string name = parameter.substr(parameter.find_last_of('.') + 1);
  return fmt::format("{}_{:.4f}", name, v);
}

}  // namespace

namespace {

// A seed of the case (`seed`, `joints.N.dfn.seed`): a model key a sweep may change, each value building its
// own model.
bool is_seed(const std::string& parameter) {
  const std::string tail = ".dfn.seed";
  return parameter == "seed" || (parameter.rfind("joints", 0) == 0 && parameter.size() > tail.size() &&
                                 parameter.compare(parameter.size() - tail.size(), tail.size(), tail) == 0);
}

// The sweep stage (0-based) after the options are checked against the case.
int check_options(const io::CaseSpec& spec, const SweepOptions& o) {
  const int stage = o.stage < 0 ? static_cast<int>(spec.stages.size()) - 1 : o.stage;
  // A seed builds a model per value, whose run may be the whole case (its first stage the sweep stage).
  const int first = is_seed(o.parameter) ? 0 : 1;
  if (stage < first || stage >= static_cast<int>(spec.stages.size()))
    throw InputError(fmt::format(
        "sweep: the sweep stage must be {} (the first stage(s) give the state every run starts from); the "
        "case has {} stages, asked for stage {}",
        first == 0 ? "one of the case's stages" : "a stage after the first", spec.stages.size(), stage + 1));
  bool has_monitor = false;
  for (const auto& m : spec.output.monitors) has_monitor |= m.name == o.monitor;
  if (!has_monitor)
    throw InputError(
        fmt::format("sweep: --monitor '{}' is not an [[output.monitors]] name of the case", o.monitor));
  if (!(o.threshold > 0))
    throw InputError(fmt::format("sweep: --threshold {} must be positive", o.threshold));
  if (o.bracket && !(o.bracket->first < o.bracket->second))
    throw InputError(
        fmt::format("sweep: --bisect {}:{} must have lo < hi", o.bracket->first, o.bracket->second));
  if (o.bracket && !(o.tolerance > 0)) throw InputError("sweep: --tolerance must be positive");
  const std::string prefix = fmt::format("stages.{}.", stage), prefix2 = fmt::format("stages[{}].", stage);
  if (o.parameter.rfind(prefix, 0) != 0 && o.parameter.rfind(prefix2, 0) != 0 && !is_seed(o.parameter))
    throw InputError(fmt::format(
        "sweep: --parameter '{}' must be a key of the sweep stage ({}...), e.g. {}joints.NAME.friction, or "
        "a seed ('seed', 'joints.N.dfn.seed': each value then builds its own model)",
        o.parameter, prefix, prefix));
  return stage;
}

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// The consolidation every run of a value resumes from: the run up to the sweep stage and its checkpoint.
struct Base {
  Vec3 u_start = Vec3::Zero();
  fs::path checkpoint;
  io::CheckpointHeader header;
};

// The ranks one value's run uses: this rank's group of a sweep with ranks_per_value > 1, else this rank.
struct ValueRanks {
  ranks::Group group;
  int groups = 1;  // how many values run at once
  int index = 0;   // this rank's group
  bool distributed = false;
  bool leader() const { return !distributed || ranks::rank(group) == 0; }
};

Base run_base(const io::CaseSpec& spec, int stage, const fs::path& dir, const std::string& monitor,
              double& wall_seconds, const ValueRanks& vr) {
  RunOptions base;
  base.distributed = vr.distributed;
  base.group = vr.group;
  base.out_dir = dir;
  base.stop_before_stage = stage;
  base.replace_outputs = true;  // the sweep's own directories: a new sweep replaces them
  const auto tb = std::chrono::steady_clock::now();
  const RunResult b = run_case(spec, base);
  wall_seconds += seconds_since(tb);
  if (b.status != RunStatus::kStopped)
    throw RuntimeError(fmt::format("sweep: the run up to stage {} ended '{}': {}", stage + 1,
                                   to_string(b.status), b.message));
  return {b.monitors.at(monitor).first, b.checkpoint, io::read_checkpoint_header(b.checkpoint)};
}

// The runs of one sweep: the consolidation checkpoint every value resumes from (one for a stage key, one per
// value for a seed), and the rows so far.
class Sweep {
 public:
  Sweep(const fs::path& case_file, const std::vector<std::string>& overrides, const io::CaseSpec& spec,
        int stage, const SweepOptions& o, SweepResult& res, const ValueRanks& vr)
      : o_(o), res_(res), case_file_(case_file), overrides_(overrides), stage_(stage), vr_(vr) {
    if (is_seed(o.parameter)) return;
    // Rank 0's group consolidates; every rank then resumes its values from that checkpoint (on a cluster
    // the output directory must be on a file system every rank sees).
    std::string shared;
    ranks::collective([&] {
      if (vr_.index != 0) return;
      base_ = run_base(spec, stage, o.out_dir / "base", o.monitor, res.base_wall_seconds, vr_);
      shared = nlohmann::json{{"u", {base_->u_start.x(), base_->u_start.y(), base_->u_start.z()}},
                              {"checkpoint", base_->checkpoint.string()},
                              {"seconds", res.base_wall_seconds}}
                   .dump();
    });
    const auto all = ranks::all_gather(shared);
    ranks::collective([&] {
      if (vr_.index == 0) return;
      const auto j = nlohmann::json::parse(all.front());
      Base b;
      b.u_start = Vec3(j["u"][0].get<double>(), j["u"][1].get<double>(), j["u"][2].get<double>());
      b.checkpoint = j["checkpoint"].get<std::string>();
      b.header = io::read_checkpoint_header(b.checkpoint);
      base_ = b;
      res.base_wall_seconds = j["seconds"].get<double>();
    });
  }

  // The runs of several values (each run once, resumed from the checkpoint; a value asked again keeps its
  // row): on one rank in turn, each reported as it finishes; on Q groups of ranks (Q = P with one rank per
  // value) value k on group k mod Q, then every rank has every row, in the order of vs, reported after the
  // round.
  void run_all(const std::vector<double>& vs) {
    const int n = vr_.groups, me = vr_.index;
    if (ranks::size() == 1) {
      for (double v : vs) {
        if (find(v)) continue;
        res_.rows.push_back(compute(v));
        report(res_.rows.back());
      }
      return;
    }
    std::vector<double> todo;
    for (double v : vs)
      if (!find(v) && std::find(todo.begin(), todo.end(), v) == todo.end()) todo.push_back(v);
    nlohmann::json mine = nlohmann::json::array();
    ranks::collective([&] {
      for (std::size_t k = 0; k < todo.size(); ++k)
        if (static_cast<int>(k % static_cast<std::size_t>(n)) == me) {
          const SweepRow row = compute(todo[k]);
          if (vr_.leader()) mine.push_back(to_json(row));  // one row per value: its group's first rank's
        }
    });
    std::vector<SweepRow> gathered;
    for (const auto& text : ranks::all_gather(mine.dump()))
      for (const auto& j : nlohmann::json::parse(text)) gathered.push_back(from_json(j));
    for (double v : todo) {
      const auto it =
          std::find_if(gathered.begin(), gathered.end(), [&](const SweepRow& r) { return r.value == v; });
      DLSM_CHECK(it != gathered.end(), "sweep: no rank returned the row of a value");
      res_.rows.push_back(*it);
      report(res_.rows.back());
    }
  }

 private:
  // Runs value v (resumed from the checkpoint) and returns its row.
  SweepRow compute(double v) {
    const std::string assignment = fmt::format("{}={}", o_.parameter, v);
    std::vector<std::string> ov = {assignment};
    Base base;
    if (base_) {
      base = *base_;
    } else {  // a new model for this value
      std::vector<std::string> with = overrides_;
      with.push_back(assignment);
      base = run_base(io::load_case(case_file_, with), stage_,
                      o_.out_dir / ("base_" + value_dir(o_.parameter, v)), o_.monitor, res_.base_wall_seconds,
                      vr_);
      ov.clear();  // the checkpoint holds the value
    }
    const io::CaseSpec c = resume_case(base.header, ov, base.checkpoint.string());
    RunOptions ro;
    ro.distributed = vr_.distributed;
    ro.group = vr_.group;
    ro.out_dir = o_.out_dir / value_dir(o_.parameter, v);
    ro.resume = base.checkpoint;
    ro.fresh_outputs = true;
    ro.replace_outputs = true;
    const auto tr = std::chrono::steady_clock::now();
    const RunResult r = run_case(c, ro);
    SweepRow row;
    row.value = v;
    row.wall_seconds = seconds_since(tr);
    row.status = to_string(r.status);
    row.steps = r.steps - base.header.clock.solver.steps;
    row.dir = ro.out_dir;
    const auto& [u, vel] = r.monitors.at(o_.monitor);
    row.u = u - base.u_start;
    row.displacement = row.u.norm();
    row.velocity = vel.norm();
    const double measure =
        o_.criterion == SweepOptions::Criterion::kDisplacement ? row.displacement : row.velocity;
    // An unstable (blown-up) run is not a stable wedge.
    row.stable = r.status == RunStatus::kCompleted && measure < o_.threshold;
    return row;
  }

 public:
  // Bisection for the smallest stable value in the bracket.
  void bisect(double lo, double hi) {
    const std::size_t before = res_.rows.size();
    run_all({lo, hi});
    const bool lo_stable = find(lo)->stable, hi_stable = find(hi)->stable;
    if (lo_stable || !hi_stable)
      throw InputError(
          fmt::format("sweep: the bracket {}:{} does not hold the critical value ({} is {}, {} is {}); "
                      "widen it",
                      lo, hi, lo, lo_stable ? "stable" : "unstable", hi, hi_stable ? "stable" : "unstable"));
    // P-section on P ranks: P values split the bracket into P + 1 parts each round, and the part where the
    // runs turn from unstable to stable is the next bracket (log_(P+1) rounds instead of log_2; one rank
    // bisects at the midpoint, as before).
    const int p = vr_.groups;
    while (hi - lo > o_.tolerance * (1 + 1e-9)) {
      std::vector<double> xs;
      if (p == 1)
        xs.push_back(0.5 * (lo + hi));
      else
        for (int k = 1; k <= p; ++k) xs.push_back(lo + (hi - lo) * k / (p + 1));
      run_all(xs);
      double below = lo, above = hi;
      for (double x : xs) {
        if (find(x)->stable) {
          above = x;
          break;
        }
        below = x;
      }
      lo = below;
      hi = above;
      ++res_.bisection_rounds;
    }
    res_.critical = hi;
    res_.largest_unstable = lo;
    res_.bisection_runs = static_cast<int>(res_.rows.size() - before);
  }

 private:
  const SweepRow* find(double v) const {
    for (const auto& r : res_.rows)
      if (r.value == v) return &r;
    return nullptr;
  }

  void report(const SweepRow& row) const {
    if (!o_.report || ranks::rank() != 0) return;
    o_.report(fmt::format("{} = {:<8g} displacement {:.4e} m  velocity {:.4e} m/s  {}  ({} steps, {:.1f} s)",
                          o_.parameter, row.value, row.displacement, row.velocity,
                          row.stable ? "stable" : "UNSTABLE", row.steps, row.wall_seconds));
  }

  // A row between ranks (doubles as JSON numbers keep every bit: 17 significant digits).
  static nlohmann::json to_json(const SweepRow& r) {
    return {{"value", r.value},       {"u", {r.u.x(), r.u.y(), r.u.z()}},
            {"d", r.displacement},    {"v", r.velocity},
            {"stable", r.stable},     {"steps", r.steps},
            {"wall", r.wall_seconds}, {"status", r.status},
            {"dir", r.dir.string()}};
  }
  static SweepRow from_json(const nlohmann::json& j) {
    SweepRow r;
    r.value = j["value"].get<double>();
    r.u = Vec3(j["u"][0].get<double>(), j["u"][1].get<double>(), j["u"][2].get<double>());
    r.displacement = j["d"].get<double>();
    r.velocity = j["v"].get<double>();
    r.stable = j["stable"].get<bool>();
    r.steps = j["steps"].get<long long>();
    r.wall_seconds = j["wall"].get<double>();
    r.status = j["status"].get<std::string>();
    r.dir = j["dir"].get<std::string>();
    return r;
  }

  const SweepOptions& o_;
  SweepResult& res_;
  fs::path case_file_;
  std::vector<std::string> overrides_;
  int stage_ = 0;
  ValueRanks vr_;
  std::optional<Base> base_;  // the one consolidation of a stage-key sweep
};

// sweep.csv and sweep.json, rows by value.
void write_tables(const fs::path& case_file, const SweepOptions& o, const SweepResult& res) {
  std::string csv = "value,displacement,velocity,ux,uy,uz,stable,steps,wall_seconds,status,dir\n";
  nlohmann::json rows = nlohmann::json::array();
  std::vector<SweepRow> sorted = res.rows;
  std::sort(sorted.begin(), sorted.end(),
            [](const SweepRow& a, const SweepRow& c) { return a.value < c.value; });
  for (const auto& r : sorted) {
    const std::string dir = fs::relative(r.dir, o.out_dir).string();
    csv += fmt::format("{},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{},{},{:.3f},{},{}\n", r.value,
                       r.displacement, r.velocity, r.u.x(), r.u.y(), r.u.z(), r.stable ? 1 : 0, r.steps,
                       r.wall_seconds, r.status, dir);
    rows.push_back({{"value", r.value},
                    {"displacement", r.displacement},
                    {"velocity", r.velocity},
                    {"u", {r.u.x(), r.u.y(), r.u.z()}},
                    {"stable", r.stable},
                    {"steps", r.steps},
                    {"wall_seconds", r.wall_seconds},
                    {"status", r.status},
                    {"dir", dir}});
  }
  nlohmann::json j = {
      {"case", case_file.string()},
      {"parameter", o.parameter},
      {"monitor", o.monitor},
      {"criterion", o.criterion == SweepOptions::Criterion::kDisplacement ? "displacement" : "velocity"},
      {"threshold", o.threshold},
      {"rows", rows},
      {"runs", res.rows.size()},
      {"bisection_runs", res.bisection_runs},
      {"bisection_rounds", res.bisection_rounds},
      {"ranks", res.ranks},
      {"ranks_per_value", res.ranks_per_value},
      {"base_wall_seconds", res.base_wall_seconds},
      {"total_wall_seconds", res.total_wall_seconds}};
  nlohmann::json stats = nlohmann::json::object();
  std::string stats_csv = "quantity,n,mean,sd,min,q05,q25,median,q75,q95,max\n";
  for (const auto& [q, sp] : sweep_spread(res.rows)) {
    stats[q] = {{"n", sp.n},     {"mean", sp.mean},     {"sd", sp.sd},   {"min", sp.min}, {"q05", sp.q05},
                {"q25", sp.q25}, {"median", sp.median}, {"q75", sp.q75}, {"q95", sp.q95}, {"max", sp.max}};
    stats_csv +=
        fmt::format("{},{},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g}\n", q,
                    sp.n, sp.mean, sp.sd, sp.min, sp.q05, sp.q25, sp.median, sp.q75, sp.q95, sp.max);
  }
  j["statistics"] = stats;
  std::size_t stable = 0;
  for (const auto& r : res.rows) stable += r.stable ? 1 : 0;
  j["stable_fraction"] = res.rows.empty() ? 0.0 : double(stable) / double(res.rows.size());
  write_file_atomically(o.out_dir / "sweep_statistics.csv", stats_csv);
  if (res.critical) {
    j["critical"] = *res.critical;
    j["largest_unstable"] = *res.largest_unstable;
    j["tolerance"] = o.tolerance;
  }
  write_file_atomically(o.out_dir / "sweep.csv", csv);
  write_file_atomically(o.out_dir / "sweep.json", j.dump(2) + "\n");
}

}  // namespace

Spread spread_of(std::vector<double> x) {
  if (x.empty()) throw std::invalid_argument("spread_of: an empty sample");
  std::sort(x.begin(), x.end());
  Spread s;
  s.n = x.size();
  double sum = 0;
  for (double v : x) sum += v;
  s.mean = sum / double(s.n);
  double ss = 0;
  for (double v : x) ss += (v - s.mean) * (v - s.mean);
  s.sd = s.n > 1 ? std::sqrt(ss / double(s.n - 1)) : 0.0;
  auto q = [&](double p) {
    const double h = double(s.n - 1) * p;
    const auto k = static_cast<std::size_t>(std::floor(h));
    return k + 1 < s.n ? x[k] + (h - double(k)) * (x[k + 1] - x[k]) : x[k];
  };
  s.min = x.front();
  s.max = x.back();
  s.q05 = q(0.05);
  s.q25 = q(0.25);
  s.median = q(0.5);
  s.q75 = q(0.75);
  s.q95 = q(0.95);
  return s;
}

std::vector<SweepSpread> sweep_spread(const std::vector<SweepRow>& rows) {
  if (rows.empty()) return {};
  std::vector<SweepSpread> out;
  auto add = [&](const char* name, auto get) {
    std::vector<double> v;
    for (const auto& r : rows) v.push_back(get(r));
    out.push_back({name, spread_of(std::move(v))});
  };
  add("displacement", [](const SweepRow& r) { return r.displacement; });
  add("velocity", [](const SweepRow& r) { return r.velocity; });
  add("ux", [](const SweepRow& r) { return r.u.x(); });
  add("uy", [](const SweepRow& r) { return r.u.y(); });
  add("uz", [](const SweepRow& r) { return r.u.z(); });
  return out;
}

SweepResult run_sweep(const fs::path& case_file, const std::vector<std::string>& overrides,
                      const SweepOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  io::CaseSpec spec;
  int stage = 0;
  // Every rank reads and checks the case (the same answer on every rank, reported once by main).
  ranks::collective([&] {
    spec = io::load_case(case_file, overrides);
    stage = check_options(spec, o);
    if (o.ranks_per_value < 1 || ranks::size() % o.ranks_per_value != 0)
      throw InputError(fmt::format(
          "sweep: --ranks-per-value {}: expected a positive divisor of the {} MPI rank{} (mpirun -np)",
          o.ranks_per_value, ranks::size(), ranks::size() == 1 ? "" : "s"));
    if (ranks::rank() == 0) fs::create_directories(o.out_dir);
  });
  SweepResult res;
  res.ranks = ranks::size();
  res.ranks_per_value = o.ranks_per_value;
  ValueRanks vr;
  if (o.ranks_per_value > 1) {
    vr.group = ranks::split(o.ranks_per_value);
    vr.distributed = true;
  }
  vr.groups = ranks::size() / o.ranks_per_value;
  vr.index = ranks::rank() / o.ranks_per_value;
  Sweep sweep(case_file, overrides, spec, stage, o, res, vr);
  sweep.run_all(o.values);
  if (o.bracket) ranks::collective([&] { sweep.bisect(o.bracket->first, o.bracket->second); });
  res.total_wall_seconds = seconds_since(t0);
  ranks::collective([&] {
    if (ranks::rank() == 0) write_tables(case_file, o, res);
  });
  return res;
}

}  // namespace dlsm
