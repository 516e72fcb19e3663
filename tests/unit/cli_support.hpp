// Runs the dlsm program from tests and reads what it wrote.
#pragma once

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

namespace dlsm::testing {

struct CliResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

inline std::string read_file(const std::filesystem::path& p) {
  std::ifstream is(p, std::ios::binary);
  std::stringstream ss;
  ss << is.rdbuf();
  return ss.str();
}

inline std::filesystem::path temp_dir(const std::string& name) {
  auto d = std::filesystem::temp_directory_path() / ("dlsm_test_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

// Runs `dlsm <args>`; args are passed to the shell as written.
inline CliResult run_dlsm(const std::string& args, const std::filesystem::path& log) {
  const std::string cmd = std::string(DLSM_BINARY) + " " + args + " > '" + log.string() + "' 2>&1";
  const int status = std::system(cmd.c_str());
  CliResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.output = read_file(log);
  return r;
}

inline std::string example(const std::string& rel) {
  return std::string(DLSM_SOURCE_DIR) + "/examples/" + rel;
}

inline nlohmann::json summary(const std::filesystem::path& out) {
  return nlohmann::json::parse(read_file(out / "summary.json"));
}

}  // namespace dlsm::testing
