#include "dlsm/io/checkpoint.hpp"

#include <fmt/format.h>
#include <hdf5.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <exception>
#include <functional>
#include <system_error>
#include <tuple>
#include <type_traits>
#include <variant>

#include "dlsm/core/atomic_file.hpp"
#include "dlsm/core/error.hpp"
#include "dlsm/core/interrupt.hpp"
#include "dlsm/core/ranks.hpp"
#include "dlsm/model/moments.hpp"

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
Vec3 vec3_at(const std::vector<double>& a, std::size_t i) {
  return {a[3 * i], a[3 * i + 1], a[3 * i + 2]};
}
Sym3 sym_at(const std::vector<double>& a, std::size_t i) {
  const double* s = &a[6 * i];
  return {s[0], s[1], s[2], s[3], s[4], s[5]};
}

// One dataset of the dynamic state: its name, values and the number of values the model needs (`size`; a
// dataset that may also be empty, such as an in-situ pre-strain never applied, has `or_empty`).
struct Dataset {
  std::string name;
  std::variant<std::vector<double>, std::vector<std::uint8_t>> values;
  std::size_t size = 0;
  bool or_empty = false;
  bool any_size = false;  // a list whose length is part of the state (the contacts)
  // Whose rows its values are, width values each (a checkpoint written by every rank writes each rank's
  // rows, OwnedRows): kNoRows (written whole by rank 0), kParticleRows, kBondRows or joint group k >= 0.
  int rows = kNoRows;
  std::size_t width = 1;
  static constexpr int kNoRows = -3, kParticleRows = -2, kBondRows = -1;
};

template <class T>
Dataset dataset(std::string name, std::vector<T> values, std::size_t size, bool or_empty = false) {
  return {std::move(name), std::move(values), size, or_empty};
}

// The same, of `rows` (Dataset::rows) with `width` values per row.
template <class T>
Dataset row_dataset(std::string name, std::vector<T> values, int rows, std::size_t count, std::size_t width,
                    bool or_empty = false) {
  Dataset d{std::move(name), std::move(values), count * width, or_empty};
  d.rows = rows;
  d.width = width;
  return d;
}

// The values of one State member over the bonds of a group: uint8_t as bytes, double and Vec3 as doubles.
template <class States, class Member>
Dataset state_member(std::string name, const States& state, Member member, int rows) {
  using T = std::decay_t<decltype(state.front().*member)>;
  const std::size_t n = state.size();
  if constexpr (std::is_same_v<T, std::uint8_t>) {
    std::vector<std::uint8_t> out(n);
    for (std::size_t e = 0; e < n; ++e) out[e] = state[e].*member;
    return row_dataset(std::move(name), std::move(out), rows, n, 1);
  } else if constexpr (std::is_same_v<T, double>) {
    std::vector<double> out(n);
    for (std::size_t e = 0; e < n; ++e) out[e] = state[e].*member;
    return row_dataset(std::move(name), std::move(out), rows, n, 1);
  } else {
    static_assert(std::is_same_v<T, Vec3>, "a State member must be uint8_t, double or Vec3");
    std::vector<double> out(3 * n);
    for (std::size_t e = 0; e < n; ++e)
      for (int c = 0; c < 3; ++c) out[3 * e + static_cast<std::size_t>(c)] = (state[e].*member)[c];
    return row_dataset(std::move(name), std::move(out), rows, n, 3);
  }
}

template <class States, class Member>
void restore_member(const Dataset& d, States& state, Member member) {
  using T = std::decay_t<decltype(state.front().*member)>;
  if constexpr (std::is_same_v<T, std::uint8_t>) {
    const auto& v = std::get<std::vector<std::uint8_t>>(d.values);
    for (std::size_t e = 0; e < state.size(); ++e) state[e].*member = v[e];
  } else if constexpr (std::is_same_v<T, double>) {
    const auto& v = std::get<std::vector<double>>(d.values);
    for (std::size_t e = 0; e < state.size(); ++e) state[e].*member = v[e];
  } else {
    const auto& v = std::get<std::vector<double>>(d.values);
    for (std::size_t e = 0; e < state.size(); ++e) state[e].*member = vec3_at(v, e);
  }
}

