#include "dlsm/io/case.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>

#include "dlsm/core/log.hpp"
#include "dlsm/io/toml_reader.hpp"
#include "dlsm/joints/joints.hpp"
#include "dlsm/laws/stiffness.hpp"

namespace dlsm::io {

namespace {

const std::vector<std::string> kFaces = {"x-", "x+", "y-", "y+", "z-", "z+"};

// Limits on counts in a case, so that hostile or mistyped input is refused before anything is allocated.
constexpr long long kMaxDiscSegments = 10'000;
constexpr std::size_t kMaxPolygonVertices = 1'000;  // ear clipping is O(n^2), O(n^3) for a bad polygon
constexpr double kMaxSetPlanes = 10'000;
constexpr std::size_t kMaxBodies = 65'534;  // body and joint indices are 16-bit
constexpr std::size_t kMaxJoints = 65'534;
constexpr std::size_t kMaxOverrideKeyParts = 64;
constexpr double kMaxCoordinateInParticles = 1e9;  // beyond, lattice positions lose precision
constexpr double kMaxSpringStiffness = 1e150;      // N/m; series stiffness 2ab/(a+b) must not overflow
constexpr double kMinWaveSpeed = 1e-3;             // m/s: sqrt(E / density) of any real material lies between
constexpr double kMaxWaveSpeed = 1e6;              // (soft gels ~1 m/s, diamond ~1.8e4 m/s)
// toml++ recurses once per part of a dotted key and per nested value, and overflows the stack on a key of
// ~10^4 parts: texts whose nesting could be that deep are refused before they are parsed.
constexpr std::size_t kMaxNesting = 4096;

// An upper bound of the nesting depth toml++ would build for `text`: (longest dotted key + 1) x (deepest
// bracket nesting + 1), scanning outside strings and comments. Legitimate cases stay far below kMaxNesting.
void check_nesting(std::string_view text, std::string_view source) {
  std::size_t dots = 0, max_dots = 0, depth = 0, max_depth = 0;
  bool token = false;  // the last significant thing was a key part (a bare word or a string)
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char ch = text[i];
    if (ch == '"' || ch == '\'') {
      const bool multi = text.substr(i, 3) == std::string_view(ch == '"' ? "\"\"\"" : "\'\'\'");
      std::size_t k = i + (multi ? 3 : 1);
      while (k < text.size()) {
        if (ch == '"' && text[k] == '\\') {
          k += 2;
          continue;
        }
        if (text[k] == ch && (!multi || text.substr(k, 3) == text.substr(i, 3))) break;
        if (!multi && text[k] == '\n') break;
        ++k;
      }
      i = std::min(text.size(), k + (multi ? 3 : 1)) - 1;
      token = true;
    } else if (ch == '#') {
      while (i < text.size() && text[i] != '\n') ++i;
      dots = 0;
      token = false;
    } else if (ch == '.') {
      if (token) max_dots = std::max(max_dots, ++dots);
      token = false;
    } else if (ch == ' ' || ch == '\t') {
      continue;
    } else if (std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-' || ch == '+') {
      token = true;
    } else {
      if (ch == '[' || ch == '{') max_depth = std::max(max_depth, ++depth);
      if ((ch == ']' || ch == '}') && depth > 0) --depth;
      dots = 0;
      token = false;
    }
    if ((max_dots + 1) * (max_depth + 1) > kMaxNesting)
      throw InputError(
          fmt::format("{}: keys or values nested too deeply (at least {} parts in a dotted key, {} "
                      "levels of brackets); expected at most {} levels of nesting",
                      source, max_dots + 1, max_depth, kMaxNesting));
  }
}

// Extent of the box [lo, hi] along the normal of a plane (dip, dip direction).
double normal_from_dip_extent(double dip, double dip_direction, const Vec3& lo, const Vec3& hi) {
  return normal_from_dip(dip, dip_direction).cwiseAbs().dot(hi - lo);
}

Check integer_in(long long lo, long long hi) {
  return {[=](double x) { return x >= double(lo) && x <= double(hi); },
          fmt::format("an integer in [{}, {}]", lo, hi)};
}

// Rethrows the std::invalid_argument of a joint geometry builder as an InputError naming the key.
template <class F>
auto joint_geometry(const TableReader& g, F&& build) {
  try {
    return build();
  } catch (const std::invalid_argument& e) {
    throw InputError(fmt::format("{}: {}", g.path(), e.what()));
  }
}

// A name that appears in an output file: non-empty, at most 100 characters, and for a column prefix of
// history.csv only letters, digits, '_' and '-'; otherwise no comma, quote or control character (it would
// break the CSV files).
std::string checked_name(TableReader& r, std::string name, bool column_prefix) {
  bool ok = !name.empty() && name.size() <= 100;
  for (const char ch : name) {
    const auto u = static_cast<unsigned char>(ch);
    if (column_prefix)
      ok = ok && (std::isalnum(u) || ch == '_' || ch == '-');
    else
      ok = ok && u >= 0x20 && ch != ',' && ch != '"' && u != 0x7f;
  }
  if (!ok)
    r.fail("name", column_prefix
                       ? "a name of 1 to 100 letters, digits, '_' or '-' (a column prefix of history.csv)"
                       : "a name of 1 to 100 characters without commas, quotes or control characters");
  return name;
}

TimeFunction read_time_function(TableReader& r, std::string_view key) {
  TimeFunction tf;
  if (!r.has(key)) return tf;
  auto t = r.table(key);
  const std::string type = t.choice("type", {"constant", "ramp", "sin2_pulse"}, std::nullopt);
  if (type == "constant") {
    tf.kind = TimeFunction::Kind::kConstant;
  } else {
    tf.kind = type == "ramp" ? TimeFunction::Kind::kRamp : TimeFunction::Kind::kSin2Pulse;
    tf.duration = t.number("duration", positive(), "duration of the ramp or pulse in s");
  }
  t.finish();
  return tf;
}

Selection read_selection(TableReader& r, const std::set<std::string>& bodies, bool allow_all) {
  Selection s;
  s.where = r.path();
  const bool has_face = r.has("face"), has_region = r.has("region"), has_all = r.has("all");
  const int n = int(has_face) + int(has_region) + int(has_all);
  if (n != 1)
    throw InputError(
        fmt::format("{}: expected exactly one of 'face' (one of x-, x+, y-, y+, z-, z+), "
                    "'region' ({{min = [..], max = [..]}}){}; found {}",
                    r.path(), allow_all ? " or 'all = true'" : "", n));
  if (has_face) {
    const std::string f = r.choice("face", kFaces, std::nullopt);
    s.kind = Selection::Kind::kFace;
    s.axis = f[0] - 'x';
    s.side = f[1] == '-' ? -1 : 1;
  } else if (has_region) {
    auto reg = r.table("region");
    s.kind = Selection::Kind::kRegion;
    s.lo = reg.vec3("min", "lower corner of the region box, m");
    s.hi = reg.vec3("max", "upper corner of the region box, m");
    for (int c = 0; c < 3; ++c)
      if (!(s.hi[c] > s.lo[c])) reg.fail("max", "each component larger than the same component of 'min'");
    reg.finish();
  } else {
    if (!allow_all || !r.boolean_or("all", false)) r.fail("all", allow_all ? "true" : "'face' or 'region'");
    s.kind = Selection::Kind::kAll;
  }
  if (r.has("body")) s.body = r.name_of("body", bodies, "a body");
  return s;
}

std::uint8_t read_components(TableReader& r) {
  const std::string comps =
      r.string_or("components", "xyz", "displacement components to fix, e.g. \"z\" or \"xyz\"");
  std::uint8_t mask = 0;
  for (char c : comps) {
    if (c != 'x' && c != 'y' && c != 'z')
      r.fail("components", "a string made of the letters x, y, z (e.g. \"xz\")");
    mask |= static_cast<std::uint8_t>(1u << (c - 'x'));
  }
  if (!mask) r.fail("components", "at least one of x, y, z");
  return mask;
}

// The law of a [materials.NAME] table (key "law") and that law's parameters.
ContinuumParams read_continuum_law(TableReader& r) {
  const std::vector<std::string> names(ContinuumLaws::names.begin(), ContinuumLaws::names.end());
  const std::string law = r.choice("law", names, std::string(ContinuumLaws::names[0]));
  ContinuumParams params = ContinuumLaws::default_params(*ContinuumLaws::find(law));
  visit_params<ContinuumLaws>(params, [&](const auto& table, auto& p) { r.read_params(table, p); });
  return params;
}

Material read_material(TableReader& r, const std::string& name) {
  Material m;
  m.name = name;
  r.read_params(Material::params(), m);
  m.law = read_continuum_law(r);
  r.finish();
  if (m.nu > 0.25)
    log::warn("{}: nu = {} > 0.25 gives negative shear springs (ks < 0); check stability", r.path(), m.nu);
  return m;
}

// The law of a [[joints]] entry (key "law") and that law's parameters.
JointParams read_joint_law(TableReader& r) {
  const std::vector<std::string> names(JointLaws::names.begin(), JointLaws::names.end());
  const std::string law = r.choice("law", names, std::string(JointLaws::names[0]));
  JointParams params = JointLaws::default_params(*JointLaws::find(law));
  visit_params<JointLaws>(params, [&](const auto& table, auto& p) { r.read_params(table, p); });
  return params;
}

// What a joint geometry reader needs: the joint's name, the box it is clipped by (the model's, or its
// body's), the body's half-spaces, and the case's directory (mesh files).
struct GeometryContext {
  std::string name;
  Vec3 lo, hi;
  std::vector<joints::ClipPlane> clip;
  std::filesystem::path base_dir;
  std::uint64_t seed = 0;        // the case's seed (stochastic fracture sets)
  CaseDfn* generated = nullptr;  // where generated fracture sets go

