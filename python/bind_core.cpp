// core/: the Snapshot type (particle arrays in SI plus the file's metadata), the
// readers behind `cairn convert` (core/formats.hpp) and the writers (Cairn HDF5, ss).
#include <cmath>
#include <optional>
#include <string>

#include <filesystem>

#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "core/error.hpp"
#include "core/formats.hpp"
#include "core/formats/code_units.hpp"
#include "core/formats/rebound.hpp"
#include "core/formats/ss.hpp"
#include "core/snapshot.hpp"
#include "core/units.hpp"
#include "python/arrays.hpp"
#include "python/bindings.hpp"
#include "python/snapshot.hpp"

namespace cairn::python {

namespace {

py::object optional_float(const std::optional<double>& x) { return x ? py::cast(*x) : py::none(); }

py::dict cloud_dict(const CloudInfo& c) {
  py::dict d;
  d["mass_kg"] = c.mass_kg;
  d["radius_m"] = c.radius_m;
  d["a_sun_m"] = c.a_sun_m;
  d["f_rotation"] = c.f_rotation;
  d["angular_momentum_direction"] = copy_vec3(c.angular_momentum_direction);
  return d;
}

CloudInfo cloud_from_dict(const py::dict& d) {
  static const char* keys[] = {"mass_kg", "radius_m", "a_sun_m", "f_rotation", "angular_momentum_direction"};
  for (auto item : d) {
    const std::string k = py::str(item.first).cast<std::string>();
    bool known = false;
    for (const char* key : keys) known = known || k == key;
    if (!known)
      throw py::value_error("cloud: unknown key '" + k +
                            "' (known: mass_kg, radius_m, a_sun_m, f_rotation, angular_momentum_direction)");
  }
  CloudInfo c;
  auto num = [&](const char* key, double& out) {
    if (d.contains(key)) out = py::cast<double>(d[key]);
  };
  num("mass_kg", c.mass_kg);
  num("radius_m", c.radius_m);
  num("a_sun_m", c.a_sun_m);
  num("f_rotation", c.f_rotation);
  if (d.contains("angular_momentum_direction"))
    c.angular_momentum_direction = vec3(d["angular_momentum_direction"], "cloud['angular_momentum_direction']");
  return c;
}

LoadOptions load_options(std::optional<std::size_t> snapshot, std::optional<double> length_unit_m,
                         std::optional<double> mass_unit_kg, std::optional<double> time_unit_s,
                         bool sidecars) {
  LoadOptions o;
  o.snapshot_index = snapshot;
  o.length_unit_m = length_unit_m;
  o.mass_unit_kg = mass_unit_kg;
  o.time_unit_s = time_unit_s;
  o.read_sidecars = sidecars;
  return o;
}

// Writes into an existing array of the same length, so views handed out stay valid.
void assign(std::vector<double>& dst, py::handle value, const char* name) {
  const F64Array a = float64_vector(value, name, static_cast<long>(dst.size()));
  std::copy(a.data(), a.data() + a.size(), dst.begin());
}
void assign(std::vector<Vec3>& dst, py::handle value, const char* name) {
  const F64Array a = float64_vec3s(value, name, static_cast<long>(dst.size()));
  const auto s = as_vec3_span(a);
  std::copy(s.begin(), s.end(), dst.begin());
}
void assign(std::vector<std::uint64_t>& dst, py::handle value, const char* name) {
  const auto in = id_vector(value, name, static_cast<long>(dst.size()));
  std::copy(in.begin(), in.end(), dst.begin());
}

double rebound_unit_si(const std::string& name, char dimension) {
  const auto unit = formats::rebound_unit_from_hash(formats::rebound_hash(name));
  if (!unit || unit->name != name)
    throw py::value_error("unknown REBOUND unit '" + name +
                          "' (known: m cm km au pc; kg g msun mearth mjupiter; s hr day days yr yr2pi kyr myr gyr)");
  if (unit->dimension != dimension)
    throw py::value_error("REBOUND unit '" + name + "' is a " +
                          (unit->dimension == 'L' ? "length" : unit->dimension == 'M' ? "mass" : "time") +
                          " unit, expected a " +
                          (dimension == 'L' ? "length" : dimension == 'M' ? "mass" : "time") + " unit");
  return unit->si;
}

// A snapshot from a code's arrays (REBOUND's G = G_code systems): the units rule of the
// REBOUND reader (core/formats/code_units.hpp resolve_units, time derived from G unless given).
PySnapshot snapshot_from_code_units(py::handle mass, py::handle radius, py::handle position,
                                    py::handle velocity, double G_code, double t_code, double length_unit_m,
                                    double mass_unit_kg, std::optional<double> time_unit_s,
                                    const std::string& length_source, const std::string& mass_source,
                                    const std::string& origin) {
  const F64Array m = float64_vector(mass, "mass");
  const long n = static_cast<long>(m.shape(0));
  const F64Array r = float64_vector(radius, "radius", n);
  const F64Array x = float64_vec3s(position, "position", n);
  const F64Array v = float64_vec3s(velocity, "velocity", n);
  PySnapshot out;
  LoadedSnapshot& s = out.loaded;
  s.format = "rebound-live";
  s.variant = "python";
  s.has_velocity = true;
  s.has_spin = false;
  s.notes.push_back(origin + ": particles of a live simulation; ids are the particles' indices; spin absent");
  LoadOptions o;
  o.time_unit_s = time_unit_s;
  const formats::ResolvedUnits u =
      formats::resolve_units(G_code, length_unit_m, length_source, mass_unit_kg, mass_source, o, s.notes);
  s.code_units = u.units;
  Particles& p = s.snapshot.particles;
  p.resize(static_cast<std::size_t>(n));
  for (long i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    p.id[k] = static_cast<std::uint64_t>(i);
    p.mass_kg[k] = m.data()[i];
    p.radius_m[k] = r.data()[i];
    p.position_m[k] = as_vec3_span(x)[k];
    p.velocity_m_s[k] = as_vec3_span(v)[k];
  }
  formats::scale_particles_to_si(p, u.units);
  s.snapshot.time_s = t_code * formats::unit_scales(u.units).time_s;
  s.snapshot.G = u.G_SI;
  check_particles(p, origin, ParticleChecks{.require_positive_radius = false});
  s.n_point_masses = static_cast<std::size_t>(std::count(p.radius_m.begin(), p.radius_m.end(), 0.0));
  if (s.n_point_masses > 0)
    s.notes.push_back(std::to_string(s.n_point_masses) + " of " + std::to_string(p.size()) +
                      " particles have zero radius (point masses): no contacts can form between them");
  return out;
}

using PySnapshotClass = py::class_<PySnapshot>;

// Snapshot(mass_kg, radius_m, position_m, ...): the arrays copied in, checked.
PySnapshot snapshot_from_arrays(py::handle mass, py::handle radius, py::handle position, py::handle velocity,
                                py::handle spin, py::handle id, double time_s, std::uint64_t step, double G,
                                py::object cloud) {
  const F64Array mm = float64_vector(mass, "mass_kg");
  const long n = static_cast<long>(mm.shape(0));
  const F64Array rr = float64_vector(radius, "radius_m", n);
  const F64Array xx = float64_vec3s(position, "position_m", n);
  PySnapshot out;
  out.loaded.format = "python";
  Snapshot& s = out.loaded.snapshot;
  Particles& p = s.particles;
  p.resize(static_cast<std::size_t>(n));
  p.mass_kg = to_vector(mm);
  p.radius_m = to_vector(rr);
  p.position_m = to_vec3s(xx);
  if (!velocity.is_none()) p.velocity_m_s = to_vec3s(float64_vec3s(velocity, "velocity_m_s", n));
  if (!spin.is_none()) p.spin_rad_s = to_vec3s(float64_vec3s(spin, "spin_rad_s", n));
  out.loaded.has_velocity = !velocity.is_none();
  out.loaded.has_spin = !spin.is_none();
  if (id.is_none()) {
    for (long i = 0; i < n; ++i) p.id[static_cast<std::size_t>(i)] = static_cast<std::uint64_t>(i);
  } else {
    p.id = id_vector(id, "id", n);
  }
  s.time_s = time_s;
  s.step = step;
  s.G = G;
  if (!cloud.is_none()) s.cloud = cloud_from_dict(cloud.cast<py::dict>());
  check_particles(p, "cairn.Snapshot", ParticleChecks{.require_positive_radius = false});
  return out;
}

// A particle array as a read-write property: a numpy view of the snapshot's memory, and
// assignment copying into it (same length).
template <class T>
void def_particle_array(PySnapshotClass& c, const char* name, std::vector<T> Particles::*member, const char* doc) {
  c.def_property(
      name, [member](py::object self) { return view(self.cast<PySnapshot&>().loaded.snapshot.particles.*member, self); },
      [member, name](PySnapshot& s, py::handle v) { assign(s.loaded.snapshot.particles.*member, v, name); }, doc);
}

void def_particle_properties(PySnapshotClass& c) {
  def_particle_array(c, "id", &Particles::id, "particle ids (N,) uint64, unique");
  def_particle_array(c, "mass_kg", &Particles::mass_kg, "masses (N,) in kg");
  def_particle_array(c, "radius_m", &Particles::radius_m, "radii (N,) in m (0 for a foreign file's point masses)");
  def_particle_array(c, "position_m", &Particles::position_m, "positions (N, 3) in m");
  def_particle_array(c, "velocity_m_s", &Particles::velocity_m_s,
                     "velocities (N, 3) in m/s (inertial frame, or the Hill frame when `frame` says so)");
  def_particle_array(c, "spin_rad_s", &Particles::spin_rad_s, "particle spins (angular velocities) (N, 3) in rad/s");
  c.def_property(
          "time_s", [](const PySnapshot& s) { return s.loaded.snapshot.time_s; },
          [](PySnapshot& s, double t) { s.loaded.snapshot.time_s = t; }, "simulation time in s")
      .def_property(
          "step", [](const PySnapshot& s) { return s.loaded.snapshot.step; },
          [](PySnapshot& s, std::uint64_t k) { s.loaded.snapshot.step = k; }, "integrator step")
      .def_property(
          "G", [](const PySnapshot& s) { return s.loaded.snapshot.G; },
          [](PySnapshot& s, double g) { s.loaded.snapshot.G = g; }, "gravitational constant in m^3 kg^-1 s^-2");
}

// What the file said beside the particles: groups, format, reader notes, code units, sidecars.
void def_metadata_properties(PySnapshotClass& c) {
  c.def_property(
          "cloud",
          [](const PySnapshot& s) -> py::object {
            return s.loaded.snapshot.cloud ? py::object(cloud_dict(*s.loaded.snapshot.cloud)) : py::none();
          },
          [](PySnapshot& s, py::object d) {
            if (d.is_none()) {
              s.loaded.snapshot.cloud.reset();
            } else {
              s.loaded.snapshot.cloud = cloud_from_dict(d.cast<py::dict>());
            }
          },
          "the /cloud group as a dict (mass_kg, radius_m, a_sun_m, f_rotation, angular_momentum_direction), or None")
      .def_property_readonly(
          "frame",
          [](const PySnapshot& s) -> py::object {
            if (!s.loaded.snapshot.frame) return py::none();
            py::dict d;
            d["type"] = "hill";
            d["orbital_frequency_rad_s"] = s.loaded.snapshot.frame->orbital_frequency_rad_s;
            return d;
          },
          "the /frame group (Hill frame: velocities relative to a frame rotating about +z), or None")
      .def_property_readonly(
          "scene",
          [](const PySnapshot& s) -> py::object {
            if (!s.loaded.snapshot.scene) return py::none();
            py::dict d;
            d["toml"] = s.loaded.snapshot.scene->toml;
            d["seed"] = s.loaded.snapshot.scene->seed;
            d["code_version"] = s.loaded.snapshot.scene->code_version;
            return d;
          },
          "the /scene group (toml, seed, code_version) of a Cairn run's snapshot, or None")
      .def_property_readonly("format", [](const PySnapshot& s) { return s.loaded.format; },
                             "\"cairn-hdf5\", \"pkdgrav-ss\", \"tipsy\", \"rebound\", \"rebound-live\" or \"python\"")
      .def_property_readonly("variant", [](const PySnapshot& s) { return s.loaded.variant; })
      .def_property_readonly("has_velocity", [](const PySnapshot& s) { return s.loaded.has_velocity; },
                             "False: the file holds no velocities (the arrays are zero)")
      .def_property_readonly("has_spin", [](const PySnapshot& s) { return s.loaded.has_spin; },
                             "False: the file holds no particle spins (the arrays are zero)")
      .def_property_readonly("notes", [](const PySnapshot& s) { return s.loaded.notes; },
                             "assumptions the reader made (units, absent fields, point masses)")
      .def_property_readonly(
          "code_units",
          [](const PySnapshot& s) -> py::object {
            if (!s.loaded.code_units) return py::none();
            py::dict d;
            d["length_m"] = s.loaded.code_units->length_m;
            d["mass_kg"] = s.loaded.code_units->mass_kg;
            d["time_s"] = s.loaded.code_units->time_s;
            d["G_code"] = s.loaded.code_units->G_code;
            return d;
          },
          "a foreign file's unit system (x_SI = x_code * unit): length_m, mass_kg, time_s, G_code; None for Cairn files")
      .def_property_readonly("timestep_s", [](const PySnapshot& s) { return optional_float(s.loaded.timestep_s); },
                             "the integrator step stored in the file (REBOUND dt) in s, or None")
      .def_property_readonly("color", [](const PySnapshot& s) { return copy_array(s.loaded.color); },
                             "ss colour code per particle (empty for other formats)")
      .def_property_readonly("original_index", [](const PySnapshot& s) { return copy_array(s.loaded.original_index); },
                             "ss org_idx per particle (empty for other formats)")
      .def_property_readonly("aggregate_id", [](const PySnapshot& s) { return copy_array(s.loaded.aggregate_id); },
                             "ss: per particle -1 - org_idx when org_idx < 0, else -1 (empty for other formats)")
      .def_property_readonly("particle_names", [](const PySnapshot& s) { return s.loaded.particle_names; },
                             "REBOUND 5 particle names (\"\" when unnamed)")
      .def_property_readonly("n_point_masses", [](const PySnapshot& s) { return s.loaded.n_point_masses; })
      .def_property_readonly("snapshot_index", [](const PySnapshot& s) { return s.loaded.snapshot_index; },
                             "index of this snapshot within its file")
      .def_property_readonly("n_snapshots_in_file", [](const PySnapshot& s) { return s.loaded.n_snapshots_in_file; })
      .def_property_readonly(
          "contact_pairs",
          [](const PySnapshot& s) -> py::object {
            if (!s.loaded.contact_pairs) return py::none();
            const auto& pairs = *s.loaded.contact_pairs;
            py::array_t<std::int64_t> a({static_cast<py::ssize_t>(pairs.size()), py::ssize_t(2)});
            for (std::size_t k = 0; k < pairs.size(); ++k) {
              a.mutable_at(k, 0) = pairs[k].first;
              a.mutable_at(k, 1) = pairs[k].second;
            }
            return a;
          },
          "(M, 2) particle index pairs from a contact sidecar (PKDGRAV .dem), or None")
      .def_property_readonly_static("units", [](py::object) {
        py::dict d;
        d["id"] = "1";
        d["mass_kg"] = "kg";
        d["radius_m"] = "m";
        d["position_m"] = "m";
        d["velocity_m_s"] = "m/s";
        d["spin_rad_s"] = "rad/s";
        d["time_s"] = "s";
        d["G"] = "m^3 kg^-1 s^-2";
        return d;
      });
}

void bind_snapshot_class(py::module_& m) {
  PySnapshotClass c(m, "Snapshot", R"doc(
One snapshot: particle arrays in SI units plus what the file said about them.

Arrays are numpy views of the snapshot's own memory (no copy): writing into them
changes the snapshot (`cairn.write` then writes the change). Assigning a whole array
copies it in and needs the same length. Units are in the names and in `Snapshot.units`.

Snapshot(mass_kg, radius_m, position_m, velocity_m_s=None, spin_rad_s=None, id=None,
         time_s=0.0, step=0, G=cairn.G_SI, cloud=None)
builds one from arrays (copied): masses (N,), radii (N,), positions (N, 3) in m,
velocities (N, 3) in m/s and spins (N, 3) in rad/s (zero when omitted), ids (default
0..N-1), and an optional cloud dict (mass_kg, radius_m, a_sun_m, f_rotation,
angular_momentum_direction) that `cairn.analyze` uses for mass fractions and Hill radii.
)doc");
  c.def(py::init(&snapshot_from_arrays),
        py::arg("mass_kg"), py::arg("radius_m"), py::arg("position_m"), py::arg("velocity_m_s") = py::none(),
        py::arg("spin_rad_s") = py::none(), py::arg("id") = py::none(), py::arg("time_s") = 0.0,
        py::arg("step") = 0, py::arg("G") = units::G_SI, py::arg("cloud") = py::none())
      .def("__len__", [](const PySnapshot& s) { return s.loaded.snapshot.particles.size(); })
      .def("__repr__",
           [](const PySnapshot& s) {
             return "<cairn.Snapshot " + s.loaded.format + ", " +
                    std::to_string(s.loaded.snapshot.particles.size()) + " particles, t = " +
                    formats::exact_number(s.loaded.snapshot.time_s) + " s>";
           });
  def_particle_properties(c);
  def_metadata_properties(c);
}

// read, read_all, count_snapshots, list_snapshots, write and the from_rebound helpers.
void bind_read_write(py::module_& m) {
  m.def(
      "read",
      [](const std::filesystem::path& path, std::optional<std::size_t> snapshot, std::optional<double> length_unit_m,
         std::optional<double> mass_unit_kg, std::optional<double> time_unit_s, bool sidecars) {
        PySnapshot out;
        const LoadOptions o = load_options(snapshot, length_unit_m, mass_unit_kg, time_unit_s, sidecars);
        {
          py::gil_scoped_release release;
          out.loaded = load_snapshot_any(path.string(), o);
        }
        return out;
      },
      py::arg("path"), py::arg("snapshot") = py::none(), py::arg("length_unit_m") = py::none(),
      py::arg("mass_unit_kg") = py::none(), py::arg("time_unit_s") = py::none(), py::arg("sidecars") = true,
      R"doc(
Reads one snapshot of any format `cairn convert` reads (Cairn HDF5, PKDGRAV ss with its
.dem contact sidecar, tipsy, REBOUND binaries and Simulationarchives), detected by
content. Returns a Snapshot in SI units with the file's metadata (format, notes,
code_units, cloud, ...).

snapshot: which snapshot of a Simulationarchive (default the last).
length_unit_m, mass_unit_kg, time_unit_s: a foreign file's code units (default: what
the format implies; time derived so that the file's G is G_SI). Raises cairn.FileError.
)doc");