// With contacts: the bonds' released flags, then the touching contacts (pairs, shear force, flags) and the
// largest overlap seen. Pairs that do not touch carry no history, and which ones the Verlet list holds does
// not change a result (model/contacts.hpp): the list is rebuilt at the first step after a restore.
void add_contact_sets(const Model& m, std::vector<Dataset>& out) {
  const auto& c = m.contacts;
  if (!c.enabled) return;
  out.push_back(dataset("bond_released", m.bonds.released, m.bonds.size()));
  for_each_group(m.joint_groups, [&](const auto& g) {
    using Law = typename std::decay_t<decltype(g)>::Law;
    out.push_back(dataset(std::string(Law::kName) + "_released", g.released, g.size()));
  });
  std::vector<double> pairs, shear, rest;
  std::vector<std::uint8_t> flags;
  for (std::size_t k = 0; k < c.list.size(); ++k) {
    if (c.list.state[k].flags == 0 && c.list.state[k].shear == Vec3::Zero()) continue;
    pairs.push_back(static_cast<double>(c.list.i[k]));
    pairs.push_back(static_cast<double>(c.list.j[k]));
    for (int a = 0; a < 3; ++a) shear.push_back(c.list.state[k].shear[a]);
    flags.push_back(c.list.state[k].flags);
    rest.push_back(c.list.state[k].rest);
  }
  const auto any = [&](const char* name, auto values) {
    Dataset d = dataset(name, std::move(values), 0);
    d.any_size = true;
    out.push_back(std::move(d));
  };
  any("contact_pairs", std::move(pairs));
  any("contact_shear", std::move(shear));
  any("contact_flags", std::move(flags));
  any("contact_rest", std::move(rest));
  out.push_back(dataset("contact_max_overlap",
                        std::vector<double>{c.max_overlap, c.max_push, c.max_centre_overlap}, 3));
  if (c.facing.any()) {
    const std::size_t n = m.particles.x0.size();
    std::vector<double> fs(3 * n), fr(n);
    std::vector<std::uint8_t> ff(n);
    for (std::size_t i = 0; i < n; ++i) {
      for (int a = 0; a < 3; ++a) fs[3 * i + static_cast<std::size_t>(a)] = c.facing.state[i].shear[a];
      ff[i] = c.facing.state[i].flags;
      fr[i] = c.facing.state[i].rest;
    }
    out.push_back(dataset("facing_shear", std::move(fs), 3 * n));
    out.push_back(dataset("facing_flags", std::move(ff), n));
    out.push_back(dataset("facing_rest", std::move(fr), n));
  }
}

// Restores what add_contact_sets wrote, from d[k...]; throws for a list that does not fit the model.
void restore_contact_sets(const std::vector<Dataset>& d, std::size_t& k, Model& m,
                          const std::function<void(const std::string&)>& corrupt) {
  auto& c = m.contacts;
  if (!c.enabled) return;
  m.bonds.released = std::get<std::vector<std::uint8_t>>(d[k++].values);
  for_each_group(m.joint_groups,
                 [&](auto& g) { g.released = std::get<std::vector<std::uint8_t>>(d[k++].values); });
  const auto& pairs = std::get<std::vector<double>>(d[k++].values);
  const auto& shear = std::get<std::vector<double>>(d[k++].values);
  const auto& flags = std::get<std::vector<std::uint8_t>>(d[k++].values);
  const auto& rest = std::get<std::vector<double>>(d[k++].values);
  const std::size_t count = flags.size();
  if (pairs.size() != 2 * count || shear.size() != 3 * count || rest.size() != count)
    corrupt(fmt::format("its contact datasets disagree ({} pairs, {} shear values, {} flags)",
                        pairs.size() / 2, shear.size() / 3, count));
  c.list.clear();
  const double n = static_cast<double>(m.particles.x0.size());
  for (std::size_t e = 0; e < count; ++e) {
    const double i = pairs[2 * e], j = pairs[2 * e + 1];
    const bool ordered = e == 0 || pairs[2 * e - 2] < i || (pairs[2 * e - 2] == i && pairs[2 * e - 1] < j);
    if (!(i >= 0 && i < j && j < n && i == std::floor(i) && j == std::floor(j)) || !ordered)
      corrupt(fmt::format("contact {} joins particles {} and {} (expected 0 <= i < j < {}, in order)", e, i,
                          j, n));
    c.list.i.push_back(static_cast<Index>(i));
    c.list.j.push_back(static_cast<Index>(j));
    c.list.property.push_back(0);  // set again by the rebuild
    c.list.state.push_back(ContactState{vec3_at(shear, e), flags[e], rest[e]});
  }
  const auto& max_overlap = std::get<std::vector<double>>(d[k++].values);
  c.max_overlap = max_overlap.at(0);
  c.max_push = max_overlap.at(1);
  c.max_centre_overlap = max_overlap.at(2);
  if (c.facing.any()) {
    const auto& fs = std::get<std::vector<double>>(d[k++].values);
    const auto& ff = std::get<std::vector<std::uint8_t>>(d[k++].values);
    const auto& fr = std::get<std::vector<double>>(d[k++].values);
    for (std::size_t i = 0; i < ff.size(); ++i)
      c.facing.state[i] = ContactState{vec3_at(fs, i), ff[i], fr[i]};
  }
  c.rebuild_needed = true;
}

