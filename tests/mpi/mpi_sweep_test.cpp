// `mpirun -np P dlsm sweep` (issue 17, item 6): the values of a sweep shared between P ranks, and the
// bisection cut into P + 1 parts per round. Each test starts mpirun (as root in CI: --allow-run-as-root,
// --oversubscribe for more ranks than cores) and compares with the same sweep on one process.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "support/cli_support.hpp"

namespace dlsm {
namespace {

using namespace dlsm::testing;

const std::string kCase = std::string(DLSM_SOURCE_DIR) + "/tests/data/sweep_incline.toml";
const std::string kSweep =
    " --parameter stages.1.joints.base.friction --monitor block --criterion velocity --threshold 1e-4 "
    "--no-plot --threads 1";

CliResult mpirun(int ranks, const std::string& args, const std::filesystem::path& log) {
  return run_command(std::string(DLSM_MPIEXEC) + " --allow-run-as-root --oversubscribe -np " +
                         std::to_string(ranks) + " " + DLSM_BINARY + " " + args,
                     log);
}

// sweep.csv without its wall-time column (the one value that differs from run to run).
std::vector<std::string> rows_without_times(const std::filesystem::path& dir) {
  std::istringstream in(read_file(dir / "sweep.csv"));
  std::vector<std::string> out;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::stringstream cs(line);
    for (std::string c; std::getline(cs, c, ',');) cells.push_back(c);
    if (cells.size() > 8) cells.erase(cells.begin() + 8);  // wall_seconds
    std::string joined;
    for (const auto& c : cells) joined += c + ",";
    out.push_back(joined);
  }
  return out;
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

TEST(MpiSweep, ValuesOnThreeRanksGiveTheSerialRunsBitwise) {
  const auto serial = temp_dir("mpi_serial"), shared = temp_dir("mpi_three");
  const std::string values = " --values 26,28,29,30,31,32,34";
  const auto a =
      run_dlsm("sweep " + kCase + kSweep + values + " --out '" + serial.string() + "'", serial / "log");
  ASSERT_EQ(a.exit_code, 0) << a.output;
  const auto b =
      mpirun(3, "sweep " + kCase + kSweep + values + " --out '" + shared.string() + "'", shared / "log");
  ASSERT_EQ(b.exit_code, 0) << b.output;
  // The same rows (displacement, velocity, u, stable, steps, status, directory: every digit written) ...
  const auto ra = rows_without_times(serial), rb = rows_without_times(shared);
  ASSERT_EQ(ra.size(), 8u);  // header and 7 values
  EXPECT_EQ(ra, rb);
  // ... and each value's run, wherever it ran, writes the same history as on one process.
  const auto j = nlohmann::json::parse(read_file(shared / "sweep.json"));
  EXPECT_EQ(j["ranks"].get<int>(), 3);
  for (const auto& row : j["rows"]) {
    const std::string dir = row["dir"].get<std::string>();
    EXPECT_EQ(read_file(serial / dir / "history.csv"), read_file(shared / dir / "history.csv")) << dir;
  }
  // Progress is printed once: one line per value, by rank 0.
  EXPECT_EQ(count(b.output, "stages.1.joints.base.friction = "), 7u) << b.output;
  std::filesystem::remove_all(serial);
  std::filesystem::remove_all(shared);
}

TEST(MpiSweep, PSectionFindsTheCriticalValueInFewerRounds) {
  const std::string bisect = " --bisect 20:40 --tolerance 0.1";
  const auto serial = temp_dir("mpi_bisect1");
  const auto a =
      run_dlsm("sweep " + kCase + kSweep + bisect + " --out '" + serial.string() + "'", serial / "log");
  ASSERT_EQ(a.exit_code, 0) << a.output;
  const auto js = nlohmann::json::parse(read_file(serial / "sweep.json"));
  const double lo1 = js["largest_unstable"], hi1 = js["critical"];
  // One rank bisects: the 20-degree bracket needs ceil(log2(20 / 0.1)) = 8 halvings.
  EXPECT_EQ(js["bisection_rounds"].get<int>(), 8);
  for (int p : {2, 3}) {
    const auto dir = temp_dir("mpi_bisect" + std::to_string(p));
    const auto b =
        mpirun(p, "sweep " + kCase + kSweep + bisect + " --out '" + dir.string() + "'", dir / "log");
    ASSERT_EQ(b.exit_code, 0) << b.output;
    const auto j = nlohmann::json::parse(read_file(dir / "sweep.json"));
    const double lo = j["largest_unstable"], hi = j["critical"];
    const int rounds = j["bisection_rounds"];
    // P values per round cut the bracket into P + 1 parts: ceil(log_(P+1)(200)) rounds, 5 on 2 ranks and
    // 4 on 3 ranks, against 8.
    const int expected = static_cast<int>(std::ceil(std::log(200.0) / std::log(p + 1.0) - 1e-9));
    std::printf(
        "sweep on %d ranks: critical in (%.4f, %.4f] after %d rounds (%d runs); one rank: (%.4f, "
        "%.4f] after 8 rounds\n",
        p, lo, hi, rounds, j["bisection_runs"].get<int>(), lo1, hi1);
    EXPECT_EQ(rounds, expected);
    EXPECT_LE(hi - lo, 0.1 * (1 + 1e-9));
    // The same critical value: the two brackets overlap (each holds the switch from unstable to stable;
    // the runs of one value are the same on any rank, the test above).
    EXPECT_LT(std::max(lo, lo1), std::min(hi, hi1));
    std::filesystem::remove_all(dir);
  }
  std::filesystem::remove_all(serial);
}

// Realisations (a seed sweep) of a one-stage case: each value builds its own fracture network and runs the
// whole case, on whichever rank; the same state digest as on one process.
TEST(MpiSweep, RealisationsOfAOneStageCaseOnTwoRanksAreTheSerialOnes) {
  const std::string file = example("rock_mass/rock_mass_dfn.toml");
  const std::string args =
      " --parameter seed --values 1,2,3 --monitor top --threshold 1 --no-plot --threads 1"
      " --set lattice.particle_size=0.15 --set stages.0.max_steps=400";
  const auto serial = temp_dir("mpi_seeds1"), shared = temp_dir("mpi_seeds2");
  const auto a = run_dlsm("sweep " + file + args + " --out '" + serial.string() + "'", serial / "log");
  ASSERT_EQ(a.exit_code, 0) << a.output;
  const auto b = mpirun(2, "sweep " + file + args + " --out '" + shared.string() + "'", shared / "log");
  ASSERT_EQ(b.exit_code, 0) << b.output;
  for (const char* seed : {"seed_1.0000", "seed_2.0000", "seed_3.0000"}) {
    const auto sa = summary(serial / seed), sb = summary(shared / seed);
    EXPECT_EQ(sa["state_digest"], sb["state_digest"]) << seed;
    EXPECT_EQ(sa["crack_tensors"], sb["crack_tensors"]) << seed;
  }
  // Three different networks.
  EXPECT_NE(summary(serial / "seed_1.0000")["state_digest"], summary(serial / "seed_2.0000")["state_digest"]);
  EXPECT_EQ(rows_without_times(serial), rows_without_times(shared));
  std::filesystem::remove_all(serial);
  std::filesystem::remove_all(shared);
}

// Four ranks in two groups of two: each value's model is stepped by its group (solver/domain.hpp), two
// values at a time; the rows and histories are the serial ones, and a bisection cuts into 3 parts per round.
TEST(MpiSweep, GroupsOfRanksRunOneValueEachAsTheSerialRuns) {
  const auto serial = temp_dir("mpi_group1"), grouped = temp_dir("mpi_group4");
  const std::string values = " --values 26,30,34";
  const auto a =
      run_dlsm("sweep " + kCase + kSweep + values + " --out '" + serial.string() + "'", serial / "log");
  ASSERT_EQ(a.exit_code, 0) << a.output;
  const auto b =
      mpirun(4, "sweep " + kCase + kSweep + values + " --ranks-per-value 2 --out '" + grouped.string() + "'",
             grouped / "log");
  ASSERT_EQ(b.exit_code, 0) << b.output;
  EXPECT_EQ(rows_without_times(serial), rows_without_times(grouped));
  const auto j = nlohmann::json::parse(read_file(grouped / "sweep.json"));
  EXPECT_EQ(j["ranks"].get<int>(), 4);
  EXPECT_EQ(j["ranks_per_value"].get<int>(), 2);
  for (const auto& row : j["rows"]) {
    const std::string dir = row["dir"].get<std::string>();
    EXPECT_EQ(read_file(serial / dir / "history.csv"), read_file(grouped / dir / "history.csv")) << dir;
  }
  const auto bisect =
      mpirun(4,
             "sweep " + kCase + kSweep + " --bisect 20:40 --tolerance 0.1 --ranks-per-value 2 --out '" +
                 (grouped / "bisect").string() + "'",
             grouped / "log2");
  ASSERT_EQ(bisect.exit_code, 0) << bisect.output;
  // Two groups: 3 parts per round, ceil(log3(200)) = 5 rounds.
  EXPECT_EQ(
      nlohmann::json::parse(read_file(grouped / "bisect" / "sweep.json"))["bisection_rounds"].get<int>(), 5);
  // A group size that does not divide the ranks is refused, once.
  const auto bad = mpirun(
      3,
      "sweep " + kCase + kSweep + values + " --ranks-per-value 2 --out '" + (grouped / "bad").string() + "'",
      grouped / "log3");
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_EQ(count(bad.output, "--ranks-per-value 2: expected a positive divisor of the 3 MPI ranks"), 1u)
      << bad.output;
  std::filesystem::remove_all(serial);
  std::filesystem::remove_all(grouped);
}

TEST(MpiSweep, ErrorsAreReportedOnceAndEveryRankExitsWithTheSameCode) {
  const auto dir = temp_dir("mpi_errors");
  // Bad input, found by every rank: printed once, exit code 2 (kInputError).
  const auto bad = mpirun(3,
                          "sweep " + kCase +
                              " --parameter stages.1.joints.base.friction --values 30 "
                              "--monitor nosuch --threshold 1e-4 --no-plot --out '" +
                              dir.string() + "'",
                          dir / "log1");
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_EQ(count(bad.output, "error: sweep: --monitor 'nosuch'"), 1u) << bad.output;
  // A bracket that does not hold the critical value: found after its runs, on every rank the same.
  const auto bracket =
      mpirun(2, "sweep " + kCase + kSweep + " --bisect 35:40 --out '" + dir.string() + "'", dir / "log2");
  EXPECT_EQ(bracket.exit_code, 2) << bracket.output;
  EXPECT_EQ(count(bracket.output, "does not hold the critical value"), 1u) << bracket.output;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace dlsm
