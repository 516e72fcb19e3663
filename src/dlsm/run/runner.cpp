#include "dlsm/run/runner.hpp"

#include <fmt/format.h>
#include <fmt/os.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "dlsm/core/error.hpp"
#include "dlsm/core/log.hpp"
#include "dlsm/io/vtk.hpp"
#include "dlsm/physics/kernels.hpp"
#include "dlsm/physics/stiffness.hpp"

namespace dlsm {

namespace fs = std::filesystem;
using io::CaseSpec;
using io::Selection;
using io::StageSpec;

Model build_case_model(const CaseSpec& c) {
  Model m = build_model(c.lattice, c.materials, c.bodies, c.joints);
  log::info(
      "model: {} particles, {} continuum bonds in {} slabs ({:.1f} % in lane blocks), {} joint bonds, {} "
      "bodies, {} joints",
      m.particles.size(), m.bonds.size(), m.bonds.slabs.count(),
      m.bonds.size() ? 100.0 * double(m.bonds.slabs.in_blocks()) / double(m.bonds.size()) : 0.0,
      m.joint_mc.size() + m.joint_urd.size(), m.bodies.size(), m.joints.size());
  return m;
}

namespace {

// A monitor resolved to particle indices: one particle (nearest to a point) or an averaged set.
struct Monitor {
  std::string name;
  std::vector<Index> particles;
  Vec3 position = Vec3::Zero();
};

std::vector<Monitor> resolve_monitors(const Model& m, const CaseSpec& c) {
  std::vector<Monitor> out;
  const auto& p = m.particles;
  for (const auto& ms : c.output.monitors) {
    Monitor mon;
    mon.name = ms.name;
    if (ms.at_point) {
      Index best = 0;
      double bd = kInf;
      for (Index i = 0; i < p.n_owned; ++i) {
        const double d2 = (p.x0[static_cast<std::size_t>(i)] - ms.point).squaredNorm();
        if (d2 < bd) {
          bd = d2;
          best = i;
        }
      }
      mon.particles = {best};
      mon.position = p.x0[static_cast<std::size_t>(best)];
    } else {
      mon.particles = io::select(m, ms.selection);
      for (Index i : mon.particles) mon.position += p.x0[static_cast<std::size_t>(i)];
      mon.position /= double(mon.particles.size());
    }
    out.push_back(std::move(mon));
  }
  return out;
}

std::pair<Vec3, Vec3> monitor_values(const Particles& p, const Monitor& mon) {
  Vec3 u = Vec3::Zero(), v = Vec3::Zero();
  for (Index i : mon.particles) {
    u += p.u[static_cast<std::size_t>(i)];
    v += p.v[static_cast<std::size_t>(i)];
  }
  const double n = double(mon.particles.size());
  return {u / n, v / n};
}

// Stage conditions after inheritance: what the stage does not set, it keeps from the previous one.
struct StageState {
  Vec3 gravity = Vec3::Zero();
  TimeFunction gravity_scale;
  Damping damping;
  std::vector<io::FixSpec> fixes;
  std::vector<io::PressureSpec> pressures;
};

Conditions make_conditions(const Model& m, const StageState& s) {
  Conditions c;
  c.gravity = s.gravity;
  c.gravity_scale = s.gravity_scale;
  c.damping = s.damping;
  for (const auto& f : s.fixes)
    c.constraints.push_back({io::select(m, f.selection), f.mask, f.velocity, f.scale});
  for (const auto& pr : s.pressures) {
    PointLoads loads;
    loads.particles = io::select(m, pr.selection);
    Vec3 outward = Vec3::Zero();
    outward[pr.selection.axis] = pr.selection.side;
    // Tributary area: each surface particle carries the area of its lattice cell face.
    const Vec3 f = -pr.value * m.constants.face_area * outward;
    loads.force.assign(loads.particles.size(), f);
    loads.scale = pr.scale;
    c.loads.push_back(std::move(loads));
  }
  return c;
}

void apply_joint_changes(Model& m, const StageSpec& st) {
  if (st.joint_changes.empty()) return;
  for (auto& jt : m.joints) {
    auto it = st.joint_changes.find(jt.name);
    if (it == st.joint_changes.end()) continue;
    const auto& ch = it->second;
    auto& p = jt.props;
    if (ch.kn) p.kn = *ch.kn;
    if (ch.ks) p.ks = *ch.ks;
    if (ch.friction) p.friction_deg = *ch.friction;
    if (ch.cohesion) p.cohesion = *ch.cohesion;
    if (ch.tensile_strength) p.tensile_strength = *ch.tensile_strength;
    if (ch.dilation) p.dilation_deg = *ch.dilation;
    if (ch.dilation_limit) p.dilation_limit = *ch.dilation_limit;
    log::info(
        "stage '{}': joint '{}' now kn = {}, ks = {}, friction = {} deg, cohesion = {}, tensile strength = "
        "{}",
        st.name, jt.name, p.kn, p.ks, p.friction_deg, p.cohesion, p.tensile_strength);
  }
  m.update_joint_laws();
}

void apply_material_changes(Model& m, const StageSpec& st) {
  if (st.material_changes.empty()) return;
  for (auto& mat : m.materials) {
    auto it = st.material_changes.find(mat.name);
    if (it == st.material_changes.end()) continue;
    const auto& ch = it->second;
    if (ch.E) mat.E = *ch.E;
    if (ch.nu) mat.nu = *ch.nu;
    if (ch.density) mat.density = *ch.density;
    if (ch.un_star) mat.un_star = *ch.un_star;
    if (ch.us_star) mat.us_star = *ch.us_star;
  }
  m.update_materials();
}

// Writes a file through a temporary name and a rename, so a crash never leaves half a file.
void write_atomically(const fs::path& file, const std::string& text) {
  const fs::path tmp = file.string() + ".tmp";
  {
    std::ofstream os(tmp, std::ios::binary | std::ios::trunc);
    os << text;
    os.flush();
    if (!os) throw RuntimeError(fmt::format("cannot write '{}': {}", tmp.string(), std::strerror(errno)));
  }
  std::error_code ec;
  fs::rename(tmp, file, ec);
  if (ec)
    throw RuntimeError(
        fmt::format("cannot rename '{}' to '{}': {}", tmp.string(), file.string(), ec.message()));
}

toml::table derived_table(const Model& m, const CaseSpec& c, double dt, double dt_stable) {
  toml::table d;
  d.insert("particles", static_cast<int64_t>(m.particles.size()));
  d.insert("continuum_bonds", static_cast<int64_t>(m.bonds.size()));
  d.insert("bond_slabs", static_cast<int64_t>(m.bonds.slabs.count()));
  d.insert("time_step", dt);
  d.insert("stable_time_step_estimate", dt_stable / c.safety_factor);
  d.insert("lattice_alpha", m.constants.alpha);
  d.insert("particle_volume", m.constants.volume);
  toml::table mats;
  for (const auto& mat : m.materials) {
    const auto k = spring_stiffness(mat.E, mat.nu, m.constants.alpha);
    mats.insert(mat.name,
                toml::table{{"kn", k.kn}, {"ks", k.ks}, {"particle_mass", mat.density * m.constants.volume}});
  }
  d.insert("materials", std::move(mats));
  toml::table bodies;
  for (const auto& b : m.bodies)
    bodies.insert(b.name, toml::table{{"particles", static_cast<int64_t>(b.count)}});
  d.insert("bodies", std::move(bodies));
  if (!m.joints.empty()) {
    d.insert("joint_bonds", static_cast<int64_t>(m.joint_mc.size() + m.joint_urd.size()));
    toml::table jts;
    for (const auto& jt : m.joints)
      jts.insert(jt.name,
                 toml::table{{"triangles", static_cast<int64_t>(jt.triangles)},
                             {"bonds_cut", static_cast<int64_t>(jt.bonds_cut)},
                             {"represented_area", jt.represented_area},
                             {"area_in_model", jt.area_in_model},
                             {"triangles_without_bonds", static_cast<int64_t>(jt.triangles_without_bonds)}});
    d.insert("joints", std::move(jts));
  }
  return d;
}

// Local strain plus the in-situ pre-strain, if any.
std::vector<Sym3> total_strain(const Particles& p) {
  if (p.prestrain.empty()) return p.strain.to_vector();
  std::vector<Sym3> out(p.strain.size());
  for (std::size_t i = 0; i < out.size(); ++i) {
    const Sym3 a = p.strain[i], &b = p.prestrain[i];
    out[i] = {a.xx + b.xx, a.yy + b.yy, a.zz + b.zz, a.yz + b.yz, a.xz + b.xz, a.xy + b.xy};
  }
  return out;
}

class Outputs {
 public:
  // With `resume`, the CSV files keep their rows up to the checkpoint's step and grow from there, and the
  // .pvd series restart from the frames the checkpoint lists.
  Outputs(const fs::path& dir, const CaseSpec& c, const Model& m, std::vector<Monitor> monitors,
          const io::CheckpointHeader* resume)
      : dir_(dir), case_(c), monitors_(std::move(monitors)), pvd_(dir / "particles.pvd") {
    std::string header =
        "step,time,stage,kinetic_energy,strain_energy,unbalanced_ratio,broken_continuum,broken_joint,"
        "sliding_joint";
    for (const auto& mon : monitors_)
      for (const char* f : {"ux", "uy", "uz", "vx", "vy", "vz"}) header += "," + mon.name + "." + f;
    open_csv(history_, dir / "history.csv", header, resume);
    open_csv(broken_, dir / "broken_bonds.csv", "step,time,x,y,z,mode,kind", resume);
    if (c.output.vtk) fs::create_directories(dir / "vtk");
    if (c.output.vtk && !m.joints.empty()) write_joints(m);
    if (resume && !resume->particle_frames.empty()) {
      for (const auto& e : resume->particle_frames) pvd_.add(e.time, e.file);
      for (const auto& e : resume->bond_frames) bonds_pvd_.add(e.time, e.file);
      frame_ = static_cast<int>(resume->particle_frames.size());
    }
  }

