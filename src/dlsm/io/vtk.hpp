// VTK XML output for ParaView: unstructured grids (.vtu) of particles, bonds and joint surfaces, and
// .pvd time series that tie the frames together.
//
// Format: <VTKFile type="UnstructuredGrid" version="1.0" header_type="UInt64">, every array in one
// <AppendedData encoding="raw"> section (UInt64 byte count, then the raw bytes in the host byte order,
// which the byte_order attribute declares). Arrays are streamed straight from the caller's vectors.
//
// Every file is written atomically: the bytes go to "<file>.tmp" in the same directory, which is flushed,
// fsync'ed and closed, then renamed onto <file>. A failure (missing directory, full disk, ...) throws
// dlsm::RuntimeError naming the file and the OS error, removes the temporary file and leaves any previous
// <file> untouched. Inconsistent input (array length, out-of-range point index) also throws
// dlsm::RuntimeError, before anything is written.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <variant>
#include <vector>

#include "dlsm/core/types.hpp"

namespace dlsm::io {

// Values of a DataArray, tuple after tuple. The alternative held decides the VTK type:
// Float64, Int64, Int32 or UInt8.
using ArrayValues = std::variant<std::vector<double>, std::vector<std::int64_t>, std::vector<std::int32_t>,
                                 std::vector<std::uint8_t>>;

// A named array attached to the points or the cells of a grid: values.size() == components * tuples,
// where tuples is the number of points (point data) or cells (cell data).
struct DataArray {
  std::string name;
  int components = 1;
  ArrayValues values;
  // Optional labels shown by ParaView (written as ComponentName<i>): empty, or exactly `components` names.
  std::vector<std::string> component_names;

  std::size_t size() const;    // number of values
  std::size_t tuples() const;  // size() / components
};

// Convenience constructors.
DataArray scalar_array(std::string name, std::vector<double> values);
DataArray int32_array(std::string name, std::vector<std::int32_t> values);
DataArray int64_array(std::string name, std::vector<std::int64_t> values);
DataArray uint8_array(std::string name, std::vector<std::uint8_t> values);
DataArray vector_array(std::string name, const std::vector<Vec3>& values);  // 3 components

enum class TensorLayout {
  // 9 components, row major: XX XY XZ YX YY YZ ZX ZY ZZ. ParaView treats it as a tensor (eigenvalues, ...).
  kFull9,
  // 6 components in VTK's symmetric order XX YY ZZ XY YZ XZ (note: not the Voigt order of Sym3).
  kSymmetric6,
};
DataArray tensor_array(std::string name, const std::vector<Sym3>& values,
                       TensorLayout layout = TensorLayout::kFull9);

// One VTK_VERTEX cell per point (particles). Cell i is point i, so there is no separate cell data.
void write_points_vtu(const std::filesystem::path& file, const std::vector<Vec3>& points,
                      const std::vector<DataArray>& point_data = {});

// The index of a partitioned particles frame (.pvtu, a PUnstructuredGrid): the pieces, each a .vtu written by
// write_points_vtu with arrays of the same names, types and components as `point_data` (its values are not
// written, only their description), paths relative to the .pvtu. ParaView and VTK's reader open it as one
// grid, the pieces' points in the order listed.
void write_points_pvtu(const std::filesystem::path& file, const std::vector<std::string>& pieces,
                       const std::vector<DataArray>& point_data);

// A value of the whole file, written as FieldData (a one-tuple Int32 array): e.g. the meaning of the codes
// of a categorical array ("state 2 = sliding"), which ParaView lists with the file's information.
struct FieldValue {
  std::string name;
  std::int32_t value;
};

// VTK_LINE cells (bonds) between points of `points`.
void write_lines_vtu(const std::filesystem::path& file, const std::vector<Vec3>& points,
                     const std::vector<std::array<std::int32_t, 2>>& lines,
                     const std::vector<DataArray>& point_data = {},
                     const std::vector<DataArray>& cell_data = {},
                     const std::vector<FieldValue>& field_data = {});

// VTK_TRIANGLE cells (joint surfaces). point_data comes last so that the common call needs only cell data.
void write_triangles_vtu(const std::filesystem::path& file, const std::vector<Vec3>& points,
                         const std::vector<std::array<std::int32_t, 3>>& tris,
                         const std::vector<DataArray>& cell_data = {},
                         const std::vector<DataArray>& point_data = {});

// VTK_POLYGON cells (planar fractures): each polygon lists its points (at least 3) in order.
void write_polygons_vtu(const std::filesystem::path& file, const std::vector<Vec3>& points,
                        const std::vector<std::vector<std::int32_t>>& polygons,
                        const std::vector<DataArray>& cell_data = {});

// A ParaView .pvd collection. Each add() appends a frame and rewrites the whole .pvd atomically, so the
// file on disk is always complete and lists every frame written so far. A new PvdSeries starts empty and
// replaces any existing file at the first add().
class PvdSeries {
 public:
  struct Entry {
    double time;
    int part;
    std::string file;  // relative to the directory of the .pvd (or absolute)
  };

  explicit PvdSeries(std::filesystem::path pvd);

  // Appends the frame and rewrites the .pvd. On failure throws RuntimeError and the series (in memory and
  // on disk) stays as it was. The time must be finite.
  void add(double time, const std::string& relative_file, int part = 0);

  const std::filesystem::path& path() const { return pvd_; }
  const std::vector<Entry>& entries() const { return entries_; }

 private:
  void write() const;

  std::filesystem::path pvd_;
  std::vector<Entry> entries_;
};

}  // namespace dlsm::io