  DfnContext dfn() const { return {name, lo, hi, clip, base_dir, seed, generated}; }
  std::vector<joints::Triangle> clipped(std::vector<joints::Triangle> tris) const {
    return clip.empty() ? tris : joints::clip_by_halfspaces(tris, clip);
  }
  // Clipped by the box too (for surfaces the builders do not clip: meshes).
  std::vector<joints::Triangle> clipped_to_box(std::vector<joints::Triangle> tris) const {
    std::vector<joints::ClipPlane> planes = clip;
    for (int a = 0; a < 3; ++a) {
      Vec3 n = Vec3::Zero();
      n[a] = 1;
      planes.push_back({hi, n});
      planes.push_back({lo, -n});
    }
    return joints::clip_by_halfspaces(tris, planes);
  }
};

struct Orientation {
  double dip = 0, dip_direction = 0;
  Vec3 point = Vec3::Zero();
};

Orientation read_orientation(TableReader& g, const char* point_key) {
  Orientation o;
  o.dip = g.number("dip", in_range(0.0, 90.0, false, false), "dip in degrees (0-90)");
  o.dip_direction = g.number("dip_direction", in_range(0.0, 360.0, false, false),
                             "dip direction in degrees clockwise from North (+y)");
  o.point = g.vec3(point_key, "a point on the joint, m");
  return o;
}

using Surfaces = std::vector<joints::JointSurface>;

Surfaces read_plane(TableReader& g, const GeometryContext& c) {
  const auto o = read_orientation(g, "point");
  return {{c.name, joint_geometry(g, [&] {
             return c.clipped(joints::plane_in_box(o.dip, o.dip_direction, o.point, c.lo, c.hi));
           })}};
}

Surfaces read_disc(TableReader& g, const GeometryContext& c) {
  const auto o = read_orientation(g, "centre");
  const double radius = g.number("radius", positive(), "disc radius, m");
  const auto segments =
      g.integer_or("segments", 64, integer_in(3, kMaxDiscSegments), "number of sides of the disc polygon");
  return {{c.name, joint_geometry(g, [&] {
             return c.clipped(joints::disc(o.dip, o.dip_direction, o.point, radius, c.lo, c.hi,
                                           static_cast<int>(segments)));
           })}};
}

Surfaces read_polygon(TableReader& g, const GeometryContext& c) {
  const auto vertices = g.numbers_nested("vertices", "polygon vertices [[x, y, z], ...], m");
  if (vertices.size() < 3) g.fail("vertices", "at least 3 vertices [[x, y, z], ...]");
  if (vertices.size() > kMaxPolygonVertices)
    g.fail("vertices", fmt::format("at most {} vertices (found {}; a mesh file can hold any surface)",
                                   kMaxPolygonVertices, vertices.size()));
  // Twice the area vector (Newell): zero for collinear (or repeated) vertices, which bound no surface.
  Vec3 twice_area = Vec3::Zero();
  double extent = 0;
  for (std::size_t k = 0; k < vertices.size(); ++k) {
    twice_area += vertices[k].cross(vertices[(k + 1) % vertices.size()]);
    extent = std::max(extent, (vertices[k] - vertices[0]).norm());
  }
  if (!(twice_area.norm() > 1e-12 * extent * extent))
    g.fail("vertices",
           fmt::format("vertices that bound a surface (these {} lie on one line: the polygon has no area)",
                       vertices.size()));
  return {{c.name, joint_geometry(g, [&] { return c.clipped(joints::polygon(vertices, c.lo, c.hi)); })}};
}

Surfaces read_set(TableReader& g, const GeometryContext& c) {
  const auto o = read_orientation(g, "point");
  const double spacing = g.number("spacing", positive(), "spacing between the planes of the set, m");
  joints::JointSetOptions opt;
  opt.max_count =
      static_cast<int>(g.integer_or("count", 0, integer_in(0, static_cast<long long>(kMaxSetPlanes)),
                                    "number of planes (0: fill the model)"));
  // Planes across the box along the normal, before any is built.
  const double across = normal_from_dip_extent(o.dip, o.dip_direction, c.lo, c.hi);
  if (!(across / spacing <= kMaxSetPlanes))
    g.fail("spacing", fmt::format("a spacing giving at most {} planes across the model's box ({} m along the "
                                  "set's normal; this spacing gives about {:.3g})",
                                  kMaxSetPlanes, across, across / spacing));
  return joint_geometry(g, [&] {
    auto planes = joints::joint_set(c.name, o.dip, o.dip_direction, o.point, spacing, c.lo, c.hi, opt);
    if (c.clip.empty()) return planes;
    // Planes of the set that miss the body's cuts are dropped; the others keep their names.
    Surfaces kept;
    for (auto& s : planes) {
      s.triangles = c.clipped(std::move(s.triangles));
      if (!s.triangles.empty()) kept.push_back(std::move(s));
    }
    return kept;
  });
}

Surfaces read_mesh(TableReader& g, const GeometryContext& c) {
  std::filesystem::path file = g.string("file", "path of an STL or OBJ file, relative to the case file");
  if (file.is_relative()) file = c.base_dir / file;
  try {
    auto res = joints::read_mesh(file.string());
    for (const auto& w : res.warnings) log::warn("{}: {}", g.path(), w);
    if (res.degenerate_dropped > 0)
      log::warn("{}: dropped {} degenerate triangles of '{}'", g.path(), res.degenerate_dropped,
                file.string());
    // Clipped to the model (or its body): a triangle's area beyond it would be given to the bonds it cuts
    // inside.
    return {{c.name, joint_geometry(g, [&] { return c.clipped_to_box(std::move(res.triangles)); })}};
  } catch (const joints::MeshError& e) {
    throw InputError(fmt::format("{}.file = \"{}\": {}", g.path(), file.string(), e.what()));
  }
}

Surfaces read_dfn_geometry(TableReader& g, const GeometryContext& c) {
  return read_dfn_set(g, c.dfn());
}

Surfaces read_dfn_file_geometry(TableReader& g, const GeometryContext& c) {
  return read_dfn_file(g, c.dfn());
}

// The joint geometries: the key of a [[joints]] entry, its reader, and whether it takes `body`.
struct GeometryKind {
  const char* key;
  Surfaces (*read)(TableReader&, const GeometryContext&);
  bool takes_body;
};
constexpr GeometryKind kGeometries[] = {{"plane", read_plane, true},
                                        {"disc", read_disc, true},
                                        {"polygon", read_polygon, true},
                                        {"set", read_set, true},
                                        {"mesh", read_mesh, true},
                                        {"dfn", read_dfn_geometry, true},
                                        {"dfn_file", read_dfn_file_geometry, true}};

// `body`: the surface is clipped by that body's box and half-spaces instead of the model's box, so that a
// joint lies only inside one (convex) body and its area counts only there.
void clip_to_body(TableReader& g, const std::vector<Body>& bodies, GeometryContext& c) {
  std::set<std::string> names;
  for (const auto& b : bodies) names.insert(b.name);
  const std::string body = g.name_of("body", names, "a body");
  const Body& found =
      *std::find_if(bodies.begin(), bodies.end(), [&](const Body& b) { return b.name == body; });
  c.lo = found.shape.lo;
  c.hi = found.shape.hi;
  for (const auto& h : found.shape.cuts) c.clip.push_back({h.point, h.normal});
}

// The surfaces of one [[joints]] entry: exactly one geometry key.
Surfaces read_joint_geometry(TableReader& r, const std::string& name, Vec3 lo, Vec3 hi, CaseSpec& cs) {
  const std::vector<Body>& bodies = cs.bodies;
  const GeometryKind* kind = nullptr;
  int found = 0;
  std::string keys;
  for (const auto& k : kGeometries) {
    keys += fmt::format("{}'{}'", keys.empty() ? "" : ", ", k.key);
    if (r.has(k.key)) {
      kind = &k;
      ++found;
    }
  }
  if (found != 1)
    throw InputError(fmt::format("{}: expected exactly one of {} (found {})", r.path(), keys, found));
  auto g = r.table(kind->key);
  GeometryContext c{name, lo, hi, {}, cs.base_dir, cs.seed, &cs.dfn};
  if (kind->takes_body && g.has("body")) clip_to_body(g, bodies, c);
  Surfaces out = kind->read(g, c);
  g.finish();
  std::size_t tris = 0;
  for (auto& s : out) {
    const std::size_t dropped = joints::drop_degenerate(s.triangles);
    if (dropped) log::warn("joint '{}': dropped {} degenerate triangles", s.name, dropped);
    tris += s.triangles.size();
  }
  if (tris == 0)
    throw InputError(
        fmt::format("{}: joint '{}' has no triangle inside the model's box [{}, {}, {}]-[{}, {}, {}]",
                    r.path(), name, lo.x(), lo.y(), lo.z(), hi.x(), hi.y(), hi.z()));
  return out;
}

// The gaps (centre distance / d - 1) of the second and third neighbour shells of the lattice: a threshold
// between them bonds exactly the first two shells. From the lattice's own points around one particle.
std::pair<double, double> bonded_gap_range(const LatticeSpec& spec) {
  LatticeSpec unit = spec;
  unit.d = 1.0;
  const auto pts = lattice_points(unit, Vec3::Zero(), {{Vec3::Zero(), Vec3::Constant(4.0)}});
  const Vec3 centre = Vec3::Constant(2.0);
  Vec3 x0 = pts.front();
  for (const auto& x : pts)
    if ((x - centre).norm() < (x0 - centre).norm()) x0 = x;
  std::vector<double> shells;
  for (const auto& x : pts) {
    const double r = (x - x0).norm();
    if (r < 1e-9) continue;
    if (std::none_of(shells.begin(), shells.end(), [&](double s) { return std::abs(s - r) < 1e-9; }))
      shells.push_back(r);
  }
  std::sort(shells.begin(), shells.end());
  DLSM_CHECK(shells.size() >= 3 && std::abs(shells[0] - 1.0) < 1e-9, "lattice without three shells");
  return {shells[1] - 1.0, shells[2] - 1.0};
}

void read_lattice(TableReader& root, CaseSpec& c) {
  auto lat = root.table("lattice");
  std::vector<std::string> names;
  for (const auto& k : lattice_kinds()) names.emplace_back(k.name);
  const std::string type = lat.choice("type", names, names.front());
  for (const auto& k : lattice_kinds())
    if (k.name == type) c.lattice.type = k.type;
  // Bounded so that d^3 (the particle volume) and the particle count stay finite and non-zero.
  const Check size_check{[](double x) { return x >= 1e-100 && x <= 1e100; },
                         "a positive number (1e-100 to 1e100)"};
  c.lattice.d = lat.number("particle_size", size_check, "particle size d in m");
  c.lattice.gap_threshold = lat.number_or("gap_threshold", 0.5, in_range(0.0, 1.0, true, true),
                                          "bond gap threshold as a fraction of d");
  // The spring constants (alpha, the bcc weights) are those of the two nearest neighbour shells: a threshold
  // that bonds fewer or more shells would give a lattice of another E and nu, not isotropic.
  const auto [lo, hi] = bonded_gap_range(c.lattice);
  if (!(c.lattice.gap_threshold > lo && c.lattice.gap_threshold < hi))
    lat.fail(
        "gap_threshold",
        fmt::format("a number in ({:.4f}, {:.4f}) for lattice.type = \"{}\": the lattice's spring "
                    "constants are those of its first two neighbour shells (at {:.4f} d and {:.4f} d), "
                    "which bond when the gap is below the threshold; the third shell (at {:.4f} d) must not",
                    lo, hi, type, 1.0, 1.0 + lo, 1.0 + hi));
  // Off by default: it makes E and the bending stiffness nearly independent of the particle count but the
  // uniaxial nu 0.4-0.5 % of nu worse at nu = 0.2 and 0.25 (docs/VERIFICATION.md, "Surface correction").
  c.lattice.surface_correction = lat.boolean_or("surface_correction", false);
  lat.finish();
}

// Reads [materials.*]: fills c.materials and the name -> index map.
void read_materials(TableReader& root, CaseSpec& c, std::map<std::string, int>& material_index) {
  auto mats = root.table("materials");
  for (const auto& name : mats.keys()) {
    mats.mark(name);
    auto mt = mats.table(name);
    material_index[name] = static_cast<int>(c.materials.size());
    c.materials.push_back(read_material(mt, name));
    // Stiffness and mass must be finite for the time step and the forces to be.
    const auto k =
        spring_stiffness(c.materials.back().E, c.materials.back().nu, lattice_constants(c.lattice).alpha);
    if (!(std::abs(k.kn) <= kMaxSpringStiffness) || !(std::abs(k.ks) <= kMaxSpringStiffness))
      mt.fail("E", fmt::format("a Young's modulus giving spring stiffnesses below {:g} N/m with nu = {} and "
                               "particle_size = {} (this one gives kn = {:g}, ks = {:g})",
                               kMaxSpringStiffness, c.materials.back().nu, c.lattice.d, k.kn, k.ks));
    // The time step scales as d / sqrt(E / density): outside this range of P-wave speeds it is not a usable
    // number (1e-152 s or 1e145 s were seen), whatever the particle size.
    const Material& mat = c.materials.back();
    const double speed = std::sqrt(mat.E / mat.density);
    if (!(speed >= kMinWaveSpeed && speed <= kMaxWaveSpeed)) {
      // Name the value that is further from a rock's (E ~ 1e10 Pa, density ~ 2500 kg/m^3).
      const bool blame_e = std::abs(std::log10(mat.E / 1e10)) >= std::abs(std::log10(mat.density / 2500.0));
      mt.fail(blame_e ? "E" : "density",
              fmt::format(
                  "a value giving a wave speed sqrt(E / density) between {:g} and {:g} m/s (rock: about 3000 "
                  "m/s; E = {:g} Pa with density = {:g} kg/m^3 gives {:.3g} m/s, and an unusable time step)",
                  kMinWaveSpeed, kMaxWaveSpeed, mat.E, mat.density, speed));
    }
    const double mass = c.materials.back().density * lattice_constants(c.lattice).volume;
    if (!(mass > 0) || !std::isfinite(mass))
      mt.fail("density",
              fmt::format("a density giving particles a positive finite mass at particle_size = {} "
                          "(this one gives {:g} kg)",
                          c.lattice.d, mass));
  }
  if (c.materials.empty())
    throw InputError("materials: expected at least one material table, e.g. [materials.rock]");
}

void read_bodies(TableReader& root, CaseSpec& c, const std::map<std::string, int>& material_index,
                 std::set<std::string>& body_names) {
  std::set<std::string> material_names;
  for (const auto& [k, v] : material_index) material_names.insert(k);
  auto bodies = root.tables("bodies");
  if (bodies.empty()) throw InputError("missing key 'bodies' (expected at least one [[bodies]] table)");
  if (bodies.size() > kMaxBodies)
    throw InputError(fmt::format("bodies: {} bodies; expected at most {}", bodies.size(), kMaxBodies));
  for (auto& b : bodies) {
    Body body;
    body.name = checked_name(b, b.string("name", "the body's name"), false);
    if (body_names.count(body.name)) b.fail("name", "a name not used by another body");
    body_names.insert(body.name);
    body.material = material_index.at(b.name_of("material", material_names, "a material"));
    auto box = b.table("box");
    body.shape.lo = box.vec3("min", "lower corner of the body's box, m");
    body.shape.hi = box.vec3("max", "upper corner of the body's box, m");
    for (int k = 0; k < 3; ++k)
      if (!(body.shape.hi[k] - body.shape.lo[k] > 0))
        box.fail("max",
                 fmt::format("a box of positive size: max[{}] > min[{}] = {}", k, k, body.shape.lo[k]));
    const double far = std::max(body.shape.lo.cwiseAbs().maxCoeff(), body.shape.hi.cwiseAbs().maxCoeff());
    if (!(far <= kMaxCoordinateInParticles * c.lattice.d))
      box.fail(body.shape.lo.cwiseAbs().maxCoeff() == far ? "min" : "max",
               fmt::format("coordinates within {:g} particle sizes ({:g} m) of the origin (farther, lattice "
                           "positions lose precision: move the model towards the origin)",
                           kMaxCoordinateInParticles, kMaxCoordinateInParticles * c.lattice.d));
    box.finish();
    for (auto& h : b.tables("halfspaces")) {
      HalfSpace hs;
      hs.point = h.vec3("point", "a point on the plane, m");
      const Vec3 n = h.vec3("normal", "outward normal of the plane (the body keeps (x - point).normal <= 0)");
      const double largest = n.cwiseAbs().maxCoeff();  // scaled first: the norm of [1e200, 0, 0] overflows
      if (!(largest > 0)) h.fail("normal", "a non-zero vector");
      hs.normal = (n / largest).normalized();
      h.finish();
      body.shape.cuts.push_back(hs);
    }
    b.finish();
    c.bodies.push_back(body);
  }
}

void read_joints(TableReader& root, CaseSpec& c) {
  Vec3 lo = c.bodies.front().shape.lo, hi = c.bodies.front().shape.hi;
  for (const auto& b : c.bodies) {
    lo = lo.cwiseMin(b.shape.lo);
    hi = hi.cwiseMax(b.shape.hi);
  }
  c.seed = static_cast<std::uint64_t>(root.integer_or(
      "seed", 0, {[](double x) { return x >= 0 && x <= 9007199254740992.0; }, "an integer in [0, 2^53]"},
      "seed of the stochastic fracture sets (joints with a `dfn` geometry)"));
  std::set<std::string> names;
  auto joint_tables = root.tables("joints");
  if (joint_tables.size() > kMaxJoints)
    throw InputError(fmt::format("joints: {} joints; expected at most {}", joint_tables.size(), kMaxJoints));
  for (auto& j : joint_tables) {
    Joint jt;
    jt.name = checked_name(j, j.string("name", "the joint's name"), false);
    if (names.count(jt.name)) j.fail("name", "a name not used by another joint");
    names.insert(jt.name);
    jt.params = read_joint_law(j);
    jt.surfaces = read_joint_geometry(j, jt.name, lo, hi, c);
    j.finish();
    c.joints.push_back(std::move(jt));
  }
}

void read_solver(TableReader& root, CaseSpec& c) {
  if (auto s = root.optional_table("solver")) {
    SolverParams sp;
    s->read_params(SolverParams::params(), sp);
    c.safety_factor = sp.safety_factor;
    const ChoiceParam& kin = SolverParams::kinematics_choice();
    const std::string kinematics = s->choice(kin.key, kin.names(), kin.default_name());
    c.kinematics = static_cast<Kinematics>(*kin.find(kinematics));
    const ChoiceParam& jr = SolverParams::joint_rotation_choice();
    c.joint_rotation = static_cast<JointRotation>(*jr.find(s->choice(jr.key, jr.names(), jr.default_name())));
    const Check normal_positive{
        [](double x) { return x >= std::numeric_limits<double>::min() && std::isfinite(x); },
        "a positive normal floating-point number"};
    c.time_step =
        s->optional_number("time_step", normal_positive, "time step in s (overrides the automatic one)");
    s->finish();
  }
}

void read_contact(TableReader& root, CaseSpec& c) {
  if (auto t = root.optional_table("contact")) {
    ContactParams cp;
    t->read_params(ContactParams::params(), cp);
    t->finish();
    if (c.kinematics != Kinematics::kLarge)
      throw InputError(
          "[contact]: new contacts need solver.kinematics = \"large\" (the small kinematics keeps the "
          "paper's reference bond directions, which cannot follow blocks past failure)");
    c.contact = cp;
  }
}

void read_output(TableReader& root, CaseSpec& c, const std::set<std::string>& body_names) {
  if (auto o = root.optional_table("output")) {
    c.output.history_every =
        o->integer_or("history_every", 100, integer_at_least(1), "steps between history rows");
    c.output.snapshot_every =
        o->integer_or("snapshot_every", 0, integer_at_least(0),
                      "steps between VTK frames (0: one frame at the end of each stage)");
    c.output.vtk = o->boolean_or("vtk", true);
    const std::string bonds =
        o->choice("bonds", {"none", "joints_and_broken", "all"}, std::string("joints_and_broken"));
    c.output.bonds = bonds == "none"  ? OutputSpec::Bonds::kNone
                     : bonds == "all" ? OutputSpec::Bonds::kAll
                                      : OutputSpec::Bonds::kJointsAndBroken;
    std::set<std::string> names;
    for (auto& m : o->tables("monitors")) {
      MonitorSpec ms;
      ms.name = checked_name(m, m.string("name", "monitor name (a column prefix in history.csv)"), true);
      if (names.count(ms.name)) m.fail("name", "a name not used by another monitor");
      names.insert(ms.name);
      if (m.has("point")) {
        ms.at_point = true;
        ms.point = m.vec3("point", "monitor position: the nearest particle is recorded");
        if (m.has("face") || m.has("region") || m.has("all"))
          m.fail("point", "either 'point' or one of 'face'/'region'/'all', not both");
      } else {
        ms.at_point = false;
        ms.selection = read_selection(m, body_names, true);
      }
      m.finish();
      c.output.monitors.push_back(ms);
    }
    o->finish();
  }
}

// The fixities and pressures of a stage (set when the stage has the key: `fix = []` removes all).
void read_stage_loads(TableReader& s, const std::set<std::string>& body_names, StageSpec& st) {
  if (s.has("fix")) {
    std::vector<FixSpec> fixes;
    for (auto& f : s.tables("fix")) {
      FixSpec fs;
      fs.selection = read_selection(f, body_names, true);
      fs.mask = read_components(f);
      fs.velocity = f.optional_vec3("velocity", "prescribed velocity in m/s of the fixed components")
                        .value_or(Vec3::Zero());
      fs.scale = read_time_function(f, "time_function");
      f.finish();
      fixes.push_back(fs);
    }
    st.fixes = fixes;
  }
  if (s.has("pressure")) {
    std::vector<PressureSpec> ps;
    for (auto& p : s.tables("pressure")) {
      PressureSpec pr;
      pr.selection = read_selection(p, body_names, false);
      if (pr.selection.kind != Selection::Kind::kFace)
        throw InputError(fmt::format("{}: a pressure acts on a 'face' (x-, x+, y-, y+, z-, z+)", p.path()));
      pr.value = p.number("value", {[](double x) { return std::isfinite(x); }, "a finite number"},
                          "pressure in Pa (positive pushes into the body)");
      pr.scale = read_time_function(p, "time_function");
      p.finish();
      ps.push_back(pr);
    }
    st.pressures = ps;
  }
}

// The material and joint values a stage changes.
void read_stage_changes(TableReader& s, const CaseSpec& c, const std::map<std::string, int>& material_index,
                        StageSpec& st) {
  std::set<std::string> material_names;
  for (const auto& [k, v] : material_index) material_names.insert(k);
  if (auto mats = s.optional_table("materials")) {
    for (const auto& name : mats->keys()) {
      mats->mark(name);
      mats->require_name(name, name, material_names, "a material");
      auto mt = mats->table(name);
      const Material& base = c.materials[static_cast<std::size_t>(material_index.at(name))];
      MaterialChange ch;
      ch.common = mt.read_param_changes(Material::params());
      visit_params<ContinuumLaws>(
          base.law, [&](const auto& table, const auto&) { ch.law = mt.read_param_changes(table); });
      mt.finish();
      st.material_changes[name] = ch;
    }
    mats->finish();
  }
  if (auto jts = s.optional_table("joints")) {
    std::set<std::string> joint_names;
    for (const auto& jt : c.joints) joint_names.insert(jt.name);
    for (const auto& name : jts->keys()) {
      jts->mark(name);
      jts->require_name(name, name, joint_names, "a joint");
      auto jt = jts->table(name);
      auto& joint =
          *std::find_if(c.joints.begin(), c.joints.end(), [&](const Joint& j) { return j.name == name; });
      JointChange ch;
      visit_params<JointLaws>(joint.params,
                              [&](const auto& table, const auto&) { ch = jt.read_param_changes(table); });
      jt.finish();
      st.joint_changes[name] = ch;
    }
    jts->finish();
  }
}

std::optional<InitialStress> read_initial_stress(TableReader& s) {
  if (auto is = s.optional_table("initial_stress")) {
    InitialStress ins;
    auto sym = [&](std::string_view key, bool required) {
      Sym3 out{};
      if (!required && !is->has(key)) return out;
      const auto v = is->numbers(key, "a stress [sxx, syy, szz, syz, sxz, sxy] in Pa, tension positive");
      if (v.size() != 6) is->fail(key, "6 numbers [sxx, syy, szz, syz, sxz, sxy] (Pa, tension positive)");
      return Sym3{v[0], v[1], v[2], v[3], v[4], v[5]};
    };
    ins.stress = sym("stress", true);
    ins.gradient = sym("gradient", false);
    ins.reference_z =
        is->number_or("reference_z", 0.0, {[](double x) { return std::isfinite(x); }, "a finite number"},
                      "z at which the stress equals 'stress', m");
    is->finish();
    return ins;
  }
  return std::nullopt;
}

// One [[stages]] entry (the stages before it are in c.stages).
StageSpec read_stage(TableReader& s, const CaseSpec& c, const std::map<std::string, int>& material_index,
                     const std::set<std::string>& body_names) {
  StageSpec st;
  st.name =
      checked_name(s, s.string_or("name", fmt::format("stage{}", c.stages.size() + 1), "stage name"), false);
  st.duration = s.optional_number("duration", positive(), "simulated time of the stage in s");
  st.steps = s.optional_integer("steps", integer_at_least(1), "number of steps of the stage");
  st.until_ratio = s.optional_number("until_ratio", in_range(0.0, 1.0, true, true),
                                     "unbalanced-force ratio below which the stage ends");
  if (!st.duration && !st.steps && !st.until_ratio)
    throw InputError(fmt::format(
        "{}: expected one of 'duration' (s), 'steps' or 'until_ratio' to end the stage", s.path()));
  if (st.duration && st.steps)
    s.fail("steps",
           "either 'steps' or 'duration', not both (each ends the stage; 'until_ratio' may go with either "
           "and then ends it first if reached)");
  st.max_steps = s.integer_or("max_steps", 10'000'000, integer_at_least(1),
                              "step limit of a stage ended by until_ratio");
  st.stall_steps =
      s.integer_or("stall_steps", 50'000, integer_at_least(1),
                   "steps without a 1 % fall of the unbalanced ratio after which an until_ratio stage "
                   "ends as stalled");
  st.check_every =
      s.integer_or("check_every", 10, integer_at_least(1), "steps between unbalanced-force checks");
  st.gravity = s.optional_vec3("gravity", "gravitational acceleration in m/s^2, e.g. [0, 0, -9.81]");
  if (s.has("gravity_ramp")) st.gravity_scale = read_time_function(s, "gravity_ramp");
  if (auto d = s.optional_table("damping")) {
    Damping dm;
    d->read_params(Damping::params(), dm);
    d->finish();
    st.damping = dm;
  }
  read_stage_loads(s, body_names, st);
  read_stage_changes(s, c, material_index, st);
  st.initial_stress = read_initial_stress(s);
  s.finish();
  return st;
}

void read_stages(TableReader& root, CaseSpec& c, const std::map<std::string, int>& material_index,
                 const std::set<std::string>& body_names) {
  auto stages = root.tables("stages");
  if (stages.empty()) throw InputError("missing key 'stages' (expected at least one [[stages]] table)");
  for (auto& s : stages) c.stages.push_back(read_stage(s, c, material_index, body_names));
}

// Refuses models that cannot fit in memory before allocating anything.
void check_memory(const CaseSpec& c) {
  const double n = estimated_particles(c);
  const double bytes = n * bytes_per_particle_estimate();
  const double limit =
      0.8 * static_cast<double>(sysconf(_SC_PHYS_PAGES)) * static_cast<double>(sysconf(_SC_PAGESIZE));
  if (!std::isfinite(bytes))
    throw InputError(
        fmt::format("lattice.particle_size = {}: the bodies would hold more particles than can be "
                    "counted (expected a larger particle size or smaller bodies)",
                    c.lattice.d));
  if (!(bytes <= limit))
    throw InputError(fmt::format(
        "lattice.particle_size = {}: the bodies would hold about {:.3g} particles, needing about "
        "{:.3g} GB of memory; this machine has {:.3g} GB (expected a larger particle size or smaller bodies)",
        c.lattice.d, n, bytes / 1e9, limit / 0.8 / 1e9));
}

}  // namespace

