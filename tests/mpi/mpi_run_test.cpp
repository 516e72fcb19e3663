// One model stepped on several ranks (issue 17, items 1-4; solver/domain.hpp): `mpirun -np P dlsm run` and
// `dlsm bench` give bitwise the serial run's state, histories and broken bonds on 1 to 4 ranks, with 1 or 2
// threads per rank, and a checkpoint written on 3 ranks resumes on 2. Each test starts mpirun (as root in
// CI, oversubscribed on two cores) and compares with the same command on one process.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "dlsm/io/checkpoint.hpp"
#include "support/cli_support.hpp"

namespace dlsm {
namespace {

using namespace dlsm::testing;

CliResult mpirun(int ranks, const std::string& args, const std::filesystem::path& log) {
  return run_command(std::string(DLSM_MPIEXEC) + " --allow-run-as-root --oversubscribe -np " +
                         std::to_string(ranks) + " " + DLSM_BINARY + " " + args,
                     log);
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

// Paper 3.5 at d = 10 mm (3 700 particles in 16 slabs, 8 pairs for the ranks to share), its first 3000
// steps: the joint bonds lose their cohesion and 4 000 continuum bonds break in them.
const std::string kSlope =
    example("jointed_slope/jointed_slope.toml") +
    " --set lattice.particle_size=0.01 --set output.history_every=50 --stop-after 3000";

TEST(MpiRun, JointedSlopeWithFractureIsBitwiseTheSerialRunOnOneToFourRanks) {
  const auto serial = temp_dir("mpirun_serial");
  const auto a =
      run_dlsm("run " + kSlope + " --threads 1 -q --out '" + serial.string() + "'", serial / "log");
  ASSERT_EQ(a.exit_code, 0) << a.output;
  const auto broken = read_csv(serial / "broken_bonds.csv");
  ASSERT_GT(broken.rows(), 1000u);  // fracture: the comparison covers breaking bonds on every side
  for (const auto& [ranks, threads] : {std::pair{1, 1}, {2, 1}, {3, 1}, {4, 1}, {2, 2}}) {
    const auto dir = temp_dir("mpirun_" + std::to_string(ranks) + "x" + std::to_string(threads));
    const auto b = mpirun(
        ranks, "run " + kSlope + " --threads " + std::to_string(threads) + " -q --out '" + dir.string() + "'",
        dir / "log");
    ASSERT_EQ(b.exit_code, 0) << b.output;
    SCOPED_TRACE(std::to_string(ranks) + " ranks x " + std::to_string(threads) + " threads");
    expect_same_run(serial, dir);
    // Printed once, by rank 0.
    EXPECT_EQ(count(b.output, "checkpoint written"), 1u) << b.output;
    std::filesystem::remove_all(dir);
  }
  std::filesystem::remove_all(serial);
}

// Every dataset of an HDF5 file as its raw values (in its own type), by name.
// The joint bonds that take the rock's rotation out (solver.joint_rotation = "removed") need the couples of
// their particles' rotations from the ranks that own them (Solver::exchange_joint_couples): the same slope,
// fracturing, bitwise the serial run on 3 ranks and on 2 ranks x 2 threads.
TEST(MpiRun, JointRotationRemovedIsBitwiseTheSerialRun) {
  const std::string slope = kSlope + " --set 'solver.joint_rotation=\"removed\"'";
  const auto serial = temp_dir("mpirun_rotation_serial");
  const auto a = run_dlsm("run " + slope + " --threads 1 -q --out '" + serial.string() + "'", serial / "log");
  ASSERT_EQ(a.exit_code, 0) << a.output;
  ASSERT_GT(read_csv(serial / "broken_bonds.csv").rows(), 1000u);
  for (const auto& [ranks, threads] : {std::pair{3, 1}, {2, 2}}) {
    const auto dir = temp_dir("mpirun_rotation_" + std::to_string(ranks) + "x" + std::to_string(threads));
    const auto b = mpirun(
        ranks, "run " + slope + " --threads " + std::to_string(threads) + " -q --out '" + dir.string() + "'",
        dir / "log");
    ASSERT_EQ(b.exit_code, 0) << b.output;
    SCOPED_TRACE(std::to_string(ranks) + " ranks x " + std::to_string(threads) + " threads");
    expect_same_run(serial, dir);
    std::filesystem::remove_all(dir);
  }
  std::filesystem::remove_all(serial);
}

std::map<std::string, std::vector<unsigned char>> datasets_of(const std::filesystem::path& file) {
  std::map<std::string, std::vector<unsigned char>> out;
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  EXPECT_GE(f, 0) << file;
  if (f < 0) return out;
  H5Literate(
      f, H5_INDEX_NAME, H5_ITER_INC, nullptr,
      [](hid_t g, const char* name, const H5L_info_t*, void* data) -> herr_t {
        const hid_t ds = H5Dopen2(g, name, H5P_DEFAULT);
        const hid_t type = H5Dget_type(ds), space = H5Dget_space(ds);
        const auto bytes = static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)) * H5Tget_size(type);
        auto& values = (*static_cast<std::map<std::string, std::vector<unsigned char>>*>(data))[name];
        values.resize(bytes);
        if (bytes > 0) H5Dread(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
        H5Sclose(space);
        H5Tclose(type);
        H5Dclose(ds);
        return 0;
      },
      &out);
  H5Fclose(f);
  return out;
}

int written_by_ranks(const std::filesystem::path& file) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t a = H5Aopen(f, "written_by_ranks", H5P_DEFAULT);
  int n = 0;
  H5Aread(a, H5T_NATIVE_INT, &n);
  H5Aclose(a);
  H5Fclose(f);
  return n;
}

// The checkpoint is written by the three ranks into one file (parallel HDF5, each rank its own rows of the
// per-particle and per-bond arrays), which holds value for value the datasets of the serial run's checkpoint
// at the same step; resumed on two ranks it ends bitwise where the uninterrupted serial run ends.
TEST(MpiRun, CheckpointWrittenOnThreeRanksResumesOnTwoAsTheUninterruptedSerialRun) {
  const auto serial = temp_dir("mpirun_ckpt_serial"), dir = temp_dir("mpirun_ckpt");
  const auto a =
      run_dlsm("run " + kSlope + " --threads 1 -q --out '" + serial.string() + "'", serial / "log");
  ASSERT_EQ(a.exit_code, 0) << a.output;
  std::string first = kSlope;
  first.replace(first.find("--stop-after 3000"), 17, "--stop-after 1400");
  const auto half = temp_dir("mpirun_ckpt_serial_1400");
  const auto s = run_dlsm("run " + first + " --threads 1 -q --out '" + half.string() + "'", half / "log");
  ASSERT_EQ(s.exit_code, 0) << s.output;
  const auto b = mpirun(3, "run " + first + " --threads 1 -q --out '" + dir.string() + "'", dir / "log1");
  ASSERT_EQ(b.exit_code, 0) << b.output;
  ASSERT_TRUE(std::filesystem::exists(dir / "checkpoint.h5"));
  EXPECT_EQ(written_by_ranks(half / "checkpoint.h5"), 1);
  EXPECT_EQ(written_by_ranks(dir / "checkpoint.h5"), io::parallel_checkpoints() ? 3 : 1);
  {
    const auto one = datasets_of(half / "checkpoint.h5"), three = datasets_of(dir / "checkpoint.h5");
    EXPECT_GT(one.size(), 10u);
    ASSERT_EQ(one.size(), three.size());
    for (const char* rows : {"u", "v", "moment_inv", "bond_state"})
      EXPECT_TRUE(one.count(rows) && !one.at(rows).empty()) << rows;
    std::size_t joint_values = 0;  // the joint groups' states, written by rows too
    for (const auto& [name, values] : one) {
      ASSERT_TRUE(three.count(name)) << name;
      EXPECT_TRUE(values == three.at(name)) << name;
      if (name.rfind("urd_", 0) == 0 || name.rfind("mohr_coulomb_", 0) == 0) joint_values += values.size();
    }
    EXPECT_GT(joint_values, 0u);
  }
  std::filesystem::remove_all(half);
  const auto c =
      mpirun(2, "run --resume '" + (dir / "checkpoint.h5").string() + "' --stop-after 3000 --threads 1 -q",
             dir / "log2");
  ASSERT_EQ(c.exit_code, 0) << c.output;
  expect_same_run(serial, dir);
  std::filesystem::remove_all(serial);
  std::filesystem::remove_all(dir);
}

// A checkpoint the ranks cannot write (here its temporary name is taken by a directory): one error, printed
// once, and every rank exits with the run-time error's code (4) instead of being aborted; the results
// written before it stay complete.
TEST(MpiRun, CheckpointThatCannotBeWrittenFailsOnEveryRankWithOneMessage) {
  const auto dir = temp_dir("mpirun_ckpt_fails");
  std::filesystem::create_directories(dir / "out" / "checkpoint.h5.tmp" / "x");
  std::string args = kSlope;
  args.replace(args.find("--stop-after 3000"), 17, "--stop-after 200");
  const auto r =
      mpirun(3, "run " + args + " --threads 1 -q --out '" + (dir / "out").string() + "'", dir / "log");
  EXPECT_EQ(r.exit_code, 4) << r.output;
  EXPECT_EQ(count(r.output, "cannot create checkpoint"), 1u) << r.output;
  EXPECT_EQ(count(r.output, "MPI_ABORT"), 0u) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "checkpoint.h5"));
  EXPECT_EQ(read_csv(dir / "out" / "history.csv").rows(), 5u);  // steps 0, 50, ..., 200
  std::filesystem::remove_all(dir);
}

