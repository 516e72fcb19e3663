// The defects of issue 12 and the guards against their classes (docs/RELIABILITY.md): group signals at random
// moments, output directories reused or shared, history rows, joints larger than the model, bodies far apart,
// stalled stages, usage errors, hints, the codes of the bond frames.
#include <gtest/gtest.h>
#include <signal.h>
#include <toml++/toml.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <random>
#include <set>
#include <string>
#include <thread>

#include "support/cli_support.hpp"

// AddressSanitizer: GCC defines __SANITIZE_ADDRESS__, Clang (the asan preset) reports it by __has_feature.
#if defined(__SANITIZE_ADDRESS__)
#define DLSM_TEST_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define DLSM_TEST_UNDER_ASAN 1
#endif
#endif
#ifndef DLSM_TEST_UNDER_ASAN
#define DLSM_TEST_UNDER_ASAN 0
#endif

namespace dlsm {
namespace {

using namespace dlsm::testing;
namespace fs = std::filesystem;

const std::string kSliding = std::string(DLSM_SOURCE_DIR) + "/tests/data/restart_sliding.toml";

// A 1 m cube of 10 x 10 x 10 particles under gravity on a fixed base (about 1000 steps).
const char* kCube = R"([lattice]
particle_size = 0.1
[materials.rock]
E = 1.0e9
nu = 0.2
density = 2500.0
[[bodies]]
name = "cube"
material = "rock"
box = { min = [0.0, 0.0, 0.0], max = [1.0, 1.0, 1.0] }
[output]
history_every = 10
vtk = false
[[output.monitors]]
name = "top"
face = "z+"
[[stages]]
name = "settle"
steps = 1000
gravity = [0.0, 0.0, -9.81]
damping = { local = 0.7 }
[[stages.fix]]
face = "z-"
)";

bool has_temporaries(const fs::path& dir) {
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.path().extension() == ".tmp") return true;
  return false;
}

// Item 1: `timeout`-style group signals (SIGTERM to the process group, then again moments later) at random
// moments, checkpoints being written all the time: every run stops with a consistent checkpoint and flushed
// outputs, leaves no temporary file, and resumes to the uninterrupted run's state.
TEST(Reliability, GroupSignalsAtRandomMomentsLeaveAResumableRun) {
  const auto dir = temp_dir("groupsig");
  const auto ref = dir / "ref";
  ASSERT_EQ(run_dlsm("run " + kSliding + " -q --out '" + ref.string() + "'", dir / "log").exit_code, 0);
  const auto digest = summary(ref)["state_digest"];
  std::mt19937 rng(std::random_device{}());
  std::uniform_int_distribution<int> start_ms(0, 850), gap_ms(0, 60);
  int interrupted = 0;
  for (int trial = 0; trial < 5; ++trial) {
    // Not "t" + std::to_string(trial): GCC 12 at -O3 warns (-Wrestrict, a false positive) on that operator+.
    const auto out = dir / std::string("t").append(std::to_string(trial));
    const pid_t pid = spawn_dlsm({"run", kSliding, "-q", "--checkpoint-every", "3", "--out", out.string()},
                                 dir / std::string("log").append(std::to_string(trial)));
    // The moments count from the run's lock on its directory: its signal handlers are installed by then (no
    // program can handle a signal before its main(), which on a loaded machine can take over 50 ms).
    for (int k = 0; k < 10000 && !fs::exists(out / ".dlsm-lock"); ++k)
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    std::this_thread::sleep_for(std::chrono::milliseconds(start_ms(rng)));
    ::kill(-pid, SIGTERM);
    std::this_thread::sleep_for(std::chrono::milliseconds(gap_ms(rng)));
    ::kill(-pid, SIGTERM);  // the group's second copy
    const int code = wait_dlsm(pid);
    ASSERT_TRUE(code == 130 || code == 0) << "trial " << trial << " exit " << code;
    EXPECT_FALSE(has_temporaries(out)) << "trial " << trial;
    ASSERT_TRUE(fs::exists(out / "summary.json")) << "trial " << trial;
    if (code == 130) {
      ++interrupted;
      EXPECT_EQ(summary(out)["status"], "interrupted");
      const auto r = run_dlsm("run --resume '" + (out / "checkpoint.h5").string() + "' -q", dir / "log_r");
      ASSERT_EQ(r.exit_code, 0) << r.output;
    }
    EXPECT_EQ(summary(out)["state_digest"], digest) << "trial " << trial;
  }
  std::printf("%d of 5 runs interrupted and resumed to the uninterrupted state\n", interrupted);
  fs::remove_all(dir);
}