std::string Selection::describe() const {
  std::string b = body.empty() ? "" : fmt::format(" of body '{}'", body);
  switch (kind) {
    case Kind::kAll:
      return "all particles" + b;
    case Kind::kFace:
      return fmt::format("face {}{}{}", char('x' + axis), side < 0 ? '-' : '+', b);
    case Kind::kRegion:
      return fmt::format("region [{}, {}, {}]-[{}, {}, {}]{}", lo.x(), lo.y(), lo.z(), hi.x(), hi.y(), hi.z(),
                         b);
  }
  return {};
}

void apply_override(toml::table& root, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError(fmt::format("--set '{}': expected key=value, e.g. materials.rock.E=2e9", assignment));
  const std::string path = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);

  // Parse the value as TOML; a bare word is taken as a string.
  check_nesting(text, fmt::format("--set '{}'", assignment));
  std::optional<toml::table> parsed;
  try {
    parsed = toml::parse("v = " + text);
  } catch (const toml::parse_error&) {
    toml::table t;
    t.insert("v", text);
    parsed = std::move(t);
  }
  const toml::node& value = *parsed->get("v");

  // Split "a.b[2].c" or "a.b.2.c" into segments.
  std::vector<std::string> segs;
  std::string cur;
  for (char ch : path) {
    if (ch == '.' || ch == '[' || ch == ']') {
      if (!cur.empty()) segs.push_back(cur);
      cur.clear();
    } else {
      cur += ch;
    }
  }
  if (!cur.empty()) segs.push_back(cur);
  if (segs.empty()) throw InputError(fmt::format("--set '{}': empty key", assignment));
  if (segs.size() > kMaxOverrideKeyParts)
    throw InputError(fmt::format("--set '{}': a key of {} parts; expected at most {}",
                                 assignment.substr(0, 80), segs.size(), kMaxOverrideKeyParts));

  toml::node* node = &root;
  std::string walked;
  for (std::size_t k = 0; k < segs.size(); ++k) {
    const std::string& s = segs[k];
    const bool last = k + 1 == segs.size();
    walked += (walked.empty() ? "" : ".") + s;
    if (auto* t = node->as_table()) {
      if (last) {
        t->insert_or_assign(s, value);
        return;
      }
      if (!t->contains(s)) t->insert(s, toml::table{});
      node = t->get(s);
    } else if (auto* a = node->as_array()) {
      char* end = nullptr;
      const long idx = std::strtol(s.c_str(), &end, 10);
      if (*end != '\0' || idx < 0 || static_cast<std::size_t>(idx) >= a->size())
        throw InputError(fmt::format("--set '{}': '{}' is not an index of an array of {} elements",
                                     assignment, walked, a->size()));
      if (last) {
        a->replace(a->begin() + idx, value);
        return;
      }
      node = a->get(static_cast<std::size_t>(idx));
    } else {
      throw InputError(fmt::format("--set '{}': '{}' is a value, not a table or array", assignment, walked));
    }
  }
}