  m.def(
      "read_all",
      [](const std::filesystem::path& path, std::optional<double> length_unit_m, std::optional<double> mass_unit_kg,
         std::optional<double> time_unit_s) {
        std::vector<LoadedSnapshot> series;
        {
          py::gil_scoped_release release;
          series = load_snapshot_series_any(
              path.string(), load_options(std::nullopt, length_unit_m, mass_unit_kg, time_unit_s, true));
        }
        py::list out;
        for (auto& s : series) out.append(PySnapshot{std::move(s)});
        return out;
      },
      py::arg("path"), py::arg("length_unit_m") = py::none(), py::arg("mass_unit_kg") = py::none(),
      py::arg("time_unit_s") = py::none(),
      "Every snapshot one file holds, in file order (a REBOUND Simulationarchive holds many), as a list of Snapshot.");

  m.def(
      "count_snapshots", [](const std::filesystem::path& path) { return count_snapshots_any(path.string()); },
      py::arg("path"),
        "Number of snapshots in one file (cheap: no particle decoding).");
  m.def(
      "list_snapshots", [](const std::filesystem::path& dir) { return list_snapshot_series(dir.string()); },
      py::arg("run_dir"),
        "Snapshot files of a run folder in time order (snap_NNNNNN.h5, numbered ss outputs).");

