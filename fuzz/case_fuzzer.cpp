// libFuzzer target: a case file, as an untrusted user would write it.
//
// The input is TOML text. Lines starting with "#set " (TOML comments, so they do not disturb the parse)
// carry --set overrides: "#set stages.0.steps=5" applies apply_override(table, "stages.0.steps=5") after
// parsing, as `dlsm run --set` does. Then parse_case() validates the case and, when the model is small
// (estimated_particles < kMaxParticles), build_case_model() builds it and validate_selections() resolves
// every selection, as `dlsm check` does.
//
// Expected outcomes: success, toml::parse_error, dlsm::InputError. Anything else (a crash, a sanitizer
// report, another exception escaping, a hang or an out-of-memory) is a bug.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "dlsm/core/error.hpp"
#include "dlsm/core/log.hpp"
#include "dlsm/io/case.hpp"
#include "dlsm/run/runner.hpp"

namespace {

constexpr double kMaxParticles = 2e4;
constexpr std::string_view kSetPrefix = "#set ";

std::vector<std::string> override_lines(std::string_view text) {
  std::vector<std::string> out;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t eol = text.find('\n', pos);
    if (eol == std::string_view::npos) eol = text.size();
    const std::string_view line = text.substr(pos, eol - pos);
    if (line.substr(0, kSetPrefix.size()) == kSetPrefix) out.emplace_back(line.substr(kSetPrefix.size()));
    pos = eol + 1;
  }
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  dlsm::log::set_sink([](dlsm::log::Level, std::string_view) {});  // warnings are expected, keep quiet
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  toml::table table;
  try {
    table = toml::parse(text);
  } catch (const toml::parse_error&) {
    return 0;
  }
  for (const std::string& o : override_lines(text)) {
    try {
      dlsm::io::apply_override(table, o);
    } catch (const dlsm::InputError&) {
    }
  }
  try {
    // Relative mesh paths resolve against the mesh seed corpus, so cases can use real meshes.
    const dlsm::io::CaseSpec spec = dlsm::io::parse_case(std::move(table), DLSM_SOURCE_DIR "/fuzz/corpus/mesh");
    const double n = dlsm::io::estimated_particles(spec);
    if (n < kMaxParticles) {
      const dlsm::Model model = dlsm::build_case_model(spec);
      dlsm::validate_selections(model, spec);
    }
  } catch (const dlsm::InputError&) {
  }
  return 0;
}
