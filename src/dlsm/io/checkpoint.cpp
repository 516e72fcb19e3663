#include "dlsm/io/checkpoint.hpp"

#include <fmt/format.h>
#include <hdf5.h>

#include <cerrno>
#include <cstring>
#include <system_error>

#include "dlsm/core/error.hpp"

namespace dlsm::io {

namespace {

// FNV-1a over raw bytes: detects flipped bytes in any restored array.
struct Digest {
  std::uint64_t h = 1469598103934665603ull;
  void add(const void* data, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t k = 0; k < n; ++k) {
      h ^= p[k];
      h *= 1099511628211ull;
    }
  }
  template <class T>
  void add(const std::vector<T>& v) {
    add(v.data(), v.size() * sizeof(T));
  }
};

// Joint state as flat arrays (JointState has padding; store its members separately).
struct JointArrays {
  std::vector<std::uint8_t> flags;
  std::vector<double> us_elastic, us_prev, dilation;
};
JointArrays flatten(const JointBonds& g) {
  JointArrays a;
  for (const auto& s : g.state) {
    a.flags.push_back(s.flags);
    a.us_elastic.insert(a.us_elastic.end(), s.us_elastic.data(), s.us_elastic.data() + 3);
    a.us_prev.insert(a.us_prev.end(), s.us_total_prev.data(), s.us_total_prev.data() + 3);
    a.dilation.push_back(s.dilation);
  }
  return a;
}

std::vector<double> flat3(const std::vector<Vec3>& v) {
  std::vector<double> out(v.size() * 3);
  for (std::size_t i = 0; i < v.size(); ++i)
    for (int c = 0; c < 3; ++c) out[3 * i + static_cast<std::size_t>(c)] = v[i][c];
  return out;
}
// Any indexable sequence of Sym3 (std::vector<Sym3>, SymField) as xx yy zz yz xz xy per tensor.
template <class Tensors>
std::vector<double> flat_sym(const Tensors& v) {
  std::vector<double> out;
  out.reserve(v.size() * 6);
  for (std::size_t i = 0; i < v.size(); ++i) {
    const Sym3 s = v[i];
    out.insert(out.end(), {s.xx, s.yy, s.zz, s.yz, s.xz, s.xy});
  }
  return out;
}

// In-situ pre-strain and joint pre-deformations (empty when no initial stress was applied).
struct Prestress {
  std::vector<double> prestrain, mc_du0, urd_du0;
};
Prestress prestress_of(const Model& m) {
  return {flat_sym(m.particles.prestrain), flat3(m.joint_mc.du0), flat3(m.joint_urd.du0)};
}

std::uint64_t digest_arrays(const std::vector<double>& u, const std::vector<double>& v,
                            const std::vector<double>& minv, const std::vector<std::uint8_t>& bonds,
                            const JointArrays& mc, const JointArrays& urd, const Prestress& pre) {
  Digest d;
  d.add(u);
  d.add(v);
  d.add(minv);
  d.add(bonds);
  d.add(pre.prestrain);
  d.add(pre.mc_du0);
  d.add(pre.urd_du0);
  for (const JointArrays* a : {&mc, &urd}) {
    d.add(a->flags);
    d.add(a->us_elastic);
    d.add(a->us_prev);
    d.add(a->dilation);
  }
  return d.h;
}

// RAII for HDF5 ids.
struct H5Id {
  hid_t id = -1;
  herr_t (*close)(hid_t) = nullptr;
  H5Id(hid_t i, herr_t (*c)(hid_t)) : id(i), close(c) {}
  ~H5Id() {
    if (id >= 0 && close) close(id);
  }
  H5Id(const H5Id&) = delete;
  H5Id& operator=(const H5Id&) = delete;
  operator hid_t() const { return id; }
};

template <class T>
hid_t h5type();
template <>
hid_t h5type<double>() {
  return H5T_NATIVE_DOUBLE;
}
template <>
hid_t h5type<std::uint8_t>() {
  return H5T_NATIVE_UINT8;
}
template <>
hid_t h5type<long long>() {
  return H5T_NATIVE_LLONG;
}
template <>
hid_t h5type<std::uint64_t>() {
  return H5T_NATIVE_UINT64;
}
template <>
hid_t h5type<int>() {
  return H5T_NATIVE_INT;
}

class Writer {
 public:
  explicit Writer(const std::string& path)
      : path_(path), file_(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose) {
    if (file_.id < 0) throw RuntimeError(fmt::format("cannot create checkpoint '{}'", path_));
  }
  template <class T>
  void dataset(const char* name, const std::vector<T>& data) {
    const hsize_t n = data.size();
    H5Id space(H5Screate_simple(1, &n, nullptr), H5Sclose);
    H5Id ds(H5Dcreate2(file_, name, h5type<T>(), space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose);
    if (ds.id < 0 || (n > 0 && H5Dwrite(ds, h5type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()) < 0))
      throw RuntimeError(
          fmt::format("cannot write dataset '{}' of checkpoint '{}' (disk full?)", name, path_));
  }
  template <class T>
  void attribute(const char* name, T value) {
    H5Id space(H5Screate(H5S_SCALAR), H5Sclose);
    H5Id a(H5Acreate2(file_, name, h5type<T>(), space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
    if (a.id < 0 || H5Awrite(a, h5type<T>(), &value) < 0)
      throw RuntimeError(fmt::format("cannot write attribute '{}' of checkpoint '{}'", name, path_));
  }
  void text(const char* name, const std::string& s) {
    std::vector<std::uint8_t> bytes(s.begin(), s.end());
    dataset(name, bytes);
  }
  void close() {
    if (H5Fflush(file_, H5F_SCOPE_GLOBAL) < 0)
      throw RuntimeError(fmt::format("cannot flush checkpoint '{}'", path_));
  }

 private:
  std::string path_;
  H5Id file_;
};

class Reader {
 public:
  explicit Reader(const std::string& path) : path_(path), file_(open(path), H5Fclose) {}
  static hid_t open(const std::string& path) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec))
      throw InputError(fmt::format("checkpoint '{}' does not exist or is not a regular file", path));
    if (H5Fis_hdf5(path.c_str()) <= 0)
      throw InputError(
          fmt::format("checkpoint '{}' is not a readable HDF5 file (truncated or corrupt?)", path));
    const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (f < 0)
      throw InputError(fmt::format("checkpoint '{}' cannot be opened (truncated or corrupt?)", path));
    return f;
  }
  template <class T>
  std::vector<T> dataset(const char* name, std::size_t expected = SIZE_MAX) {
    if (H5Lexists(file_, name, H5P_DEFAULT) <= 0) corrupt(fmt::format("dataset '{}' is missing", name));
    H5Id ds(H5Dopen2(file_, name, H5P_DEFAULT), H5Dclose);
    if (ds.id < 0) corrupt(fmt::format("dataset '{}' cannot be opened", name));
    H5Id space(H5Dget_space(ds), H5Sclose);
    hsize_t n = 0;
    if (H5Sget_simple_extent_ndims(space) != 1 || H5Sget_simple_extent_dims(space, &n, nullptr) != 1)
      corrupt(fmt::format("dataset '{}' has the wrong shape", name));
    if (expected != SIZE_MAX && n != expected)
      corrupt(fmt::format("dataset '{}' has {} values, the model needs {}", name, n, expected));
    if (n > (1ull << 40)) corrupt(fmt::format("dataset '{}' claims {} values", name, n));
    std::vector<T> out(static_cast<std::size_t>(n));
    if (n > 0 && H5Dread(ds, h5type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
      corrupt(fmt::format("dataset '{}' cannot be read", name));
    return out;
  }
  template <class T>
  T attribute(const char* name) {
    if (H5Aexists(file_, name) <= 0) corrupt(fmt::format("attribute '{}' is missing", name));
    H5Id a(H5Aopen(file_, name, H5P_DEFAULT), H5Aclose);
    T value{};
    if (a.id < 0 || H5Aread(a, h5type<T>(), &value) < 0)
      corrupt(fmt::format("attribute '{}' cannot be read", name));
    return value;
  }
  std::string text(const char* name) {
    const auto bytes = dataset<std::uint8_t>(name);
    return std::string(bytes.begin(), bytes.end());
  }
  [[noreturn]] void corrupt(const std::string& what) const {
    throw InputError(fmt::format("checkpoint '{}' is corrupt or incompatible: {}", path_, what));
  }

 private:
  std::string path_;
  H5Id file_;
};

void quiet_hdf5() {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}

void write_series(Writer& w, const char* prefix, const std::vector<SeriesEntry>& s) {
  std::vector<double> times;
  std::string names;
  for (const auto& e : s) {
    times.push_back(e.time);
    names += e.file + '\n';
  }
  w.dataset((std::string(prefix) + "_times").c_str(), times);
  w.text((std::string(prefix) + "_files").c_str(), names);
}

std::vector<SeriesEntry> read_series(Reader& r, const char* prefix) {
  const auto times = r.dataset<double>((std::string(prefix) + "_times").c_str());
  const std::string names = r.text((std::string(prefix) + "_files").c_str());
  std::vector<SeriesEntry> out;
  std::size_t pos = 0;
  for (double t : times) {
    const auto nl = names.find('\n', pos);
    if (nl == std::string::npos) r.corrupt(std::string(prefix) + " series is inconsistent");
    out.push_back({t, names.substr(pos, nl - pos)});
    pos = nl + 1;
  }
  return out;
}

}  // namespace

std::uint64_t state_digest(const Model& m) {
  return digest_arrays(flat3(m.particles.u), flat3(m.particles.v), flat_sym(m.particles.moment_inv),
                       m.bonds.state, flatten(m.joint_mc), flatten(m.joint_urd), prestress_of(m));
}

void write_checkpoint(const std::filesystem::path& file, const CheckpointHeader& h, const Model& m) {
  quiet_hdf5();
  const std::string tmp = file.string() + ".tmp";
  {
    Writer w(tmp);
    const auto u = flat3(m.particles.u), v = flat3(m.particles.v), minv = flat_sym(m.particles.moment_inv);
    const auto mc = flatten(m.joint_mc), urd = flatten(m.joint_urd);
    w.attribute("format_version", kCheckpointVersion);
    w.text("case_text", h.case_text);
    w.text("base_dir", h.base_dir);
    w.attribute("stage_index", h.clock.stage_index);
    w.attribute("stage_step", h.clock.stage_step);
    w.attribute("steps", h.clock.steps);
    w.attribute("time", h.clock.time);
    w.attribute("stage_time", h.clock.stage_time);
    w.attribute("broken_continuum", h.clock.broken_continuum);
    w.attribute("broken_joint", h.clock.broken_joint);
    w.attribute("last_ratio", h.clock.last_ratio);
    w.attribute("particles", static_cast<long long>(m.particles.size()));
    w.dataset("u", u);
    w.dataset("v", v);
    w.dataset("moment_inv", minv);
    w.dataset("bond_state", m.bonds.state);
    w.dataset("mc_flags", mc.flags);
    w.dataset("mc_us_elastic", mc.us_elastic);
    w.dataset("mc_us_prev", mc.us_prev);
    w.dataset("mc_dilation", mc.dilation);
    w.dataset("urd_flags", urd.flags);
    w.dataset("urd_us_elastic", urd.us_elastic);
    w.dataset("urd_us_prev", urd.us_prev);
    w.dataset("urd_dilation", urd.dilation);
    const auto pre = prestress_of(m);
    w.dataset("prestrain", pre.prestrain);
    w.dataset("mc_du0", pre.mc_du0);
    w.dataset("urd_du0", pre.urd_du0);
    write_series(w, "particle_frames", h.particle_frames);
    write_series(w, "bond_frames", h.bond_frames);
    w.attribute("checksum", digest_arrays(u, v, minv, m.bonds.state, mc, urd, pre));
    w.close();
  }
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw RuntimeError(
        fmt::format("cannot rename checkpoint '{}' to '{}': {}", tmp, file.string(), ec.message()));
  }
}

CheckpointHeader read_checkpoint_header(const std::filesystem::path& file) {
  quiet_hdf5();
  Reader r(file.string());
  CheckpointHeader h;
  h.version = r.attribute<int>("format_version");
  if (h.version != kCheckpointVersion)
    r.corrupt(fmt::format("format version {} (this dlsm reads version {})", h.version, kCheckpointVersion));
  h.case_text = r.text("case_text");
  h.base_dir = r.text("base_dir");
  h.clock.stage_index = r.attribute<int>("stage_index");
  h.clock.stage_step = r.attribute<long long>("stage_step");
  h.clock.steps = r.attribute<long long>("steps");
  h.clock.time = r.attribute<double>("time");
  h.clock.stage_time = r.attribute<double>("stage_time");
  h.clock.broken_continuum = r.attribute<std::uint64_t>("broken_continuum");
  h.clock.broken_joint = r.attribute<std::uint64_t>("broken_joint");
  h.clock.last_ratio = r.attribute<double>("last_ratio");
  h.particle_frames = read_series(r, "particle_frames");
  h.bond_frames = read_series(r, "bond_frames");
  if (h.clock.stage_index < 0 || h.clock.stage_step < 0 || h.clock.steps < 0)
    r.corrupt("negative step counters");
  return h;
}

void read_checkpoint_state(const std::filesystem::path& file, Model& m) {
  quiet_hdf5();
  Reader r(file.string());
  const std::size_t n = m.particles.x0.size();
  if (r.attribute<long long>("particles") != static_cast<long long>(n))
    r.corrupt("its particle count does not match the model rebuilt from its case");
  const auto u = r.dataset<double>("u", 3 * n), v = r.dataset<double>("v", 3 * n);
  const auto minv = r.dataset<double>("moment_inv", 6 * n);
  const auto bonds = r.dataset<std::uint8_t>("bond_state", m.bonds.size());
  JointArrays mc, urd;
  mc.flags = r.dataset<std::uint8_t>("mc_flags", m.joint_mc.size());
  mc.us_elastic = r.dataset<double>("mc_us_elastic", 3 * m.joint_mc.size());
  mc.us_prev = r.dataset<double>("mc_us_prev", 3 * m.joint_mc.size());
  mc.dilation = r.dataset<double>("mc_dilation", m.joint_mc.size());
  urd.flags = r.dataset<std::uint8_t>("urd_flags", m.joint_urd.size());
  urd.us_elastic = r.dataset<double>("urd_us_elastic", 3 * m.joint_urd.size());
  urd.us_prev = r.dataset<double>("urd_us_prev", 3 * m.joint_urd.size());
  urd.dilation = r.dataset<double>("urd_dilation", m.joint_urd.size());
  Prestress pre;
  pre.prestrain = r.dataset<double>("prestrain");
  pre.mc_du0 = r.dataset<double>("mc_du0");
  pre.urd_du0 = r.dataset<double>("urd_du0");
  if (!(pre.prestrain.empty() || pre.prestrain.size() == 6 * n) ||
      !(pre.mc_du0.empty() || pre.mc_du0.size() == 3 * m.joint_mc.size()) ||
      !(pre.urd_du0.empty() || pre.urd_du0.size() == 3 * m.joint_urd.size()))
    r.corrupt("its in-situ pre-strain arrays do not match the model");
  if (digest_arrays(u, v, minv, bonds, mc, urd, pre) != r.attribute<std::uint64_t>("checksum"))
    r.corrupt("checksum mismatch (the file was modified or damaged)");
  auto& p = m.particles;
  for (std::size_t i = 0; i < n; ++i) {
    p.u[i] = Vec3(u[3 * i], u[3 * i + 1], u[3 * i + 2]);
    p.v[i] = Vec3(v[3 * i], v[3 * i + 1], v[3 * i + 2]);
    const double* s = &minv[6 * i];
    p.moment_inv.set(i, Sym3{s[0], s[1], s[2], s[3], s[4], s[5]});
  }
  m.bonds.state = bonds;
  auto restore = [](JointBonds& g, const JointArrays& a) {
    for (std::size_t e = 0; e < g.size(); ++e) {
      auto& s = g.state[e];
      s.flags = a.flags[e];
      s.us_elastic = Vec3(a.us_elastic[3 * e], a.us_elastic[3 * e + 1], a.us_elastic[3 * e + 2]);
      s.us_total_prev = Vec3(a.us_prev[3 * e], a.us_prev[3 * e + 1], a.us_prev[3 * e + 2]);
      s.dilation = a.dilation[e];
    }
  };
  restore(m.joint_mc, mc);
  restore(m.joint_urd, urd);
  p.prestrain.clear();
  for (std::size_t i = 0; i < pre.prestrain.size() / 6; ++i) {
    const double* s = &pre.prestrain[6 * i];
    p.prestrain.push_back(Sym3{s[0], s[1], s[2], s[3], s[4], s[5]});
  }
  auto restore3 = [](std::vector<Vec3>& out, const std::vector<double>& a) {
    out.clear();
    for (std::size_t e = 0; e < a.size() / 3; ++e) out.emplace_back(a[3 * e], a[3 * e + 1], a[3 * e + 2]);
  };
  restore3(m.joint_mc.du0, pre.mc_du0);
  restore3(m.joint_urd.du0, pre.urd_du0);
}

}  // namespace dlsm::io