  // Opens a CSV for writing; on resume keeps the header and the rows whose first column (step) is not
  // beyond the checkpoint, dropping rows an interrupted run wrote after it.
  static void open_csv(std::ofstream& os, const fs::path& file, const std::string& header,
                       const io::CheckpointHeader* resume) {
    std::string kept = header + "\n";
    if (resume) {
      std::ifstream in(file);
      std::string line;
      std::getline(in, line);
      if (in && line != header)
        throw InputError(
            fmt::format("cannot resume into '{}': its columns differ from this case's", file.string()));
      while (std::getline(in, line))
        if (std::strtoll(line.c_str(), nullptr, 10) <= resume->clock.steps) kept += line + "\n";
    }
    os.open(file, std::ios::trunc);
    os << kept;
    if (!os) throw RuntimeError(fmt::format("cannot write '{}': {}", file.string(), std::strerror(errno)));
  }

  std::vector<io::SeriesEntry> particle_frames() const { return series(pvd_); }
  std::vector<io::SeriesEntry> bond_frames() const { return series(bonds_pvd_); }
  static std::vector<io::SeriesEntry> series(const io::PvdSeries& s) {
    std::vector<io::SeriesEntry> out;
    for (const auto& e : s.entries()) out.push_back({e.time, e.file});
    return out;
  }

