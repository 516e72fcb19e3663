// Runs the dlsm program from tests and reads what it wrote.
#pragma once

#include <fcntl.h>
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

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

// Writes a case file (text) as dir/name and returns its path.
inline std::string write_case(const std::filesystem::path& dir, const std::string& name,
                              const std::string& text) {
  const auto file = dir / name;
  std::ofstream(file) << text;
  return file.string();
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

// Runs a shell command (not dlsm), stdout and stderr to log.
inline CliResult run_command(const std::string& cmd, const std::filesystem::path& log) {
  const int status = std::system((cmd + " > '" + log.string() + "' 2>&1").c_str());
  CliResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.output = read_file(log);
  return r;
}

// Starts `dlsm <args>` in a process group of its own (as a batch scheduler or `timeout` does), stdout and
// stderr to log; returns its pid (= the group id). Wait with wait_dlsm.
inline pid_t spawn_dlsm(const std::vector<std::string>& args, const std::filesystem::path& log) {
  posix_spawn_file_actions_t files;
  posix_spawn_file_actions_init(&files);
  posix_spawn_file_actions_addopen(&files, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&files, 1, 2);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attr, 0);
  std::vector<std::string> all{DLSM_BINARY};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, DLSM_BINARY, &files, &attr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&files);
  posix_spawnattr_destroy(&attr);
  EXPECT_EQ(rc, 0) << "posix_spawn failed";
  return pid;
}

// Exit code of a spawned run (-signal when a signal killed it).
inline int wait_dlsm(pid_t pid) {
  int status = 0;
  if (waitpid(pid, &status, 0) != pid) return -1000;
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return WIFSIGNALED(status) ? -WTERMSIG(status) : -1000;
}

inline std::string example(const std::string& rel) {
  return std::string(DLSM_SOURCE_DIR) + "/examples/" + rel;
}

inline nlohmann::json summary(const std::filesystem::path& out) {
  return nlohmann::json::parse(read_file(out / "summary.json"));
}

// Two runs ended in the same state, bitwise: histories, broken bonds, the frame series, the state digest
// (every particle's and bond's state), monitors and global values.
inline void expect_same_run(const std::filesystem::path& a, const std::filesystem::path& b) {
  EXPECT_EQ(read_file(a / "history.csv"), read_file(b / "history.csv"));
  EXPECT_EQ(read_file(a / "broken_bonds.csv"), read_file(b / "broken_bonds.csv"));
  EXPECT_EQ(read_file(a / "particles.pvd"), read_file(b / "particles.pvd"));
  const auto sa = summary(a), sb = summary(b);
  EXPECT_EQ(sa["state_digest"], sb["state_digest"]);
  EXPECT_EQ(sa["monitors"].dump(), sb["monitors"].dump());
  EXPECT_EQ(sa["global"].dump(), sb["global"].dump());
  EXPECT_EQ(sa["steps"], sb["steps"]);
}

// A number of a toml view (e.g. of resolved.toml); a missing one fails the test and reads NaN.
template <class View>
double toml_number(const View& v) {
  const auto d = v.template value<double>();
  EXPECT_TRUE(d.has_value()) << "missing number in resolved.toml";
  return d.value_or(NAN);
}

// A CSV file written by dlsm (history.csv, broken_bonds.csv): every cell as text and as a number (strtod;
// text such as a stage name reads 0). A row with another cell count than the header (a line cut short) is
// left out.
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> text;
  std::vector<std::vector<double>> values;
  std::size_t rows() const { return values.size(); }
  std::size_t col(const std::string& name) const {
    for (std::size_t k = 0; k < header.size(); ++k)
      if (header[k] == name) return k;
    ADD_FAILURE() << "no column " << name;
    return 0;
  }
  double at(std::size_t row, const std::string& name) const { return values[row][col(name)]; }
  const std::string& cell(std::size_t row, const std::string& name) const { return text[row][col(name)]; }
};

inline Csv read_csv(const std::filesystem::path& file) {
  Csv c;
  std::istringstream is(read_file(file));
  std::string line, cell;
  std::getline(is, line);
  std::istringstream hs(line);
  while (std::getline(hs, cell, ',')) c.header.push_back(cell);
  while (std::getline(is, line)) {
    std::istringstream ls(line);
    std::vector<std::string> row;
    while (std::getline(ls, cell, ',')) row.push_back(cell);
    if (row.size() != c.header.size()) continue;
    std::vector<double> numbers;
    for (const std::string& t : row) numbers.push_back(std::strtod(t.c_str(), nullptr));
    c.text.push_back(std::move(row));
    c.values.push_back(std::move(numbers));
  }
  return c;
}

}  // namespace dlsm::testing