CaseSpec load_case(const std::filesystem::path& file, const std::vector<std::string>& overrides) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec))
    throw InputError(fmt::format("case file '{}' does not exist or is not a regular file", file.string()));
  std::ifstream in(file, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  if (!in) throw InputError(fmt::format("case file '{}' cannot be read", file.string()));
  toml::table t = parse_toml(text.str(), file.string());
  for (const auto& o : overrides) apply_override(t, o);
  return parse_case(std::move(t),
                    file.parent_path().empty() ? std::filesystem::path(".") : file.parent_path());
}

toml::table parse_toml(std::string_view text, const std::string& source) {
  check_nesting(text, source);
  try {
    return toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    const auto& src = e.source();
    throw InputError(fmt::format("{}:{}:{}: TOML syntax error: {}", source, src.begin.line, src.begin.column,
                                 e.description()));
  }
}

CaseSpec parse_case(toml::table input, const std::filesystem::path& base_dir) {
  CaseSpec c;
  c.base_dir = base_dir;
  c.input = input;
  TableReader root(c.input, "");
  c.title = root.string_or("title", "dlsm case", "a title for the case");
  std::map<std::string, int> material_index;
  std::set<std::string> body_names;
  read_lattice(root, c);
  read_materials(root, c, material_index);
  read_bodies(root, c, material_index, body_names);
  read_joints(root, c);
  read_solver(root, c);
  read_contact(root, c);
  read_output(root, c, body_names);
  read_stages(root, c, material_index, body_names);
  root.finish();
  if (c.joint_rotation == JointRotation::kRemoved && c.kinematics == Kinematics::kSmall)
    for (std::size_t k = 0; k < c.stages.size(); ++k)
      if (c.stages[k].initial_stress)
        throw InputError(
            fmt::format("solver.joint_rotation = \"removed\" with stages.{}.initial_stress: expected "
                        "solver.joint_rotation = "
                        "\"kept\" (the pre-loaded joint bonds' couples on their particles' rotations are not "
                        "balanced yet)",
                        k));
  check_memory(c);
  return c;
}

