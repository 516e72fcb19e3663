// Runtime dispatch of the step's kernels (strain, continuum and joint bond forces, integration). One binary
// carries them compiled for several instruction sets (kernels/targets.cpp, Google Highway's foreach_target:
// baseline x86-64 (SSE2), SSE4, AVX2+FMA, AVX-512 on x86-64; only the build's own target elsewhere, or with
// -march=native); at start-up the best one the CPU supports is chosen. DLSM_KERNEL=NAME in the environment
// (or select_kernel(), `dlsm bench --kernel`) forces another. Every kernel gives bitwise the same results
// (ARCHITECTURE.md "Kernels and rounding").
#pragma once

#include <string>
#include <string_view>
#include <tuple>
#include <vector>

#include "dlsm/laws/law_list.hpp"
#include "dlsm/model/bonds.hpp"
#include "dlsm/model/joint_bonds.hpp"
#include "dlsm/model/particles.hpp"

namespace dlsm {

struct JointEvent {
  std::size_t bond;
  std::uint8_t event;  // kJointBrokeTension or kJointBrokeShear
};

// The central-difference update of particles [first, n): prescribed components keep their velocity.
struct IntegrationStep {
  double dt = 0;
  double local_damping = 0;
  double viscous_damping = 0;
  Vec3 gravity = Vec3::Zero();
  std::size_t n = 0;
  std::size_t first = 0;  // a distributed step's first owned particle (solver/domain.hpp)
};

template <class Law>
using ContinuumForcesFn = void (*)(Particles&, ContinuumBonds&, const std::vector<Law>&,
                                   std::vector<std::size_t>&, std::vector<double>*);
template <class Law>
using StepSweepFn = void (*)(Particles&, ContinuumBonds&, const std::vector<Law>&, std::vector<std::size_t>&,
                             std::vector<double>*, const IntegrationStep*, const SlabWindow&);
template <class Law>
using JointForcesFn = void (*)(Particles&, JointGroup<Law>&, std::vector<JointEvent>&, std::vector<double>*,
                               SlabRange);

// The kernels of one target.
struct KernelTable {
  const char* name;  // "baseline", "sse4", "avx2", "avx512", ... (kernel_names())
  void (*strain)(Particles&, const ContinuumBonds&);
  ContinuumLaws::Tuple<ContinuumForcesFn> continuum_forces;
  ContinuumLaws::Tuple<StepSweepFn> strain_and_forces;  // strain, forces (and integration) in one sweep
  JointLaws::Tuple<JointForcesFn> joint_forces;
  void (*integrate)(Particles&, const IntegrationStep&);
};

// The active kernels. The first call chooses them: DLSM_KERNEL if set (throws InputError if it names no
// kernel of this binary or one this CPU cannot run), else the best the CPU supports.
const KernelTable& kernels();
// Name of the active kernel.
std::string_view kernel_name();
// Kernels compiled into this binary, best first, and those of them this CPU can run.
std::vector<std::string> compiled_kernels();
std::vector<std::string> supported_kernels();
// Makes `name` the active kernel for the rest of the process (or until the next call). Throws InputError
// with the list of usable kernels if this binary has no such kernel or the CPU cannot run it.
void select_kernel(std::string_view name);
// Applies DLSM_KERNEL (if set) now, so that a bad value is reported at start-up; returns the active name.
std::string_view init_kernels();

}  // namespace dlsm
