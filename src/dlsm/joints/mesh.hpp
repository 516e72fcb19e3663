// Triangle-mesh readers for joint surfaces: STL (ASCII or binary, detected from the content) and Wavefront
// OBJ. The readers are meant to survive any input: every size is checked before it is read and counts are
// capped by the file size. Problems are reported as MeshError naming the file, the line (text) or byte offset
// (binary) and what was expected.
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "dlsm/joints/geometry.hpp"

namespace dlsm::joints {

class MeshError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct MeshReadResult {
  std::vector<Triangle> triangles;     // in file order, degenerate ones removed, orientation as in the file
  std::size_t degenerate_dropped = 0;  // see is_degenerate()
  std::vector<std::string> warnings;   // e.g. trailing bytes after a binary STL
};

// Reads path as STL or OBJ according to its extension (.stl / .obj, case-insensitive); throws MeshError.
//  - STL: binary when the file size is exactly 84 + 50 n (n = the count at byte 80), or when it does not
//    look like text starting with "solid"; otherwise ASCII (keywords case-insensitive; facet normals are
//    ignored, the triangle orientation is the vertex order).
//  - OBJ: "v x y z [...]" and "f i[/t][/n] ..." statements (1-based, negative = relative to the last vertex);
//    faces with more than 3 vertices are fan-triangulated; other known statements are ignored, unknown ones
//    are errors. Non-finite coordinates are errors in both formats.
MeshReadResult read_mesh(const std::string& path);
MeshReadResult read_stl(const std::string& path);
MeshReadResult read_obj(const std::string& path);

}  // namespace dlsm::joints
