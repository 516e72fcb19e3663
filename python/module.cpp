// The Python module `dlsm` (its compiled part, dlsm._dlsm): the case reader, `dlsm check` and the run loop of
// the library (run/runner.hpp class Run), with the engine's arrays as NumPy views. Nothing here computes what
// the library computes; it converts and forwards (ARCHITECTURE.md "Python").
#include <fmt/format.h>
#include <omp.h>
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "dlsm/core/error.hpp"
#include "dlsm/core/log.hpp"
#include "dlsm/io/case.hpp"
#include "dlsm/io/checkpoint.hpp"
#include "dlsm/kernels/dispatch.hpp"
#include "dlsm/run/check.hpp"
#include "dlsm/run/monitors.hpp"
#include "dlsm/run/runner.hpp"
#include "dlsm/run/stages.hpp"

namespace py = pybind11;

namespace dlsm::python {
namespace {

// TOML values as Python values (tables as dicts, arrays as lists).
py::object to_python(const toml::node& n) {
  if (const auto* t = n.as_table()) {
    py::dict d;
    for (const auto& [k, v] : *t) d[py::str(std::string(k.str()))] = to_python(v);
    return d;
  }
  if (const auto* a = n.as_array()) {
    py::list l;
    for (const auto& v : *a) l.append(to_python(v));
    return l;
  }
  if (const auto* s = n.as_string()) return py::str(s->get());
  if (const auto* i = n.as_integer()) return py::int_(i->get());
  if (const auto* f = n.as_floating_point()) return py::float_(f->get());
  if (const auto* b = n.as_boolean()) return py::bool_(b->get());
  std::ostringstream os;
  n.visit([&](auto&& v) { os << v; });
  return py::str(os.str());
}

// Python data as TOML (dicts as tables, lists and tuples as arrays); where names the key for messages.
void insert_toml(toml::table& t, const std::string& key, py::handle v, const std::string& where);
toml::array to_toml_array(py::handle v, const std::string& where);

toml::table to_toml_table(py::handle v, const std::string& where) {
  toml::table t;
  for (auto [k, item] : py::reinterpret_borrow<py::dict>(v)) {
    const auto key = py::str(k).cast<std::string>();
    insert_toml(t, key, item, where.empty() ? key : where + "." + key);
  }
  return t;
}

template <class F>
void with_toml_value(py::handle v, const std::string& where, F&& f) {
  if (py::isinstance<py::bool_>(v))
    f(v.cast<bool>());
  else if (py::isinstance<py::int_>(v))
    f(v.cast<std::int64_t>());
  else if (py::isinstance<py::float_>(v))
    f(v.cast<double>());
  else if (py::isinstance<py::str>(v))
    f(v.cast<std::string>());
  else if (py::isinstance<py::dict>(v))
    f(to_toml_table(v, where));
  else if (py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v))
    f(to_toml_array(v, where));
  else
    throw InputError(fmt::format(
        "{} = {}: expected a bool, int, float, str, dict or list (a TOML value), not {}", where,
        py::repr(v).cast<std::string>(), py::str(v.get_type().attr("__name__")).cast<std::string>()));
}

void insert_toml(toml::table& t, const std::string& key, py::handle v, const std::string& where) {
  with_toml_value(v, where, [&](auto&& x) { t.insert_or_assign(key, std::forward<decltype(x)>(x)); });
}

toml::array to_toml_array(py::handle v, const std::string& where) {
  toml::array a;
  std::size_t k = 0;
  for (auto item : v) {
    with_toml_value(item, fmt::format("{}[{}]", where, k),
                    [&](auto&& x) { a.push_back(std::forward<decltype(x)>(x)); });
    ++k;
  }
  return a;
}

// An override's value as the text of `--set key=value`: a str as written (TOML, or else a string, as on the
// command line), anything else as its TOML value.
std::string override_text(py::handle v, const std::string& key) {
  if (py::isinstance<py::str>(v)) return v.cast<std::string>();
  toml::table t;
  insert_toml(t, "v", v, key);
  std::ostringstream os;
  t["v"].node()->visit([&](auto&& x) { os << x; });
  return os.str();
}

std::vector<std::string> overrides_of(const py::object& overrides) {
  std::vector<std::string> out;
  if (overrides.is_none()) return out;
  if (py::isinstance<py::dict>(overrides)) {
    for (auto [k, v] : overrides.cast<py::dict>()) {
      const auto key = py::str(k).cast<std::string>();
      out.push_back(key + "=" + override_text(v, key));
    }
    return out;
  }
  for (auto item : overrides) out.push_back(item.cast<std::string>());  // "key=value" strings, as --set
  return out;
}

// A validated case (io::CaseSpec), shared with the simulations made from it.
struct Case {
  std::shared_ptr<const io::CaseSpec> spec;
};

Case load(const std::filesystem::path& file, const py::object& overrides) {
  return {std::make_shared<const io::CaseSpec>(io::load_case(file, overrides_of(overrides)))};
}

// A case from TOML text or from Python data (a dict with the case file's tables), with the overrides.
Case parse(const py::object& data, const std::filesystem::path& base_dir, const py::object& overrides) {
  toml::table input = py::isinstance<py::str>(data) ? io::parse_toml(data.cast<std::string>(), "<text>")
                                                    : to_toml_table(data, "");
  for (const auto& o : overrides_of(overrides)) io::apply_override(input, o);
  return {std::make_shared<const io::CaseSpec>(io::parse_case(std::move(input), base_dir))};
}

py::dict check(const Case& c) {
  const CheckReport r = [&] {
    py::gil_scoped_release release;
    return check_case(*c.spec);
  }();
  py::list stages;
  for (const auto& s : r.stages)
    stages.append(py::dict(py::arg("name") = s.name, py::arg("end") = s.end, py::arg("steps") = s.steps,
                           py::arg("simulated") = s.simulated, py::arg("wall_seconds") = s.wall_seconds));
  return py::dict(py::arg("derived") = to_python(r.derived), py::arg("dt") = r.dt,
                  py::arg("seconds_per_step") = r.seconds_per_step,
                  py::arg("measured_steps") = r.measured_steps, py::arg("stages") = stages,
                  py::arg("report") = format_check_report(r));
}

py::dict result_dict(const RunResult& r) {
  py::dict mons;
  for (const auto& [name, uv] : r.monitors) {
    py::array_t<double> u(3), v(3);
    for (int k = 0; k < 3; ++k) {
      u.mutable_at(k) = uv.first[k];
      v.mutable_at(k) = uv.second[k];
    }
    mons[py::str(name)] = py::dict(py::arg("u") = u, py::arg("v") = v);
  }
  return py::dict(py::arg("status") = to_string(r.status), py::arg("message") = r.message,
                  py::arg("steps") = r.steps, py::arg("time") = r.time,
                  py::arg("checkpoint") = r.checkpoint.string(), py::arg("monitors") = mons);
}

// One run (class Run) with the Python-side options. The case is kept alive by the run's own copy.
class Simulation {
 public:
  Simulation(const Case& c, const std::filesystem::path& out, bool force, long long checkpoint_every,
             double checkpoint_every_time, const std::optional<std::filesystem::path>& resume,
             bool fresh_outputs) {
    RunOptions opt;
    opt.out_dir = out;
    opt.replace_outputs = force;
    opt.checkpoint_every_steps = checkpoint_every;
    opt.checkpoint_every_time = checkpoint_every_time;
    opt.resume = resume;
    opt.fresh_outputs = fresh_outputs;
    run_ = std::make_unique<Run>(*c.spec, std::move(opt));
  }