  // Joint surfaces as triangles, with the number of bonds each triangle cut (n^TC).
  void write_joints(const Model& m) {
    std::vector<Vec3> pts;
    std::vector<std::array<std::int32_t, 3>> tris;
    std::vector<std::int32_t> joint_id;
    for (std::size_t k = 0; k < m.joints.size(); ++k)
      for (const auto& s : m.joints[k].surfaces)
        for (const auto& t : s.triangles) {
          const auto base = static_cast<std::int32_t>(pts.size());
          pts.insert(pts.end(), {t.a, t.b, t.c});
          tris.push_back({base, base + 1, base + 2});
          joint_id.push_back(static_cast<std::int32_t>(k));
        }
    io::write_triangles_vtu(dir_ / "joints.vtu", pts, tris, {io::int32_array("joint", joint_id)});
  }

  void history_row(const Solver& s, const std::string& stage, const Metrics& mt) {
    const auto& p = s.model().particles;
    history_ << fmt::format("{},{:.10g},{},{:.10g},{:.10g},{:.6g},{},{},{}", s.steps(), s.time(), stage,
                            mt.kinetic_energy, mt.strain_energy, mt.unbalanced_ratio, mt.broken_bonds,
                            mt.broken_joint_bonds, mt.sliding_joint_bonds);
    for (const auto& mon : monitors_) {
      const auto [u, v] = monitor_values(p, mon);
      history_ << fmt::format(",{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g}", u.x(), u.y(), u.z(), v.x(),
                              v.y(), v.z());
    }
    history_ << '\n';
  }

