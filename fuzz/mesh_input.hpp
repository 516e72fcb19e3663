// The pipeline of the mesh fuzzer (mesh_fuzzer.cpp), shared with its regression test
// (tests/joints/mesh_fuzz_regression_test.cpp), which replays fuzz/regressions/mesh/ through it.
//
// The first byte of an input picks the format (even: .stl, odd: .obj); the other bytes are written to a file
// of that extension and read with read_mesh(). A mesh that reads is then measured and cut against a small
// lattice of bonds, as the engine does with a case's mesh joint.
//
// Expected outcomes: success or joints::MeshError. Anything else (a crash, a sanitizer report, another
// exception escaping, a hang or an out-of-memory) is a bug.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "dlsm/joints/joints.hpp"

namespace dlsm::fuzz {

// A 6 x 6 x 6 cubic lattice of spacing 1 in [0, 6]^3 with its face and edge bonds.
struct MeshFuzzLattice {
  std::vector<Vec3> x0;
  std::vector<Index> bi, bj;
  MeshFuzzLattice() {
    const int n = 6;
    auto id = [&](int i, int j, int k) { return static_cast<Index>((k * n + j) * n + i); };
    for (int k = 0; k < n; ++k)
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) x0.emplace_back(i + 0.5, j + 0.5, k + 0.5);
    const int offsets[9][3] = {{1, 0, 0}, {0, 1, 0},  {0, 0, 1}, {1, 1, 0}, {1, -1, 0},
                               {1, 0, 1}, {1, 0, -1}, {0, 1, 1}, {0, 1, -1}};
    for (int k = 0; k < n; ++k)
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i)
          for (const auto& o : offsets) {
            const int a = i + o[0], b = j + o[1], c = k + o[2];
            if (a < 0 || b < 0 || c < 0 || a >= n || b >= n || c >= n) continue;
            bi.push_back(id(i, j, k));
            bj.push_back(id(a, b, c));
          }
  }
};

// Runs one input, writing the mesh file into dir. Throws joints::MeshError when the mesh does not read;
// returns the cutting result otherwise. Any other exception is a bug.
inline joints::CutResult run_mesh_input(const std::uint8_t* data, std::size_t size,
                                        const std::filesystem::path& dir, const MeshFuzzLattice& lattice) {
  if (size == 0) return {};
  const std::filesystem::path path = dir / ((data[0] & 1) ? "mesh.obj" : "mesh.stl");
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data + 1), static_cast<std::streamsize>(size - 1));
    if (!out) throw std::runtime_error("cannot write " + path.string());
  }
  joints::MeshReadResult mesh = joints::read_mesh(path.string());
  const Vec3 lo = Vec3::Zero(), hi = Vec3::Constant(6.0);
  (void)joints::total_area(mesh.triangles);
  (void)joints::area_inside_box(mesh.triangles, lo, hi);
  const std::vector<joints::JointSurface> surfaces{{"mesh", std::move(mesh.triangles)}};
  joints::CutOptions options;
  options.threads = 1;
  return joints::cut_bonds(lattice.x0, lattice.bi, lattice.bj, surfaces, options);
}

}  // namespace dlsm::fuzz
