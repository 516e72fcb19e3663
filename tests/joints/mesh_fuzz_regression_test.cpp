// Replays every input of fuzz/regressions/mesh/ (crashes and hangs found by fuzzing the mesh readers, see
// fuzz/) through the mesh fuzzer's pipeline: the first byte picks .stl (even) or .obj (odd), the rest is the
// file; a mesh that reads is cut against a small lattice. The expected outcome is in the file name: "error_*"
// must throw a MeshError, "ok_*" must read; other inputs may do either. Any other exception is a failure, and
// so is an input that takes long (a hang come back); a mesh that reads must cut as the brute-force search
// does.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <typeinfo>
#include <vector>

#include "../../fuzz/mesh_input.hpp"

namespace dlsm::joints {
namespace {

namespace fs = std::filesystem;

TEST(MeshFuzzRegression, MeshInputs) {
  const fs::path dir = fs::path(DLSM_SOURCE_DIR) / "fuzz" / "regressions" / "mesh";
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file()) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  ASSERT_FALSE(files.empty()) << dir;
  const fs::path tmp =
      fs::temp_directory_path() / ("dlsm_mesh_fuzz_regression_" + std::to_string(::getpid()));
  fs::create_directories(tmp);
  const fuzz::MeshFuzzLattice lattice;
  for (const auto& f : files) {
    const std::string name = f.filename().string();
    SCOPED_TRACE(name);
    std::ifstream in(f, std::ios::binary);
    const std::vector<char> bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    const auto* data = reinterpret_cast<const std::uint8_t*>(bytes.data());
    const auto t0 = std::chrono::steady_clock::now();
    bool mesh_error = false;
    try {
      const CutResult r = fuzz::run_mesh_input(data, bytes.size(), tmp, lattice);
      if (!r.joint.empty()) {
        // The spatial index finds what the brute-force search finds.
        const fs::path path = tmp / ((data[0] & 1) ? "mesh.obj" : "mesh.stl");
        const std::vector<JointSurface> surfaces{{"mesh", read_mesh(path.string()).triangles}};
        CutOptions brute;
        brute.use_spatial_index = false;
        brute.threads = 1;
        EXPECT_EQ(cut_bonds(lattice.x0, lattice.bi, lattice.bj, surfaces, brute).joint, r.joint);
      }
    } catch (const MeshError& e) {
      mesh_error = true;
      EXPECT_NE(std::string(e.what()).find("mesh file"), std::string::npos) << e.what();
    } catch (const std::exception& e) {
      ADD_FAILURE() << "exception other than MeshError: " << typeid(e).name() << ": " << e.what();
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_LT(seconds, 20.0) << "slow: a hang has come back?";
    if (name.rfind("error_", 0) == 0) {
      EXPECT_TRUE(mesh_error) << "expected a MeshError";
    }
    if (name.rfind("ok_", 0) == 0) {
      EXPECT_FALSE(mesh_error) << "expected the mesh to read";
    }
  }
  std::error_code ec;
  fs::remove_all(tmp, ec);
}

}  // namespace
}  // namespace dlsm::joints