  void broken(const Solver& s) {
    const auto& m = s.model();
    for (const auto& b : s.last_broken()) {
      Index i = 0, j = 0;
      const char* kind = "continuum";
      if (b.kind == BondKind::kContinuum) {
        i = m.bonds.i[b.bond];
        j = m.bonds.j[b.bond];
      } else {
        const auto& g = b.kind == BondKind::kJointMohrCoulomb ? m.joint_mc : m.joint_urd;
        i = g.i[b.bond];
        j = g.j[b.bond];
        kind = "joint";
      }
      const Vec3 x =
          0.5 * (m.particles.x0[static_cast<std::size_t>(i)] + m.particles.x0[static_cast<std::size_t>(j)]);
      broken_ << fmt::format("{},{:.10g},{:.6g},{:.6g},{:.6g},{},{}\n", b.step, b.time, x.x(), x.y(), x.z(),
                             b.tension ? "tension" : "shear", kind);
    }
  }

  void flush() {
    history_.flush();
    broken_.flush();
    if (!history_ || !broken_)
      throw RuntimeError(fmt::format("cannot write histories in '{}' (disk full?)", dir_.string()));
  }

  void snapshot(Solver& s) {
    if (!case_.output.vtk) return;
    auto& m = s.model();
    const auto& p = m.particles;
    const auto stress = s.particle_stress();  // also refreshes the local strains
    std::vector<Vec3> pos(p.x0.size());
    for (std::size_t i = 0; i < pos.size(); ++i) pos[i] = p.x0[i] + p.u[i];
    std::vector<std::int32_t> body(p.body.begin(), p.body.end());
    const std::string name = fmt::format("particles_{:06d}.vtu", frame_++);
    io::write_points_vtu(
        dir_ / "vtk" / name, pos,
        {io::vector_array("displacement", p.u), io::vector_array("velocity", p.v),
         io::tensor_array("stress", stress), io::tensor_array("strain", total_strain(p)),
         io::int32_array("body", body), io::uint8_array("fixed", p.fixed), io::int64_array("id", p.gid)});
    pvd_.add(s.time(), "vtk/" + name);
    if (case_.output.bonds != io::OutputSpec::Bonds::kNone) write_bonds(s, pos, frame_ - 1);
  }

