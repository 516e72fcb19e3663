#include "dlsm/run/docs.hpp"

#include <fmt/format.h>

#include "dlsm/io/dfn_case.hpp"
#include "dlsm/lattice/lattice.hpp"
#include "dlsm/laws/contact.hpp"
#include "dlsm/laws/law_list.hpp"
#include "dlsm/model/model.hpp"
#include "dlsm/solver/conditions.hpp"
#include "dlsm/solver/settings.hpp"

namespace dlsm {

namespace {

template <class List>
std::string law_sections(const char* heading, const char* key) {
  std::string out;
  List::for_each([&](auto type, std::size_t k) {
    using Law = typename decltype(type)::type;
    out += fmt::format("### {} `{} = \"{}\"`{}\n\n", heading, key, Law::kName, k == 0 ? " (default)" : "");
    if constexpr (requires { Law::kSummary; }) out += fmt::format("{}.\n\n", Law::kSummary);
    out += Law::params().empty() ? "No parameters.\n\n" : markdown_table(Law::params()) + "\n";
  });
  return out;
}

}  // namespace

std::string case_file_reference() {
  std::string s = std::string(kGeneratedDocsBegin) + "\n\n";
  s += "### `lattice.type`\n\n| value | lattice |\n|---|---|\n";
  for (const auto& k : lattice_kinds())
    s += fmt::format("| `\"{}\"`{} | {} |\n", k.name, k.type == LatticeType::kCubic2 ? " (default)" : "",
                     k.doc);
  s += "\n### `[materials.NAME]`: every material\n\n" + markdown_table(Material::params()) + "\n";
  s += "plus `law` (the continuum law, default `\"" + std::string(ContinuumLaws::names[0]) +
       "\"`; every material of a case uses the same one) and that law's parameters:\n\n";
  s += law_sections<ContinuumLaws>("Continuum law", "law");
  s += "### `[[joints]]`: the joint law and its parameters\n\n"
       "`law` picks the law (default `\"" +
       std::string(JointLaws::names[0]) + "\"`); the joint then takes that law's parameters:\n\n";
  s += law_sections<JointLaws>("Joint law", "law");
  s += io::dfn_reference();
  s += "### `[solver]`\n\n" + markdown_table(SolverParams::params()) + "\n";
  s += fmt::format("`{}`: {}\n\n", SolverParams::kinematics_choice().key,
                   SolverParams::kinematics_choice().doc);
  s += markdown_table(SolverParams::kinematics_choice()) + "\n";
  s += fmt::format("`{}`: {}\n\n", SolverParams::joint_rotation_choice().key,
                   SolverParams::joint_rotation_choice().doc);
  s += markdown_table(SolverParams::joint_rotation_choice()) + "\n";
  s += "### `[contact]`: new contacts (needs `solver.kinematics = \"large\"`)\n\n"
       "With this table, particles not joined by an active bond push each other apart when closer than the "
       "contact distance (linear normal spring, compression only) and resist sliding by Coulomb friction "
       "(incremental shear spring). Pairs across a joint take the joint's stiffness and friction.\n\n" +
       markdown_table(ContactParams::params()) + "\n";
  s += "### `damping = { ... }` of a stage\n\n" + markdown_table(Damping::params()) + "\n";
  s += "A stage can change any material or joint parameter above (`[stages.materials.NAME]`, "
       "`[stages.joints.NAME]`), with the same checks.\n\n";
  return s + kGeneratedDocsEnd + "\n";
}

}  // namespace dlsm