// Every dynamic state array of the model, in a fixed order: particles, continuum bonds, in-situ pre-strain,
// then per joint group (JointLaws order) its pre-deformation and every member its law's State lists.
std::vector<Dataset> gather(const Model& m) {
  const auto& p = m.particles;
  const std::size_t n = p.x0.size();
  std::vector<Dataset> out;
  constexpr int kP = Dataset::kParticleRows;
  out.push_back(row_dataset("u", flat3(p.u), kP, n, 3));
  out.push_back(row_dataset("v", flat3(p.v), kP, n, 3));
  out.push_back(row_dataset("moment_inv", flat_sym(p.moment_inv), kP, n, 6));
  out.push_back(row_dataset("bond_state", m.bonds.state, Dataset::kBondRows, m.bonds.size(), 1));
  out.push_back(row_dataset("prestrain", flat_sym(p.prestrain), kP, n, 6, true));
  int group = 0;
  for_each_group(m.joint_groups, [&](const auto& g) {
    using Law = typename std::decay_t<decltype(g)>::Law;
    const std::string law(Law::kName);
    out.push_back(row_dataset(law + "_du0", flat3(g.du0), group, g.size(), 3, true));
    std::apply(
        [&](const auto&... f) {
          (out.push_back(state_member(law + "_" + f.name, g.state, f.member, group)), ...);
        },
        Law::State::fields());
    ++group;
  });
  add_contact_sets(m, out);
  return out;
}

// Puts the datasets (in gather() order, sizes checked) back into the model.
void scatter(const std::vector<Dataset>& d, Model& m,
             const std::function<void(const std::string&)>& corrupt) {
  auto& p = m.particles;
  const std::size_t n = p.x0.size();
  std::size_t k = 0;
  const auto& u = std::get<std::vector<double>>(d[k++].values);
  const auto& v = std::get<std::vector<double>>(d[k++].values);
  const auto& minv = std::get<std::vector<double>>(d[k++].values);
  for (std::size_t i = 0; i < n; ++i) {
    p.u[i] = vec3_at(u, i);
    p.v[i] = vec3_at(v, i);
    p.moment_inv.set(i, sym_at(minv, i));
  }
  update_moment_bulk(p);
  m.bonds.state = std::get<std::vector<std::uint8_t>>(d[k++].values);
  const auto& pre = std::get<std::vector<double>>(d[k++].values);
  p.prestrain.clear();
  for (std::size_t i = 0; i < pre.size() / 6; ++i) p.prestrain.push_back(sym_at(pre, i));
  for_each_group(m.joint_groups, [&](auto& g) {
    using Law = typename std::decay_t<decltype(g)>::Law;
    const auto& du0 = std::get<std::vector<double>>(d[k++].values);
    g.du0.clear();
    for (std::size_t e = 0; e < du0.size() / 3; ++e) g.du0.push_back(vec3_at(du0, e));
    std::apply([&](const auto&... f) { (restore_member(d[k++], g.state, f.member), ...); },
               Law::State::fields());
  });
  restore_contact_sets(d, k, m, corrupt);
}

std::uint64_t digest(const std::vector<Dataset>& sets) {
  Digest h;
  for (const auto& s : sets) std::visit([&](const auto& v) { h.add(v); }, s.values);
  return h.h;
}

