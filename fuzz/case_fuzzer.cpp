// libFuzzer target: a case file, as an untrusted user would write it (see case_input.hpp for the pipeline).
// Relative mesh paths resolve against the mesh seed corpus, so cases can use real meshes.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "case_input.hpp"
#include "dlsm/core/log.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  dlsm::log::set_sink([](dlsm::log::Level, std::string_view) {});  // warnings are expected, keep quiet
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  (void)dlsm::fuzz::run_case_input(std::string_view(reinterpret_cast<const char*>(data), size),
                                   DLSM_SOURCE_DIR "/fuzz/corpus/mesh");
  return 0;
}