double bytes_per_particle_estimate() {
  return 600.0;
}

double estimated_particles(const CaseSpec& c) {
  const double vol = lattice_constants(c.lattice).volume;
  double n = 0;
  for (const auto& b : c.bodies) {
    const Vec3 ext = (b.shape.hi - b.shape.lo).array() + c.lattice.d;
    n += ext.x() * ext.y() * ext.z() / vol;
  }
  return n;
}

std::vector<Index> select(const Model& m, const Selection& s) {
  const auto& p = m.particles;
  int body = -1;
  Vec3 lo = m.lo, hi = m.hi;
  if (!s.body.empty()) {
    for (std::size_t b = 0; b < m.bodies.size(); ++b)
      if (m.bodies[b].name == s.body) body = static_cast<int>(b);
    if (body < 0) throw InputError(fmt::format("{}: body '{}' does not exist", s.where, s.body));
    lo = m.bodies[static_cast<std::size_t>(body)].lo;
    hi = m.bodies[static_cast<std::size_t>(body)].hi;
  }
  const double layer = m.constants.face_layer;
  std::vector<Index> out;
  for (Index i = 0; i < p.n_owned; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (body >= 0 && p.body[k] != body) continue;
    const Vec3& x = p.x0[k];
    bool in = false;
    switch (s.kind) {
      case Selection::Kind::kAll:
        in = true;
        break;
      case Selection::Kind::kFace:
        in = s.side < 0 ? x[s.axis] <= lo[s.axis] + layer : x[s.axis] >= hi[s.axis] - layer;
        break;
      case Selection::Kind::kRegion:
        in = (x.array() >= s.lo.array()).all() && (x.array() <= s.hi.array()).all();
        break;
    }
    if (in) out.push_back(i);
  }
  if (out.empty()) throw InputError(fmt::format("{}: {} contains no particle", s.where, s.describe()));
  return out;
}

}  // namespace dlsm::io
