// integrator/: scenes (core/scene.hpp, edited key by key with the suite runner's
// FlatScene, stats/suite.hpp) and runs (integrator/simulation.hpp, as `cairn run`).
#include <sstream>
#include <string>

#include <filesystem>

#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "core/error.hpp"
#include "core/scene.hpp"
#include "integrator/simulation.hpp"
#include "python/bindings.hpp"
#include "stats/suite.hpp"

namespace cairn::python {

namespace {

// A scene as TOML text: `set` edits one key and re-validates the whole scene with the
// scene parser, so a Scene is always one that `cairn run` accepts.
class PyScene {
 public:
  PyScene(std::string text, std::string origin) : text_(std::move(text)), origin_(std::move(origin)) {
    parsed_ = parse_scene_text(text_, origin_);
  }
  const std::string& text() const { return text_; }
  const std::string& origin() const { return origin_; }
  const Scene& parsed() const { return parsed_; }

  void set(const std::string& key, const stats::SceneValue& value) {
    stats::FlatScene flat = stats::flat_scene_from_toml_text(text_, origin_);
    stats::set_scene_value(flat, key, value);
    std::string text = stats::scene_to_toml(flat);
    parsed_ = parse_scene_text(text, origin_);  // throws SceneError naming the key
    text_ = std::move(text);
  }

  py::object get(const std::string& key) const {
    const stats::FlatScene flat = stats::flat_scene_from_toml_text(text_, origin_);
    const auto dot = key.find('.');
    const auto find = [&](const std::vector<std::pair<std::string, stats::SceneValue>>& entries,
                          const std::string& k) -> py::object {
      for (const auto& [name, v] : entries)
        if (name == k) return to_python(v);
      throw py::key_error(key);
    };
    if (dot == std::string::npos) return find(flat.top_level, key);
    for (const auto& [section, entries] : flat.sections)
      if (section == key.substr(0, dot)) return find(entries, key.substr(dot + 1));
    throw py::key_error(key);
  }

  std::vector<std::string> keys() const {
    const stats::FlatScene flat = stats::flat_scene_from_toml_text(text_, origin_);
    std::vector<std::string> out;
    for (const auto& kv : flat.top_level) out.push_back(kv.first);
    for (const auto& [section, entries] : flat.sections)
      for (const auto& kv : entries) out.push_back(section + "." + kv.first);
    return out;
  }

  static py::object to_python(const stats::SceneValue& v) {
    if (auto* d = std::get_if<double>(&v.value)) return py::cast(*d);
    if (auto* i = std::get_if<long long>(&v.value)) return py::cast(*i);
    if (auto* b = std::get_if<bool>(&v.value)) return py::cast(*b);
    if (auto* s = std::get_if<std::string>(&v.value)) return py::cast(*s);
    py::list out;
    for (const auto& item : std::get<std::vector<stats::SceneValue>>(v.value)) out.append(to_python(item));
    return out;
  }

  static stats::SceneValue from_python(py::handle obj, const std::string& key) {
    stats::SceneValue v;
    if (py::isinstance<py::bool_>(obj)) {
      v.value = obj.cast<bool>();
    } else if (py::isinstance<py::int_>(obj)) {
      v.value = obj.cast<long long>();
    } else if (py::isinstance<py::float_>(obj)) {
      v.value = obj.cast<double>();
    } else if (py::isinstance<py::str>(obj)) {
      v.value = obj.cast<std::string>();
    } else if (py::isinstance<py::list>(obj) || py::isinstance<py::tuple>(obj)) {
      std::vector<stats::SceneValue> items;
      for (auto item : obj) items.push_back(from_python(item, key));
      v.value = std::move(items);
    } else if (py::hasattr(obj, "dtype") && py::hasattr(obj, "item")) {  // numpy scalar
      return from_python(obj.attr("item")(), key);
    } else {
      throw py::value_error(key + ": a scene value must be a bool, int, float, str or list, got " +
                            py::str(py::type::of(obj).attr("__name__")).cast<std::string>());
    }
    return v;
  }

