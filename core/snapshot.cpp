#include "core/snapshot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/hdf5_util.hpp"

namespace cairn {

void ContactHistory::clear() {
  id_a.clear();
  id_b.clear();
  shear_m.clear();
  normal_prev.clear();
  roll_rad.clear();
  twist_rad.clear();
  ended_ahead_a.clear();
  ended_ahead_b.clear();
}

std::string snapshot_file_name(std::uint64_t step) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "snap_%06llu.h5", static_cast<unsigned long long>(step));
  return buf;
}

namespace {

void check_contacts_consistent(const ContactHistory& c, const std::string& file) {
  const std::size_t m = c.id_a.size();
  if (c.id_b.size() != m || c.shear_m.size() != m || c.normal_prev.size() != m ||
      c.roll_rad.size() != m || c.twist_rad.size() != m)
    throw FileError(file, "/contacts", "contact arrays have different lengths");
}

// /provenance: scalar attributes; notes joined one per line; absent units are not written.
void write_provenance(hid_t root, const ProvenanceRecord& p, const std::string& file) {
  h5::Handle g = h5::create_group(root, "provenance", file);
  h5::write_attr(g.get(), "command_line", p.command_line);
  h5::write_attr(g.get(), "code_version", p.code_version);
  h5::write_attr(g.get(), "source_path", p.source_path);
  h5::write_attr(g.get(), "source_format", p.source_format);
  h5::write_attr(g.get(), "source_variant", p.source_variant);
  h5::write_attr(g.get(), "source_snapshot_index", p.source_snapshot_index);
  h5::write_attr(g.get(), "source_n_snapshots", p.source_n_snapshots);
  const std::pair<const char*, const std::optional<double>*> units[] = {
      {"length_unit_m", &p.length_unit_m}, {"mass_unit_kg", &p.mass_unit_kg},
      {"time_unit_s", &p.time_unit_s}, {"G_code", &p.G_code}};
  for (const auto& [name, value] : units)
    if (*value) h5::write_attr(g.get(), name, **value);
  const std::pair<const char*, const std::string*> sources[] = {{"length_unit_source", &p.length_unit_source},
                                                                {"mass_unit_source", &p.mass_unit_source},
                                                                {"time_unit_source", &p.time_unit_source}};
  for (const auto& [name, value] : sources)
    if (!value->empty()) h5::write_attr(g.get(), name, *value);
  std::string notes;
  for (const auto& n : p.notes) notes += (notes.empty() ? "" : "\n") + n;
  h5::write_attr(g.get(), "notes", notes);
}

ProvenanceRecord read_provenance(hid_t g) {
  ProvenanceRecord p;
  p.command_line = h5::read_attr_string(g, "command_line").value_or("");
  p.code_version = h5::read_attr_string(g, "code_version").value_or("");
  p.source_path = h5::read_attr_string(g, "source_path").value_or("");
  p.source_format = h5::read_attr_string(g, "source_format").value_or("");
  p.source_variant = h5::read_attr_string(g, "source_variant").value_or("");
  p.source_snapshot_index = static_cast<std::uint64_t>(h5::read_attr_int(g, "source_snapshot_index").value_or(0));
  p.source_n_snapshots = static_cast<std::uint64_t>(h5::read_attr_int(g, "source_n_snapshots").value_or(1));
  p.length_unit_m = h5::read_attr_double(g, "length_unit_m");
  p.mass_unit_kg = h5::read_attr_double(g, "mass_unit_kg");
  p.time_unit_s = h5::read_attr_double(g, "time_unit_s");
  p.G_code = h5::read_attr_double(g, "G_code");
  p.length_unit_source = h5::read_attr_string(g, "length_unit_source").value_or("");
  p.mass_unit_source = h5::read_attr_string(g, "mass_unit_source").value_or("");
  p.time_unit_source = h5::read_attr_string(g, "time_unit_source").value_or("");
  const std::string notes = h5::read_attr_string(g, "notes").value_or("");
  for (std::size_t begin = 0; begin < notes.size();) {
    const std::size_t end = std::min(notes.find('\n', begin), notes.size());
    p.notes.push_back(notes.substr(begin, end - begin));
    begin = end + 1;
  }
  return p;
}

void fill_snapshot(hid_t root, const std::string& final_path, const Snapshot& s) {
  const Particles& p = s.particles;
  const std::size_t n = p.size();
  h5::write_attr(root, "format", std::string(kSnapshotFormat));
  h5::write_attr(root, "format_version", static_cast<std::int64_t>(kSnapshotFormatVersion));
  h5::write_attr(root, "time_s", s.time_s);
  h5::write_attr(root, "step", s.step);
  h5::write_attr(root, "G", s.G);

  {
    h5::Handle g = h5::create_group(root, "particles", final_path);
    h5::write_dataset(g.get(), "id", p.id, "1", final_path);
    h5::write_dataset(g.get(), "mass", p.mass_kg, "kg", final_path);
    h5::write_dataset(g.get(), "radius", p.radius_m, "m", final_path);
    h5::write_dataset(g.get(), "position", p.position_m, "m", final_path);
    h5::write_dataset(g.get(), "velocity", p.velocity_m_s, "m/s", final_path);
    h5::write_dataset(g.get(), "spin", p.spin_rad_s, "rad/s", final_path);
  }
  if (s.contacts) {
    const ContactHistory& c = *s.contacts;
    check_contacts_consistent(c, final_path);
    h5::Handle g = h5::create_group(root, "contacts", final_path);
    h5::write_dataset(g.get(), "id_a", c.id_a, "1", final_path);
    h5::write_dataset(g.get(), "id_b", c.id_b, "1", final_path);
    if (c.ended_ahead_a.size() != c.ended_ahead_b.size())
      throw FileError(final_path, "/contacts/ended_ahead_a", "ended_ahead_a and ended_ahead_b differ in length");
    if (!c.ended_ahead_a.empty()) {
      h5::write_dataset(g.get(), "ended_ahead_a", c.ended_ahead_a, "1", final_path);
      h5::write_dataset(g.get(), "ended_ahead_b", c.ended_ahead_b, "1", final_path);
    }
    h5::write_dataset(g.get(), "shear", c.shear_m, "m", final_path);
    h5::write_dataset(g.get(), "normal_prev", c.normal_prev, "1", final_path);
    h5::write_dataset(g.get(), "roll", c.roll_rad, "rad", final_path);
    h5::write_dataset(g.get(), "twist", c.twist_rad, "rad", final_path);
  }
  if (s.integrator) {
    const IntegratorState& is = *s.integrator;
    if (is.acceleration_m_s2.size() != n || is.angular_acceleration_rad_s2.size() != n)
      throw FileError(final_path, "/integrator", "arrays must have N entries");
    h5::Handle g = h5::create_group(root, "integrator", final_path);
    h5::write_dataset(g.get(), "acceleration", is.acceleration_m_s2, "m/s^2", final_path);
    h5::write_dataset(g.get(), "angular_acceleration", is.angular_acceleration_rad_s2, "rad/s^2",
                      final_path);
    if (is.every_steps > 0) h5::write_attr(g.get(), "every_steps", is.every_steps);
    if (!is.slow_acceleration_m_s2.empty()) {
      if (is.slow_acceleration_m_s2.size() != n)
        throw FileError(final_path, "/integrator/slow_acceleration", "must have N entries");
      h5::write_dataset(g.get(), "slow_acceleration", is.slow_acceleration_m_s2, "m/s^2", final_path);
    }
  }
  if (s.cloud) {
    h5::Handle g = h5::create_group(root, "cloud", final_path);
    h5::write_attr(g.get(), "mass_kg", s.cloud->mass_kg);
    h5::write_attr(g.get(), "radius_m", s.cloud->radius_m);
    h5::write_attr(g.get(), "a_sun_m", s.cloud->a_sun_m);
    h5::write_attr(g.get(), "f_rotation", s.cloud->f_rotation);
    h5::write_attr_vec3(g.get(), "angular_momentum_direction", s.cloud->angular_momentum_direction);
  }
  if (s.frame) {
    h5::Handle g = h5::create_group(root, "frame", final_path);
    h5::write_attr(g.get(), "type", std::string("hill"));
    h5::write_attr(g.get(), "orbital_frequency_rad_s", s.frame->orbital_frequency_rad_s);
  }
  if (s.scene) {
    h5::Handle g = h5::create_group(root, "scene", final_path);
    h5::write_attr(g.get(), "toml", s.scene->toml);
    h5::write_attr(g.get(), "seed", s.scene->seed);
    h5::write_attr(g.get(), "code_version", s.scene->code_version);
    if (!s.scene->command_line.empty()) h5::write_attr(g.get(), "command_line", s.scene->command_line);
  }
  if (s.provenance) write_provenance(root, *s.provenance, final_path);
}

void write_snapshot_file(const std::string& tmp, const std::string& final_path, const Snapshot& s) {
  const Particles& p = s.particles;
  const std::size_t n = p.size();
  if (p.mass_kg.size() != n || p.radius_m.size() != n || p.position_m.size() != n ||
      p.velocity_m_s.size() != n || p.spin_rad_s.size() != n)
    throw FileError(final_path, "/particles", "particle arrays have different lengths");
  h5::write_file_image(tmp, final_path, [&](hid_t root) { fill_snapshot(root, final_path, s); });
}

// The schema's unit of each dataset and the units a reader converts from (x_SI = x * factor).
struct UnitChoice {
  const char* name;
  double factor;
};

double unit_factor(const std::string& file, const std::string& path, const std::optional<std::string>& found,
                   const std::string& expected) {
  if (!found || *found == expected) return 1.0;  // absent: SI, as the schema says
  static const std::vector<std::pair<std::string, std::vector<UnitChoice>>> known = {
      {"m", {{"km", 1.0e3}, {"cm", 1.0e-2}, {"mm", 1.0e-3}, {"AU", units::AU_m}, {"au", units::AU_m}}},
      {"kg", {{"g", 1.0e-3}, {"t", 1.0e3}}},
      {"m/s", {{"km/s", 1.0e3}, {"cm/s", 1.0e-2}, {"m s^-1", 1.0}, {"m s-1", 1.0}}},
      {"m/s^2", {{"km/s^2", 1.0e3}, {"cm/s^2", 1.0e-2}, {"m s^-2", 1.0}}},
      {"rad/s", {{"rad s^-1", 1.0}, {"1/s", 1.0}, {"s^-1", 1.0}}},
      {"rad/s^2", {{"rad s^-2", 1.0}, {"1/s^2", 1.0}, {"s^-2", 1.0}}},
      {"rad", {}},
      {"1", {{"", 1.0}, {"dimensionless", 1.0}, {"none", 1.0}}},
  };
  for (const auto& [unit, choices] : known) {
    if (unit != expected) continue;
    for (const auto& c : choices)
      if (*found == c.name) return c.factor;
  }
  throw FileError(file, path, "has units \"" + *found + "\", which cannot be converted to the schema's \"" +
                                  expected + "\"");
}

template <class T>
void scale_in_place(std::vector<T>& v, double factor) {
  if (factor == 1.0) return;
  for (auto& x : v) x *= factor;
}

// Reads a dataset and converts it to the schema's unit (see unit_factor).
std::vector<double> read_doubles_in(hid_t g, const std::string& name, const std::string& file, const std::string& path,
                                    long long n, const std::string& unit, const std::string& n_from = "/particles/id") {
  auto v = h5::read_doubles(g, name, file, path, n, n_from);
  scale_in_place(v, unit_factor(file, path, h5::read_units(g, name), unit));
  return v;
}
std::vector<Vec3> read_vec3s_in(hid_t g, const std::string& name, const std::string& file, const std::string& path,
                                long long n, const std::string& unit, const std::string& n_from = "/particles/id") {
  auto v = h5::read_vec3s(g, name, file, path, n, n_from);
  scale_in_place(v, unit_factor(file, path, h5::read_units(g, name), unit));
  return v;
}
std::vector<std::uint64_t> read_ids(hid_t g, const std::string& name, const std::string& file, const std::string& path,
                                    long long n, const std::string& n_from = "/particles/id") {
  auto v = h5::read_uint64s(g, name, file, path, n, n_from);
  unit_factor(file, path, h5::read_units(g, name), "1");
  return v;
}

void check_finite3(const std::vector<Vec3>& v, const std::string& file, const std::string& path) {
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!v[i].allFinite()) throw FileError(file, path, "entry " + std::to_string(i) + " is not finite");
}

