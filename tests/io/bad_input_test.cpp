// Every class of bad input stops before anything runs, with a message naming the key, the value and
// what was expected, and exit code 2.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <ostream>
#include <string>
#include <vector>

#include "support/cli_support.hpp"

namespace dlsm {
namespace {

const char* kValidCase = R"(title = "bad input probe"
[lattice]
type = "cubic2"
particle_size = 1.0
[materials.rock]
E = 1.0e9
nu = 0.2
density = 2450.0
[[bodies]]
name = "block"
material = "rock"
box = { min = [0.0, 0.0, 0.0], max = [4.0, 4.0, 4.0] }
[[output.monitors]]
name = "top"
face = "z+"
[[stages]]
name = "load"
steps = 10
[[stages.fix]]
face = "z-"
components = "z"
[[stages.pressure]]
face = "z+"
value = 1.0e6
)";

// A valid stochastic set, for the probes of the `dfn` geometry to edit.
const std::string kDfn = R"(
[[joints]]
name = "set1"
kn = 1e8
ks = 1e8
friction = 30.0
[joints.dfn]
orientation = { dip = 60.0, dip_direction = 120.0, kappa = 20.0 }
size = { distribution = "power_law", r_min = 0.5, r_max = 2.0, exponent = 2.5 }
shape = { sides = 6 }
p32 = 0.5
)";

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto pos = s.find(from);
  if (pos == std::string::npos) throw std::runtime_error("probe text not found: " + from);
  return s.replace(pos, from.size(), to);
}

struct Probe {
  const char* name;
  std::string text;                 // case file content
  std::string extra;                // extra command-line arguments
  std::vector<std::string> expect;  // substrings the message must contain
};

// Names the probe in test listings (instead of the bytes of the struct).
void PrintTo(const Probe& p, std::ostream* os) {
  *os << p.name;
}

class BadInput : public ::testing::TestWithParam<Probe> {};

TEST_P(BadInput, StopsWithClearMessageBeforeRunning) {
  const Probe& p = GetParam();
  const auto dir = testing::temp_dir(std::string("bad_") + p.name);
  const auto file = dir / "case.toml";
  std::ofstream(file) << p.text;
  const auto out = dir / "out";
  for (const char* cmd : {"check", "run"}) {
    std::string args = std::string(cmd) + " '" + file.string() + "' " + p.extra;
    if (std::string(cmd) == "run") args += " -q --out '" + out.string() + "'";
    const auto r = testing::run_dlsm(args, dir / "log.txt");
    EXPECT_EQ(r.exit_code, 2) << cmd << ": " << r.output;
    for (const auto& s : p.expect)
      EXPECT_NE(r.output.find(s), std::string::npos) << cmd << " output: " << r.output << "\nmissing: " << s;
    EXPECT_EQ(r.output.find("internal"), std::string::npos) << r.output;
  }
  EXPECT_FALSE(std::filesystem::exists(out)) << "nothing may be written for bad input";
  std::filesystem::remove_all(dir);
}

const std::string V = kValidCase;