// Items 2 and 3: a directory holding another run's results is refused (or replaced with --force); a resume
// proves its checkpoint belongs to the outputs beside it; a second run into a directory in use is refused
// with the holder's pid.
TEST(Reliability, OutputDirectoryBelongsToOneRun) {
  const auto dir = temp_dir("ownership");
  const auto out = dir / "out";
  const std::string cube = write_case(dir, "cube.toml", kCube);
  ASSERT_EQ(
      run_dlsm("run " + kSliding + " -q --stop-after 50 --out '" + out.string() + "'", dir / "l").exit_code,
      0);
  fs::copy_file(out / "checkpoint.h5", dir / "old.h5");
  const auto again = run_dlsm("run " + cube + " -q --out '" + out.string() + "'", dir / "l");
  EXPECT_EQ(again.exit_code, 2) << again.output;
  EXPECT_NE(again.output.find("holds the results of another run"), std::string::npos) << again.output;
  EXPECT_NE(again.output.find("--force"), std::string::npos) << again.output;
  ASSERT_EQ(run_dlsm("run " + cube + " -q --force --out '" + out.string() + "'", dir / "l").exit_code, 0);
  EXPECT_FALSE(fs::exists(out / "checkpoint.h5")) << "--force leaves the old run's checkpoint";
  // The old run's checkpoint put back beside the new run's outputs: refused, nothing appended.
  fs::copy_file(dir / "old.h5", out / "checkpoint.h5");
  const std::string history = read_file(out / "history.csv");
  const auto resume = run_dlsm("run --resume '" + (out / "checkpoint.h5").string() + "' -q", dir / "l");
  EXPECT_EQ(resume.exit_code, 2) << resume.output;
  EXPECT_NE(resume.output.find("belong to run"), std::string::npos) << resume.output;
  EXPECT_EQ(read_file(out / "history.csv"), history);
  // A run in progress holds the directory.
  const auto busy = dir / "busy";
  const pid_t pid = spawn_dlsm({"run", cube, "-q", "--set", "stages.0.steps=2000000", "--out", busy.string()},
                               dir / "busy.log");
  for (int k = 0; k < 200 && !fs::exists(busy / "resolved.toml"); ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const auto second = run_dlsm("run " + cube + " -q --force --out '" + busy.string() + "'", dir / "l");
  ::kill(pid, SIGKILL);
  wait_dlsm(pid);
  EXPECT_EQ(second.exit_code, 2) << second.output;
  EXPECT_NE(second.output.find("in use by another dlsm run (pid " + std::to_string(pid) + ")"),
            std::string::npos)
      << second.output;
  // The lock dies with its holder (even killed): the directory can be taken over with --force.
  EXPECT_EQ(run_dlsm("run " + cube + " -q --force --out '" + busy.string() + "'", dir / "l").exit_code, 0);
  fs::remove_all(dir);
}

// Found by scripts/fault_injection.sh: SIGKILL during a checkpoint write left checkpoint.h5.tmp beside the
// resumed run's results for good. A run that takes the directory removes the temporaries of its own files
// that a killed writer left (the files themselves are the last complete versions), and nothing else.
TEST(Reliability, TemporariesOfAKilledWriterAreRemovedOnResume) {
  const auto dir = temp_dir("stale_tmp");
  const auto out = dir / "out";
  ASSERT_EQ(
      run_dlsm("run " + kSliding + " -q --stop-after 50 --out '" + out.string() + "'", dir / "l").exit_code,
      0);
  std::ofstream(out / "checkpoint.h5.tmp") << "half a checkpoint";
  std::ofstream(out / "summary.json.tmp") << "{";
  std::ofstream(out / "vtk" / "particles_000009.vtu.tmp") << "<VTKFile";
  std::ofstream(out / "notes.tmp") << "the user's";
  const auto r = run_dlsm("run --resume '" + (out / "checkpoint.h5").string() + "' -q", dir / "l");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* f : {"checkpoint.h5.tmp", "summary.json.tmp", "vtk/particles_000009.vtu.tmp"})
    EXPECT_FALSE(fs::exists(out / f)) << f;
  EXPECT_TRUE(fs::exists(out / "notes.tmp"));
  EXPECT_EQ(summary(out)["status"], "completed");
  fs::remove_all(dir);
}

// Item 4: no step appears twice in history.csv, also when a stage ends on a history step.
TEST(Reliability, HistoryHasOneRowPerStep) {
  const auto dir = temp_dir("rows");
  const std::string cube = write_case(dir, "cube.toml", kCube);
  ASSERT_EQ(run_dlsm("run " + cube + " -q --out '" + (dir / "o").string() + "'", dir / "l").exit_code, 0);
  const Csv h = read_csv(dir / "o" / "history.csv");
  std::set<long long> steps;
  for (std::size_t r = 0; r < h.rows(); ++r)
    EXPECT_TRUE(steps.insert(static_cast<long long>(h.at(r, "step"))).second) << "step " << h.at(r, "step");
  EXPECT_EQ(h.rows(), 101u);  // step 0, then every 10 steps to 1000
  fs::remove_all(dir);
}