  m.def(
      "write",
      [](const std::filesystem::path& path, const PySnapshot& snap, const std::string& format,
         const std::string& byte_order,
         std::optional<double> length_unit_m, std::optional<double> mass_unit_kg,
         std::optional<double> time_unit_s) {
        if (format == "cairn") {
          if (length_unit_m || mass_unit_kg || time_unit_s)
            throw py::value_error("cairn.write: unit arguments apply to format='ss' only (Cairn files are SI)");
          py::gil_scoped_release release;
          write_snapshot(path.string(), snap.loaded.snapshot);
        } else if (format == "ss") {
          formats::SsWriteOptions w;
          if (byte_order != "big" && byte_order != "little")
            throw py::value_error("cairn.write: byte_order = '" + byte_order + "', expected 'big' or 'little'");
          w.order = byte_order == "little" ? formats::ByteOrder::little : formats::ByteOrder::big;
          w.length_unit_m = length_unit_m;
          w.mass_unit_kg = mass_unit_kg;
          w.time_unit_s = time_unit_s;
          if (snap.loaded.format == "pkdgrav-ss") {  // keep colours and original indices (as cairn convert)
            w.color = snap.loaded.color;
            w.org_idx.assign(snap.loaded.original_index.begin(), snap.loaded.original_index.end());
          }
          py::gil_scoped_release release;
          formats::write_ss(path.string(), snap.loaded.snapshot, w);
        } else {
          throw py::value_error("cairn.write: format = '" + format + "', expected 'cairn' (HDF5) or 'ss'");
        }
      },
      py::arg("path"), py::arg("snapshot"), py::arg("format") = "cairn", py::arg("byte_order") = "big",
      py::arg("length_unit_m") = py::none(), py::arg("mass_unit_kg") = py::none(),
      py::arg("time_unit_s") = py::none(),
      R"doc(
Writes a Snapshot atomically: format='cairn' (HDF5, needs positive radii) or 'ss'
(PKDGRAV standard records; byte_order 'big' (XDR) or 'little'; code units default to
1 AU, 1 M_sun and the time unit that makes G = 1). Raises cairn.FileError.
)doc");

  m.def("_snapshot_from_code_units", &snapshot_from_code_units, py::arg("mass"), py::arg("radius"),
        py::arg("position"), py::arg("velocity"), py::arg("G_code"), py::arg("t_code"), py::arg("length_unit_m"),
        py::arg("mass_unit_kg"), py::arg("time_unit_s"), py::arg("length_source"), py::arg("mass_source"),
        py::arg("origin"),
        "Snapshot from code-unit arrays (used by cairn.from_rebound).");
  m.def("_rebound_unit_si", &rebound_unit_si, py::arg("name"), py::arg("dimension"),
        "SI value of a REBOUND unit name ('au', 'msun', 'yr2pi', ...) of dimension 'L', 'M' or 'T'.");
  m.def("_data_address", &data_address, py::arg("array"), py::arg("name") = "array",
        "Address at which a float64 argument reaches the C++ code (equal to the array's own: no copy).");
}

}  // namespace

void bind_core(py::module_& m) {
  m.attr("G_SI") = units::G_SI;
  m.attr("AU_m") = units::AU_m;
  m.attr("M_sun_kg") = units::M_sun_kg;
  bind_snapshot_class(m);
  bind_read_write(m);
}

}  // namespace cairn::python