  // Bonds as line cells: kind 0 continuum / 1 joint; state 0 intact, 1 broken, 2 sliding, 3 open;
  // normal force (tension positive) and shear force magnitude.
  void write_bonds(Solver& s, const std::vector<Vec3>& pos, int frame) {
    auto& m = s.model();
    const auto& p = m.particles;
    const bool all = case_.output.bonds == io::OutputSpec::Bonds::kAll;
    std::vector<std::array<std::int32_t, 2>> lines;
    std::vector<std::uint8_t> kind, state;
    std::vector<double> fn, fs;
    std::vector<std::int32_t> joint;
    auto add = [&](Index i, Index j, std::uint8_t k, std::uint8_t st, const Vec3& f, const Vec3& n,
                   std::int32_t jt) {
      lines.push_back({i, j});
      kind.push_back(k);
      state.push_back(st);
      fn.push_back(f.dot(n));  // the force on i points to j (+n) when the bond is in tension
      fs.push_back((f - f.dot(n) * n).norm());
      joint.push_back(jt);
    };
    compute_strain(m.particles, m.bonds);
    for (std::size_t e = 0; e < m.bonds.size(); ++e) {
      const bool broken = m.bonds.state[e] != kIntact;
      if (!all && !broken) continue;
      const auto k = kinematics(p, m.bonds, e);
      const Vec3 f = m.laws[m.bonds.law[e]].respond(k, m.bonds.state[e]).force;
      add(m.bonds.i[e], m.bonds.j[e], 0, broken ? 1 : 0, f, k.n, -1);
    }
    auto add_joints = [&](const JointBonds& g, const auto& laws) {
      for (std::size_t e = 0; e < g.size(); ++e) {
        const auto k = joint_kinematics(p, g, e);
        const auto r = laws[g.law[e]].respond(k, g.state[e]);
        const auto& st = g.state[e];
        const std::uint8_t code = st.open() ? 3 : st.sliding() ? 2 : st.broken() ? 1 : 0;
        add(g.i[e], g.j[e], 1, code, r.force, k.n, g.joint[e]);
      }
    };
    add_joints(m.joint_mc, m.mc_laws);
    add_joints(m.joint_urd, m.urd_laws);
    const std::string name = fmt::format("bonds_{:06d}.vtu", frame);
    io::write_lines_vtu(
        dir_ / "vtk" / name, pos, lines, {},
        {io::uint8_array("kind", kind), io::uint8_array("state", state), io::scalar_array("normal_force", fn),
         io::scalar_array("shear_force", fs), io::int32_array("joint", joint)});
    bonds_pvd_.add(s.time(), "vtk/" + name);
  }

  const std::vector<Monitor>& monitors() const { return monitors_; }

 private:
  fs::path dir_;
  const CaseSpec& case_;
  std::vector<Monitor> monitors_;
  std::ofstream history_, broken_;
  io::PvdSeries pvd_;
  io::PvdSeries bonds_pvd_{dir_ / "bonds.pvd"};
  int frame_ = 0;
};

std::string format_reason(const char* r) {
  return r;
}

}  // namespace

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
  for (const char* key : {"lattice", "materials", "bodies", "joints", "solver"})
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
  return io::parse_case(std::move(input), header.base_dir);
}

void validate_selections(const Model& model, const CaseSpec& c) {
  (void)resolve_monitors(model, c);
  StageState s;
  for (const auto& st : c.stages) {
    if (st.fixes) s.fixes = *st.fixes;
    if (st.pressures) s.pressures = *st.pressures;
    (void)make_conditions(model, s);
  }
}