// Item 6: a mesh joint far larger than the model counts only its part inside: its bonds represent the
// joint's area in the model, and the time step is the intact block's (not 45 000 times stiffer joint
// springs).
TEST(Reliability, MeshJointsAreClippedToTheModel) {
  const auto dir = temp_dir("bigmesh");
  std::ofstream(dir / "big.obj") << "v -150 -150 0.5\nv 150 -150 0.5\nv 0 150 0.5\nf 1 2 3\n";
  const std::string joint = std::string(kCube) + R"(
[[joints]]
name = "big"
kn = 1.0e9
ks = 1.0e9
friction = 30.0
mesh = { file = "big.obj" }
)";
  const std::string file = write_case(dir, "case.toml", joint);
  const std::string intact = write_case(dir, "intact.toml", kCube);
  ASSERT_EQ(
      run_dlsm("run " + file + " -q --set stages.0.steps=1 --out '" + (dir / "j").string() + "'", dir / "l")
          .exit_code,
      0);
  ASSERT_EQ(
      run_dlsm("run " + intact + " -q --set stages.0.steps=1 --out '" + (dir / "i").string() + "'", dir / "l")
          .exit_code,
      0);
  const auto rj = toml::parse_file((dir / "j" / "resolved.toml").string());
  const auto ri = toml::parse_file((dir / "i" / "resolved.toml").string());
  const double represented = toml_number(rj["derived"]["joints"]["big"]["represented_area"]);
  // The plane z = 0.5 through the 1 m^2 cube; every bond crossing it is cut, sum A^D = the clipped area
  // (1 m^2) up to rounding of the clipping.
  EXPECT_NEAR(represented, 1.0, 1e-9);
  const double dt_joint = toml_number(rj["derived"]["time_step"]),
               dt_intact = toml_number(ri["derived"]["time_step"]);
  // kn = 1e9 Pa/m over A^D = 0.01 m^2 is far softer than the rock's bonds: the time step stays the rock's.
  EXPECT_GT(dt_joint, 0.5 * dt_intact);
  fs::remove_all(dir);
}

// Item 7: memory and work follow the particles, not the bodies' bounding box: two 1 m^3 bodies 1e5 m apart
// build in well under a gigabyte of address space (the bounding box would need ~10^20 points).
TEST(Reliability, BodiesFarApartCostTheirParticlesOnly) {
  const auto dir = temp_dir("far");
  const std::string text = std::string(kCube) + R"(
[[bodies]]
name = "far"
material = "rock"
box = { min = [100000.0, 100000.0, 100000.0], max = [100001.0, 100001.0, 100001.0] }
)";
  const std::string file = write_case(dir, "far.toml", text);
#if DLSM_TEST_UNDER_ASAN
  // AddressSanitizer reserves ~15 TB of shadow address space at start-up, so an address-space limit cannot be
  // applied to a sanitized binary; the limit is tested by the ci preset, this build checks the run only.
  const std::string limit;
#else
  const std::string limit = "ulimit -v 1000000; ";
#endif
  const std::string cmd = "bash -c \"" + limit + "exec " + std::string(DLSM_BINARY) + " check '" + file +
                          "'\" > '" + (dir / "l").string() + "' 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << read_file(dir / "l");
  EXPECT_NE(read_file(dir / "l").find("OK (2000 particles"), std::string::npos) << read_file(dir / "l");
  fs::remove_all(dir);
}

// Item 9: check prints the derived values, the time step and each stage's steps and wall time estimate.
TEST(Reliability, CheckPrintsTheTimeStepAndTheStages) {
  const auto dir = temp_dir("check");
  const std::string cube = write_case(dir, "cube.toml", kCube);
  const auto r = run_dlsm("check " + cube, dir / "l");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  for (const char* s : {"[derived]", "time_step = ", "time step ", "settle", "steps", "wall time", "1000"})
    EXPECT_NE(r.output.find(s), std::string::npos) << s << "\n" << r.output;
  fs::remove_all(dir);
}

