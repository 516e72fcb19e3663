// New contacts (issue 15; model/contacts.hpp, kernels/contact_forces.hpp): the Verlet list holds exactly the
// pairs in reach that no active bond joins, two blocks colliding head-on conserve momentum, a block dropped
// on a rigid base lands at the free-fall time and comes to rest without interpenetration, joint bonds hand
// their load over to contacts as a block slides off them, the results do not depend on the thread count, and
// a resumed run is bitwise the uninterrupted one.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <set>

#include "dlsm/io/checkpoint.hpp"
#include "dlsm/solver/solver.hpp"
#include "support/cli_support.hpp"
#include "support/test_support.hpp"

namespace dlsm {
namespace {

Body box(const std::string& name, Vec3 lo, Vec3 hi) {
  Body b = testing::box_body(hi - lo, name);
  b.shape.lo = lo;
  b.shape.hi = hi;
  return b;
}

std::vector<Index> particles_of(const Model& m, int body) {
  std::vector<Index> out;
  for (std::size_t i = 0; i < m.particles.x0.size(); ++i)
    if (m.particles.body[i] == body) out.push_back(static_cast<Index>(i));
  return out;
}

Vec3 momentum(const Model& m) {
  Vec3 s = Vec3::Zero();
  for (std::size_t i = 0; i < m.particles.x0.size(); ++i) s += m.particles.mass[i] * m.particles.v[i];
  return s;
}

double mass_times_speed(const Model& m) {
  double s = 0;
  for (std::size_t i = 0; i < m.particles.x0.size(); ++i) s += m.particles.mass[i] * m.particles.v[i].norm();
  return s;
}

// The smallest distance between particles of different bodies (brute force).
double closest_between_bodies(const Model& m) {
  const auto& p = m.particles;
  double best = kInf;
  for (std::size_t i = 0; i < p.x0.size(); ++i)
    for (std::size_t j = i + 1; j < p.x0.size(); ++j)
      if (p.body[i] != p.body[j]) best = std::min(best, (p.x0[j] + p.u[j] - p.x0[i] - p.u[i]).norm());
  return best;
}

double momentum_of_body_x(const Model& m, int body) {
  double s = 0;
  for (std::size_t i = 0; i < m.particles.x0.size(); ++i)
    if (m.particles.body[i] == body) s += m.particles.mass[i] * m.particles.v[i].x();
  return s;
}

Vec3 mean_displacement(const Model& m, const std::vector<Index>& set) {
  Vec3 s = Vec3::Zero();
  for (Index i : set) s += m.particles.u[static_cast<std::size_t>(i)];
  return s / double(set.size());
}

TEST(Contacts, ListHoldsExactlyThePairsInReachThatNoActiveBondJoins) {
  LatticeSpec lat;
  Model m = build_model(lat, {testing::rock_material()},
                        {box("a", Vec3(0, 0, 0), Vec3(5, 5, 5)), box("b", Vec3(6, 0, 0), Vec3(10, 4, 4))});
  ContactParams cp;
  enable_contacts(m, cp);
  set_large_kinematics(m.particles, true, false);
  // Block b moved into block a's corner, turned a little and jittered: many pairs of all distances.
  auto& p = m.particles;
  std::uint64_t state = 12345;
  auto uniform = [&] {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return double(state >> 11) / double(1ULL << 53) - 0.5;
  };
  for (Index i : particles_of(m, 1)) {
    const auto k = static_cast<std::size_t>(i);
    p.u[k] = Vec3(-1.7, 0.3, 0.4) + 0.2 * Vec3(uniform(), uniform(), uniform());
  }
  // One intact bond of block a released by hand (as a broken bond that slid away would be): its pair must
  // be listed once in reach, the others never.
  m.bonds.released[7] = 1;
  rebuild_contacts(m);
  const double reach = m.contacts.distance + m.contacts.skin;
  std::set<std::pair<Index, Index>> bonded;
  for (std::size_t e = 0; e < m.bonds.size(); ++e)
    if (!m.bonds.released[e])
      bonded.insert({std::min(m.bonds.i[e], m.bonds.j[e]), std::max(m.bonds.i[e], m.bonds.j[e])});
  std::vector<std::pair<Index, Index>> expected;
  for (std::size_t i = 0; i < p.x0.size(); ++i)
    for (std::size_t j = i + 1; j < p.x0.size(); ++j)
      if ((p.x0[j] + p.u[j] - p.x0[i] - p.u[i]).norm() < reach &&
          !bonded.count({static_cast<Index>(i), static_cast<Index>(j)}))
        expected.emplace_back(static_cast<Index>(i), static_cast<Index>(j));
  std::vector<std::pair<Index, Index>> listed;
  for (std::size_t k = 0; k < m.contacts.list.size(); ++k)
    listed.emplace_back(m.contacts.list.i[k], m.contacts.list.j[k]);
  EXPECT_GT(expected.size(), 50u);
  EXPECT_EQ(listed, expected);  // the same pairs, in (i, j) order
  const std::pair<Index, Index> released{m.bonds.i[7], m.bonds.j[7]};
  EXPECT_TRUE(std::find(listed.begin(), listed.end(), released) != listed.end());
}

// Two equal blocks one lattice site apart, moving towards each other at 1 m/s, frictionless contacts, no
// damping: the total momentum stays zero to rounding, and they separate again.
TEST(Contacts, HeadOnCollisionConservesMomentum) {
  LatticeSpec lat;
  Model m = build_model(lat, {testing::rock_material()},
                        {box("a", Vec3(0, 0, 0), Vec3(4, 4, 4)), box("b", Vec3(5, 0, 0), Vec3(9, 4, 4))});
  ContactParams cp;
  cp.friction_deg = 0;
  enable_contacts(m, cp);
  const double dt = stable_time_step(m, 0.5);
  Solver solver(m, dt, Kinematics::kLarge);
  solver.set_conditions({});
  for (Index i : particles_of(m, 0)) m.particles.v[static_cast<std::size_t>(i)] = Vec3(1, 0, 0);
  for (Index i : particles_of(m, 1)) m.particles.v[static_cast<std::size_t>(i)] = Vec3(-1, 0, 0);
  const double scale = mass_times_speed(m);
  const double ke0 = solver.quick_metrics().kinetic_energy;
  double worst = 0, closest = kInf;
  std::size_t touched = 0;
  // The gap (one site, minus the contact distance: 1 m) closes in 0.5 s; the collision itself takes a few
  // wave transits; run to 1.5 s.
  const int steps = static_cast<int>(1.5 / dt);
  for (int s = 0; s < steps; ++s) {
    solver.step();
    worst = std::max(worst, momentum(m).norm() / scale);
    touched = std::max(touched, solver.quick_metrics().contacts);
    if (s % 20 == 0) closest = std::min(closest, closest_between_bodies(m));
  }
  const double ke1 = solver.quick_metrics().kinetic_energy;
  std::printf(
      "head-on collision: %zu contacts at most, closest approach %.4f d, kinetic energy after %.6f of "
      "before, max |momentum| / sum m|v| = %.3e\n",
      touched, closest, ke1 / ke0, worst);
  EXPECT_GT(touched, 10u);
  // Every force is added as +f to one particle and -f to the other, and the update is per particle: the sum
  // of momenta changes only by rounding (1e-16 per operation over a few thousand steps).
  EXPECT_LT(worst, 1e-10);
  // They separate: block a moves back (-x) at the end.
  EXPECT_LT(momentum_of_body_x(m, 0), 0.0);
  EXPECT_GT(closest, 0.5);
}

// The bundled example's geometry at d = 1 m: a 4 x 4 x 2 block whose lowest particles are 1 m above contact
// with a fixed 8 x 8 x 2 base; gravity 9.81 m/s^2. It lands at sqrt(2 h / g), bounces, and local damping
// brings it to rest on the base.
struct Drop {
  Model m;
  std::vector<Index> block, base;
  double dt;
};

Drop make_drop(Vec3 base_hi, Vec3 block_lo, Vec3 block_hi, const ContactParams& cp = {}) {
  LatticeSpec lat;
  Drop d{build_model(lat, {testing::rock_material()},
                     {box("base", Vec3(0, 0, 0), base_hi), box("block", block_lo, block_hi)}),
         {},
         {},
         0};
  enable_contacts(d.m, cp);
  d.base = particles_of(d.m, 0);
  d.block = particles_of(d.m, 1);
  d.dt = stable_time_step(d.m, 0.5);
  return d;
}

Conditions drop_conditions(const Drop& d, double local_damping) {
  Conditions c;
  c.gravity = Vec3(0, 0, -9.81);
  c.damping.local = local_damping;
  VelocityConstraint fix;
  fix.particles = d.base;
  fix.mask = kFixX | kFixY | kFixZ;
  c.constraints.push_back(fix);
  return c;
}

TEST(Contacts, DroppedBlockLandsAtTheFreeFallTimeAndComesToRestWithoutInterpenetration) {
  Drop d = make_drop(Vec3(8, 8, 2), Vec3(2, 2, 4), Vec3(6, 6, 6));  // centres: base top 1.5, block 4.5
  Solver solver(d.m, d.dt, Kinematics::kLarge);
  solver.set_conditions(drop_conditions(d, 0.0));
  const double h = 4.5 - 1.5 - d.m.contacts.distance;  // fall height to the first contact: 2 m
  double landed = -1, closest = kInf;
  while (solver.time() < 1.0) {
    solver.step();
    if (landed < 0 && solver.quick_metrics().contacts > 0) landed = solver.time();
    if (solver.steps() % 10 == 0) closest = std::min(closest, closest_between_bodies(d.m));
  }
  const double expected = std::sqrt(2 * h / 9.81);
  std::printf("drop: first contact at %.5f s, free fall sqrt(2h/g) = %.5f s\n", landed, expected);
  // The first contact is seen at the end of the step in which it happens: within one step of the formula
  // (the central-difference free fall itself is exact for constant gravity, to rounding).
  EXPECT_NEAR(landed, expected, 1.01 * d.dt);
  // Now settle it: local damping 0.7 for 4 s.
  solver.set_conditions(drop_conditions(d, 0.7));
  while (solver.stage_time() < 4.0) {
    solver.step();
    if (solver.steps() % 10 == 0) closest = std::min(closest, closest_between_bodies(d.m));
  }
  const Metrics mt = solver.metrics();
  const double weight = 2450.0 * double(d.block.size()) * 9.81;
  std::printf(
      "drop: at rest after %.2f s: kinetic energy %.3e J (m g h = %.3e J), %zu contacts, closest pair "
      "%.4f d, max overlap %.4f d\n",
      solver.time(), mt.kinetic_energy, weight * h, mt.contacts, closest, d.m.contacts.max_overlap);
  EXPECT_GT(closest, 0.5);  // the bound: no particle pair closer than half a particle size
  // At rest: its kinetic energy a negligible part of what it fell with, on the base (centres one contact
  // distance minus the weight's overlap above the base's top layer).
  EXPECT_LT(mt.kinetic_energy, 1e-6 * weight * h);
  const double dz = mean_displacement(d.m, d.block).z();
  EXPECT_NEAR(dz, -h, 0.05);
  EXPECT_GE(mt.contacts, 16u);  // every bottom particle of the block (4 x 4) rests on the base
}

// Whether any touching contact (sphere or facing) joins a particle of body a to one of body b.
bool touching_between(const Model& m, int a, int b) {
  const auto& l = m.contacts.list;
  const auto& body = m.particles.body;
  for (std::size_t k = 0; k < l.size(); ++k) {
    if (!l.state[k].touching()) continue;
    const int bi = body[static_cast<std::size_t>(l.i[k])], bj = body[static_cast<std::size_t>(l.j[k])];
    if ((bi == a && bj == b) || (bi == b && bj == a)) return true;
  }
  const auto& f = m.contacts.facing;  // contacts across a joint: a particle and its partner
  for (std::size_t i = 0; i < f.state.size(); ++i) {
    if (!f.state[i].touching()) continue;
    const int bi = body[i], bj = body[static_cast<std::size_t>(f.partner[i])];
    if ((bi == a && bj == b) || (bi == b && bj == a)) return true;
  }
  return false;
}

// Whether a joint bond still pushes or pulls (not released, force not zero).
bool joint_bonds_act(const Model& m) {
  bool any = false;
  for_each_group(m.joint_groups, [&](const auto& g) {
    for (std::size_t e = 0; e < g.size() && !any; ++e)
      any = !g.released[e] && joint_bond_force(m.particles, g, e) != Vec3::Zero();
  });
  return any;
}

struct BodyState {
  Vec3 x, v;
};
BodyState centre_of_mass(const Model& m, const std::vector<Index>& set) {
  BodyState s{Vec3::Zero(), Vec3::Zero()};
  double mass = 0;
  for (Index i : set) {
    const auto k = static_cast<std::size_t>(i);
    s.x += m.particles.mass[k] * (m.particles.x0[k] + m.particles.u[k]);
    s.v += m.particles.mass[k] * m.particles.v[k];
    mass += m.particles.mass[k];
  }
  return {s.x / mass, s.v / mass};
}

// A block sliding (frictionless) on a fixed table, joined to it by a horizontal joint, runs off the table's
// edge and falls 2 m to a fixed floor. Its joint bonds are released as it slides, the table's particles
// beyond its first footprint carry it through contacts, and from the moment nothing of the table touches it,
// its centre of mass flies as a projectile: the landing point against projectile motion from the velocity
// with which it left the edge, within the 2 % of the drop distance.
TEST(Contacts, BlockSlidingOffATableLandsWhereProjectileMotionPutsIt) {
  LatticeSpec lat;
  lat.d = 0.5;
  const Vec3 lo(0, 0, 0), hi(12, 3, 4);
  Joint top;
  top.name = "table_top";
  top.params = MohrCoulombJoint::Params{1e9, 1e9, 0, 0, 0};  // frictionless, no strength
  top.surfaces = joints::joint_set("table_top", 0.0, 0.0, Vec3(1, 1, 3), 100.0, lo, hi);
  Model m =
      build_model(lat, {testing::rock_material()},
                  {box("floor", Vec3(0, 0, 0), Vec3(12, 3, 1)), box("table", Vec3(0, 0, 1), Vec3(3, 3, 3)),
                   box("block", Vec3(0.5, 0.5, 3), Vec3(2, 2, 4))},
                  {top});
  ASSERT_GT(m.joint_bond_count(), 0u);
  ContactParams cp;
  cp.friction_deg = 0;  // frictionless everywhere: the table's far part meets the block through contacts
  enable_contacts(m, cp);
  const auto floor = particles_of(m, 0), table = particles_of(m, 1), block = particles_of(m, 2);
  Solver solver(m, stable_time_step(m, 0.5), Kinematics::kLarge);
  Conditions c;
  c.gravity = Vec3(0, 0, -9.81);
  VelocityConstraint fix;
  fix.particles = floor;
  fix.particles.insert(fix.particles.end(), table.begin(), table.end());
  fix.mask = kFixX | kFixY | kFixZ;
  c.constraints.push_back(fix);
  solver.set_conditions(c);
  const double v0 = 3.0;
  for (Index i : block) m.particles.v[static_cast<std::size_t>(i)] = Vec3(v0, 0, 0);
  std::optional<BodyState> off;
  double t_off = 0;
  std::optional<BodyState> landed;
  double t_land = 0;
  bool released_all = false;
  double worst_vz = 0, worst_vx = 0;
  while (solver.time() < 3.0 && !landed) {
    solver.step();
    const auto cm = centre_of_mass(m, block);
    if (cm.x.x() < 2.4) {  // sliding on the table, its leading particles short of the edge's
      worst_vz = std::max(worst_vz, std::abs(cm.v.z()));
      worst_vx = std::max(worst_vx, std::abs(cm.v.x() - v0));
    }
    const bool on_table = touching_between(m, 1, 2) || joint_bonds_act(m);
    if (!on_table && !off) {
      off = centre_of_mass(m, block);
      t_off = solver.time();
      released_all = !joint_bonds_act(m);
    }
    if (on_table) off.reset();  // it may hop over the bumps of the lattice: the last time it leaves counts
    if (off && touching_between(m, 0, 2)) {
      landed = centre_of_mass(m, block);
      t_land = solver.time();
    }
  }
  ASSERT_TRUE(off.has_value());
  ASSERT_TRUE(landed.has_value());
  EXPECT_TRUE(released_all);
  const double drop = 2.0;  // block's lowest centres 3.25 m, floor's top 0.75 m, contact distance 0.5 m
  const double t = t_land - t_off;
  const Vec3 predicted = off->x + off->v * t + 0.5 * t * t * Vec3(0, 0, -9.81);
  const double error = (landed->x - predicted).norm();
  std::printf(
      "table drop: left the table at t = %.4f s, x = %.4f m, v = (%.4f, %.4f, %.4f) m/s (started at %.1f); "
      "landed at t = %.4f s, x = %.4f m; projectile %.4f m; error %.3e m = %.3e of the drop\n",
      t_off, off->x.x(), off->v.x(), off->v.y(), off->v.z(), v0, t_land, landed->x.x(), predicted.x(), error,
      error / drop);
  // Sliding on the table, through the release of its joint bonds (at a slip of 0.5 d = 0.25 m) and on
  // over table particles it was never bonded to: no bump, no jump in the support. The vertical velocity is
  // the block's settling on the joint's springs (its weight applied at t = 0: amplitude W / k omega), the
  // horizontal one constant (frictionless).
  std::printf("table drop: while sliding on the table |v_z| <= %.4f m/s, |v_x - v0| <= %.2e m/s\n", worst_vz,
              worst_vx);
  EXPECT_LT(worst_vz, 0.02);
  EXPECT_LT(worst_vx, 1e-3 * v0);
  EXPECT_GT(off->x.x(), 3.0);       // its centre past the edge when it left
  EXPECT_GT(off->v.x(), 0.5 * v0);  // it slid there, not stopped by the lattice's bumps
  EXPECT_LT(error, 0.02 * drop);    // the bound (free flight is exact to rounding in this scheme)
}

// Hand-over by opening: a block on a horizontal joint (no strength) is lifted by its top layer until the
// joint bonds open past the release distance and hand their pairs over to contacts, then pushed back down
// past its first position. While open, nothing pulls (no jump at the release: the bonds carried no force);
// closed again, the contacts push with the joint's stiffness: kn^J times the joint's area times the closure.
TEST(Contacts, JointBondsOpenedPastTheReleaseDistanceHandTheirPairsToContactsWithTheJointsStiffness) {
  LatticeSpec lat;
  lat.d = 0.5;
  const double knj = 1e9;
  Joint jt;
  jt.name = "j";
  jt.params = MohrCoulombJoint::Params{knj, knj, 0, 0, 30};
  jt.surfaces = joints::joint_set("j", 0.0, 0.0, Vec3(1, 1, 1), 100.0, Vec3(0, 0, 0), Vec3(2, 2, 2));
  Model m = build_model(
      lat, {testing::rock_material()},
      {box("below", Vec3(0, 0, 0), Vec3(2, 2, 1)), box("above", Vec3(0, 0, 1), Vec3(2, 2, 2))}, {jt});
  enable_contacts(m, ContactParams{});
  const auto below = particles_of(m, 0), above = particles_of(m, 1);
  std::vector<Index> top, bottom_of_above, top_of_below;
  for (Index i : above)
    (m.particles.x0[static_cast<std::size_t>(i)].z() > 1.7 ? top : bottom_of_above).push_back(i);
  for (Index i : below)
    if (m.particles.x0[static_cast<std::size_t>(i)].z() > 0.7) top_of_below.push_back(i);
  Solver solver(m, stable_time_step(m, 0.5), Kinematics::kLarge);
  auto conditions = [&](double vz) {
    Conditions c;
    c.damping.local = 0.7;
    VelocityConstraint fix{below, kFixX | kFixY | kFixZ, Vec3::Zero(), {}};
    VelocityConstraint pull{top, kFixX | kFixY | kFixZ, Vec3(0, 0, vz), {}};
    c.constraints = {fix, pull};
    return c;
  };
  // The force on the upper block from the lower one (its internal forces cancel) and the gap between the
  // two layers that face each other (0 where they started).
  auto push = [&] {
    double f = 0;
    for (Index i : above) f += m.particles.f[static_cast<std::size_t>(i)].z();
    return f;
  };
  auto gap = [&] {
    return mean_displacement(m, bottom_of_above).z() - mean_displacement(m, top_of_below).z();
  };
  const double d = lat.d, v = 0.5;
  solver.set_conditions(conditions(v));
  double pull_max = 0;
  while (gap() < 0.75 * d) {
    solver.step();
    pull_max = std::max(pull_max, std::abs(push()));
  }
  std::size_t released = 0;
  for_each_group(m.joint_groups, [&](const auto& g) {
    for (auto r : g.released) released += r;
  });
  EXPECT_EQ(released, m.joint_bond_count());  // every joint bond opened past 0.5 d and was released
  // Open, the joint carries nothing (no strength): only rounding of the block's own internal forces.
  EXPECT_LT(pull_max, 1e-6 * knj * 4.0 * d);
  // Back down to a closure of 0.02 d, then held there while the damping settles the block.
  solver.set_conditions(conditions(-v));
  while (gap() > -0.02 * d) solver.step();
  Conditions hold = conditions(0.0);
  solver.set_conditions(hold);
  for (int s = 0; s < 4000; ++s) solver.step();
  const double closure = -gap();
  const double expected = knj * 4.0 * closure;  // kn^J x the joint's 2 m x 2 m x the closure
  const double got = push();                    // upwards on the upper block
  std::printf(
      "hand-over by opening: %zu joint bonds released, largest pull while open %.3e N; closed by "
      "%.4e m: contacts push %.6e N, kn^J A closure = %.6e N (%.3f %%), %zu contacts\n",
      released, pull_max, closure, got, expected, 100 * (got / expected - 1),
      solver.quick_metrics().contacts);
  // Each of the 16 facing pairs takes kn^J times its particle's face area d^2 (the joint's area per pair):
  // the same total stiffness; the margin is the damped residual oscillation after 4000 steps.
  EXPECT_NEAR(got / expected, 1.0, 0.01);
}

// A block of base b (along the slope) and height h on an incline of angle alpha with joint friction phi:
// the incline is a fixed horizontal table under gravity tilted by alpha (the incline's own frame), the block
// joined to it by a horizontal Mohr-Coulomb joint without strength. The classical regime chart (Goodman &
// Bray; Hoek & Bray, Rock Slope Engineering, Fig. 9.1): it slides when tan(alpha) > tan(phi), topples when
// tan(alpha) > b/h, both, or neither.
struct Incline {
  double alpha_deg, phi_deg;
  int nb, nh;  // particles along the slope and up
};

struct InclineRun {
  double rotation_deg = 0;  // of the block's upslope edge, at the end
  double edge_slide = 0;    // how far its downslope bottom corner moved along the slope, m
  double time_to_45 = -1;   // when it had turned 45 degrees (toppling), s
  double slide_at_45 = 0;   // how far its downslope bottom corner had moved by then, m
  double rest_rotation_deg = 0, rest_speed = 0;  // after a damped settling stage (toppling cases)
  double predicted_45 = -1;         // the rigid block's time to turn 45 degrees about that corner, s
  double predicted_45_inner = -1;   // the same about the point below the outermost particles' centres
  double kinetic_energy = 0;        // at the end
  double weight_height = 0;         // m g h, for scale
  double pivot_x = 0, pivot_z = 0;  // the downslope bottom particle's reference centre
  Model model;
};

constexpr double kInclineD = 0.25;

// The time a rigid body of these particles takes to turn from rest by theta1 about the y axis through the
// corner, under gravity g: (1/2) I w^2 = M g . (r_c(theta) - r_c(0)), t = int dtheta / w, with theta =
// theta1 u^2 (the start, where w ~ sqrt(theta), becomes smooth), Simpson's rule on 2000 intervals.
double rigid_toppling_time(const Particles& p, const std::vector<Index>& set, const Vec3& corner,
                           const Vec3& g, double theta1) {
  double I = 0, M = 0;
  Vec3 rc = Vec3::Zero();
  for (Index k : set) {
    const auto i = static_cast<std::size_t>(k);
    const Vec3 r = p.x0[i] + p.u[i] - corner;
    I += p.mass[i] * (r.x() * r.x() + r.z() * r.z());
    M += p.mass[i];
    rc += p.mass[i] * r;
  }
  rc /= M;
  auto turned = [&](double th) {  // +y rotation by th: x' = x cos + z sin, z' = -x sin + z cos
    return Vec3(rc.x() * std::cos(th) + rc.z() * std::sin(th), rc.y(),
                -rc.x() * std::sin(th) + rc.z() * std::cos(th));
  };
  auto integrand = [&](double u) {
    if (u == 0) {
      // w ~ u sqrt(2 theta1 tau0 / I), tau0 = M g . d r_c/dtheta at 0.
      const Vec3 dr(rc.z(), 0, -rc.x());
      const double tau0 = M * g.dot(dr);
      return 2 * theta1 / std::sqrt(2 * theta1 * tau0 / I);
    }
    const double th = theta1 * u * u;
    const double w = std::sqrt(2 * M * g.dot(turned(th) - rc) / I);
    return 2 * theta1 * u / w;
  };
  const int n = 2000;
  double sum = integrand(0) + integrand(1);
  for (int k = 1; k < n; ++k) sum += (k % 2 ? 4 : 2) * integrand(double(k) / n);
  return sum / (3.0 * n);
}

// d: the particle size (the block's b = nb d, h = nh d); come_to_rest: after toppling, a damped stage in
// which the block comes to rest where it landed; stiffer: a factor on the rock's E and the joint's kn (the
// rigid block on a rigid incline is their limit).
InclineRun run_incline(const Incline& c, double duration, double d_particle = kInclineD,
                       bool come_to_rest = true, double stiffer = 1.0) {
  LatticeSpec lat;
  lat.d = d_particle;
  const double d = lat.d, b = c.nb * d, h = c.nh * d, width = 2 * d;
  Joint jt;
  jt.name = "incline";
  const double knj = 4e8 * stiffer;  // per unit area, about the rock's E / d at d = 0.25 m
  // URD (incremental Coulomb shear, no dilation): the paper's Mohr-Coulomb joint caps the total shear
  // deformation, which is not dissipative under a rocking normal load (a resting block on it gains energy
  // without damping); the URD law unloads along its elastic branch.
  URDJoint::Params urd;
  urd.kn = knj;
  urd.ks = knj;
  urd.friction_deg = c.phi_deg;
  jt.params = urd;
  const double length = b + 4 * h;  // room to slide or to land after toppling
  jt.surfaces = joints::joint_set("incline", 0.0, 0.0, Vec3(0, 0, 2 * d), 100.0, Vec3(0, 0, 0),
                                  Vec3(length, width, 2 * d + h));
  const double x0 = std::round(0.5 * h / d) * d;  // the block's faces between lattice sites
  Model m = build_model(lat, {testing::rock_material(1e8 * stiffer, 0.2)},
                        {box("incline", Vec3(0, 0, 0), Vec3(length, width, 2 * d)),
                         box("block", Vec3(x0, 0, 2 * d), Vec3(x0 + b, width, 2 * d + h))},
                        {jt});
  ContactParams cp;
  cp.friction_deg = c.phi_deg;  // the block's other faces on the incline: the same rock, the same friction
  enable_contacts(m, cp);
  const auto base = particles_of(m, 0), block = particles_of(m, 1);
  Solver solver(m, stable_time_step(m, 0.5), Kinematics::kLarge);
  const double a = c.alpha_deg * M_PI / 180.0;
  Conditions cond;
  VelocityConstraint fix;
  fix.particles = base;
  fix.mask = kFixX | kFixY | kFixZ;
  cond.constraints.push_back(fix);
  // First the block settles on the joint under the normal part of its weight (damped), as a model is
  // brought to equilibrium before the load that matters; then the incline's full gravity, undamped.
  cond.gravity = 9.81 * Vec3(0, 0, -std::cos(a));
  cond.damping.local = 0.8;
  solver.set_conditions(cond);
  while (solver.time() < 0.2) solver.step();
  cond.gravity = 9.81 * Vec3(std::sin(a), 0, -std::cos(a));  // downslope is +x
  cond.damping.local = 0.0;
  solver.set_conditions(cond);
  const double t_release = solver.time();
  // The upslope edge's bottom and top particles, and the downslope bottom one (the pivot of toppling).
  const auto& p = m.particles;
  auto at = [&](double x, double z) {
    for (Index i : block)
      if ((p.x0[static_cast<std::size_t>(i)] - Vec3(x, 0.5 * d, z)).norm() < 1e-9)
        return static_cast<std::size_t>(i);
    ADD_FAILURE() << "no particle at " << x << ", " << z;
    return std::size_t{0};
  };
  const std::size_t lo = at(x0 + 0.5 * d, 2.5 * d), hi = at(x0 + 0.5 * d, 2 * d + h - 0.5 * d),
                    pivot = at(x0 + b - 0.5 * d, 2.5 * d);
  auto rotation = [&] {
    const Vec3 e = (p.x0[hi] + p.u[hi]) - (p.x0[lo] + p.u[lo]);
    return std::atan2(e.x(), e.z()) * 180.0 / M_PI;  // > 0: turned downslope
  };
  InclineRun r;
  r.pivot_x = p.x0[pivot].x();
  r.pivot_z = p.x0[pivot].z();
  const Vec3 u_pivot0 = p.u[pivot];
  const double hd = 0.5 * d;
  auto corner_slide = [&](double rot_deg) {
    // The block's downslope bottom corner (half a particle size out and down from that particle), carried
    // with the block's rotation: it stays where it was when the block topples about it, and moves when
    // the block slides.
    const double th = rot_deg * M_PI / 180.0;
    return p.u[pivot].x() - u_pivot0.x() + (hd * std::cos(th) - hd * std::sin(th)) - hd;
  };
  {
    const Vec3 corner = p.x0[pivot] + p.u[pivot] + Vec3(hd, 0, -hd);
    r.predicted_45 = rigid_toppling_time(p, block, corner, cond.gravity, M_PI / 4);
    r.predicted_45_inner =
        rigid_toppling_time(p, block, p.x0[pivot] + p.u[pivot] + Vec3(0, 0, -hd), cond.gravity, M_PI / 4);
  }
  while (solver.time() < t_release + duration) {
    solver.step();
    if (r.time_to_45 < 0 && rotation() >= 45.0) {
      r.time_to_45 = solver.time() - t_release;
      r.slide_at_45 = corner_slide(rotation());
      if (!come_to_rest) break;  // only the toppling time is wanted
    }
  }
  r.rotation_deg = rotation();
  r.edge_slide = corner_slide(r.rotation_deg);
  if (r.time_to_45 >= 0 && come_to_rest) {  // toppled: let it come to rest (damped), where it landed
    cond.damping.local = 0.7;
    solver.set_conditions(cond);
    const double t1 = solver.time();
    while (solver.time() < t1 + 1.0) solver.step();
    r.rest_rotation_deg = rotation();
    r.rest_speed = std::sqrt(2 * solver.quick_metrics().kinetic_energy / (2450.0 * b * h * width));
  }
  r.kinetic_energy = solver.quick_metrics().kinetic_energy;
  double mass = 0;
  for (Index i : block) mass += p.mass[static_cast<std::size_t>(i)];
  r.weight_height = mass * 9.81 * h;
  r.model = std::move(m);
  return r;
}

// The regime chart: eight (alpha, phi, b/h) cases, two in each regime, each away from the chart's lines
// (also for the lattice's effective base b - d between the outer particles' centres), classified by the
// run within 1.2 s of release: toppled = turned past 45 degrees; slid = its downslope bottom corner moved
// more than half a particle size along the slope (by the time it turned 45 degrees if it toppled: a
// toppling block's corner stays within a few per cent of d, a sliding one moves many d).
// The "sliding and toppling" cases also have b/h < tan(phi): a block released from rest that slides feels
// gravity tilted by phi, not alpha, in its own accelerating frame (the friction force takes the rest), so it
// topples while sliding only if b/h < tan(phi); with tan(phi) < b/h < tan(alpha) it slides without toppling
// (Sagaseta 1986, a refinement of the chart's line b/h = tan(alpha) for this region).
TEST(Contacts, BlockOnAnInclineSlidesTopplesBothOrNeitherAsTheRegimeChartSays) {
  const Incline cases[] = {
      {20, 35, 8, 8}, {30, 40, 8, 8},  // stable: tan(alpha) < tan(phi) and < b/h = 1
      {35, 20, 8, 8}, {32, 15, 8, 8},  // sliding: tan(alpha) > tan(phi), < b/h = 1
      {35, 55, 4, 8}, {40, 60, 4, 9},  // toppling: tan(alpha) < tan(phi), > b/h = 0.5, 0.33
      {50, 35, 3, 9}, {45, 30, 2, 8},  // sliding and toppling: also b/h < tan(phi) (see below)
  };
  int right = 0;
  for (const auto& c : cases) {
    const double ta = std::tan(c.alpha_deg * M_PI / 180), tp = std::tan(c.phi_deg * M_PI / 180);
    const double bh = double(c.nb) / c.nh;
    const bool slides = ta > tp, topples = ta > bh;
    const InclineRun r = run_incline(c, 1.2);
    const bool toppled = r.time_to_45 >= 0;
    const double slide = toppled ? r.slide_at_45 : r.edge_slide;
    const bool slid = slide > 0.5 * kInclineD;
    std::printf(
        "incline alpha %2.0f phi %2.0f b/h %.2f: expected %s%s; turned %6.1f deg, corner slid %.4f m "
        "(%.3f d)%s",
        c.alpha_deg, c.phi_deg, bh, slides ? "sliding" : (topples ? "" : "stable"),
        topples ? (slides ? " and toppling" : "toppling") : "", r.rotation_deg, slide, slide / kInclineD,
        toppled ? " by 45 degrees" : "");
    if (toppled)
      std::printf(
          "; 45 degrees at %.4f s (rigid block about its corner %.4f s, %+.2f %%; about the point "
          "below its outer particles %.4f s, %+.2f %%); at rest %.1f deg, %.2e m/s",
          r.time_to_45, r.predicted_45, 100 * (r.time_to_45 / r.predicted_45 - 1), r.predicted_45_inner,
          100 * (r.time_to_45 / r.predicted_45_inner - 1), r.rest_rotation_deg, r.rest_speed);
    std::printf("\n");
    EXPECT_EQ(slid, slides) << c.alpha_deg << " " << c.phi_deg << " " << bh;
    EXPECT_EQ(toppled, topples) << c.alpha_deg << " " << c.phi_deg << " " << bh;
    if (topples && !slides) {
      // Toppled about its corner: it lands on its side and comes to rest there (damped).
      EXPECT_NEAR(r.rest_rotation_deg, 90.0, 5.0);
      EXPECT_LT(r.rest_speed, 1e-3);
      // The rigid-body time to 45 degrees about the block's corner, and about the point under its
      // outermost particles' centres: the lattice block's edge is supported between the two (its outer
      // particles' bonds and contacts reach from the one to the other), so its time lies between them. The
      // issue's 5 % against the corner needs finer particles and stiffer springs than these (b = 4 d, soft
      // rock and joint): Contacts.DISABLED_TopplingTimeApproachesTheRigidBlocksAsTheParticlesShrink.
      EXPECT_GT(r.time_to_45, r.predicted_45_inner);
      EXPECT_LT(r.time_to_45, r.predicted_45);
    }
    if (!slides && !topples) {  // stable: it has not moved
      EXPECT_LT(std::abs(r.rotation_deg), 0.5);
      EXPECT_LT(std::abs(r.edge_slide), 0.05 * kInclineD);
    }
    right += slid == slides && toppled == topples;
  }
  EXPECT_EQ(right, 8);
}

// The toppling cases of the regime chart, the same blocks (b, h in metres) with the rock and the joint 100
// times stiffer (E = 10 GPa, kn = 40 GPa/m: a real rock's values, the chart's runs use soft ones for speed),
// at particle sizes d, d/2 and d/4 (b = 4, 8 and 16 particles). The rigid block on a rigid incline is the
// limit of two things: d / b -> 0 (the lattice block's edge lies between its outer particles' centres and its
// corner, half a particle apart) and stiffness -> infinity (the block rocks on the joint's and the rock's
// springs under its edge: an elastic foundation whose contact zone, wide while the block has barely turned,
// moves the pivot inwards; that is where the time to topple is spent). At the chart's stiffness the time
// stays 8 % and 4 % short of the rigid block's at b = 16 d (docs/VERIFICATION.md). Minutes of CPU: not in
// CI, run by scripts/verify_toppling.sh. The target: within 5 % of the rigid block about its corner.
TEST(Contacts, DISABLED_TopplingTimeApproachesTheRigidBlocksAsTheParticlesShrink) {
  const Incline cases[] = {{35, 55, 4, 8}, {40, 60, 4, 9}};
  const double stiffer = 100;
  for (const auto& c : cases) {
    double previous = 1.0;  // |error| at the coarser d
    for (int r : {1, 2, 4}) {
      const Incline fine{c.alpha_deg, c.phi_deg, c.nb * r, c.nh * r};
      const InclineRun run = run_incline(fine, 1.2, kInclineD / r, false, stiffer);
      ASSERT_GE(run.time_to_45, 0) << "did not topple at d / " << r;
      const double error = run.time_to_45 / run.predicted_45 - 1;
      std::printf(
          "toppling alpha %2.0f phi %2.0f, b = %d d (d = %.4f m), E and kn x %g: 45 degrees at %.4f s; rigid "
          "block about its corner %.4f s (%+.2f %%), about the point below its outer particles %.4f s "
          "(%+.2f %%); its corner slid %.3f d by then\n",
          c.alpha_deg, c.phi_deg, fine.nb, kInclineD / r, stiffer, run.time_to_45, run.predicted_45,
          100 * error, run.predicted_45_inner, 100 * (run.time_to_45 / run.predicted_45_inner - 1),
          run.slide_at_45 / (kInclineD / r));
      std::fflush(stdout);
      EXPECT_LT(std::abs(error), previous) << "no closer to the rigid block at b = " << fine.nb << " d";
      previous = std::abs(error);
    }
    EXPECT_LT(previous, 0.05) << "the issue's 5 % at b = 16 d";
  }
}

TEST(Contacts, ResultsDoNotDependOnTheThreadCount) {
  // Big enough for every parallel loop to run parallel (> kParallelMin particles, bonds and listed pairs:
  // the skin of one particle size lists about ten base particles per bottom particle).
  std::uint64_t digest[2] = {0, 0};
  ContactParams cp;
  cp.skin = 1.0;
  for (int t : {1, 2}) {
    omp_set_num_threads(t);
    Drop d = make_drop(Vec3(20, 20, 3), Vec3(2, 2, 4), Vec3(18, 18, 8), cp);
    // The block starts 0.1 m above contact, moving down at 1 m/s.
    for (Index i : d.block) {
      d.m.particles.u[static_cast<std::size_t>(i)] = Vec3(0, 0, -0.9);
      d.m.particles.v[static_cast<std::size_t>(i)] = Vec3(0.1, 0, -1);
    }
    Solver solver(d.m, d.dt, Kinematics::kLarge);
    solver.set_conditions(drop_conditions(d, 0.0));
    std::size_t touching = 0;
    for (int s = 0; s < 320; ++s) {
      solver.step(s % 50 == 0);
      touching = std::max(touching, solver.quick_metrics().contacts);
    }
    EXPECT_GE(touching, 256u);  // the whole bottom layer (16 x 16) touched
    EXPECT_GT(d.m.contacts.list.size(), std::size_t{2048});
    digest[t - 1] = io::state_digest(d.m);
  }
  omp_set_num_threads(2);
  EXPECT_EQ(digest[0], digest[1]);
}

TEST(Contacts, ResumedRunIsBitwiseTheUninterruptedOne) {
  using namespace dlsm::testing;
  const std::string file = example("block_drop/block_drop.toml");
  // Shortened: the landing and the first bounce, where the contacts carry shear histories.
  const std::string extra = " -q --set 'stages[0].duration=0.52' --set 'stages[1].duration=0.03'";
  const auto full = temp_dir("cfull"), part = temp_dir("cpart");
  ASSERT_EQ(run_dlsm("run " + file + extra + " --out '" + full.string() + "'", full / "log").exit_code, 0);
  const auto stop =
      run_dlsm("run " + file + extra + " --out '" + part.string() + "' --stop-after 2500", part / "log");
  ASSERT_EQ(stop.exit_code, 0) << stop.output;
  const auto resumed = run_dlsm("run --resume '" + (part / "checkpoint.h5").string() + "' -q", part / "log2");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_EQ(read_file(full / "history.csv"), read_file(part / "history.csv"));
  const auto sa = summary(full), sb = summary(part);
  EXPECT_EQ(sa["state_digest"], sb["state_digest"]);
  EXPECT_EQ(sa["contacts"]["max_interpenetration"], sb["contacts"]["max_interpenetration"]);
  // The checkpoint was taken in contact (the landing is at step ~2350 of 0.19 ms steps).
  EXPECT_GT(sa["contacts"]["list_builds"].get<int>(), 1);
  std::filesystem::remove_all(full);
  std::filesystem::remove_all(part);
}

}  // namespace
}  // namespace dlsm
