// VTK XML writer: see vtk.hpp for the format and the atomicity guarantees.
#include "dlsm/io/vtk.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cmath>
#include <functional>
#include <set>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <utility>

#include "dlsm/core/atomic_file.hpp"
#include "dlsm/core/error.hpp"

namespace dlsm::io {

namespace fs = std::filesystem;

namespace {

static_assert(std::endian::native == std::endian::little || std::endian::native == std::endian::big,
              "mixed-endian hosts are not supported");
constexpr const char* kByteOrder = std::endian::native == std::endian::little ? "LittleEndian" : "BigEndian";

// The arrays below are written straight from memory: their elements must be tightly packed.
static_assert(sizeof(Vec3) == 3 * sizeof(double));
static_assert(sizeof(std::array<std::int32_t, 2>) == 2 * sizeof(std::int32_t));
static_assert(sizeof(std::array<std::int32_t, 3>) == 3 * sizeof(std::int32_t));

constexpr std::uint8_t kVtkVertex = 1;
constexpr std::uint8_t kVtkLine = 3;
constexpr std::uint8_t kVtkTriangle = 5;
constexpr std::uint8_t kVtkPolygon = 7;

[[noreturn]] void fail_input(const fs::path& file, const std::string& what) {
  throw RuntimeError(fmt::format("cannot write '{}': {}", file.string(), what));
}

std::string xml_escape(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (const char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

template <class T>
constexpr const char* vtk_type_name() {
  if constexpr (std::is_same_v<T, double>) return "Float64";
  if constexpr (std::is_same_v<T, std::int64_t>) return "Int64";
  if constexpr (std::is_same_v<T, std::int32_t>) return "Int32";
  if constexpr (std::is_same_v<T, std::uint8_t>) return "UInt8";
}

// Streams count values f(0), ..., f(count - 1) of type T through a small chunk (no full-size temporary).
template <class T, class F>
void write_generated(AtomicFile& out, std::size_t count, F f) {
  constexpr std::size_t kChunk = 8192;
  std::vector<T> chunk(std::min(count, kChunk));
  for (std::size_t start = 0; start < count; start += kChunk) {
    const std::size_t m = std::min(kChunk, count - start);
    for (std::size_t j = 0; j < m; ++j) chunk[j] = f(start + j);
    out.write(chunk.data(), m * sizeof(T));
  }
}

// One DataArray of the file: its XML description and how to stream its bytes into the appended section.
struct Block {
  const char* type;
  std::string name;
  int components;
  const std::vector<std::string>* component_names;
  std::uint64_t bytes;
  std::function<void(AtomicFile&)> write;
};

template <class T>
Block raw_block(std::string name, int components, const T* data, std::size_t count,
                const std::vector<std::string>* component_names = nullptr) {
  return {vtk_type_name<T>(), std::move(name),
          components,         component_names,
          count * sizeof(T),  [data, count](AtomicFile& out) { out.write(data, count * sizeof(T)); }};
}

template <class T, class F>
Block generated_block(std::string name, std::size_t count, F f) {
  return {vtk_type_name<T>(), std::move(name), 1, nullptr, count * sizeof(T), [count, f](AtomicFile& out) {
            write_generated<T>(out, count, f);
          }};
}

Block data_block(const DataArray& a) {
  return std::visit(
      [&a](const auto& v) { return raw_block(a.name, a.components, v.data(), v.size(), &a.component_names); },
      a.values);
}

void check_arrays(const fs::path& file, const std::vector<DataArray>& arrays, std::size_t tuples,
                  std::string_view where) {
  std::set<std::string_view> seen;
  for (const auto& a : arrays) {
    if (a.name.empty()) fail_input(file, fmt::format("{} array without a name", where));
    if (!seen.insert(a.name).second) fail_input(file, fmt::format("duplicate {} array '{}'", where, a.name));
    if (a.components < 1) {
      fail_input(file, fmt::format("{} array '{}' has {} components", where, a.name, a.components));
    }
    const auto expected = tuples * static_cast<std::size_t>(a.components);
    if (a.size() != expected) {
      fail_input(file, fmt::format("{} array '{}' has {} values, expected {} ({} tuples of {} components)",
                                   where, a.name, a.size(), expected, tuples, a.components));
    }
    if (!a.component_names.empty() && a.component_names.size() != static_cast<std::size_t>(a.components)) {
      fail_input(file, fmt::format("{} array '{}' has {} component names for {} components", where, a.name,
                                   a.component_names.size(), a.components));
    }
  }
}

template <std::size_t N>
void check_cells(const fs::path& file, const std::vector<std::array<std::int32_t, N>>& cells,
                 std::size_t n_points) {
  for (std::size_t c = 0; c < cells.size(); ++c) {
    for (const std::int32_t p : cells[c]) {
      if (p < 0 || static_cast<std::size_t>(p) >= n_points) {
        fail_input(file, fmt::format("cell {} refers to point {}, but there are {} points", c, p, n_points));
      }
    }
  }
}

void append_data_array_xml(std::string& xml, const Block& b, std::uint64_t offset, int indent) {
  fmt::format_to(std::back_inserter(xml), "{:{}}<DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\"",
                 "", indent, b.type, xml_escape(b.name), b.components);
  if (b.component_names != nullptr) {
    for (std::size_t i = 0; i < b.component_names->size(); ++i) {
      fmt::format_to(std::back_inserter(xml), " ComponentName{}=\"{}\"", i,
                     xml_escape((*b.component_names)[i]));
    }
  }
  fmt::format_to(std::back_inserter(xml), " format=\"appended\" offset=\"{}\"/>\n", offset);
}

struct Sections {
  std::vector<FieldValue> field;
  std::vector<Block> points;  // exactly one
  std::vector<Block> cells;   // connectivity, offsets, types
  std::vector<Block> point_data;
  std::vector<Block> cell_data;
};

void write_vtu(const fs::path& file, std::size_t n_points, std::size_t n_cells, const Sections& s) {
  std::string xml;
  xml.reserve(4096);
  fmt::format_to(
      std::back_inserter(xml),
      "<?xml version=\"1.0\"?>\n"
      "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"{}\" header_type=\"UInt64\">\n"
      "  <UnstructuredGrid>\n",
      kByteOrder);
  if (!s.field.empty()) {
    xml += "    <FieldData>\n";
    for (const auto& f : s.field)
      fmt::format_to(std::back_inserter(xml),
                     "      <DataArray type=\"Int32\" Name=\"{}\" NumberOfTuples=\"1\" "
                     "format=\"ascii\">{}</DataArray>\n",
                     xml_escape(f.name), f.value);
    xml += "    </FieldData>\n";
  }
  fmt::format_to(std::back_inserter(xml), "    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">\n",
                 n_points, n_cells);
  std::uint64_t offset = 0;
  const auto section = [&](const char* tag, const std::vector<Block>& blocks) {
    if (blocks.empty()) return;
    fmt::format_to(std::back_inserter(xml), "      <{}>\n", tag);
    for (const auto& b : blocks) {
      append_data_array_xml(xml, b, offset, 8);
      offset += sizeof(std::uint64_t) + b.bytes;
    }
    fmt::format_to(std::back_inserter(xml), "      </{}>\n", tag);
  };
  section("PointData", s.point_data);
  section("CellData", s.cell_data);
  section("Points", s.points);
  section("Cells", s.cells);
  xml +=
      "    </Piece>\n"
      "  </UnstructuredGrid>\n"
      "  <AppendedData encoding=\"raw\">\n"
      "   _";

  AtomicFile out(file);
  out.write(xml);
  for (const auto* blocks : {&s.point_data, &s.cell_data, &s.points, &s.cells}) {
    for (const auto& b : *blocks) {
      out.write_value(b.bytes);
      b.write(out);
    }
  }
  out.write(
      "\n"
      "  </AppendedData>\n"
      "</VTKFile>\n");
  out.commit();
}

std::vector<Block> data_blocks(const std::vector<DataArray>& arrays) {
  std::vector<Block> blocks;
  blocks.reserve(arrays.size());
  for (const auto& a : arrays) blocks.push_back(data_block(a));
  return blocks;
}

Block points_block(const std::vector<Vec3>& points) {
  const double* data = points.empty() ? nullptr : points.front().data();
  return raw_block("Points", 3, data, 3 * points.size());
}

template <std::size_t N>
void write_cells_vtu(const fs::path& file, const std::vector<Vec3>& points,
                     const std::vector<std::array<std::int32_t, N>>& cells, std::uint8_t cell_type,
                     const std::vector<DataArray>& point_data, const std::vector<DataArray>& cell_data,
                     const std::vector<FieldValue>& field_data = {}) {
  check_arrays(file, point_data, points.size(), "point");
  check_arrays(file, cell_data, cells.size(), "cell");
  check_cells(file, cells, points.size());
  Sections s;
  s.points.push_back(points_block(points));
  const std::int32_t* conn = cells.empty() ? nullptr : cells.front().data();
  s.cells.push_back(raw_block("connectivity", 1, conn, N * cells.size()));
  s.cells.push_back(generated_block<std::int64_t>(
      "offsets", cells.size(), [](std::size_t i) { return static_cast<std::int64_t>(N * (i + 1)); }));
  s.cells.push_back(
      generated_block<std::uint8_t>("types", cells.size(), [cell_type](std::size_t) { return cell_type; }));
  s.point_data = data_blocks(point_data);
  s.cell_data = data_blocks(cell_data);
  s.field = field_data;
  write_vtu(file, points.size(), cells.size(), s);
}

}  // namespace

std::size_t DataArray::size() const {
  return std::visit([](const auto& v) { return v.size(); }, values);
}

std::size_t DataArray::tuples() const {
  return components > 0 ? size() / static_cast<std::size_t>(components) : 0;
}

DataArray scalar_array(std::string name, std::vector<double> values) {
  return {std::move(name), 1, std::move(values), {}};
}
DataArray int32_array(std::string name, std::vector<std::int32_t> values) {
  return {std::move(name), 1, std::move(values), {}};
}
DataArray int64_array(std::string name, std::vector<std::int64_t> values) {
  return {std::move(name), 1, std::move(values), {}};
}
DataArray uint8_array(std::string name, std::vector<std::uint8_t> values) {
  return {std::move(name), 1, std::move(values), {}};
}

DataArray vector_array(std::string name, const std::vector<Vec3>& values) {
  std::vector<double> flat;
  flat.reserve(3 * values.size());
  for (const auto& v : values) flat.insert(flat.end(), {v.x(), v.y(), v.z()});
  return {std::move(name), 3, std::move(flat), {}};
}

DataArray tensor_array(std::string name, const std::vector<Sym3>& values, TensorLayout layout) {
  std::vector<double> flat;
  if (layout == TensorLayout::kFull9) {
    flat.reserve(9 * values.size());
    for (const auto& t : values)
      flat.insert(flat.end(), {t.xx, t.xy, t.xz, t.xy, t.yy, t.yz, t.xz, t.yz, t.zz});
    return {std::move(name), 9, std::move(flat), {"XX", "XY", "XZ", "YX", "YY", "YZ", "ZX", "ZY", "ZZ"}};
  }
  flat.reserve(6 * values.size());
  for (const auto& t : values) flat.insert(flat.end(), {t.xx, t.yy, t.zz, t.xy, t.yz, t.xz});
  return {std::move(name), 6, std::move(flat), {"XX", "YY", "ZZ", "XY", "YZ", "XZ"}};
}

void write_points_vtu(const fs::path& file, const std::vector<Vec3>& points,
                      const std::vector<DataArray>& point_data) {
  check_arrays(file, point_data, points.size(), "point");
  const std::size_t n = points.size();
  Sections s;
  s.points.push_back(points_block(points));
  s.cells.push_back(generated_block<std::int64_t>(
      "connectivity", n, [](std::size_t i) { return static_cast<std::int64_t>(i); }));
  s.cells.push_back(generated_block<std::int64_t>(
      "offsets", n, [](std::size_t i) { return static_cast<std::int64_t>(i + 1); }));
  s.cells.push_back(generated_block<std::uint8_t>("types", n, [](std::size_t) { return kVtkVertex; }));
  s.point_data = data_blocks(point_data);
  write_vtu(file, n, n, s);
}

void write_points_pvtu(const fs::path& file, const std::vector<std::string>& pieces,
                       const std::vector<DataArray>& point_data) {
  std::string xml = fmt::format(
      "<?xml version=\"1.0\"?>\n"
      "<VTKFile type=\"PUnstructuredGrid\" version=\"1.0\" byte_order=\"{}\" header_type=\"UInt64\">\n"
      "  <PUnstructuredGrid GhostLevel=\"0\">\n"
      "    <PPointData>\n",
      kByteOrder);
  for (const auto& a : point_data) {
    const char* type = std::visit(
        [](const auto& v) { return vtk_type_name<typename std::decay_t<decltype(v)>::value_type>(); },
        a.values);
    fmt::format_to(std::back_inserter(xml),
                   "      <PDataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\"", type,
                   xml_escape(a.name), a.components);
    for (std::size_t k = 0; k < a.component_names.size(); ++k)
      fmt::format_to(std::back_inserter(xml), " ComponentName{}=\"{}\"", k, xml_escape(a.component_names[k]));
    xml += "/>\n";
  }
  xml +=
      "    </PPointData>\n"
      "    <PPoints>\n"
      "      <PDataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\"/>\n"
      "    </PPoints>\n";
  for (const auto& piece : pieces)
    fmt::format_to(std::back_inserter(xml), "    <Piece Source=\"{}\"/>\n", xml_escape(piece));
  xml +=
      "  </PUnstructuredGrid>\n"
      "</VTKFile>\n";
  AtomicFile out(file);
  out.write(xml);
  out.commit();
}

void write_lines_vtu(const fs::path& file, const std::vector<Vec3>& points,
                     const std::vector<std::array<std::int32_t, 2>>& lines,
                     const std::vector<DataArray>& point_data, const std::vector<DataArray>& cell_data,
                     const std::vector<FieldValue>& field_data) {
  write_cells_vtu(file, points, lines, kVtkLine, point_data, cell_data, field_data);
}

void write_triangles_vtu(const fs::path& file, const std::vector<Vec3>& points,
                         const std::vector<std::array<std::int32_t, 3>>& tris,
                         const std::vector<DataArray>& cell_data, const std::vector<DataArray>& point_data) {
  write_cells_vtu(file, points, tris, kVtkTriangle, point_data, cell_data);
}

void write_polygons_vtu(const fs::path& file, const std::vector<Vec3>& points,
                        const std::vector<std::vector<std::int32_t>>& polygons,
                        const std::vector<DataArray>& cell_data) {
  check_arrays(file, cell_data, polygons.size(), "cell");
  std::vector<std::int32_t> conn;  // alive until write_vtu has written the blocks that point into them
  std::vector<std::int64_t> offsets;
  for (std::size_t c = 0; c < polygons.size(); ++c) {
    if (polygons[c].size() < 3)
      fail_input(file, fmt::format("polygon {} has {} points, expected at least 3", c, polygons[c].size()));
    for (const std::int32_t p : polygons[c]) {
      if (p < 0 || static_cast<std::size_t>(p) >= points.size())
        fail_input(file,
                   fmt::format("cell {} refers to point {}, but there are {} points", c, p, points.size()));
      conn.push_back(p);
    }
    offsets.push_back(static_cast<std::int64_t>(conn.size()));
  }
  Sections s;
  s.points.push_back(points_block(points));
  s.cells.push_back(raw_block("connectivity", 1, conn.data(), conn.size()));
  s.cells.push_back(raw_block("offsets", 1, offsets.data(), offsets.size()));
  s.cells.push_back(
      generated_block<std::uint8_t>("types", polygons.size(), [](std::size_t) { return kVtkPolygon; }));
  s.cell_data = data_blocks(cell_data);
  write_vtu(file, points.size(), polygons.size(), s);
}

PvdSeries::PvdSeries(fs::path pvd) : pvd_(std::move(pvd)) {}

void PvdSeries::add(double time, const std::string& relative_file, int part) {
  if (!std::isfinite(time))
    fail_input(pvd_, fmt::format("time {} of '{}' is not finite", time, relative_file));
  entries_.push_back({time, part, relative_file});
  try {
    write();
  } catch (...) {
    entries_.pop_back();
    throw;
  }
}

void PvdSeries::write() const {
  std::string xml = fmt::format(
      "<?xml version=\"1.0\"?>\n"
      "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"{}\">\n"
      "  <Collection>\n",
      kByteOrder);
  for (const auto& e : entries_) {
    // {} prints the shortest representation that reads back to the same double.
    fmt::format_to(std::back_inserter(xml),
                   "    <DataSet timestep=\"{}\" group=\"\" part=\"{}\" file=\"{}\"/>\n", e.time, e.part,
                   xml_escape(e.file));
  }
  xml +=
      "  </Collection>\n"
      "</VTKFile>\n";
  AtomicFile out(pvd_);
  out.write(xml);
  out.commit();
}

}  // namespace dlsm::io
