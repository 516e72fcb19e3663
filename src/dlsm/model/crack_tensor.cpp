#include "dlsm/model/crack_tensor.hpp"

#include <utility>
#include <variant>

#include "dlsm/model/model.hpp"

namespace dlsm {

namespace {

// The normal and shear stiffness of a joint's law (Pa/m), if it has constant ones.
std::optional<std::pair<double, double>> stiffnesses(const JointParams& params) {
  return std::visit(
      [](const auto& p) -> std::optional<std::pair<double, double>> {
        if constexpr (requires { p.kn, p.ks; })
          return std::pair{p.kn, p.ks};
        else if constexpr (requires { p.kni, p.ks; })
          return std::pair{p.kni, p.ks};
        else
          return std::nullopt;
      },
      params);
}

}  // namespace

std::vector<JointCrackTensor> crack_tensors(const Model& m) {
  double volume = 0;
  for (double v : m.particles.volume) volume += v;
  std::vector<JointCrackTensor> out(m.joints.size());
  for (std::size_t k = 0; k < m.joints.size(); ++k) out[k].joint = m.joints[k].name;
  if (!(volume > 0)) return out;
  // Bond by bond in the groups' order: the same sums on every thread count.
  for_each_group(m.joint_groups, [&](const auto& g) {
    for (std::size_t e = 0; e < g.size(); ++e) {
      auto& t = out[g.joint[e]];
      const Vec3& n = g.normal[e];
      const double a = g.area[e] / volume;
      t.second.xx += a * n.x() * n.x();
      t.second.yy += a * n.y() * n.y();
      t.second.zz += a * n.z() * n.z();
      t.second.yz += a * n.y() * n.z();
      t.second.xz += a * n.x() * n.z();
      t.second.xy += a * n.x() * n.y();
      t.fourth_axes += a * n.cwiseProduct(n).cwiseProduct(n.cwiseProduct(n));
    }
  });
  for (std::size_t k = 0; k < m.joints.size(); ++k) {
    const auto stiff = stiffnesses(m.joints[k].params);
    if (!stiff) continue;
    auto& t = out[k];
    const Vec3 f2(t.second.xx, t.second.yy, t.second.zz);
    t.added_compliance = Vec3(t.fourth_axes / stiff->first + (f2 - t.fourth_axes) / stiff->second);
  }
  return out;
}

}  // namespace dlsm