// Every contact names two particles of the file, ordered id_a < id_b, once; values finite.
void check_contacts(const ContactHistory& h, const Particles& p, const std::string& file) {
  std::vector<std::uint64_t> ids = p.id;
  std::sort(ids.begin(), ids.end());
  const auto known = [&](std::uint64_t id) { return std::binary_search(ids.begin(), ids.end(), id); };
  for (std::size_t k = 0; k < h.size(); ++k) {
    if (!known(h.id_a[k]))
      throw FileError(file, "/contacts/id_a", "entry " + std::to_string(k) + " names particle id " +
                                                  std::to_string(h.id_a[k]) + ", which is not in /particles/id");
    if (!known(h.id_b[k]))
      throw FileError(file, "/contacts/id_b", "entry " + std::to_string(k) + " names particle id " +
                                                  std::to_string(h.id_b[k]) + ", which is not in /particles/id");
    if (!(h.id_a[k] < h.id_b[k]))
      throw FileError(file, "/contacts/id_b", "entry " + std::to_string(k) + ": id_a = " + std::to_string(h.id_a[k]) +
                                                  " must be less than id_b = " + std::to_string(h.id_b[k]));
  }
  std::vector<std::pair<std::uint64_t, std::uint64_t>> pairs(h.size());
  for (std::size_t k = 0; k < h.size(); ++k) pairs[k] = {h.id_a[k], h.id_b[k]};
  std::sort(pairs.begin(), pairs.end());
  const auto dup = std::adjacent_find(pairs.begin(), pairs.end());
  if (dup != pairs.end())
    throw FileError(file, "/contacts/id_a", "the pair (" + std::to_string(dup->first) + ", " +
                                                std::to_string(dup->second) + ") appears twice");
  check_finite3(h.shear_m, file, "/contacts/shear");
  check_finite3(h.normal_prev, file, "/contacts/normal_prev");
  check_finite3(h.roll_rad, file, "/contacts/roll");
  for (std::size_t k = 0; k < h.twist_rad.size(); ++k)
    if (!std::isfinite(h.twist_rad[k])) throw FileError(file, "/contacts/twist", "entry " + std::to_string(k) + " is not finite");
}

}  // namespace