  Run& run() { return *run_; }
  Particles& particles() { return run_->model().particles; }

  // Without a callback, signals (Ctrl-C) are checked this often.
  static constexpr long long kSignalSteps = 1000;

  // Steps while the stage goes on, at most n (n < 0: to its end), calling f every `every` steps of the stage
  // (stage_step a multiple of it). Returns the steps done.
  long long advance(long long n, const std::function<void()>& f, long long every) {
    if (every <= 0 && f)
      throw InputError(fmt::format("every = {}: expected a positive number of steps between calls", every));
    long long done = 0;
    while (run_->state().ongoing && (n < 0 || done < n)) {
      bool more = true;
      {
        py::gil_scoped_release release;
        do {
          more = run_->step();
          ++done;
        } while (more && (n < 0 || done < n) &&
                 (f ? run_->state().stage_step % every != 0 : done % kSignalSteps != 0));
      }
      if (PyErr_CheckSignals() != 0) throw py::error_already_set();
      if (more && f && run_->state().stage_step % every == 0) f();
    }
    return done;
  }

 private:
  std::unique_ptr<Run> run_;
};

// A read-only NumPy view of n x cols values of T at `data` (rows `row_bytes` apart), owned by `owner`.
template <class T>
py::array view(py::handle owner, const T* data, std::size_t n, std::size_t cols, std::size_t row_bytes,
               bool writable = false) {
  std::vector<py::ssize_t> shape{static_cast<py::ssize_t>(n)}, strides{static_cast<py::ssize_t>(row_bytes)};
  if (cols > 1) {
    shape.push_back(static_cast<py::ssize_t>(cols));
    strides.push_back(static_cast<py::ssize_t>(sizeof(T)));
  }
  py::array a(py::dtype::of<T>(), shape, strides, data, owner);
  if (!writable) a.attr("setflags")(py::arg("write") = false);
  return a;
}

py::array vec3_view(py::handle owner, const std::vector<Vec3>& v) {
  static_assert(sizeof(Vec3) == 3 * sizeof(double));
  return view(owner, v.empty() ? nullptr : v.data()->data(), v.size(), 3, sizeof(Vec3));
}

template <class T>
py::array vector_view(py::handle owner, const std::vector<T>& v) {
  return view(owner, v.data(), v.size(), 1, sizeof(T));
}

const Monitor& find_monitor(Run& r, const std::string& name) {
  std::vector<std::string> names;
  for (const auto& m : r.monitors()) {
    if (m.name == name) return m;
    names.push_back(m.name);
  }
  throw InputError(
      fmt::format("monitor '{}': no such monitor (expected one of: {})", name, fmt::join(names, ", ")));
}

py::array_t<double> array3(const Vec3& v) {
  py::array_t<double> a(3);
  for (int k = 0; k < 3; ++k) a.mutable_at(k) = v[k];
  return a;
}

}  // namespace
}  // namespace dlsm::python