// The datasets' part of a version 4 checksum: every dataset cut into blocks of kHashBlock values, each block
// hashed on its own (FNV-1a of its bytes), then the value count and the block hashes of every dataset in
// order. The blocks are independent, so threads and ranks hash them in parallel (a rank the blocks that
// start in its rows) and the result does not depend on how many did. Version 3 hashed all bytes in one
// sequence (digest()), which one thread of one rank must do.
inline constexpr std::size_t kHashBlock = std::size_t{1} << 16;

// The number of values a dataset holds (0 for a pre-strain never applied, whatever d.size says).
std::size_t value_count(const Dataset& d) {
  return std::visit([](const auto& v) { return v.size(); }, d.values);
}

std::size_t block_count(const Dataset& d) {
  return (value_count(d) + kHashBlock - 1) / kHashBlock;
}

// The hashes of blocks [b0, b1) of d into out[b0, b1).
void hash_blocks(const Dataset& d, std::size_t b0, std::size_t b1, std::uint64_t* out) {
  std::visit(
      [&](const auto& v) {
        const auto nb = static_cast<std::ptrdiff_t>(b1 - b0);
#pragma omp parallel for schedule(static) if (nb > 1)
        for (std::ptrdiff_t k = 0; k < nb; ++k) {
          const std::size_t b = b0 + static_cast<std::size_t>(k);
          const std::size_t first = b * kHashBlock, count = std::min(kHashBlock, v.size() - first);
          Digest h;
          h.add(v.data() + first, count * sizeof(v[0]));
          out[b] = h.h;
        }
      },
      d.values);
}

// Combines the block hashes of every dataset (blocks[k]: dataset k's, all of them).
std::uint64_t block_digest(const std::vector<Dataset>& sets,
                           const std::vector<std::vector<std::uint64_t>>& blocks) {
  Digest h;
  for (std::size_t k = 0; k < sets.size(); ++k) {
    const std::uint64_t n = value_count(sets[k]);
    h.add(&n, sizeof n);
    h.add(blocks[k]);
  }
  return h.h;
}

// Every dataset's block hashes, on this process.
std::vector<std::vector<std::uint64_t>> all_block_hashes(const std::vector<Dataset>& sets) {
  std::vector<std::vector<std::uint64_t>> blocks;
  for (const auto& d : sets) {
    blocks.emplace_back(block_count(d));
    hash_blocks(d, 0, blocks.back().size(), blocks.back().data());
  }
  return blocks;
}

// The checksum of a file: its header (case, clock, series, run id) and its datasets' digest (block_digest
// for version 4, digest for version 3), so that a damaged byte anywhere in what is read back is found.
std::uint64_t checksum(const CheckpointHeader& hd, std::uint64_t data) {
  Digest h;
  auto add_text = [&](const std::string& t) {
    const std::uint64_t n = t.size();
    h.add(&n, sizeof n);
    h.add(t.data(), t.size());
  };
  add_text(hd.case_text);
  add_text(hd.base_dir);
  const auto& c = hd.clock;
  for (const double v : {c.solver.time, c.solver.stage_time, c.solver.last_ratio}) h.add(&v, sizeof v);
  for (const std::uint64_t v :
       {std::uint64_t(c.stage_index), std::uint64_t(c.stage_step), std::uint64_t(c.solver.steps),
        c.solver.broken_continuum, c.solver.broken_joint, hd.run_id})
    h.add(&v, sizeof v);
  for (const auto* series : {&hd.particle_frames, &hd.bond_frames})
    for (const auto& e : *series) {
      h.add(&e.time, sizeof e.time);
      add_text(e.file);
    }
  h.add(&data, sizeof data);
  return h.h;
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
  // A new file, or (append) the file the ranks' rows were written into.
  explicit Writer(const std::string& path, bool append = false)
      : path_(path),
        file_(append ? H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT)
                     : H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT),
              H5Fclose) {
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
  bool has(const char* name) { return H5Lexists(file_, name, H5P_DEFAULT) > 0; }
  bool has_attribute(const char* name) { return H5Aexists(file_, name) > 0; }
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
  return digest(gather(m));
}

