// The joint bond force sweep (dlsm::add_joint_forces, joint_forces.hpp) of one target: a per-target header,
// compiled once per dispatched target by kernels/targets.cpp (see simd.hpp).
#if defined(DLSM_KERNELS_JOINT_FORCES_INL_) == defined(HWY_TARGET_TOGGLE)
#ifdef DLSM_KERNELS_JOINT_FORCES_INL_
#undef DLSM_KERNELS_JOINT_FORCES_INL_
#else
#define DLSM_KERNELS_JOINT_FORCES_INL_
#endif

#include <hwy/highway.h>
#include <omp.h>

#include <algorithm>
#include <cassert>
#include <vector>

#include "dlsm/kernels/joint_forces.hpp"
#include "dlsm/model/joint_rotation.hpp"
#include "dlsm/model/slab_loop.hpp"

HWY_BEFORE_NAMESPACE();
namespace dlsm {
namespace HWY_NAMESPACE {

// Adds the forces of the group's bonds to p.f (and |F| to magnitude, when given) and updates their history.
// Bonds that break are appended to events in increasing bond order.
template <class Law>
void joint_forces(Particles& p, JointGroup<Law>& g, std::vector<JointEvent>& events,
                  std::vector<double>* magnitude, SlabRange window) {
  if (g.size() == 0) return;
  const int nthreads = omp_get_max_threads();
  std::vector<std::vector<JointEvent>> found(static_cast<std::size_t>(nthreads));
  const auto& sl = g.slabs;
  const auto& laws = g.laws;
  // The couples of the rotations the joint bonds take out (model/joint_rotation.hpp), when they do.
  const bool couples = !p.joint_rotation.empty();
#pragma omp parallel if (g.size() > kParallelMin)
  {
    auto& mine = found[static_cast<std::size_t>(omp_get_thread_num())];
    for (std::size_t parity = 0; parity < 2; ++parity)
      for_slabs_of_parity(window.lo, std::min(sl.count(), window.hi), parity, [&](std::size_t s) {
        for (std::size_t e = sl.begin[s], e1 = sl.begin[s + 1]; e < e1; ++e) {
          const auto i = static_cast<std::size_t>(g.i[e]);
          const auto j = static_cast<std::size_t>(g.j[e]);
          assert(g.law[e] < laws.size());
          const auto r = laws[g.law[e]].respond(joint_kinematics(p, g, e), g.state[e]);
          if (r.event != kJointNoEvent) mine.push_back({e, r.event});
          g.state[e] = r.state;
          p.f[i] += r.force;
          p.f[j] -= r.force;
          if (couples) add_joint_couple(p, g, e, r.force);
          if (magnitude) {
            const double m = r.force.norm();
            (*magnitude)[i] += m;
            (*magnitude)[j] += m;
          }
        }
      });
  }
  std::size_t first = events.size();
  for (auto& v : found) events.insert(events.end(), v.begin(), v.end());
  std::sort(events.begin() + static_cast<std::ptrdiff_t>(first), events.end(),
            [](const JointEvent& a, const JointEvent& b) { return a.bond < b.bond; });
}

}  // namespace HWY_NAMESPACE
}  // namespace dlsm
HWY_AFTER_NAMESPACE();

#endif  // per-target include guard