PYBIND11_MODULE(_dlsm, m) {
  using namespace dlsm;
  using namespace dlsm::python;
  m.doc() =
      "dlsm: the Distinct Lattice Spring Model engine (case reader, check, run loop, views of the state)";
  py::register_exception<InputError>(m, "InputError", PyExc_ValueError);
  py::register_exception<dlsm::RuntimeError>(m, "RuntimeError", PyExc_RuntimeError);
  init_kernels();

  m.def(
      "kernel", [] { return std::string(kernel_name()); },
      "the kernel the steps run on (as `dlsm --version`)");
  m.def(
      "set_threads", [](int n) { omp_set_num_threads(n); }, py::arg("threads"),
      "OpenMP threads of the steps");
  m.def(
      "set_log_level",
      [](const std::string& level) {
        const std::vector<std::pair<std::string, log::Level>> levels{{"debug", log::Level::debug},
                                                                     {"info", log::Level::info},
                                                                     {"warn", log::Level::warn},
                                                                     {"error", log::Level::error}};
        for (const auto& [name, l] : levels)
          if (name == level) return log::set_level(l);
        throw InputError(fmt::format("log level '{}': expected debug, info, warn or error", level));
      },
      py::arg("level"), "messages of the library on stderr from this level on (the CLI's -q is 'warn')");

  py::class_<Case>(m, "Case", "A validated case (the case file after overrides)")
      .def_property_readonly("title", [](const Case& c) { return c.spec->title; })
      .def_property_readonly("stages",
                             [](const Case& c) {
                               std::vector<std::string> names;
                               for (const auto& s : c.spec->stages) names.push_back(s.name);
                               return names;
                             })
      .def_property_readonly(
          "input", [](const Case& c) { return to_python(c.spec->input); },
          "the input after overrides, as a dict")
      .def_property_readonly("base_dir", [](const Case& c) { return c.spec->base_dir; })
      .def("check", &check,
           "what `dlsm check` does and reports: builds the model, resolves the selections, measures a step; "
           "InputError where `dlsm run` would fail");
  m.def("load_case", &load, py::arg("file"), py::arg("overrides") = py::none(),
        "reads a case file; overrides: a dict {key: value} or a list of 'key=value', as `--set key=value`");
  m.def("parse_case", &parse, py::arg("data"), py::arg("base_dir") = ".", py::arg("overrides") = py::none(),
        "a case from TOML text or from a dict of the case file's tables, validated as a case file");

  py::class_<Simulation>(
      m, "Simulation",
      "A run of a case (the library's Run): stages, steps, callbacks, checkpoints, views of the state")
      .def(py::init<const Case&, const std::filesystem::path&, bool, long long, double,
                    const std::optional<std::filesystem::path>&, bool>(),
           py::arg("case"), py::arg("out"), py::arg("force") = false, py::arg("checkpoint_every") = 0,
           py::arg("checkpoint_every_time") = 0.0, py::arg("resume") = py::none(),
           py::arg("fresh_outputs") = false)
      .def(
          "start_stage",
          [](Simulation& s) {
            py::gil_scoped_release r;
            return s.run().start_stage();
          },
          "starts the next stage (ending the current one); False when none is left or the run halted")
      .def(
          "step", [](Simulation& s, long long n) { return s.advance(n, {}, 0); }, py::arg("n") = 1,
          "up to n steps of the current stage (fewer if it ends); returns the steps done")
      .def(
          "run_stage",
          [](Simulation& s, const std::function<void()>& f, long long every) {
            if (s.run().state().stage < 0 && !s.run().start_stage()) return 0LL;
            return s.advance(-1, f, every);
          },
          py::arg("callback") = nullptr, py::arg("every") = 100,
          "runs the current stage (or starts the next) to its end, calling callback() every `every` steps")
      .def(
          "stop_stage", [](Simulation& s) { s.run().stop_stage(); }, "ends the current stage at this step")
      .def("end_stage", [](Simulation& s) { s.run().end_stage(); })
      .def(
          "finish", [](Simulation& s) { return result_dict(s.run().finish()); },
          "ends the current stage and writes summary.json; returns the result")
      .def(
          "checkpoint",
          [](Simulation& s) {
            s.run().checkpoint();
            return s.run().checkpoint_file();
          },
          "writes checkpoint.h5 at this step (as --stop-after does); returns its path")
      .def(
          "flush", [](Simulation& s) { s.run().flush(); }, "flushes history.csv and broken_bonds.csv")
      .def(
          "set_pressure", [](Simulation& s, std::size_t k, double v) { s.run().set_pressure(k, v); },
          py::arg("index"), py::arg("value"), "sets the current stage's pressure `index` to `value` Pa")
      .def(
          "set_velocity",
          [](Simulation& s, std::size_t k, const std::array<double, 3>& v) {
            auto& cs = s.run().solver().conditions().constraints;
            if (k >= cs.size())
              throw InputError(fmt::format(
                  "fix {}: the current stage has {} fixes (expected an index below it)", k, cs.size()));
            cs[k].velocity = Vec3(v[0], v[1], v[2]);
          },
          py::arg("index"), py::arg("velocity"),
          "sets the prescribed velocity of the current stage's fix `index` (its components stay those fixed)")
      .def(
          "velocity",
          [](Simulation& s, std::size_t k) {
            const auto& cs = s.run().solver().conditions().constraints;
            if (k >= cs.size())
              throw InputError(fmt::format(
                  "fix {}: the current stage has {} fixes (expected an index below it)", k, cs.size()));
            return array3(cs[k].velocity);
          },
          py::arg("index"))
      .def(
          "monitor",
          [](Simulation& s, const std::string& name) {
            const Monitor& mon = find_monitor(s.run(), name);
            const auto [u, v] = monitor_values(s.particles(), mon);
            return py::dict(py::arg("u") = array3(u), py::arg("v") = array3(v),
                            py::arg("f") = array3(monitor_force(s.particles(), mon)),
                            py::arg("position") = array3(mon.position),
                            py::arg("particles") = mon.particles.size());
          },
          py::arg("name"),
          "mean displacement u, velocity v and resultant force f of a monitor (as history.csv)")
      .def(
          "monitor_particles",
          [](py::object self, const std::string& name) {
            const Monitor& mon = find_monitor(self.cast<Simulation&>().run(), name);
            return vector_view(self, mon.particles);
          },
          py::arg("name"), "indices of a monitor's particles (a view)")
      .def_property_readonly("monitors",
                             [](Simulation& s) {
                               std::vector<std::string> names;
                               for (const auto& mon : s.run().monitors()) names.push_back(mon.name);
                               return names;
                             })
      .def(
          "metrics",
          [](Simulation& s) {
            const Metrics mt = s.run().solver().metrics();
            return py::dict(
                py::arg("kinetic_energy") = mt.kinetic_energy, py::arg("strain_energy") = mt.strain_energy,
                py::arg("unbalanced_ratio") = mt.unbalanced_ratio,
                py::arg("max_displacement") = mt.max_displacement, py::arg("max_velocity") = mt.max_velocity,
                py::arg("broken_bonds") = mt.broken_bonds,
                py::arg("broken_joint_bonds") = mt.broken_joint_bonds,
                py::arg("sliding_joint_bonds") = mt.sliding_joint_bonds, py::arg("finite") = mt.finite);
          },
          "energies and extremes now (refreshes the local strains; as a history row)")
      .def(
          "state_digest",
          [](Simulation& s) { return fmt::format("{:016x}", io::state_digest(s.run().model())); },
          "the digest of the dynamic state, as summary.json's state_digest")
      .def(
          "stress",
          [](Simulation& s) {
            const auto st = s.run().solver().particle_stress();
            py::array_t<double> a({static_cast<py::ssize_t>(st.size()), py::ssize_t{6}});
            auto w = a.mutable_unchecked<2>();
            for (std::size_t i = 0; i < st.size(); ++i) {
              const double c[6] = {st[i].xx, st[i].yy, st[i].zz, st[i].yz, st[i].xz, st[i].xy};
              for (int k = 0; k < 6; ++k) w(static_cast<py::ssize_t>(i), k) = c[k];
            }
            return a;
          },
          "virial stress of every particle (a new array, n x 6: xx yy zz yz xz xy, tension positive)")
      // Views of the engine's arrays, read-only, valid while the Simulation lives (it is their base).
      .def_property_readonly(
          "x0", [](py::object self) { return vec3_view(self, self.cast<Simulation&>().particles().x0); },
          "reference positions (n x 3, a read-only view)")
      .def_property_readonly(
          "u", [](py::object self) { return vec3_view(self, self.cast<Simulation&>().particles().u); },
          "displacements (n x 3, a read-only view)")
      .def_property_readonly(
          "v", [](py::object self) { return vec3_view(self, self.cast<Simulation&>().particles().v); },
          "velocities at t - dt/2 (n x 3, a read-only view)")
      .def_property_readonly(
          "f", [](py::object self) { return vec3_view(self, self.cast<Simulation&>().particles().f); },
          "forces of the last step (n x 3, a read-only view)")
      .def_property_readonly(
          "mass",
          [](py::object self) { return vector_view(self, self.cast<Simulation&>().particles().mass); })
      .def_property_readonly(
          "body",
          [](py::object self) { return vector_view(self, self.cast<Simulation&>().particles().body); })
      .def_property_readonly(
          "fixed",
          [](py::object self) { return vector_view(self, self.cast<Simulation&>().particles().fixed); },
          "fixed velocity components per particle (bits 1 x, 2 y, 4 z)")
      .def_property_readonly(
          "strain",
          [](py::object self) {
            auto& p = self.cast<Simulation&>().particles();
            py::dict d;
            const char* names[6] = {"xx", "yy", "zz", "yz", "xz", "xy"};
            for (int k = 0; k < 6; ++k)
              d[names[k]] = view(self, p.strain.component(k), p.strain.size(), 1, sizeof(double));
            return d;
          },
          "local strain, one read-only view per component (xx yy zz yz xz xy: the engine stores six arrays)")
      .def_property_readonly(
          "bond_ij",
          [](py::object self) {
            const auto& b = self.cast<Simulation&>().run().model().bonds;
            return py::make_tuple(vector_view(self, b.i), vector_view(self, b.j));
          },
          "the continuum bonds' particles (i, j): read-only views")
      .def_property_readonly(
          "bond_state",
          [](py::object self) {
            return vector_view(self, self.cast<Simulation&>().run().model().bonds.state);
          },
          "continuum bond states (0 intact, 1 broken in tension, 2 in shear): a read-only view")
      .def_property_readonly(
          "joint_bonds",
          [](py::object self) {
            py::dict d;
            for_each_group(self.cast<Simulation&>().run().model().joint_groups, [&](auto& g) {
              using Group = std::decay_t<decltype(g)>;
              using State = typename decltype(g.state)::value_type;
              if (g.i.empty()) return;
              const auto* flags = g.state.empty() ? nullptr : &g.state.front().flags;
              d[py::str(std::string(Group::Law::kName))] = py::dict(
                  py::arg("i") = vector_view(self, g.i), py::arg("j") = vector_view(self, g.j),
                  py::arg("flags") = view(self, flags, g.state.size(), 1, sizeof(State)),
                  py::arg("area") = vector_view(self, g.area), py::arg("normal") = vec3_view(self, g.normal));
            });
            return d;
          },
          "per joint law in use: its bonds' i, j, area, normal and state flags (1 broken, 2 sliding, 4 "
          "open); views")
      .def_property_readonly("time", [](Simulation& s) { return s.run().solver().time(); })
      .def_property_readonly("steps", [](Simulation& s) { return s.run().solver().steps(); })
      .def_property_readonly("dt", [](Simulation& s) { return s.run().time_step().dt; })
      .def_property_readonly(
          "stage_index", [](Simulation& s) { return s.run().state().stage; },
          "index of the current stage, -1 between stages")
      .def_property_readonly("stage",
                             [](Simulation& s) -> py::object {
                               const int k = s.run().state().stage;
                               if (k < 0) return py::none();
                               return py::str(s.run().spec().stages[static_cast<std::size_t>(k)].name);
                             })
      .def_property_readonly("stage_step", [](Simulation& s) { return s.run().state().stage_step; })
      .def_property_readonly("stage_limit", [](Simulation& s) { return s.run().state().stage_limit; })
      .def_property_readonly(
          "ongoing", [](Simulation& s) { return s.run().state().ongoing; },
          "the current stage has steps left")
      .def_property_readonly("status", [](Simulation& s) { return to_string(s.run().state().status); })
      .def_property_readonly("message", [](Simulation& s) { return s.run().state().message; })
      .def_property_readonly(
          "ratio", [](Simulation& s) { return s.run().state().ratio; },
          "the last measured unbalanced-force ratio")
      .def_property_readonly("particle_count", [](Simulation& s) { return s.particles().size(); });

  m.def(
      "resume_case",
      [](const std::filesystem::path& checkpoint, const py::object& overrides) {
        const auto header = io::read_checkpoint_header(checkpoint);
        return Case{std::make_shared<const io::CaseSpec>(
            resume_case(header, overrides_of(overrides), checkpoint.string()))};
      },
      py::arg("checkpoint"), py::arg("overrides") = py::none(),
      "the case of a checkpoint with overrides of later stages and outputs, as `dlsm run --resume --set`");
}