namespace {

// The header, the scalars and every dataset of `sets` that `written` does not mark (all of them in a file
// written by one rank), then the checksum of the whole.
void write_whole(Writer& w, const CheckpointHeader& h, const Model& m, const std::vector<Dataset>& sets,
                 const std::vector<bool>& written, int ranks_writing, std::uint64_t data_digest) {
  w.attribute("format_version", kCheckpointVersion);
  w.text("case_text", h.case_text);
  w.text("base_dir", h.base_dir);
  w.attribute("stage_index", h.clock.stage_index);
  w.attribute("stage_step", h.clock.stage_step);
  w.attribute("steps", static_cast<long long>(h.clock.solver.steps));
  w.attribute("time", h.clock.solver.time);
  w.attribute("stage_time", h.clock.solver.stage_time);
  w.attribute("broken_continuum", h.clock.solver.broken_continuum);
  w.attribute("broken_joint", h.clock.solver.broken_joint);
  w.attribute("last_ratio", h.clock.solver.last_ratio);
  w.attribute("particles", static_cast<long long>(m.particles.size()));
  w.attribute("run_id", h.run_id);
  w.attribute("surface_correction", static_cast<int>(m.lattice.surface_correction));
  w.attribute("written_by_ranks", ranks_writing);  // information only (not read back, not in the checksum)
  // A dataset of no values (the groups of joint laws no joint uses) is not written: a checkpoint holds what
  // its model needs, the same whatever laws JointLaws lists (read_checkpoint_state accepts their absence).
  for (std::size_t k = 0; k < sets.size(); ++k) {
    const auto& d = sets[k];
    if (!written[k] && (d.size > 0 || d.any_size))
      std::visit([&](const auto& v) { w.dataset(d.name.c_str(), v); }, d.values);
  }
  write_series(w, "particle_frames", h.particle_frames);
  write_series(w, "bond_frames", h.bond_frames);
  w.attribute("checksum", checksum(h, data_digest));
  w.close();
}

#ifdef DLSM_HDF5_PARALLEL
// Written row by row by every rank: a dataset of rows that the model fills (not an in-situ pre-strain never
// applied, which is empty).
bool by_rows(const Dataset& d) {
  return d.rows != Dataset::kNoRows && d.size > 0 && value_count(d) == d.size;
}

// The rows of dataset d (Dataset::rows) that `mine` holds.
std::pair<std::size_t, std::size_t> rows_of(const Dataset& d, const OwnedRows& mine) {
  if (d.rows == Dataset::kParticleRows) return {mine.particles.first, mine.particles.last};
  if (d.rows == Dataset::kBondRows) return mine.bonds;
  return mine.joint.at(static_cast<std::size_t>(d.rows));
}

// Every dataset's block hashes (block_digest) on every rank of the group: each rank hashes the blocks that
// start in its rows of the datasets written by rows, rank 0 the other datasets' blocks.
std::vector<std::vector<std::uint64_t>> shared_block_hashes(const std::vector<Dataset>& sets,
                                                            const RankRows& r) {
  const int me = ranks::rank(r.group);
  std::vector<std::vector<std::uint64_t>> blocks;
  for (const auto& d : sets) {
    const std::size_t nb = block_count(d);
    blocks.emplace_back(nb, 0);
    std::vector<std::size_t> first, count;
    for (std::size_t k = 0; k < r.all.size(); ++k) {
      std::size_t b0 = 0, b1 = k == 0 ? nb : 0;
      if (by_rows(d)) {
        const auto [lo, hi] = rows_of(d, r.all[k]);
        b0 = std::min(nb, (lo * d.width + kHashBlock - 1) / kHashBlock);
        b1 = std::max(b0, std::min(nb, (hi * d.width + kHashBlock - 1) / kHashBlock));
      }
      first.push_back(b0);
      count.push_back(b1 - b0);
      if (static_cast<int>(k) == me) hash_blocks(d, b0, b1, blocks.back().data());
    }
    if (nb > 0) ranks::all_gather_blocks(blocks.back().data(), sizeof(std::uint64_t), first, count, r.group);
  }
  return blocks;
}

// Every rank creates the row datasets of `sets` in a new file `path` and writes its own rows of each, all of
// it collectively (MPI-IO). Returns the first error, empty if none; every rank makes the same calls in the
// same order whatever happens, and a dataset that one rank could not create is written by none.
std::string write_rows(const std::string& path, const std::vector<Dataset>& sets, const OwnedRows& mine,
                       ranks::Group group) {
  std::string error;
  const auto fail = [&](std::string what) {
    if (error.empty()) error = std::move(what);
  };
  H5Id fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  const auto* comm = static_cast<const MPI_Comm*>(ranks::communicator(group));
  if (comm == nullptr || H5Pset_fapl_mpio(fapl, *comm, MPI_INFO_NULL) < 0)
    return fmt::format("cannot open checkpoint '{}' for parallel writing (MPI-IO)", path);
  H5Id file(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl), H5Fclose);
  if (file.id < 0) fail(fmt::format("cannot create checkpoint '{}'", path));
  // Every value is written by one rank: HDF5 need not fill the datasets first.
  H5Id dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  H5Pset_fill_time(dcpl, H5D_FILL_TIME_NEVER);
  // Collective writes: MPI-IO gathers the ranks' rows into large contiguous writes (0.41 s against 0.58 s for
  // independent writes of 210 MB from 2 ranks here, docs/PERFORMANCE.md).
  H5Id collective(H5Pcreate(H5P_DATASET_XFER), H5Pclose);
  H5Pset_dxpl_mpio(collective, H5FD_MPIO_COLLECTIVE);
  for (const auto& d : sets) {
    if (!by_rows(d)) continue;
    const auto rows = rows_of(d, mine);
    std::visit(
        [&](const auto& v) {
          using T = typename std::decay_t<decltype(v)>::value_type;
          const hsize_t n = v.size();
          H5Id space(H5Screate_simple(1, &n, nullptr), H5Sclose);
          H5Id ds(H5Dcreate2(file, d.name.c_str(), h5type<T>(), space, H5P_DEFAULT, dcpl, H5P_DEFAULT),
                  H5Dclose);
          const hsize_t start = rows.first * d.width, count = (rows.second - rows.first) * d.width;
          // Agreed before the collective write, so that no rank waits in it for one that cannot join.
          if (ranks::any(ds.id < 0 || start + count > n, group))
            return fail(fmt::format("cannot create dataset '{}' of checkpoint '{}'", d.name, path));
          // A rank without rows of this dataset joins with an empty selection.
          const hsize_t memory_count = count > 0 ? count : 1;
          H5Id memory(H5Screate_simple(1, &memory_count, nullptr), H5Sclose);
          const bool selected =
              count > 0 ? H5Sselect_hyperslab(space, H5S_SELECT_SET, &start, nullptr, &count, nullptr) >= 0
                        : H5Sselect_none(space) >= 0 && H5Sselect_none(memory) >= 0;
          if (!selected || H5Dwrite(ds, h5type<T>(), memory, space, collective, v.data() + start) < 0)
            fail(fmt::format("cannot write dataset '{}' of checkpoint '{}' (disk full?)", d.name, path));
        },
        d.values);
  }
  return error;
}