// VTK frames of a distributed run: one piece per rank and a .pvtu index, which VTK's reader opens as the
// serial run's frame, value for value (scripts/compare_frames.py); bond frames stay whole and identical.
TEST(MpiRun, ParticleFramesArePiecesThatVtkReadsAsTheSerialFrame) {
  std::string args = kSlope;
  args.replace(args.find("--stop-after 3000"), 17, "--stop-after 2000 --set output.snapshot_every=1000");
  const auto serial = temp_dir("mpirun_vtk1"), dir = temp_dir("mpirun_vtk3");
  const auto a = run_dlsm("run " + args + " --threads 1 -q --out '" + serial.string() + "'", serial / "log");
  ASSERT_EQ(a.exit_code, 0) << a.output;
  const auto b = mpirun(3, "run " + args + " --threads 1 -q --out '" + dir.string() + "'", dir / "log");
  ASSERT_EQ(b.exit_code, 0) << b.output;
  for (int frame : {0, 1}) {
    const std::string name = "vtk/particles_00000" + std::to_string(frame);
    for (int r = 0; r < 3; ++r)
      EXPECT_TRUE(std::filesystem::exists(dir / (name + "_" + std::to_string(r) + ".vtu"))) << name << r;
    const auto cmp =
        run_command("/usr/bin/python3 " + std::string(DLSM_SOURCE_DIR) + "/scripts/compare_frames.py '" +
                        (serial / (name + ".vtu")).string() + "' '" + (dir / (name + ".pvtu")).string() + "'",
                    dir / "compare.log");
    EXPECT_EQ(cmp.exit_code, 0) << cmp.output;
    EXPECT_NE(cmp.output.find("same: 3690 points, 7 arrays"), std::string::npos) << cmp.output;
    const std::string bonds = "vtk/bonds_00000" + std::to_string(frame) + ".vtu";
    EXPECT_EQ(read_file(serial / bonds), read_file(dir / bonds)) << bonds;
  }
  // The series lists the same times, the indices instead of the whole files.
  std::string pvd = read_file(serial / "particles.pvd");
  for (auto at = pvd.find(".vtu\""); at != std::string::npos; at = pvd.find(".vtu\"", at))
    pvd.replace(at, 5, ".pvtu\"");
  EXPECT_EQ(pvd, read_file(dir / "particles.pvd"));
  EXPECT_EQ(summary(serial)["state_digest"], summary(dir)["state_digest"]);
  std::filesystem::remove_all(serial);
  std::filesystem::remove_all(dir);
}

