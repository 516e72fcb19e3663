#include "dlsm/run/check.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "dlsm/core/log.hpp"
#include "dlsm/run/diagnostics.hpp"
#include "dlsm/run/runner.hpp"
#include "dlsm/run/stages.hpp"

namespace dlsm {

namespace {

// Wall time of one step of this model, from `steps` steps after a warm-up step (first touch, threads).
double seconds_per_step(Model& m, double dt, Kinematics kinematics, int steps) {
  Solver solver(m, dt, kinematics);
  solver.step();
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < steps; ++k) solver.step(k == steps - 1);
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / steps;
}

std::string hms(double s) {
  if (!(s >= 0) || s > 3.6e7) return "> 10000 h";
  const long t = static_cast<long>(s + 0.5);
  return fmt::format("{:02d}:{:02d}:{:02d}", t / 3600, (t / 60) % 60, t % 60);
}

// Cantilever tip deflection against Timoshenko (examples/bending/cantilever.toml, L/h = 10, nu = 0.2),
// relative error at n particles through the depth, measured by scripts/bending_table.py
// (docs/VERIFICATION.md, "Bending"): plain DLSM and with the surface correction.
struct BendingError {
  double n, plain, corrected;
};
constexpr BendingError kBendingErrors[] = {
    {2, 1.580, 0.394}, {4, 0.528, 0.109}, {6, 0.303, 0.055}, {10, 0.160, 0.020}};

}  // namespace

double particles_for_bending(bool corrected) {
  auto err = [&](const BendingError& e) { return std::abs(corrected ? e.corrected : e.plain); };
  // The error falls as a power of n between two measured depths: log-log interpolation.
  const auto* prev = std::begin(kBendingErrors);
  if (err(*prev) <= kBendingTolerance) return prev->n;
  for (const auto* e = prev + 1; e != std::end(kBendingErrors); prev = e++)
    if (err(*e) <= kBendingTolerance) {
      const double p = std::log(err(*prev) / err(*e)) / std::log(e->n / prev->n);
      return prev->n * std::pow(err(*prev) / kBendingTolerance, 1.0 / p);
    }
  const auto& last = *(std::end(kBendingErrors) - 1);
  return last.n * err(last) / kBendingTolerance;  // beyond the table: as 1/n
}

std::vector<std::string> resolution_warnings(const Model& m, const io::CaseSpec& c) {
  std::vector<std::string> out;
  const double d = m.lattice.d;
  const bool corrected = m.lattice.surface_correction;
  const double need = particles_for_bending(corrected);
  const char* axes = "xyz";
  for (const auto& b : m.bodies) {
    // Thickness in particle sizes: the extent of the body's particles plus one cell.
    int thin = 0;
    double t = kInf;
    for (int a = 0; a < 3; ++a) {
      const double ta = (b.hi[a] - b.lo[a]) / d + 1.0;
      if (ta < t) {
        t = ta;
        thin = a;
      }
    }
    if (t < need - 1e-9)
      out.push_back(fmt::format(
          "body '{}' is {:.3g} particles thick along {} ({:.4g} m at lattice.particle_size = {:.4g} m): bent "
          "across that thickness it deflects more than {:.0f} % beyond beam theory below {:.3g} particles "
          "(cantilever, {}, docs/VERIFICATION.md \"Bending\"); lattice.particle_size <= {:.4g} m meets it",
          b.name, t, axes[thin], t * d, d, 100 * kBendingTolerance, need,
          corrected ? "lattice.surface_correction = true" : "plain DLSM, lattice.surface_correction = false",
          t * d / std::ceil(need)));
  }
  // Joint sets: the columns between two joints have joint faces, which the correction leaves alone.
  const double need_joint = particles_for_bending(false);
  if (const auto* joints = c.input["joints"].as_array())
    for (const auto& node : *joints) {
      const auto* jt = node.as_table();
      if (!jt) continue;
      const auto spacing = (*jt)["set"]["spacing"].value<double>();
      if (!spacing) continue;
      const double n = *spacing / d;
      if (n < need_joint - 1e-9)
        out.push_back(fmt::format(
            "joint set '{}': its spacing {:.4g} m is {:.3g} particle sizes (lattice.particle_size = {:.4g} "
            "m), "
            "and a column between two of its joints bent across its thickness deflects more than {:.0f} % "
            "beyond beam theory below {:.3g} particles (cantilever, plain DLSM: the surface correction does "
            "not stiffen joint faces, docs/VERIFICATION.md \"Bending\"); lattice.particle_size <= {:.4g} m "
            "meets it",
            (*jt)["name"].value_or(std::string("?")), *spacing, n, d, 100 * kBendingTolerance, need_joint,
            *spacing / std::ceil(need_joint)));
    }
  for (const auto& w : out) log::warn("{}", w);
  return out;
}

CheckReport check_case(const io::CaseSpec& c) {
  Model model = build_case_model(c);
  validate_selections(model, c);
  const TimeStep ts = choose_time_step(model, c);
  CheckReport r;
  r.derived = derived_table(model, c, ts.dt, ts.stable);
  r.resolution = resolution_warnings(model, c);
  r.dt = ts.dt;
  r.measured_steps = 5;
  r.seconds_per_step = seconds_per_step(model, ts.dt, c.kinematics, r.measured_steps);
  for (const auto& st : c.stages) {
    const StagePlan plan = plan_stage(st, ts.dt);
    StageEstimate e{st.name, plan.planned >= 0 ? to_string(plan.end) : "until_ratio", plan.limit,
                    double(plan.limit) * ts.dt, double(plan.limit) * r.seconds_per_step};
    if (plan.planned >= 0 && st.until_ratio) e.end += " or until_ratio";
    r.stages.push_back(e);
  }
  return r;
}

std::string format_check_report(const CheckReport& r) {
  std::ostringstream os;
  os << "[derived]\n" << r.derived << "\n\n";
  os << fmt::format(
      "time step {:.6g} s; one step takes {:.3g} ms on this machine (measured over {} steps)\n\n", r.dt,
      1e3 * r.seconds_per_step, r.measured_steps);
  os << fmt::format("{:<4} {:<24} {:<26} {:>12} {:>16} {:>12}\n", "#", "stage", "ends by", "steps",
                    "simulated (s)", "wall time");
  for (std::size_t k = 0; k < r.stages.size(); ++k) {
    const auto& e = r.stages[k];
    const bool limit = e.end == "until_ratio";
    os << fmt::format("{:<4} {:<24} {:<26} {:>12} {:>16.6g} {:>12}\n", k + 1, e.name, e.end,
                      (limit ? "<= " : "") + std::to_string(e.steps), e.simulated,
                      (limit ? "<= " : "") + hms(e.wall_seconds));
  }
  return os.str();
}

}  // namespace dlsm