// Item 10: an until_ratio stage that cannot reach its target ends as stalled, with a warning, instead of
// running to max_steps.
TEST(Reliability, StalledStageEndsWithAWarning) {
  const auto dir = temp_dir("stall");
  // The cube falls freely (no support): the unbalanced force is its weight and the ratio stays near 1.
  std::string text = kCube;
  text.replace(text.find("steps = 1000"), 12, "until_ratio = 1e-12\nstall_steps = 300");
  text.erase(text.find("[[stages.fix]]"));
  const std::string file = write_case(dir, "stall.toml", text);
  const auto r = run_dlsm("run " + file + " --out '" + (dir / "o").string() + "'", dir / "l");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("ended as stalled"), std::string::npos) << r.output;
  const auto s = summary(dir / "o");
  EXPECT_EQ(s["stages"][0]["end"], "stalled");
  EXPECT_LT(s["stages"][0]["steps"].get<long long>(), 5000);
  fs::remove_all(dir);
}

// Item 12: every usage error exits 2 with a short message; --version; --threads above the cores warns;
// --quiet leaves out the informational lines.
TEST(Reliability, UsageErrorsExitTwo) {
  const auto dir = temp_dir("usage");
  const std::string cube = write_case(dir, "cube.toml", kCube);
  struct Usage {
    std::string args, expect;
  };
  const Usage cases[] = {
      {"run --threads 1" + std::string(308, '0') + " " + cube, "is not an integer >= 0"},
      {"run --stop-after -5 " + cube, "is not a positive integer"},
      {"run --out '' " + cube, "--out: an empty value"},
      {"bench --n 0", "is not a positive integer"},
      {"wedge --plane 400/130 --plane 60/220", "dip must be in [0, 90]"},
      {"wedge --plane 40/x --plane 60/220", "is not a number"},
      {"frobnicate", "error:"},
      {"run --no-such-option " + cube, "error:"},
  };
  for (const auto& u : cases) {
    const auto r = run_dlsm(u.args, dir / "l");
    EXPECT_EQ(r.exit_code, 2) << u.args << ": " << r.output;
    EXPECT_NE(r.output.find(u.expect), std::string::npos) << u.args << ": " << r.output;
    EXPECT_LT(r.output.size(), 400u) << "a short message: " << r.output;
  }
  const auto v = run_dlsm("--version", dir / "l");
  EXPECT_EQ(v.exit_code, 0);
  EXPECT_EQ(v.output.rfind("dlsm ", 0), 0u) << v.output;
  const auto many = run_dlsm(
      "run " + cube + " -q --threads 4096 --set stages.0.steps=2 --out '" + (dir / "m").string() + "'",
      dir / "l");
  EXPECT_EQ(many.exit_code, 0) << many.output;
  EXPECT_NE(many.output.find("exceeds the"), std::string::npos) << many.output;
  const auto quiet =
      run_dlsm("run " + cube + " -q --set stages.0.steps=2 --out '" + (dir / "q").string() + "'", dir / "l");
  EXPECT_EQ(quiet.output.find("model:"), std::string::npos) << quiet.output;
  EXPECT_EQ(quiet.output.find("time step"), std::string::npos) << quiet.output;
  fs::remove_all(dir);
}

// Item 13: the hints name what to change; the documented default un_star = inf is accepted as written.
TEST(Reliability, HintsNameWhatToChange) {
  const auto dir = temp_dir("hints");
  const std::string cube = write_case(dir, "cube.toml", kCube);
  const auto r = run_dlsm(
      "run " + cube + " -q --set solver.time_step=1e-3 --out '" + (dir / "o").string() + "'", dir / "l");
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("smaller solver.time_step"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("safety_factor"), std::string::npos) << r.output;
  const auto inf = run_dlsm("check " + cube + " --set materials.rock.un_star=inf", dir / "l");
  EXPECT_EQ(inf.exit_code, 0) << inf.output;
  fs::remove_all(dir);
}

// Item 14: the bond frames carry the meaning of their codes; a joint without cohesion or tensile strength
// slides and opens but never "breaks".
TEST(Reliability, BondFramesCarryTheirCodesAndStrengthlessJointsNeverBreak) {
  const auto dir = temp_dir("codes");
  const auto out = dir / "o";
  ASSERT_EQ(run_dlsm("run " + kSliding + " -q --set joints.0.cohesion=0 --set output.vtk=true --out '" +
                         out.string() + "'",
                     dir / "l")
                .exit_code,
            0);
  const auto s = summary(out);
  EXPECT_EQ(s["global"]["broken_joint_bonds"].get<int>(), 0);
  EXPECT_GT(s["global"]["sliding_joint_bonds"].get<int>(), 0);
  const std::string vtu = read_file(out / "vtk" / "bonds_000000.vtu");
  for (const char* s2 :
       {"<FieldData>", "state 2: joint sliding", "state 3: joint open", "kind 1: joint bond"})
    EXPECT_NE(vtu.find(s2), std::string::npos) << s2;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace dlsm