void write_snapshot(const std::string& path, const Snapshot& snap) {
  write_file_atomically(path, [&](const std::string& tmp) { write_snapshot_file(tmp, path, snap); });
}

bool is_cairn_snapshot(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return false;
  h5::QuietErrors quiet;
  if (H5Fis_hdf5(path.c_str()) <= 0) return false;
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return false;
  h5::Handle file(f, H5Fclose);
  const auto format = h5::read_attr_string(file.get(), "format");
  return format && *format == kSnapshotFormat;
}

namespace {

// The root's `format` and `format_version`: a Cairn snapshot this cairn can read.
void check_format(hid_t root, const std::string& path) {
  const auto format = h5::read_attr_string(root, "format");
  if (!format)
    throw FileError(path, "/", "no `format` attribute: not a Cairn snapshot (expected format = \"" +
                                   std::string(kSnapshotFormat) + "\")");
  if (*format != kSnapshotFormat)
    throw FileError(path, "/", "format is \"" + *format + "\", not \"" + kSnapshotFormat + "\"");
  const auto version = h5::read_attr_int(root, "format_version");
  if (!version) throw FileError(path, "/", "missing or non-integer `format_version` attribute");
  if (*version > kSnapshotFormatVersion)
    throw FileError(path, "/",
                    "format_version " + std::to_string(*version) +
                        " is newer than this cairn reads (" +
                        std::to_string(kSnapshotFormatVersion) + "); upgrade cairn");
  if (*version < 1) throw FileError(path, "/", "invalid format_version " + std::to_string(*version));
}

// /cloud: the cloud's mass, radius, heliocentric distance, rotation and its direction.
CloudInfo read_cloud(hid_t cloud, const std::string& path) {
  CloudInfo ci;
  auto need = [&](const char* key, bool positive) {
    const auto v = h5::read_attr_double(cloud, key);
    if (!v) throw FileError(path, std::string("/cloud"), std::string("missing attribute ") + key);
    if (!std::isfinite(*v) || (positive ? !(*v > 0.0) : *v < 0.0))
      throw FileError(path, std::string("/cloud/") + key,
                      "is out of range: " + std::to_string(*v) + (positive ? " (must be > 0)" : " (must be >= 0)"));
    return *v;
  };
  ci.mass_kg = need("mass_kg", true);
  ci.radius_m = need("radius_m", true);
  ci.a_sun_m = need("a_sun_m", false);
  ci.f_rotation = need("f_rotation", false);
  if (const auto dir = h5::read_attr_vec3(cloud, "angular_momentum_direction"))
    ci.angular_momentum_direction = *dir;
  else
    throw FileError(path, "/cloud", "missing attribute angular_momentum_direction [3]");
  if (!ci.angular_momentum_direction.allFinite())
    throw FileError(path, "/cloud/angular_momentum_direction", "is not finite");
  return ci;
}

// /frame: the rotating Hill frame and its orbital frequency.
FrameInfo read_frame(hid_t frame, const std::string& path) {
  const auto type = h5::read_attr_string(frame, "type");
  if (!type || *type != "hill")
    throw FileError(path, "/frame", "unknown frame type (expected type = \"hill\")");
  const auto w = h5::read_attr_double(frame, "orbital_frequency_rad_s");
  if (!w) throw FileError(path, "/frame", "missing attribute orbital_frequency_rad_s");
  if (!std::isfinite(*w)) throw FileError(path, "/frame/orbital_frequency_rad_s", "is not finite");
  return FrameInfo{*w};
}

// /scene: the scene text the run was started from, its seed, code version and command line.
SceneRecord read_scene_record(hid_t root, const std::string& path) {
  auto sg = h5::open_group_if_exists(root, "scene");
  if (!sg) throw FileError(path, "/scene", "is not a readable group");
  SceneRecord r;
  const auto toml = h5::read_attr_string(sg->get(), "toml");
  if (!toml) throw FileError(path, "/scene", "missing or non-string attribute `toml` (corrupt /scene group)");
  r.toml = *toml;
  if (const auto seed = h5::read_attr_int(sg->get(), "seed")) {
    if (*seed < 0) throw FileError(path, "/scene/seed", "is negative");
    r.seed = static_cast<std::uint64_t>(*seed);
  } else {
    throw FileError(path, "/scene", "missing or non-integer attribute `seed` (corrupt /scene group)");
  }
  r.code_version = h5::read_attr_string(sg->get(), "code_version").value_or("");
  r.command_line = h5::read_attr_string(sg->get(), "command_line").value_or("");
  return r;
}

}  // namespace