// The whole step under mpirun, measured by the bench: the same kinetic energy and state digest on every
// rank count, intact and cut by a joint set.
TEST(MpiRun, BenchBlockIsBitwiseTheSerialOneOnAnyRankCount) {
  for (const std::string extra : {"", " --joints 0.3"}) {
    const auto dir = temp_dir("mpirun_bench");
    const std::string args = "bench --n 24 --steps 30 --threads 1" + extra + " --json ";
    const auto a = run_dlsm(args + "'" + (dir / "serial.json").string() + "'", dir / "log");
    ASSERT_EQ(a.exit_code, 0) << a.output;
    const auto ja = nlohmann::json::parse(read_file(dir / "serial.json"))[0];
    for (int ranks : {2, 3}) {
      const auto out = dir / ("ranks" + std::to_string(ranks) + ".json");
      const auto b = mpirun(ranks, args + "'" + out.string() + "'", dir / "log");
      ASSERT_EQ(b.exit_code, 0) << b.output;
      const auto jb = nlohmann::json::parse(read_file(out))[0];
      EXPECT_EQ(jb["ranks"].get<int>(), ranks);
      EXPECT_EQ(ja["state_digest"], jb["state_digest"]) << extra << " on " << ranks << " ranks";
      EXPECT_EQ(ja["kinetic_energy"].dump(), jb["kinetic_energy"].dump());
      EXPECT_GT(jb["bytes_sent_per_rank_step"].get<double>(), 0.0);
      EXPECT_EQ(count(b.output, "state digest"), 1u) << b.output;  // one report, by rank 0
    }
    std::filesystem::remove_all(dir);
  }
}

TEST(MpiRun, WhatRunsOnOneRankOnlyIsRefusedOnceWithTheSameCodeOnEveryRank) {
  const auto dir = temp_dir("mpirun_refused");
  // Large kinematics and contacts: refused before the first step, on every rank (exit code 2).
  const auto large =
      mpirun(2, "run " + example("block_drop/block_drop.toml") + " -q --out '" + (dir / "a").string() + "'",
             dir / "log1");
  EXPECT_EQ(large.exit_code, 2) << large.output;
  EXPECT_EQ(count(large.output, "on 2 MPI ranks"), 1u) << large.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "a" / "summary.json"));
  // A one-process tool.
  const auto check = mpirun(2, "check " + example("uniaxial/uniaxial.toml"), dir / "log2");
  EXPECT_EQ(check.exit_code, 2) << check.output;
  EXPECT_EQ(count(check.output, "only run, bench and sweep use several ranks"), 1u) << check.output;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace dlsm
