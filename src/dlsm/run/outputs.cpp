#include "dlsm/run/outputs.hpp"

#include <fmt/format.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

#include "dlsm/core/atomic_file.hpp"
#include "dlsm/core/error.hpp"
#include "dlsm/core/interrupt.hpp"
#include "dlsm/joints/dfn_io.hpp"
#include "dlsm/kernels/contact_forces.hpp"
#include "dlsm/run/diagnostics.hpp"

namespace dlsm {

namespace fs = std::filesystem;

long long open_csv(std::ofstream& os, const fs::path& file, const std::string& header,
                   const io::CheckpointHeader* resume) {
  std::string kept = header + "\n";
  long long last = -1;
  if (resume) {
    std::ifstream in(file);
    std::string line;
    std::getline(in, line);
    if (in && line != header)
      throw InputError(
          fmt::format("cannot resume into '{}': its columns differ from this case's", file.string()));
    while (std::getline(in, line)) {
      const long long step = std::strtoll(line.c_str(), nullptr, 10);
      if (step > resume->clock.solver.steps) continue;
      kept += line + "\n";
      last = step;
    }
  }
  // Whole, then appended to: a crash while the kept rows are rewritten leaves the old file.
  write_file_atomically(file, kept);
  os.open(file, std::ios::app);
  if (!os) throw RuntimeError(fmt::format("cannot write '{}': {}", file.string(), std::strerror(errno)));
  return last;
}

void write_summary(const fs::path& dir, const nlohmann::json& summary) {
  // NaN is not JSON: an unstable run reports null for non-finite values.
  write_file_atomically(dir / "summary.json", summary.dump(2) + "\n");
}

Outputs::Outputs(const fs::path& dir, const io::CaseSpec& c, const Model& m, std::vector<Monitor> monitors,
                 const io::CheckpointHeader* resume, bool files)
    : dir_(dir),
      case_(c),
      monitors_(std::move(monitors)),
      pvd_(dir / "particles.pvd"),
      bonds_pvd_(dir / "bonds.pvd"),
      contacts_pvd_(dir / "contacts.pvd"),
      files_(files) {
  if (!files_) {  // the frame numbers only (a distributed run's pieces)
    if (resume) frame_ = static_cast<int>(resume->particle_frames.size());
    return;
  }
  std::string header =
      "step,time,stage,kinetic_energy,strain_energy,unbalanced_ratio,broken_continuum,broken_joint,"
      "sliding_joint";
  if (m.contacts.enabled) header += ",contacts,sliding_contacts,max_overlap";
  for (const auto& mon : monitors_)
    for (const char* f : {"ux", "uy", "uz", "vx", "vy", "vz", "fx", "fy", "fz"})
      header += "," + mon.name + "." + f;
  last_row_step_ = open_csv(history_, dir / "history.csv", header, resume);
  open_csv(broken_, dir / "broken_bonds.csv", "step,time,x,y,z,mode,kind", resume);
  if (c.output.vtk) fs::create_directories(dir / "vtk");
  if (c.output.vtk && !m.joints.empty()) write_joints(m);
  if (!c.dfn.empty()) write_dfn(dir, c.dfn.network, c.output.vtk);
  if (resume && !resume->particle_frames.empty()) {
    for (const auto& e : resume->particle_frames) pvd_.add(e.time, e.file);
    for (const auto& e : resume->bond_frames) bonds_pvd_.add(e.time, e.file);
    // Contact frames are written with every particle frame, under the same number.
    if (m.contacts.enabled)
      for (const auto& e : resume->particle_frames) {
        std::string file = e.file;
        if (const auto at = file.find("particles_"); at != std::string::npos)
          file.replace(at, 10, "contacts_");
        contacts_pvd_.add(e.time, file);
      }
    frame_ = static_cast<int>(resume->particle_frames.size());
  }
}

std::vector<io::SeriesEntry> Outputs::series(const io::PvdSeries& s) {
  std::vector<io::SeriesEntry> out;
  for (const auto& e : s.entries()) out.push_back({e.time, e.file});
  return out;
}

// Joint surfaces as triangles, with the joint each belongs to.
void Outputs::write_joints(const Model& m) {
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

void write_dfn(const fs::path& dir, const joints::DfnNetwork& net, bool vtk) {
  write_file_atomically(dir / "dfn.fab", joints::format_fab(net));
  if (!vtk) return;
  std::vector<Vec3> pts;
  std::vector<std::vector<std::int32_t>> polys;
  std::vector<std::int32_t> set;
  std::vector<std::int64_t> id;
  std::vector<double> radius, area;
  for (const auto& f : net.fractures) {
    std::vector<std::int32_t> poly;
    Vec3 twice_area = Vec3::Zero();  // Newell
    for (std::size_t k = 0; k < f.vertices.size(); ++k) {
      poly.push_back(static_cast<std::int32_t>(pts.size()));
      pts.push_back(f.vertices[k]);
      twice_area += f.vertices[k].cross(f.vertices[(k + 1) % f.vertices.size()]);
    }
    polys.push_back(std::move(poly));
    set.push_back(f.set);
    id.push_back(f.id);
    radius.push_back(f.radius);
    area.push_back(0.5 * twice_area.norm());
  }
  io::write_polygons_vtu(
      dir / "dfn.vtu", pts, polys,
      {io::int32_array("set", std::move(set)), io::int64_array("fracture", std::move(id)),
       io::scalar_array("radius", std::move(radius)), io::scalar_array("area", std::move(area))});
}

void Outputs::history_row(const Solver& s, const std::string& stage, const Metrics& mt) {
  if (!files_) return;
  if (s.steps() == last_row_step_) return;
  last_row_step_ = s.steps();
  const auto& p = s.model().particles;
  history_ << fmt::format("{},{:.10g},{},{:.10g},{:.10g},{:.6g},{},{},{}", s.steps(), s.time(), stage,
                          mt.kinetic_energy, mt.strain_energy, mt.unbalanced_ratio, mt.broken_bonds,
                          mt.broken_joint_bonds, mt.sliding_joint_bonds);
  if (s.model().contacts.enabled)
    history_ << fmt::format(",{},{},{:.6g}", mt.contacts, mt.sliding_contacts, mt.max_overlap);
  for (const auto& mon : monitors_) {
    const auto [u, v] = monitor_values(p, mon);
    const Vec3 f = monitor_force(p, mon);
    history_ << fmt::format(",{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g}", u.x(),
                            u.y(), u.z(), v.x(), v.y(), v.z(), f.x(), f.y(), f.z());
  }
  history_ << '\n';
}

void Outputs::broken(const Solver& s) {
  if (!files_) return;
  const auto& m = s.model();
  for (const auto& b : s.last_broken()) {
    Index i = 0, j = 0;
    if (b.group == kContinuumGroup) {
      i = m.bonds.i[b.bond];
      j = m.bonds.j[b.bond];
    } else {
      with_group(m.joint_groups, static_cast<std::size_t>(b.group), [&](const auto& g) {
        i = g.i[b.bond];
        j = g.j[b.bond];
      });
    }
    const Vec3 x =
        0.5 * (m.particles.x0[static_cast<std::size_t>(i)] + m.particles.x0[static_cast<std::size_t>(j)]);
    broken_ << fmt::format("{},{:.10g},{:.6g},{:.6g},{:.6g},{},{}\n", b.step, b.time, x.x(), x.y(), x.z(),
                           b.tension ? "tension" : "shear",
                           b.group == kContinuumGroup ? "continuum" : "joint");
  }
}

void Outputs::flush() {
  if (!files_) return;
  const interrupt::WriteSection section;
  history_.flush();
  broken_.flush();
  if (!history_ || !broken_)
    throw RuntimeError(fmt::format("cannot write histories in '{}' (disk full?)", dir_.string()));
}

void Outputs::partition(int rank, std::vector<std::pair<std::size_t, std::size_t>> owned,
                        std::function<void()> barrier) {
  piece_rank_ = rank;
  pieces_ = std::move(owned);
  barrier_ = std::move(barrier);
  // vtk/ is the writing rank's (its constructor makes it, after taking the directory): every piece is
  // written after a collective of the run that follows it.
}

void Outputs::snapshot(Solver& s) {
  if (!case_.output.vtk || (!files_ && piece_rank_ < 0)) return;
  auto& m = s.model();
  const auto& p = m.particles;
  const auto stress = s.particle_stress();  // also refreshes the local strains
  std::vector<Vec3> pos(p.x0.size());
  for (std::size_t i = 0; i < pos.size(); ++i) pos[i] = p.x0[i] + p.u[i];
  const std::vector<Sym3> strain = total_strain(p);
  const int frame = frame_++;
  // The arrays of the particles [first, last).
  auto part = [](const auto& v, std::size_t first, std::size_t last) {
    using V = std::decay_t<decltype(v)>;
    return V(v.begin() + static_cast<std::ptrdiff_t>(first), v.begin() + static_cast<std::ptrdiff_t>(last));
  };
  auto arrays_of = [&](std::size_t first, std::size_t last) {
    std::vector<std::int32_t> body(p.body.begin() + static_cast<std::ptrdiff_t>(first),
                                   p.body.begin() + static_cast<std::ptrdiff_t>(last));
    return std::vector<io::DataArray>{io::vector_array("displacement", part(p.u, first, last)),
                                      io::vector_array("velocity", part(p.v, first, last)),
                                      io::tensor_array("stress", part(stress, first, last)),
                                      io::tensor_array("strain", part(strain, first, last)),
                                      io::int32_array("body", std::move(body)),
                                      io::uint8_array("fixed", part(p.fixed, first, last)),
                                      io::int64_array("id", part(p.gid, first, last))};
  };
  auto write_particles = [&](const fs::path& file, std::size_t first, std::size_t last) {
    auto arrays = arrays_of(first, last);
    io::write_points_vtu(file, part(pos, first, last), arrays);
    return arrays;
  };
  const std::string base = fmt::format("particles_{:06d}", frame);
  if (piece_rank_ < 0) {
    write_particles(dir_ / "vtk" / (base + ".vtu"), 0, pos.size());
    pvd_.add(s.time(), "vtk/" + base + ".vtu");
  } else {
    const auto [first, last] = pieces_[static_cast<std::size_t>(piece_rank_)];
    std::vector<io::DataArray> arrays;
    if (last > first)
      arrays = write_particles(dir_ / "vtk" / fmt::format("{}_{}.vtu", base, piece_rank_), first, last);
    barrier_();  // every piece is on disk before the index names it
    if (files_) {
      if (arrays.empty()) arrays = arrays_of(0, 0);  // the arrays' description only
      std::vector<std::string> names;
      for (std::size_t r = 0; r < pieces_.size(); ++r)
        if (pieces_[r].second > pieces_[r].first) names.push_back(fmt::format("{}_{}.vtu", base, r));
      io::write_points_pvtu(dir_ / "vtk" / (base + ".pvtu"), names, arrays);
      pvd_.add(s.time(), "vtk/" + base + ".pvtu");
    }
  }
  if (!files_) return;
  if (case_.output.bonds != io::OutputSpec::Bonds::kNone) write_bonds(s, pos, frame);
  if (m.contacts.enabled) write_contacts(s, pos, frame);
}

void Outputs::write_contacts(Solver& s, const std::vector<Vec3>& pos, int frame) {
  const auto& m = s.model();
  const auto& c = m.contacts;
  std::vector<std::array<std::int32_t, 2>> lines;
  std::vector<double> normal, shear;
  std::vector<std::uint8_t> sliding;
  for (std::size_t k = 0; k < c.list.size(); ++k) {
    if (!c.list.state[k].touching()) continue;
    const auto i = static_cast<std::size_t>(c.list.i[k]);
    const auto j = static_cast<std::size_t>(c.list.j[k]);
    const Vec3 d = pos[j] - pos[i];
    const Vec3 n = d.norm() > 0 ? Vec3(d.normalized()) : Vec3(Vec3::UnitX());
    const Vec3 f = contact_force(m.particles, c, k);  // on i: -fn n + shear
    lines.push_back({static_cast<std::int32_t>(i), static_cast<std::int32_t>(j)});
    normal.push_back(-f.dot(n));  // compression positive: a contact only pushes
    shear.push_back((f - f.dot(n) * n).norm());
    sliding.push_back(c.list.state[k].sliding() ? 1 : 0);
  }
  for (const auto& fc : facing_forces(m.particles, c)) {
    lines.push_back({static_cast<std::int32_t>(fc.i), static_cast<std::int32_t>(fc.j)});
    normal.push_back(-fc.force.dot(fc.n));
    shear.push_back((fc.force - fc.force.dot(fc.n) * fc.n).norm());
    sliding.push_back(fc.sliding ? 1 : 0);
  }
  const std::string name = fmt::format("contacts_{:06d}.vtu", frame);
  io::write_lines_vtu(
      dir_ / "vtk" / name, pos, lines, {},
      {io::scalar_array("normal_force", std::move(normal)), io::scalar_array("shear_force", std::move(shear)),
       io::uint8_array("sliding", std::move(sliding))},
      {});
  contacts_pvd_.add(s.time(), "vtk/" + name);
}

void Outputs::write_bonds(Solver& s, const std::vector<Vec3>& pos, int frame) {
  auto f = bond_frame(s.model(), case_.output.bonds == io::OutputSpec::Bonds::kAll);
  std::vector<io::FieldValue> legend;
  for (auto& [text, code] : bond_code_legend()) legend.push_back({std::move(text), code});
  const std::string name = fmt::format("bonds_{:06d}.vtu", frame);
  io::write_lines_vtu(
      dir_ / "vtk" / name, pos, f.lines, {},
      {io::uint8_array("kind", std::move(f.kind)), io::uint8_array("state", std::move(f.state)),
       io::scalar_array("normal_force", std::move(f.normal_force)),
       io::scalar_array("shear_force", std::move(f.shear_force)),
       io::int32_array("joint", std::move(f.joint))},
      legend);
  bonds_pvd_.add(s.time(), "vtk/" + name);
}

}  // namespace dlsm