RunResult run_case(const CaseSpec& c, const RunOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };

  std::optional<io::CheckpointHeader> resume;
  if (opt.resume) resume = io::read_checkpoint_header(*opt.resume);
  std::optional<io::CheckpointHeader> output_resume = resume;  // what the outputs continue from
  if (output_resume && opt.fresh_outputs) {
    output_resume->particle_frames.clear();
    output_resume->bond_frames.clear();
  }

  Model model = build_case_model(c);
  const double dt_stable = stable_time_step(model, c.safety_factor);
  double dt = dt_stable;
  if (c.time_step) {
    if (*c.time_step > dt_stable / c.safety_factor)
      log::warn("solver.time_step = {} exceeds the stable estimate {}; the run may become unstable",
                *c.time_step, dt_stable / c.safety_factor);
    dt = *c.time_step;
  }
  if (!(dt > 0) || !std::isfinite(dt))
    throw InputError("the model has no bonds: no stable time step can be computed");

  // Resolve every selection before anything is written, so bad input stops the run cleanly.
  validate_selections(model, c);
  std::vector<Monitor> monitors = resolve_monitors(model, c);
  if (resume) {
    io::read_checkpoint_state(*opt.resume, model);
    if (resume->clock.stage_index >= static_cast<int>(c.stages.size()))
      throw InputError(fmt::format("checkpoint '{}' is at stage {}, but its case has {} stages",
                                   opt.resume->string(), resume->clock.stage_index + 1, c.stages.size()));
  }

  std::error_code ec;
  fs::create_directories(opt.out_dir, ec);
  if (ec || !fs::is_directory(opt.out_dir))
    throw RuntimeError(fmt::format("cannot create output directory '{}': {}", opt.out_dir.string(),
                                   ec ? ec.message() : "not a directory"));
  {
    toml::table resolved = c.input;
    resolved.insert_or_assign("derived", derived_table(model, c, dt, dt_stable));
    std::ostringstream os;
    os << "# Resolved input of this run: the case file after --set overrides, with derived values.\n"
       << resolved << '\n';
    write_atomically(opt.out_dir / "resolved.toml", os.str());
  }
  log::info("time step {:.4g} s (safety factor {}), results in {}", dt, c.safety_factor,
            opt.out_dir.string());

  Solver solver(model, dt);
  Outputs out(opt.out_dir, c, model, std::move(monitors),
              output_resume && !opt.fresh_outputs ? &*output_resume : nullptr);
  RunResult result{"completed", "", 0, 0, {}, {}};
  nlohmann::json stages_json = nlohmann::json::array();
  StageState state;
  const double blowup = 10.0 * model.diagonal();
  Metrics last{};
  auto last_progress = -1.0;
  const fs::path checkpoint_file = opt.out_dir / "checkpoint.h5";
  std::ostringstream case_text;
  case_text << c.input;

  auto checkpoint = [&](int stage_index, long long stage_step) {
    out.flush();
    io::CheckpointHeader h;
    h.case_text = case_text.str();
    h.base_dir = c.base_dir.string();
    const auto clk = solver.clock();
    h.clock = {stage_index,    stage_step,           clk.steps,        clk.time,
               clk.stage_time, clk.broken_continuum, clk.broken_joint, clk.last_ratio};
    h.particle_frames = out.particle_frames();
    h.bond_frames = out.bond_frames();
    io::write_checkpoint(checkpoint_file, h, model);
    result.checkpoint = checkpoint_file;
  };
  double next_checkpoint_time = opt.checkpoint_every_time > 0 ? opt.checkpoint_every_time : kInf;
  if (resume && opt.checkpoint_every_time > 0)
    next_checkpoint_time =
        (std::floor(resume->clock.time / opt.checkpoint_every_time + 1e-9) + 1) * opt.checkpoint_every_time;

  const std::size_t first_stage = resume ? static_cast<std::size_t>(resume->clock.stage_index) : 0;
  if (!resume || opt.fresh_outputs) {
    if (resume)
      solver.restore({resume->clock.time, 0, resume->clock.steps, resume->clock.broken_continuum,
                      resume->clock.broken_joint, resume->clock.last_ratio});
    out.history_row(solver, c.stages[resume ? static_cast<std::size_t>(resume->clock.stage_index) : 0].name,
                    solver.metrics());
  }
  bool halted = false;  // interrupted or stopped: leave without the stage-end outputs
  for (std::size_t si = 0; si < c.stages.size() && result.status == "completed" && !halted; ++si) {
    const StageSpec& st = c.stages[si];
    if (st.gravity) state.gravity = *st.gravity;
    if (st.gravity_scale) state.gravity_scale = *st.gravity_scale;
    if (st.damping) state.damping = *st.damping;
    if (st.fixes) state.fixes = *st.fixes;
    if (st.pressures) state.pressures = *st.pressures;
    if (static_cast<int>(si) == opt.stop_before_stage && !(resume && si == first_stage)) {
      checkpoint(static_cast<int>(si), 0);
      result.status = "stopped";
      result.message = fmt::format(
          "stopped before stage '{}' at step {} (t = {:.6g} s); checkpoint written. Resume with: "
          "dlsm run --resume {}",
          st.name, solver.steps(), solver.time(), checkpoint_file.string());
      halted = true;
      break;
    }
    apply_material_changes(model, st);
    apply_joint_changes(model, st);
    if (si < first_stage) {
      stages_json.push_back({{"name", st.name}, {"end", "before resume"}});
      continue;
    }
    const bool mid_stage_resume = resume && si == first_stage && resume->clock.stage_step > 0;
    if (st.initial_stress && !mid_stage_resume) {
      apply_initial_stress(model, *st.initial_stress);
      log::info("stage '{}': initial stress applied (displacements restart from zero)", st.name);
    }
    solver.set_conditions(make_conditions(model, state));

    long long planned = -1;
    if (st.steps) planned = *st.steps;
    if (st.duration) {
      const long long by_time = static_cast<long long>(std::ceil(*st.duration / dt - 1e-9));
      planned = planned < 0 ? by_time : std::min(planned, by_time);
    }
    const long long limit = planned >= 0 ? planned : st.max_steps;
    std::string end = planned >= 0
                          ? (st.steps && (!st.duration || planned == *st.steps) ? "steps" : "duration")
                          : "max_steps";
    long long k = 0;
    if (resume && si == first_stage) {
      const auto& rc = resume->clock;
      solver.restore({rc.time, rc.stage_time, rc.steps, rc.broken_continuum, rc.broken_joint, rc.last_ratio});
      k = rc.stage_step;
      log::info("resumed from '{}' at step {} (stage '{}', step {} of it, t = {:.6g} s)",
                opt.resume->string(), rc.steps, st.name, k, rc.time);
    }
    double ratio = 1.0;
    while (k < limit) {
      const bool check =
          ((k + 1) % st.check_every == 0) || ((solver.steps() + 1) % c.output.history_every == 0);
      solver.step(check);
      ++k;
      out.broken(solver);
      if (check) {
        const bool history = solver.steps() % c.output.history_every == 0;
        last = history ? solver.metrics() : solver.quick_metrics();
        ratio = last.unbalanced_ratio;
        if (!last.finite || !(last.max_displacement < blowup)) {
          result.status = "unstable";
          result.message = fmt::format(
              "stage '{}' became unstable at step {} (t = {:.6g} s): {}; outputs up to this step are kept. "
              "Try a smaller solver.safety_factor (now {}) or check the material values",
              st.name, solver.steps(), solver.time(),
              !last.finite
                  ? "non-finite energy (NaN)"
                  : fmt::format("displacement {:.3g} m exceeds 10 x the model size", last.max_displacement),
              c.safety_factor);
          break;
        }
        if (history) out.history_row(solver, st.name, last);
        if (st.until_ratio && ratio < *st.until_ratio) {
          end = "until_ratio";
          break;
        }
      }
      if (c.output.snapshot_every > 0 && solver.steps() % c.output.snapshot_every == 0) out.snapshot(solver);
      if (opt.progress && (elapsed() - last_progress > 0.2)) {
        last_progress = elapsed();
        opt.progress({st.name, int(si), int(c.stages.size()), k, planned, ratio, st.until_ratio.value_or(0.0),
                      solver.time(), elapsed(), false});
      }
      const bool interrupted = opt.stop && opt.stop->load();
      const bool stop_here = opt.stop_after_steps > 0 && solver.steps() >= opt.stop_after_steps;
      if (interrupted || stop_here) {
        checkpoint(static_cast<int>(si), k);
        result.status = interrupted ? "interrupted" : "stopped";
        result.message = fmt::format(
            "{} in stage '{}' at step {} (t = {:.6g} s); checkpoint written. Resume with: dlsm run --resume "
            "{}",
            interrupted ? "interrupted" : "stopped", st.name, solver.steps(), solver.time(),
            checkpoint_file.string());
        halted = true;
        break;
      }
      const bool by_steps =
          opt.checkpoint_every_steps > 0 && solver.steps() % opt.checkpoint_every_steps == 0;
      const bool by_time = solver.time() >= next_checkpoint_time - 1e-12 * dt;
      if ((by_steps || by_time) && k < limit) {
        checkpoint(static_cast<int>(si), k);
        while (next_checkpoint_time <= solver.time() + 1e-12 * dt)
          next_checkpoint_time += opt.checkpoint_every_time;
      }
    }
    if (halted) break;
    if (end == "max_steps")
      log::warn("stage '{}' reached max_steps = {} before the unbalanced ratio fell below {} (now {:.3g})",
                st.name, st.max_steps, st.until_ratio.value_or(0.0), ratio);
    last = solver.metrics();
    out.history_row(solver, st.name, last);
    if (result.status != "unstable") out.snapshot(solver);
    out.flush();
    if (opt.progress)
      opt.progress({st.name, int(si), int(c.stages.size()), k, planned, last.unbalanced_ratio,
                    st.until_ratio.value_or(0.0), solver.time(), elapsed(), true});
    stages_json.push_back({{"name", st.name},
                           {"steps", k},
                           {"end", result.status == "completed" ? end : result.status},
                           {"time", solver.time()},
                           {"unbalanced_ratio", last.unbalanced_ratio}});
  }
  if (halted) {
    out.flush();
    last = solver.metrics();
  }

  result.steps = solver.steps();
  result.time = solver.time();
  nlohmann::json mons = nlohmann::json::object();
  for (const auto& mon : out.monitors()) {
    const auto [u, v] = monitor_values(model.particles, mon);
    result.monitors[mon.name] = {u, v};
    mons[mon.name] = {{"particles", mon.particles.size()},
                      {"position", {mon.position.x(), mon.position.y(), mon.position.z()}},
                      {"ux", u.x()},
                      {"uy", u.y()},
                      {"uz", u.z()},
                      {"vx", v.x()},
                      {"vy", v.y()},
                      {"vz", v.z()},
                      {"u", u.norm()}};
  }
  nlohmann::json summary = {{"title", c.title},
                            {"status", result.status},
                            {"message", result.message},
                            {"particles", model.particles.size()},
                            {"continuum_bonds", model.bonds.size()},
                            {"time_step", dt},
                            {"steps", result.steps},
                            {"time", result.time},
                            {"wall_seconds", elapsed()},
                            {"stages", stages_json},
                            {"monitors", mons},
                            {"global",
                             {{"kinetic_energy", last.kinetic_energy},
                              {"strain_energy", last.strain_energy},
                              {"unbalanced_ratio", last.unbalanced_ratio},
                              {"broken_continuum_bonds", last.broken_bonds},
                              {"broken_joint_bonds", last.broken_joint_bonds},
                              {"sliding_joint_bonds", last.sliding_joint_bonds},
                              {"joint_bonds", model.joint_mc.size() + model.joint_urd.size()},
                              {"max_displacement", last.max_displacement}}},
                            {"state_digest", fmt::format("{:016x}", io::state_digest(model))}};
  // NaN is not JSON: an unstable run reports null for non-finite values.
  write_atomically(opt.out_dir / "summary.json", summary.dump(2) + "\n");
  (void)format_reason;
  return result;
}

}  // namespace dlsm