#endif

}  // namespace

bool parallel_checkpoints() {
#ifdef DLSM_HDF5_PARALLEL
  return true;
#else
  return false;
#endif
}

void write_checkpoint(const std::filesystem::path& file, const CheckpointHeader& h, const Model& m,
                      const RankRows* mine) {
  quiet_hdf5();
  const interrupt::WriteSection section;  // an abort by signal waits for the checkpoint to be complete
  const std::filesystem::path tmp = temporary_name(file);
  const auto sets = gather(m);
  if (mine == nullptr) {
    try {
      Writer w(tmp.string());
      write_whole(w, h, m, sets, std::vector<bool>(sets.size(), false), 1,
                  block_digest(sets, all_block_hashes(sets)));
    } catch (...) {
      discard_temporary(file);
      throw;
    }
    commit_written_file(file);
    return;
  }
#ifdef DLSM_HDF5_PARALLEL
  // Every rank its rows of the large arrays; then rank 0 the rest (the header, the scalars, the lists that
  // are not rows) and the checksum, which it computes from its copy of the whole synchronized state. Each
  // part is a collective: a failure on any rank is every rank's error (reported once, the same exit code).
  const ranks::Group group = mine->group;
  const bool root = ranks::rank(group) == 0;
  DLSM_CHECK(mine->all.size() == static_cast<std::size_t>(ranks::size(group)),
             "write_checkpoint: one OwnedRows per rank of the group");
  const OwnedRows& own = mine->all[static_cast<std::size_t>(ranks::rank(group))];
  const std::uint64_t data_digest = block_digest(sets, shared_block_hashes(sets, *mine));
  try {
    ranks::collective(
        [&] {
          if (const std::string e = write_rows(tmp.string(), sets, own, group); !e.empty())
            throw RuntimeError(e);
        },
        group);
    ranks::collective(
        [&] {
          if (!root) return;
          std::vector<bool> written;
          for (const auto& d : sets) written.push_back(by_rows(d));
          Writer w(tmp.string(), true);
          write_whole(w, h, m, sets, written, ranks::size(group), data_digest);
        },
        group);
  } catch (...) {
    if (root) discard_temporary(file);
    throw;
  }
  ranks::collective(
      [&] {
        if (root) commit_written_file(file);
      },
      group);
#else
  throw RuntimeError(
      fmt::format("checkpoint '{}': this dlsm is built without parallel HDF5, so one rank "
                  "writes the checkpoint (write_checkpoint without rows)",
                  file.string()));
#endif
}