// Every probe: one edit of the valid case each.
const std::vector<Probe>& probes() {
  static const std::vector<Probe> list{
      Probe{"unknown_key",
            replace(V, "density = 2450.0", "densty = 2450.0"),
            "",
            {"unknown key 'materials.rock.densty'", "did you mean 'density'"}},
      Probe{"unknown_top_level",
            V + "\n[solvr]\nsafety_factor = 0.3\n",
            "",
            {"unknown key 'solvr'", "did you mean 'solver'"}},
      Probe{"missing_key",
            replace(V, "E = 1.0e9\n", ""),
            "",
            {"missing key 'materials.rock.E'", "Young's modulus"}},
      // A gap threshold that bonds fewer or more than the lattice's two nearest shells (cubic II: 0.4142 to
      // 0.7321; bcc: 0.1547 to 0.6330) would give springs of another E and nu.
      Probe{"gap_threshold_one_shell",
            replace(V, "particle_size = 1.0", "particle_size = 1.0\ngap_threshold = 0.3"),
            "",
            {"lattice.gap_threshold = 0.3", "(0.4142, 0.7321)", "\"cubic2\""}},
      Probe{"gap_threshold_three_shells_bcc",
            replace(V, "type = \"cubic2\"\nparticle_size = 1.0",
                    "type = \"bcc\"\nparticle_size = 1.0\ngap_threshold = 0.7"),
            "",
            {"lattice.gap_threshold = 0.7", "(0.1547, 0.6330)", "\"bcc\""}},
      Probe{"missing_stages", V.substr(0, V.find("[[stages]]")), "", {"missing key 'stages'"}},
      Probe{"wrong_type",
            replace(V, "E = 1.0e9", "E = \"stiff\""),
            "",
            {"materials.rock.E = \"stiff\"", "expected Young's modulus in Pa: a positive number"}},
      Probe{"nu_out_of_range",
            replace(V, "nu = 0.2", "nu = 0.6"),
            "",
            {"materials.rock.nu = 0.6", "Poisson's ratio", "(-1, 0.5)"}},
      Probe{"negative_density",
            replace(V, "density = 2450.0", "density = -2450.0"),
            "",
            {"materials.rock.density = -2450.0", "a positive number"}},
      Probe{"negative_size",
            replace(V, "particle_size = 1.0", "particle_size = -1.0"),
            "",
            {"lattice.particle_size = -1.0", "a positive number"}},
      Probe{"inverted_box",
            replace(V, "max = [4.0, 4.0, 4.0]", "max = [4.0, -4.0, 4.0]"),
            "",
            {"bodies[0].box.max", "positive size"}},
      Probe{"body_without_particles",
            V + "\n[[bodies]]\nname = \"sliver\"\nmaterial = \"rock\"\nbox = { min = [10.0, 0.0, 0.0], max "
                "= [10.2, 0.2, 0.2] }\n",
            "",
            {"body 'sliver' contains no particles"}},
      Probe{"joint_set_unknown_body",
            V + "\n[[joints]]\nname = \"set\"\nkn = 1e9\nks = 1e9\nfriction = 30.0\nset = { dip = 80.0, "
                "dip_direction = 270.0, point = [2.0, 2.0, 2.0], spacing = 1.0, body = \"blok\" }\n",
            "",
            {"joints[0].set.body = \"blok\"", "the name of a body", "did you mean \"block\""}},
      Probe{"unknown_material",
            replace(V, "material = \"rock\"", "material = \"rok\""),
            "",
            {"bodies[0].material = \"rok\"", "did you mean \"rock\""}},
      Probe{"bad_face",
            replace(V, "face = \"z-\"", "face = \"z*\""),
            "",
            {"stages[0].fix[0].face = \"z*\"", "one of"}},
      Probe{"bad_components",
            replace(V, "components = \"z\"", "components = \"w\""),
            "",
            {"stages[0].fix[0].components = \"w\"", "letters x, y, z"}},
      Probe{"empty_region",
            replace(V, "face = \"z-\"", "region = { min = [20.0, 20.0, 20.0], max = [21.0, 21.0, 21.0] }"),
            "",
            {"stages[0].fix[0]", "contains no particle"}},
      Probe{"no_stage_end", replace(V, "steps = 10\n", ""), "", {"stages[0]", "'duration'", "'until_ratio'"}},
      Probe{"toml_syntax", replace(V, "nu = 0.2", "nu = = 0.2"), "", {"case.toml:7", "TOML syntax error"}},
      Probe{"bad_override_index",
            V,
            "--set 'stages[3].steps=5'",
            {"--set 'stages[3].steps=5'", "not an index"}},
      Probe{"override_wrong_value",
            V,
            "--set materials.rock.nu=abc",
            {"materials.rock.nu = \"abc\"", "Poisson's ratio"}},
      Probe{"joint_cuts_no_bond",
            V + "\n[[joints]]\nname = \"j1\"\nkn = 1e8\nks = 1e8\nfriction = 30.0\n"
                "plane = { dip = 0.0, dip_direction = 0.0, point = [2.0, 2.0, 3.5] }\n",
            "",
            {"joint 'j1' cuts no bond"}},
      // Item 8: a disc of radius 0.5 d in a layer of particles, centred between four: too small for the
      // lattice; the message names the particle size and the radius that would do.
      Probe{"joint_disc_too_small",
            V + "\n[[joints]]\nname = \"j1\"\nkn = 1e8\nks = 1e8\nfriction = 30.0\n"
                "disc = { dip = 0.0, dip_direction = 0.0, centre = [2.0, 2.0, 2.5], radius = 0.5 }\n",
            "",
            {"joint 'j1' cuts no bond", "disc of radius 0.4996 m", "lattice.particle_size = 1 m",
             "use lattice.particle_size <= 0.4996 m, or a joint of radius >= 1 m"}},
      Probe{"joint_friction_out_of_range",
            V + "\n[[joints]]\nname = \"j1\"\nkn = 1e8\nks = 1e8\nfriction = 95.0\n"
                "plane = { dip = 0.0, dip_direction = 0.0, point = [2.0, 2.0, 2.0] }\n",
            "",
            {"joints[0].friction = 95.0", "friction angle in degrees", "[0, 90)"}},
      Probe{"joint_negative_stiffness",
            V + "\n[[joints]]\nname = \"j1\"\nkn = -1e8\nks = 1e8\nfriction = 30.0\n"
                "plane = { dip = 0.0, dip_direction = 0.0, point = [2.0, 2.0, 2.0] }\n",
            "",
            {"joints[0].kn = -100000000.0", "joint normal stiffness in Pa/m: a positive number"}},
      Probe{"joint_mesh_missing",
            V + "\n[[joints]]\nname = \"j1\"\nkn = 1e8\nks = 1e8\nfriction = 30.0\n"
                "mesh = { file = \"no_such_mesh.stl\" }\n",
            "",
            {"joints[0].mesh.file", "no_such_mesh.stl"}},
      Probe{"joint_outside_model",
            V + "\n[[joints]]\nname = \"j1\"\nkn = 1e8\nks = 1e8\nfriction = 30.0\n"
                "disc = { dip = 0.0, dip_direction = 0.0, centre = [50.0, 50.0, 2.0], radius = 1.0 }\n",
            "",
            {"joint 'j1' has no triangle inside the model"}},
      Probe{"joint_two_geometries",
            V + "\n[[joints]]\nname = \"j1\"\nkn = 1e8\nks = 1e8\nfriction = 30.0\n"
                "plane = { dip = 0.0, dip_direction = 0.0, point = [2.0, 2.0, 2.0] }\n"
                "disc = { dip = 0.0, dip_direction = 0.0, centre = [2.0, 2.0, 2.0], radius = 1.0 }\n",
            "",
            {"joints[0]: expected exactly one of 'plane', 'disc'"}},
      Probe{"stage_unknown_joint",
            V + "\n[[joints]]\nname = \"j1\"\nkn = 1e8\nks = 1e8\nfriction = 30.0\n"
                "plane = { dip = 0.0, dip_direction = 0.0, point = [2.0, 2.0, 2.0] }\n"
                "[[stages]]\nname = \"two\"\nsteps = 5\n[stages.joints.j2]\nfriction = 20.0\n",
            "",
            {"stages[1].joints.j2", "did you mean \"j1\""}},
      Probe{"monitor_name_with_comma",
            replace(V, "name = \"top\"", "name = \"to,p\""),
            "",
            {"output.monitors[0].name = \"to,p\"", "letters, digits"}},
      Probe{"monitor_name_empty",
            replace(V, "name = \"top\"", "name = \"\""),
            "",
            {"output.monitors[0].name = \"\"", "a name of 1 to 100"}},
      Probe{"stage_name_with_quote",
            replace(V, "name = \"load\"", "name = 'lo\"ad'"),
            "",
            {"stages[0].name", "without commas, quotes"}},
      Probe{"steps_and_duration",
            replace(V, "steps = 10\n", "steps = 10\nduration = 1.0\n"),
            "",
            {"stages[0].steps = 10", "either 'steps' or 'duration', not both"}},
      Probe{"density_1e300",
            replace(V, "density = 2450.0", "density = 1e300"),
            "",
            {"materials.rock.density = 1e+300", "wave speed", "m/s"}},
      Probe{"E_1e_minus_300",
            replace(V, "E = 1.0e9", "E = 1e-300"),
            "",
            {"materials.rock.E = 1e-300", "wave speed"}},
      Probe{"time_step_subnormal",
            V + "\n[solver]\ntime_step = 1e-320\n",
            "",
            {"solver.time_step", "a positive normal floating-point number"}},
      Probe{"kinematics_misspelt",
            V + "\n[solver]\nkinematics = \"larg\"\n",
            "",
            {"solver.kinematics", "one of \"small\", \"large\"", "did you mean \"large\""}},
      Probe{"joint_rotation_misspelt",
            V + "\n[solver]\njoint_rotation = \"remove\"\n",
            "",
            {"solver.joint_rotation", "one of \"kept\", \"removed\"", "did you mean \"removed\""}},
      Probe{"joint_rotation_removed_with_initial_stress",
            replace(V, "steps = 10\n",
                    "steps = 10\ninitial_stress = { stress = [-1e6, -1e6, -1e6, 0, 0, 0] }\n") +
                "\n[solver]\njoint_rotation = \"removed\"\n",
            "",
            {"solver.joint_rotation = \"removed\" with stages.0.initial_stress",
             "expected solver.joint_rotation = \"kept\""}},
      Probe{"collinear_polygon",
            V + "\n[[joints]]\nname = \"j1\"\nkn = 1e8\nks = 1e8\nfriction = 30.0\n"
                "polygon = { vertices = [[0.5, 0.5, 2.0], [1.5, 1.5, 2.0], [2.5, 2.5, 2.0]] }\n",
            "",
            {"joints[0].polygon.vertices", "lie on one line"}},
      Probe{"no_bonds",
            replace(V, "max = [4.0, 4.0, 4.0]", "max = [1.0, 1.0, 1.0]"),
            "",
            {"the model has no bonds", "two particles thick"}},
      Probe{"dfn_without_orientation",
            V + replace(kDfn, "orientation = { dip = 60.0, dip_direction = 120.0, kappa = 20.0 }\n", ""),
            "",
            {"missing key 'joints[0].dfn.orientation'"}},
      Probe{"dfn_negative_kappa",
            V + replace(kDfn, "kappa = 20.0", "kappa = -1.0"),
            "",
            {"joints[0].dfn.orientation.kappa = -1.0", "Fisher concentration K", "a positive number"}},
      Probe{"dfn_bootstrap_lengths",
            V + replace(kDfn, "dip = 60.0, dip_direction = 120.0, kappa = 20.0",
                        "dips = [60.0, 50.0], dip_directions = [120.0]"),
            "",
            {"joints[0].dfn.orientation.dip_directions", "as many dip directions as dips (2 dips, 1"}},
      Probe{"dfn_r_max_below_r_min",
            V + replace(kDfn, "r_max = 2.0", "r_max = 0.2"),
            "",
            {"joints[0].dfn.size.r_max = 0.2", "a radius above r_min = 0.5"}},
      Probe{"dfn_unknown_distribution",
            V + replace(kDfn, "\"power_law\"", "\"powerlaw\""),
            "",
            {"joints[0].dfn.size.distribution = \"powerlaw\"", "\"power_law\""}},
      Probe{"dfn_fractional_sides",
            V + replace(kDfn, "sides = 6", "sides = 6.5"),
            "",
            {"joints[0].dfn.shape.sides = 6.5", "number of polygon sides: an integer in [3, 1024]"}},
      Probe{"dfn_p32_and_count",
            V + replace(kDfn, "p32 = 0.5", "p32 = 0.5\ncount = 3"),
            "",
            {"joints[0].dfn: expected exactly one of 'p32'", "or 'count'"}},
      Probe{"dfn_p32_too_high",
            V + replace(kDfn, "p32 = 0.5", "p32 = 1e6"),
            "",
            {"joints[0].dfn.p32 = 1000000.0", "at most 100000 fractures", "3.82e+07 fractures"}},
      Probe{"dfn_negative_seed",
            "seed = -1\n" + V + kDfn,
            "",
            {"seed = -1", "seed of the stochastic fracture sets", "[0, 2^53]"}},
      Probe{"dfn_file_missing",
            V + "\n[[joints]]\nname = \"j1\"\nkn = 1e8\nks = 1e8\nfriction = 30.0\n"
                "dfn_file = { file = \"no_such.fab\" }\n",
            "",
            {"joints[0].dfn_file.file", "no_such.fab"}},
      Probe{"huge_model",
            replace(V, "particle_size = 1.0", "particle_size = 1.0e-4"),
            "",
            {"lattice.particle_size = 0.0001", "particles", "GB of memory"}}};
  return list;
}