 private:
  std::string text_;
  std::string origin_;
  Scene parsed_;
};

ProgressMode progress_mode(const std::string& s) {
  if (s == "auto") return ProgressMode::automatic;
  if (s == "line") return ProgressMode::line;
  if (s == "plain") return ProgressMode::plain;
  if (s == "quiet") return ProgressMode::quiet;
  throw py::value_error("progress = '" + s + "': expected 'auto', 'line', 'plain' or 'quiet'");
}

py::dict run_result(const RunResult& r, const std::string& log) {
  py::dict d;
  d["dt_s"] = r.dt_s;
  d["start_step"] = r.start_step;
  d["final_step"] = r.final_step;
  d["end_step"] = r.end_step;
  d["already_finished"] = r.already_finished;
  d["interrupted"] = r.interrupted;
  d["final_snapshot"] = r.final_snapshot;
  d["n_snapshots_written"] = r.n_snapshots_written;
  d["wall_time_s"] = r.times.total_s;
  if (r.errors) {
    py::dict e;
    e["energy"] = r.errors->energy;
    e["momentum"] = r.errors->momentum;
    e["angular_momentum"] = r.errors->angular_momentum;
    d["conservation_errors"] = e;
  } else {
    d["conservation_errors"] = py::none();
  }
  d["log"] = log;
  return d;
}

// Runs with the GIL released; Ctrl-C (SIGINT seen by Python) stops the run after a
// final snapshot, as `cairn run` does, and then raises KeyboardInterrupt.
template <class F>
py::dict run_with_python_signals(int threads, bool check_forces, bool force, const std::string& progress, F&& start) {
  RunOptions o;
  o.threads = threads;
  o.check_forces = check_forces;
  o.force = force;
  o.progress = progress_mode(progress);
  std::ostringstream log;
  if (o.progress == ProgressMode::quiet) o.log = &log;
  bool interrupted_by_signal = false;
  o.should_stop = [&](std::uint64_t) {
    py::gil_scoped_acquire acquire;
    if (PyErr_CheckSignals() != 0) {
      interrupted_by_signal = true;
      return true;
    }
    return false;
  };
  RunResult r;
  {
    py::gil_scoped_release release;
    r = start(o);
  }
  if (interrupted_by_signal) throw py::error_already_set();
  return run_result(r, log.str());
}

}  // namespace

void bind_integrator(py::module_& m) {
  py::class_<PyScene>(m, "Scene", R"doc(
A scene (TOML, the input of `cairn run`), validated by the same parser.

Scene()              the scene compiled into Cairn (`cairn run --print-default-scene`)
Scene(text)          from TOML text
Scene.from_file(p)   from a scene file, e.g. data/scenes/small.toml

scene["cloud.n_particles"] = 500   or   scene.set("cloud.n_particles", 500)   edits one
key ("section.key", or a top-level key such as "initial") and re-validates: unknown keys
and out-of-range values raise cairn.SceneError naming the key. scene.text is the TOML
that cairn.run writes to RUN/scene.toml (after an edit, comments are dropped).
)doc")
      .def(py::init([](std::optional<std::string> text, const std::string& origin) {
             return PyScene(text ? *text : std::string(default_scene_text()), origin);
           }),
           py::arg("text") = py::none(), py::arg("origin") = "<python scene>")
      .def_static(
          "from_file",
          [](const std::filesystem::path& path) {
            const Scene s = parse_scene_file(path.string());  // reads and validates (SceneError naming the file)
            return PyScene(s.source_text, path.string());
          },
          py::arg("path"))
      .def_property_readonly("text", &PyScene::text)
      .def_property_readonly("origin", &PyScene::origin)
      .def("keys", &PyScene::keys, "Every key as \"section.key\" (top-level keys bare).")
      .def("get", &PyScene::get, py::arg("key"))
      .def("__getitem__", &PyScene::get, py::arg("key"))
      .def(
          "set",
          [](PyScene& s, const std::string& key, py::handle value) -> PyScene& {
            s.set(key, PyScene::from_python(value, key));
            return s;
          },
          py::arg("key"), py::arg("value"), py::return_value_policy::reference_internal,
          "Sets one key and returns the scene (so edits chain).")
      .def("__setitem__",
           [](PyScene& s, const std::string& key, py::handle value) { s.set(key, PyScene::from_python(value, key)); })
      .def("copy", [](const PyScene& s) { return PyScene(s); })
      .def("__repr__", [](const PyScene& s) { return "<cairn.Scene " + s.origin() + ">"; })
      .def_property_readonly("seed", [](const PyScene& s) { return s.parsed().run.seed; })
      .def_property_readonly("t_end_s", [](const PyScene& s) { return s.parsed().run.t_end_s; });

  m.def(
      "run",
      [](py::handle scene, const std::filesystem::path& out, int threads, bool force, const std::string& progress,
         bool check_forces) {
        Scene parsed;
        if (py::isinstance<PyScene>(scene)) {
          const PyScene& s = scene.cast<const PyScene&>();
          parsed = parse_scene_text(s.text(), s.origin());
        } else if (py::isinstance<py::str>(scene) || py::hasattr(scene, "__fspath__")) {
          parsed = parse_scene_file(py::str(scene).cast<std::string>());
        } else {
          throw py::value_error("cairn.run: scene must be a cairn.Scene or a scene file path");
        }
        return run_with_python_signals(threads, check_forces, force, progress, [&](const RunOptions& o) {
          return run_simulation(parsed, out.string(), o);
        });
      },
      py::arg("scene"), py::arg("out"), py::arg("threads") = 0, py::arg("force") = false,
      py::arg("progress") = "quiet", py::arg("check_forces") = false,
      R"doc(
Runs a scene into the folder `out`, exactly as `cairn run SCENE --out OUT`: OUT/scene.toml,
OUT/snap_NNNNNN.h5 (every output_every_s and at the end), OUT/diagnostics.csv. A run is a
pure function of its scene (seed included) and does not depend on `threads`.
scene: a cairn.Scene or a scene file path. force: start over in a folder with snapshots.
progress: 'quiet' (default; the log goes to the result's 'log'), 'plain', 'line', 'auto'.
Returns a dict: final_snapshot, final_step, dt_s, n_snapshots_written, conservation_errors, ...
Ctrl-C stops after writing a final snapshot (cairn.resume continues it) and raises KeyboardInterrupt.
)doc");

  m.def(
      "resume",
      [](const std::filesystem::path& out, int threads, const std::string& progress) {
        return run_with_python_signals(threads, false, false, progress, [&](const RunOptions& o) {
          return resume_simulation(out.string(), o);
        });
      },
      py::arg("out"), py::arg("threads") = 0, py::arg("progress") = "quiet",
      "Continues the run in `out` from its newest complete snapshot, bit for bit (as `cairn run --resume`).");
}

}  // namespace cairn::python