CheckpointHeader read_checkpoint_header(const std::filesystem::path& file) {
  quiet_hdf5();
  Reader r(file.string());
  CheckpointHeader h;
  h.version = r.attribute<int>("format_version");
  if (h.version != kCheckpointVersion && h.version != kSequentialChecksumVersion)
    r.corrupt(
        fmt::format("format version {} (this dlsm reads versions 3 and {})", h.version, kCheckpointVersion));
  h.case_text = r.text("case_text");
  h.base_dir = r.text("base_dir");
  h.clock.stage_index = r.attribute<int>("stage_index");
  h.clock.stage_step = r.attribute<long long>("stage_step");
  h.clock.solver.steps = r.attribute<long long>("steps");
  h.clock.solver.time = r.attribute<double>("time");
  h.clock.solver.stage_time = r.attribute<double>("stage_time");
  h.clock.solver.broken_continuum = r.attribute<std::uint64_t>("broken_continuum");
  h.clock.solver.broken_joint = r.attribute<std::uint64_t>("broken_joint");
  h.clock.solver.last_ratio = r.attribute<double>("last_ratio");
  h.particle_frames = read_series(r, "particle_frames");
  h.bond_frames = read_series(r, "bond_frames");
  h.run_id = r.attribute<std::uint64_t>("run_id");
  h.surface_correction = r.has_attribute("surface_correction") && r.attribute<int>("surface_correction") != 0;
  if (h.clock.stage_index < 0 || h.clock.stage_step < 0 || h.clock.solver.steps < 0)
    r.corrupt("negative step counters");
  return h;
}

void read_checkpoint_state(const std::filesystem::path& file, Model& m) {
  const CheckpointHeader header = read_checkpoint_header(file);
  Reader r(file.string());
  if (r.attribute<long long>("particles") != static_cast<long long>(m.particles.x0.size()))
    r.corrupt("its particle count does not match the model rebuilt from its case");
  if (header.surface_correction != m.lattice.surface_correction)
    throw InputError(fmt::format(
        "checkpoint '{}' was written with lattice.surface_correction = {} (a checkpoint without that "
        "attribute "
        "predates the correction), the model to restore it into has {}: expected the checkpoint's setting (a "
        "resumed run takes it from the checkpoint, resume_case)",
        file.string(), header.surface_correction, m.lattice.surface_correction));
  auto sets = gather(m);  // names, types and sizes the model needs
  for (auto& d : sets) {
    // A dataset the model needs no value of (the group of a joint law that no joint uses) is not written, and
    // may be present in older checkpoints; empty, it adds nothing to the checksum either way.
    if (d.size == 0 && !d.any_size && !r.has(d.name.c_str())) continue;
    std::visit(
        [&](auto& v) {
          using T = typename std::decay_t<decltype(v)>::value_type;
          v = r.dataset<T>(d.name.c_str(), d.or_empty || d.any_size ? SIZE_MAX : d.size);
          if (d.or_empty && !(v.empty() || v.size() == d.size))
            r.corrupt(
                fmt::format("dataset '{}' has {} values, the model needs 0 or {}", d.name, v.size(), d.size));
        },
        d.values);
  }
  const std::uint64_t data = header.version == kSequentialChecksumVersion
                                 ? digest(sets)
                                 : block_digest(sets, all_block_hashes(sets));
  if (checksum(header, data) != r.attribute<std::uint64_t>("checksum"))
    r.corrupt("checksum mismatch (the file was modified or damaged)");
  scatter(sets, m, [&](const std::string& why) { r.corrupt(why); });
}

}  // namespace dlsm::io
