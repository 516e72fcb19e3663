// libFuzzer target: a joint mesh file (see mesh_input.hpp for the pipeline).
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "mesh_input.hpp"

namespace {

std::filesystem::path g_dir;

void remove_dir() {
  std::error_code ec;
  std::filesystem::remove_all(g_dir, ec);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  std::string tmpl = (std::filesystem::temp_directory_path() / "dlsm_mesh_fuzz_XXXXXX").string();
  if (!mkdtemp(tmpl.data())) {
    std::perror("mkdtemp");
    std::abort();
  }
  g_dir = tmpl;
  std::atexit(remove_dir);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const dlsm::fuzz::MeshFuzzLattice lattice;
  try {
    (void)dlsm::fuzz::run_mesh_input(data, size, g_dir, lattice);
  } catch (const dlsm::joints::MeshError&) {
  }
  return 0;
}
