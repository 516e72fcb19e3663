// Checkpoint and restart: a run stopped half-way and resumed ends bitwise where an uninterrupted run
// ends; SIGINT writes a checkpoint that resumes to the same state; corrupt checkpoints are refused.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cstdio>
#include <fstream>
#include <string>

#include "dlsm/io/checkpoint.hpp"
#include "dlsm/laws/law_list.hpp"
#include "support/cli_support.hpp"

namespace dlsm {
namespace {

using namespace dlsm::testing;

struct Probe {
  std::string file;   // case path
  std::string extra;  // --set options
  int steps;          // total steps of the run
};

const Probe kIntact{testing::example("uniaxial/uniaxial.toml"),
                    "--set lattice.particle_size=1.0 --set output.history_every=10", 520};
const Probe kJointed{std::string(DLSM_SOURCE_DIR) + "/tests/data/restart_sliding.toml", "", 400};
// With the surface correction (issue 14): its face bonds' laws are rebuilt with the model from the
// checkpoint's case and its recorded setting.
const Probe kIntactCorrected{kIntact.file, kIntact.extra + " --set lattice.surface_correction=true", 520};
// The same in large kinematics (kernels/large.hpp): its rotations and stretches are recomputed from the
// displacements, so the checkpoint's state is all it needs.
const Probe kJointedLarge{kJointed.file, "--set solver.kinematics=large", 400};

TEST(Restart, StopHalfwayAndResumeIsBitwiseIdentical) {
  for (const Probe* p : {&kIntact, &kIntactCorrected, &kJointed, &kJointedLarge}) {
    for (int threads : {1, 2}) {
      const std::string t = " -q --threads " + std::to_string(threads) + " ";
      const auto full = temp_dir("full"), part = temp_dir("part");
      ASSERT_EQ(run_dlsm("run " + p->file + t + "--out '" + full.string() + "' " + p->extra, full / "log")
                    .exit_code,
                0);
      const auto stop = run_dlsm("run " + p->file + t + "--out '" + part.string() + "' " + p->extra +
                                     " --stop-after " + std::to_string(p->steps / 2),
                                 part / "log");
      ASSERT_EQ(stop.exit_code, 0) << stop.output;
      EXPECT_NE(stop.output.find("Resume with: dlsm run --resume"), std::string::npos) << stop.output;
      const auto res =
          run_dlsm("run --resume '" + (part / "checkpoint.h5").string() + "'" + t, part / "log2");
      ASSERT_EQ(res.exit_code, 0) << res.output;
      expect_same_run(full, part);
      if (p != &kIntact && p != &kIntactCorrected) {
        const auto s = summary(full);
        // The probe must exercise the histories that a checkpoint has to carry.
        EXPECT_GT(s["global"]["broken_continuum_bonds"].get<int>(), 0);
        EXPECT_GT(s["global"]["broken_joint_bonds"].get<int>(), 0);
        EXPECT_GT(s["global"]["sliding_joint_bonds"].get<int>(), 0);
      }
      std::filesystem::remove_all(full);
      std::filesystem::remove_all(part);
    }
  }
}

TEST(Restart, PeriodicCheckpointsResumeToTheSameEnd) {
  const auto full = temp_dir("pfull"), part = temp_dir("ppart"), again = temp_dir("pagain");
  const std::string args = " -q " + kJointed.extra;
  ASSERT_EQ(run_dlsm("run " + kJointed.file + args + " --out '" + full.string() + "' --checkpoint-every 150",
                     full / "log")
                .exit_code,
            0);
  // The last checkpoint (step 300) resumes into a copy of the directory and ends identically.
  std::filesystem::copy(full, part, std::filesystem::copy_options::recursive);
  ASSERT_EQ(run_dlsm("run --resume '" + (part / "checkpoint.h5").string() + "' -q", part / "log2").exit_code,
            0);
  expect_same_run(full, part);
  // Simulated-time checkpoints: every 0.05 s.
  ASSERT_EQ(
      run_dlsm("run " + kJointed.file + args + " --out '" + again.string() + "' --checkpoint-every 0.05s",
               again / "log")
          .exit_code,
      0);
  EXPECT_TRUE(std::filesystem::exists(again / "checkpoint.h5"));
  for (const auto& d : {full, part, again}) std::filesystem::remove_all(d);
}

TEST(Restart, SigintCheckpointsAndResumesToTheUninterruptedState) {
  const auto full = temp_dir("sfull"), part = temp_dir("spart");
  // A longer run so that the signal arrives mid-way.
  const std::string args = " -q --set stages.0.steps=20000 ";
  ASSERT_EQ(run_dlsm("run " + kJointed.file + args + "--out '" + full.string() + "'", full / "log").exit_code,
            0);
  const std::string cmd = std::string(DLSM_BINARY) + " run " + kJointed.file + args + "--out '" +
                          part.string() + "' > '" + (part / "log").string() +
                          "' 2>&1 & pid=$!; sleep 0.5; kill -INT $pid; wait $pid; echo $? > '" +
                          (part / "code").string() + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const std::string code = read_file(part / "code");
  const std::string log = read_file(part / "log");
  EXPECT_EQ(std::stoi(code), 130) << log;
  EXPECT_NE(log.find("interrupted in stage"), std::string::npos) << log;
  EXPECT_NE(log.find("Resume with: dlsm run --resume"), std::string::npos) << log;
  EXPECT_EQ(summary(part)["status"], "interrupted");
  const auto res = run_dlsm("run --resume '" + (part / "checkpoint.h5").string() + "' -q", part / "log2");
  ASSERT_EQ(res.exit_code, 0) << res.output;
  expect_same_run(full, part);
  std::filesystem::remove_all(full);
  std::filesystem::remove_all(part);
}

// A checkpoint holds the datasets of the joint groups its model uses only, so that adding a law to JointLaws
// changes no checkpoint of a model without it; and a checkpoint that does hold the empty datasets of unused
// laws (as those written before this rule did) resumes to the same end. The probe's joint is Mohr-Coulomb.
TEST(Restart, CheckpointsHoldOnlyTheJointGroupsInUse) {
  const auto full = temp_dir("lfull"), part = temp_dir("lpart");
  const std::string args = " -q " + kJointed.extra;
  ASSERT_EQ(
      run_dlsm("run " + kJointed.file + args + " --out '" + full.string() + "'", full / "log").exit_code, 0);
  ASSERT_EQ(run_dlsm("run " + kJointed.file + args + " --out '" + part.string() + "' --stop-after " +
                         std::to_string(kJointed.steps / 2),
                     part / "log")
                .exit_code,
            0);
  std::vector<std::string> unused;  // the datasets of every other law's group
  JointLaws::for_each([&](auto type, std::size_t) {
    using Law = typename decltype(type)::type;
    if (Law::kName == MohrCoulombJoint::kName) return;
    unused.push_back(std::string(Law::kName) + "_du0");
    std::apply([&](const auto&... fd) { (unused.push_back(std::string(Law::kName) + "_" + fd.name), ...); },
               Law::State::fields());
  });
  ASSERT_FALSE(unused.empty());
  const std::string file = (part / "checkpoint.h5").string();
  {
    const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    EXPECT_GT(H5Lexists(f, "mohr_coulomb_flags", H5P_DEFAULT), 0);
    for (const auto& n : unused) {
      EXPECT_LE(H5Lexists(f, n.c_str(), H5P_DEFAULT), 0) << n;
      // Add it back, empty: the layout of a checkpoint that lists every group.
      const hsize_t zero = 0;
      const hid_t space = H5Screate_simple(1, &zero, nullptr);
      const hid_t type = n.ends_with("_flags") ? H5T_NATIVE_UINT8 : H5T_NATIVE_DOUBLE;
      const hid_t ds = H5Dcreate2(f, n.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
      EXPECT_GE(ds, 0) << n;
      H5Dclose(ds);
      H5Sclose(space);
    }
    H5Fclose(f);
  }
  const auto res = run_dlsm("run --resume '" + file + "' -q", part / "log2");
  ASSERT_EQ(res.exit_code, 0) << res.output;
  expect_same_run(full, part);
  std::filesystem::remove_all(full);
  std::filesystem::remove_all(part);
}

// A model with a Barton-Bandis joint (examples/direct_shear, a short shear stage at 0.5 MPa that slides):
// stopped in the shear stage and resumed, it ends bitwise where the uninterrupted run ends, at 1 and 2
// threads.
TEST(Restart, BartonBandisJointResumesBitwise) {
  const std::string file = testing::example("direct_shear/direct_shear.toml");
  // A short consolidation (to a ratio of 1e-3) and 0.1 mm of shear, past the peak (0.06 mm at 0.5 MPa).
  const std::string extra =
      " --set stages.0.pressure.0.value=0.5e6 --set stages.0.until_ratio=1e-3 --set stages.1.duration=0.001";
  for (int threads : {1, 2}) {
    const std::string t = " -q --threads " + std::to_string(threads) + " ";
    const auto full = temp_dir("bbfull"), part = temp_dir("bbpart");
    ASSERT_EQ(run_dlsm("run " + file + t + "--out '" + full.string() + "'" + extra, full / "log").exit_code,
              0);
    const auto s = summary(full);
    // Three quarters into the shear stage, past the peak (reached after 60 % of it).
    const long long stop =
        s["stages"][0]["steps"].get<long long>() + s["stages"][1]["steps"].get<long long>() * 3 / 4;
    const auto r = run_dlsm(
        "run " + file + t + "--out '" + part.string() + "'" + extra + " --stop-after " + std::to_string(stop),
        part / "log");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const auto res = run_dlsm("run --resume '" + (part / "checkpoint.h5").string() + "'" + t, part / "log2");
    ASSERT_EQ(res.exit_code, 0) << res.output;
    expect_same_run(full, part);
    EXPECT_GT(s["global"]["sliding_joint_bonds"].get<int>(), 0);  // the checkpoint carried sliding histories
    std::filesystem::remove_all(full);
    std::filesystem::remove_all(part);
  }
}

// A damaged checkpoint is either refused with a message that names it, or (damage where nothing is read, such
// as unused bytes of the HDF5 file) resumes to exactly the state of the uninterrupted run: never a silently
// different run.
// Checkpoint format 4 changed only how the checksum hashes the datasets (in blocks, so that threads and ranks
// share it). tests/data/checkpoint_v3/ is a run of restart_sliding.toml with output.vtk = false stopped at
// step 200 by dlsm before that change (version 3), with its outputs: this dlsm resumes it to the
// uninterrupted run's end, bitwise.
// solver.joint_rotation = "removed" (model/joint_rotation.hpp): the rotations, couples and their clusters are
// recomputed from the checkpointed state at every step, so a run of the rock-mass cube at beta = 60 (its
// blocks shearing on the inclined joints) stopped halfway resumes bitwise, and 1 and 2 threads agree.
TEST(Restart, JointRotationRemovedResumesBitwiseOnAnyThreadCount) {
  const std::string file = testing::example("rock_mass/rock_mass.toml");
  const std::string extra = " --set joints.0.set.dip=60 --set stages.0.steps=600";
  std::vector<std::filesystem::path> ends;
  for (int threads : {1, 2}) {
    const std::string t = " -q --threads " + std::to_string(threads) + " ";
    const auto full = temp_dir("rotfull" + std::to_string(threads)), part = temp_dir("rotpart");
    ASSERT_EQ(run_dlsm("run " + file + t + "--out '" + full.string() + "'" + extra, full / "log").exit_code,
              0);
    const auto r = run_dlsm("run " + file + t + "--out '" + part.string() + "'" + extra + " --stop-after 300",
                            part / "log");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const auto res = run_dlsm("run --resume '" + (part / "checkpoint.h5").string() + "'" + t, part / "log2");
    ASSERT_EQ(res.exit_code, 0) << res.output;
    expect_same_run(full, part);
    std::filesystem::remove_all(part);
    ends.push_back(full);
  }
  expect_same_run(ends[0], ends[1]);
  for (const auto& d : ends) std::filesystem::remove_all(d);
}

TEST(Restart, VersionThreeCheckpointResumesToTheUninterruptedRun) {
  const auto data = std::filesystem::path(DLSM_SOURCE_DIR) / "tests/data/checkpoint_v3";
  EXPECT_EQ(io::read_checkpoint_header(data / "checkpoint.h5").version, 3);
  const auto full = temp_dir("v3full"), part = temp_dir("v3part");
  std::filesystem::remove_all(part);
  std::filesystem::copy(data, part, std::filesystem::copy_options::recursive);
  const auto a = run_dlsm("run " + kJointed.file + " -q --set output.vtk=false --out '" + full.string() + "'",
                          full / "log");
  ASSERT_EQ(a.exit_code, 0) << a.output;
  const auto b = run_dlsm("run --resume '" + (part / "checkpoint.h5").string() + "' -q", part / "log2");
  ASSERT_EQ(b.exit_code, 0) << b.output;
  expect_same_run(full, part);
  std::filesystem::remove_all(full);
  std::filesystem::remove_all(part);
}

TEST(Restart, CorruptCheckpointsAreRefusedOrHarmless) {
  const auto dir = temp_dir("corrupt");
  const auto ref = dir / "ref", part = dir / "part";
  ASSERT_EQ(run_dlsm("run " + kJointed.file + " -q --out '" + ref.string() + "'", dir / "log").exit_code, 0);
  ASSERT_EQ(
      run_dlsm("run " + kJointed.file + " -q --out '" + part.string() + "' --stop-after 100", dir / "log")
          .exit_code,
      0);
  const auto good = read_file(part / "checkpoint.h5");
  ASSERT_GT(good.size(), 1000u);
  struct Damage {
    std::string name;
    std::string bytes;
  };
  std::vector<Damage> damages;
  damages.push_back({"truncated", good.substr(0, good.size() / 2)});
  damages.push_back({"empty", ""});
  for (int k = 1; k < 20; ++k) {  // 8 flipped bytes at 5 %, 10 %, ..., 95 % of the file
    std::string b = good;
    const std::size_t at = static_cast<std::size_t>(0.05 * k * double(b.size()));
    for (std::size_t q = at; q < at + 8 && q < b.size(); ++q) b[q] = static_cast<char>(b[q] ^ 0x5a);
    damages.push_back({"flipped at " + std::to_string(5 * k) + " %", b});
  }
  int refused = 0;
  for (const auto& d : damages) {
    const auto copy = dir / "copy";
    std::filesystem::remove_all(copy);
    std::filesystem::copy(part, copy, std::filesystem::copy_options::recursive);
    std::ofstream(copy / "checkpoint.h5", std::ios::binary | std::ios::trunc) << d.bytes;
    const auto r = run_dlsm("run --resume '" + (copy / "checkpoint.h5").string() + "' -q", dir / "log2");
    if (r.exit_code == 2) {
      ++refused;
      EXPECT_NE(r.output.find("checkpoint.h5"), std::string::npos) << d.name << ": " << r.output;
      const bool clear =
          r.output.find("corrupt") != std::string::npos || r.output.find("truncated") != std::string::npos;
      EXPECT_TRUE(clear) << d.name << ": " << r.output;
    } else {
      EXPECT_EQ(r.exit_code, 0) << d.name << ": " << r.output;
      EXPECT_EQ(summary(copy)["state_digest"], summary(ref)["state_digest"])
          << d.name << " resumed differently";
    }
  }
  std::printf("%d of %zu damaged checkpoints refused, the others resumed to the uninterrupted state\n",
              refused, damages.size());
  EXPECT_GE(refused, 3);  // at least the truncated, the empty and one flip in the data are refused
  const auto missing = run_dlsm("run --resume '" + (dir / "nope.h5").string() + "' -q", dir / "log3");
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.output.find("does not exist"), std::string::npos) << missing.output;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace dlsm