INSTANTIATE_TEST_SUITE_P(Classes, BadInput, ::testing::ValuesIn(probes()),
                         [](const ::testing::TestParamInfo<Probe>& param_info) {
                           return std::string(param_info.param.name);
                         });

// The probes as files NAME.toml (the case) and NAME.args (the extra arguments) in DLSM_BAD_INPUT_DUMP (or a
// temporary directory): the Python module's tests (tests/python/test_case.py) run each through the module
// and the program and compare the messages.
TEST(BadInputProbes, WrittenAsFiles) {
  const char* env = std::getenv("DLSM_BAD_INPUT_DUMP");
  const auto dir = env ? std::filesystem::path(env) : testing::temp_dir("bad_probes");
  std::filesystem::create_directories(dir);
  for (const auto& p : probes()) {
    EXPECT_NE(p.text + p.extra, std::string(kValidCase)) << p.name << " makes no edit";
    std::ofstream(dir / (std::string(p.name) + ".toml")) << p.text;
    std::ofstream(dir / (std::string(p.name) + ".args")) << p.extra;
  }
  std::size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) files += e.path().extension() == ".toml";
  EXPECT_GE(files, probes().size());
  if (!env) std::filesystem::remove_all(dir);
}

TEST(BadInputFile, MissingCaseFile) {
  const auto dir = testing::temp_dir("missing");
  const auto r = testing::run_dlsm("check '" + (dir / "nope.toml").string() + "'", dir / "log.txt");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("nope.toml' does not exist"), std::string::npos) << r.output;
  std::filesystem::remove_all(dir);
}

TEST(BadInputFile, ValidProbeIsAccepted) {
  // The probes above differ from this case by one edit each, so each failure is due to that edit.
  const auto dir = testing::temp_dir("valid");
  std::ofstream(dir / "case.toml") << kValidCase;
  const auto r = testing::run_dlsm("check '" + (dir / "case.toml").string() + "'", dir / "log.txt");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("OK (64 particles"), std::string::npos) << r.output;
  std::filesystem::remove_all(dir);
}

TEST(BadInputFile, ValidDfnProbeIsAccepted) {
  // The dfn probes differ from this case by one edit each.
  const auto dir = testing::temp_dir("valid_dfn");
  std::ofstream(dir / "case.toml") << std::string(kValidCase) + kDfn;
  const auto r = testing::run_dlsm("check '" + (dir / "case.toml").string() + "'", dir / "log.txt");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace dlsm