Snapshot read_snapshot(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw FileError(path, "", "no such file");
  if (!std::filesystem::is_regular_file(path, ec)) throw FileError(path, "", "not a regular file");
  if (const auto problem = h5::truncation_problem(path)) throw FileError(path, "", *problem);
  {
    h5::QuietErrors quiet;
    if (H5Fis_hdf5(path.c_str()) <= 0) throw FileError(path, "", "not an HDF5 file");
  }
  h5::Handle f = h5::open_file_readonly(path);
  const hid_t root = f.get();

  check_format(root, path);

  Snapshot s;
  const auto time = h5::read_attr_double(root, "time_s");
  if (!time) throw FileError(path, "/", "missing `time_s` attribute");
  if (!std::isfinite(*time)) throw FileError(path, "/time_s", "is not finite");
  s.time_s = *time;
  const auto step = h5::read_attr_int(root, "step");
  if (!step || *step < 0) throw FileError(path, "/", "missing or negative `step` attribute");
  s.step = static_cast<std::uint64_t>(*step);
  const auto G = h5::read_attr_double(root, "G");
  if (!G) throw FileError(path, "/", "missing `G` attribute");
  if (!std::isfinite(*G) || !(*G > 0.0))
    throw FileError(path, "/G", "must be a positive finite number (G = " + std::to_string(*G) + ")");
  s.G = *G;

  auto particles = h5::open_group_if_exists(root, "particles");
  if (!particles) throw FileError(path, "/particles", "missing group");
  const hid_t g = particles->get();
  Particles& p = s.particles;
  p.id = read_ids(g, "id", path, "/particles/id", -1);
  if (p.id.empty()) throw FileError(path, "/particles/id", "holds no particles (N = 0)");
  const auto n = static_cast<long long>(p.id.size());
  p.mass_kg = read_doubles_in(g, "mass", path, "/particles/mass", n, "kg");
  p.radius_m = read_doubles_in(g, "radius", path, "/particles/radius", n, "m");
  p.position_m = read_vec3s_in(g, "position", path, "/particles/position", n, "m");
  p.velocity_m_s = read_vec3s_in(g, "velocity", path, "/particles/velocity", n, "m/s");
  p.spin_rad_s = read_vec3s_in(g, "spin", path, "/particles/spin", n, "rad/s");
  check_particles(p, path);

  if (auto c = h5::open_group_if_exists(root, "contacts")) {
    ContactHistory h;
    h.id_a = read_ids(c->get(), "id_a", path, "/contacts/id_a", -1);
    const auto m = static_cast<long long>(h.id_a.size());
    const std::string from = "/contacts/id_a";
    h.id_b = read_ids(c->get(), "id_b", path, "/contacts/id_b", m, from);
    h.shear_m = read_vec3s_in(c->get(), "shear", path, "/contacts/shear", m, "m", from);
    h.normal_prev = read_vec3s_in(c->get(), "normal_prev", path, "/contacts/normal_prev", m, "1", from);
    h.roll_rad = read_vec3s_in(c->get(), "roll", path, "/contacts/roll", m, "rad", from);
    h.twist_rad = read_doubles_in(c->get(), "twist", path, "/contacts/twist", m, "rad", from);
    if (h5::exists(c->get(), "ended_ahead_a")) {
      h.ended_ahead_a = read_ids(c->get(), "ended_ahead_a", path, "/contacts/ended_ahead_a", -1);
      h.ended_ahead_b = read_ids(c->get(), "ended_ahead_b", path, "/contacts/ended_ahead_b",
                                 static_cast<long long>(h.ended_ahead_a.size()), "/contacts/ended_ahead_a");
      for (std::size_t k = 0; k < h.ended_ahead_a.size(); ++k)
        if (!(h.ended_ahead_a[k] < h.ended_ahead_b[k]))
          throw FileError(path, "/contacts/ended_ahead_a", "entry " + std::to_string(k) + " has id_a = " +
                                                               std::to_string(h.ended_ahead_a[k]) + " not below id_b = " +
                                                               std::to_string(h.ended_ahead_b[k]));
    }
    check_contacts(h, p, path);
    s.contacts = std::move(h);
  }
  if (auto ig = h5::open_group_if_exists(root, "integrator")) {
    IntegratorState is;
    is.acceleration_m_s2 = read_vec3s_in(ig->get(), "acceleration", path, "/integrator/acceleration", n, "m/s^2");
    is.angular_acceleration_rad_s2 = read_vec3s_in(ig->get(), "angular_acceleration", path,
                                                   "/integrator/angular_acceleration", n, "rad/s^2");
    check_finite3(is.acceleration_m_s2, path, "/integrator/acceleration");
    check_finite3(is.angular_acceleration_rad_s2, path, "/integrator/angular_acceleration");
    if (const auto k = h5::read_attr_int(ig->get(), "every_steps")) {
      if (*k < 1) throw FileError(path, "/integrator", "attribute every_steps = " + std::to_string(*k) + " must be >= 1");
      is.every_steps = static_cast<std::uint64_t>(*k);
    }
    if (h5::exists(ig->get(), "slow_acceleration")) {
      is.slow_acceleration_m_s2 = read_vec3s_in(ig->get(), "slow_acceleration", path,
                                                "/integrator/slow_acceleration", n, "m/s^2");
      check_finite3(is.slow_acceleration_m_s2, path, "/integrator/slow_acceleration");
    }
    s.integrator = std::move(is);
  }
  if (auto cg = h5::open_group_if_exists(root, "cloud")) s.cloud = read_cloud(cg->get(), path);
  if (auto fg = h5::open_group_if_exists(root, "frame")) s.frame = read_frame(fg->get(), path);
  if (auto pg = h5::open_group_if_exists(root, "provenance")) s.provenance = read_provenance(pg->get());
  if (h5::exists(root, "scene")) s.scene = read_scene_record(root, path);
  return s;
}

}  // namespace cairn
