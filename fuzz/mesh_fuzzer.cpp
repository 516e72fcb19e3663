// libFuzzer target: a joint mesh file. The first byte picks the format (even: .stl, odd: .obj); the other
// bytes are written to a temporary file of that extension and read with read_mesh(). A mesh that reads is
// then measured and cut against a small lattice of bonds, as the engine does with a case's mesh joint.
//
// Expected outcomes: success or joints::MeshError. Anything else (a crash, a sanitizer report, another
// exception escaping, a hang or an out-of-memory) is a bug.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "dlsm/joints/joints.hpp"

namespace {

namespace fs = std::filesystem;

fs::path g_dir;
std::vector<dlsm::Vec3> g_x0;
std::vector<dlsm::Index> g_bi, g_bj;

void remove_dir() {
  std::error_code ec;
  fs::remove_all(g_dir, ec);
}

// A 6 x 6 x 6 cubic lattice of spacing 1 in [0, 6]^3 with face and edge bonds.
void make_lattice() {
  const int n = 6;
  auto id = [&](int i, int j, int k) { return static_cast<dlsm::Index>((k * n + j) * n + i); };
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) g_x0.emplace_back(i + 0.5, j + 0.5, k + 0.5);
  const int offsets[9][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 0}, {1, -1, 0},
                             {1, 0, 1}, {1, 0, -1}, {0, 1, 1}, {0, 1, -1}};
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
        for (const auto& o : offsets) {
          const int a = i + o[0], b = j + o[1], c = k + o[2];
          if (a < 0 || b < 0 || c < 0 || a >= n || b >= n || c >= n) continue;
          g_bi.push_back(id(i, j, k));
          g_bj.push_back(id(a, b, c));
        }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  std::string tmpl = (fs::temp_directory_path() / "dlsm_mesh_fuzz_XXXXXX").string();
  if (!mkdtemp(tmpl.data())) {
    std::perror("mkdtemp");
    std::abort();
  }
  g_dir = tmpl;
  std::atexit(remove_dir);
  make_lattice();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const fs::path path = g_dir / ((data[0] & 1) ? "mesh.obj" : "mesh.stl");
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data + 1), static_cast<std::streamsize>(size - 1));
    if (!out) std::abort();
  }
  dlsm::joints::MeshReadResult mesh;
  try {
    mesh = dlsm::joints::read_mesh(path.string());
  } catch (const dlsm::joints::MeshError&) {
    return 0;
  }
  const dlsm::Vec3 lo = dlsm::Vec3::Zero(), hi = dlsm::Vec3::Constant(6.0);
  (void)dlsm::joints::total_area(mesh.triangles);
  (void)dlsm::joints::area_inside_box(mesh.triangles, lo, hi);
  const std::vector<dlsm::joints::JointSurface> surfaces{{"mesh", std::move(mesh.triangles)}};
  dlsm::joints::CutOptions options;
  options.threads = 1;
  (void)dlsm::joints::cut_bonds(g_x0, g_bi, g_bj, surfaces, options);
  return 0;
}
