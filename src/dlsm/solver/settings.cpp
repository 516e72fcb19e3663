#include "dlsm/solver/settings.hpp"

namespace dlsm {

const ParamTable<SolverParams>& SolverParams::params() {
  static const ParamTable<SolverParams> table{
      {"safety_factor", &SolverParams::safety_factor, 0.5, in_range(0.0, 2.0, true, false), "",
       "fraction of the estimated critical time step",
       "time step = safety x min over particles sqrt(2m / sum(kn + |ks|))"}};
  return table;
}

const ChoiceParam& SolverParams::kinematics_choice() {
  static const ChoiceParam choice{
      "kinematics",
      "how the bonds see the motion",
      {{"small",
        "the paper's linearised springs: reference bond directions and lengths, strain sym(grad u); a rigid "
        "rotation by theta strains the bonds by about theta^2 / 2"},
       {"large",
        "normal springs along the current bond with its current length, shear springs from each "
        "particle's strain with its rigid rotation removed (polar decomposition F = R U) and rotated back, "
        "joint bonds in the frame that turns with their blocks: any rigid motion gives no force (slower: "
        "a scalar path)"}}};
  return choice;
}

const ChoiceParam& SolverParams::joint_rotation_choice() {
  static const ChoiceParam choice{
      "joint_rotation",
      "what a joint bond's springs act on in small kinematics",
      {{"kept",
        "the whole relative displacement u_j - u_i (the paper's Eq. 29): a rotation w of the blocks loads "
        "the joint bonds by w x (x_j - x_i), and a free body's blocks turn to relieve them (an inclined "
        "joint is then about 0.6 times as stiff in shear as its ks, at any particle size)"},
       {"removed",
        "the jump across the joint: u_j - u_i with the rotation of the rock on either side taken out (each "
        "particle's local rotation, the skew part of its strain cluster's displacement gradient, and the "
        "joint bonds' reactions on those clusters), so that a rotation of the rock loads no joint bond, as "
        "in large kinematics. Experimental: refused with an initial stress, and a joint stiff against one "
        "particle gap of rock (kn d / E >~ 1) can open under its block's own weight (docs/VERIFICATION.md "
        "\"Rock mass\")"}}};
  return choice;
}

}  // namespace dlsm
