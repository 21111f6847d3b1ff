#include "core/snapshot.hpp"

#include <algorithm>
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

void write_snapshot_file(const std::string& tmp, const std::string& final_path, const Snapshot& s) {
  const Particles& p = s.particles;
  const std::size_t n = p.size();
  if (p.mass_kg.size() != n || p.radius_m.size() != n || p.position_m.size() != n ||
      p.velocity_m_s.size() != n || p.spin_rad_s.size() != n)
    throw FileError(final_path, "/particles", "particle arrays have different lengths");

  h5::Handle f = h5::create_file(tmp);
  const hid_t root = f.get();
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
  }
  if (s.provenance) write_provenance(root, *s.provenance, final_path);
  if (H5Fflush(root, H5F_SCOPE_GLOBAL) < 0) throw FileError(final_path, "", "flush failed (disk full?)");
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

Snapshot read_snapshot(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw FileError(path, "", "no such file");
  if (!std::filesystem::is_regular_file(path, ec)) throw FileError(path, "", "not a regular file");
  {
    h5::QuietErrors quiet;
    if (H5Fis_hdf5(path.c_str()) <= 0) throw FileError(path, "", "not an HDF5 file");
  }
  h5::Handle f = h5::open_file_readonly(path);
  const hid_t root = f.get();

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

  Snapshot s;
  const auto time = h5::read_attr_double(root, "time_s");
  if (!time) throw FileError(path, "/", "missing `time_s` attribute");
  s.time_s = *time;
  const auto step = h5::read_attr_int(root, "step");
  if (!step || *step < 0) throw FileError(path, "/", "missing or negative `step` attribute");
  s.step = static_cast<std::uint64_t>(*step);
  const auto G = h5::read_attr_double(root, "G");
  if (!G) throw FileError(path, "/", "missing `G` attribute");
  s.G = *G;

  auto particles = h5::open_group_if_exists(root, "particles");
  if (!particles) throw FileError(path, "/particles", "missing group");
  const hid_t g = particles->get();
  Particles& p = s.particles;
  p.id = h5::read_uint64s(g, "id", path, "/particles/id", -1);
  const auto n = static_cast<long long>(p.id.size());
  p.mass_kg = h5::read_doubles(g, "mass", path, "/particles/mass", n);
  p.radius_m = h5::read_doubles(g, "radius", path, "/particles/radius", n);
  p.position_m = h5::read_vec3s(g, "position", path, "/particles/position", n);
  p.velocity_m_s = h5::read_vec3s(g, "velocity", path, "/particles/velocity", n);
  p.spin_rad_s = h5::read_vec3s(g, "spin", path, "/particles/spin", n);
  check_particles(p, path);

  if (auto c = h5::open_group_if_exists(root, "contacts")) {
    ContactHistory h;
    h.id_a = h5::read_uint64s(c->get(), "id_a", path, "/contacts/id_a", -1);
    const auto m = static_cast<long long>(h.id_a.size());
    h.id_b = h5::read_uint64s(c->get(), "id_b", path, "/contacts/id_b", m);
    h.shear_m = h5::read_vec3s(c->get(), "shear", path, "/contacts/shear", m);
    h.normal_prev = h5::read_vec3s(c->get(), "normal_prev", path, "/contacts/normal_prev", m);
    h.roll_rad = h5::read_vec3s(c->get(), "roll", path, "/contacts/roll", m);
    h.twist_rad = h5::read_doubles(c->get(), "twist", path, "/contacts/twist", m);
    s.contacts = std::move(h);
  }
  if (auto ig = h5::open_group_if_exists(root, "integrator")) {
    IntegratorState is;
    is.acceleration_m_s2 = h5::read_vec3s(ig->get(), "acceleration", path, "/integrator/acceleration", n);
    is.angular_acceleration_rad_s2 = h5::read_vec3s(ig->get(), "angular_acceleration", path,
                                                    "/integrator/angular_acceleration", n);
    s.integrator = std::move(is);
  }
  if (auto cg = h5::open_group_if_exists(root, "cloud")) {
    CloudInfo ci;
    auto need = [&](const char* key) {
      const auto v = h5::read_attr_double(cg->get(), key);
      if (!v) throw FileError(path, std::string("/cloud"), std::string("missing attribute ") + key);
      return *v;
    };
    ci.mass_kg = need("mass_kg");
    ci.radius_m = need("radius_m");
    ci.a_sun_m = need("a_sun_m");
    ci.f_rotation = need("f_rotation");
    if (const auto dir = h5::read_attr_vec3(cg->get(), "angular_momentum_direction"))
      ci.angular_momentum_direction = *dir;
    else
      throw FileError(path, "/cloud", "missing attribute angular_momentum_direction [3]");
    s.cloud = ci;
  }
  if (auto fg = h5::open_group_if_exists(root, "frame")) {
    const auto type = h5::read_attr_string(fg->get(), "type");
    if (!type || *type != "hill")
      throw FileError(path, "/frame", "unknown frame type (expected type = \"hill\")");
    const auto w = h5::read_attr_double(fg->get(), "orbital_frequency_rad_s");
    if (!w) throw FileError(path, "/frame", "missing attribute orbital_frequency_rad_s");
    s.frame = FrameInfo{*w};
  }
  if (auto pg = h5::open_group_if_exists(root, "provenance")) s.provenance = read_provenance(pg->get());
  if (auto sg = h5::open_group_if_exists(root, "scene")) {
    SceneRecord r;
    r.toml = h5::read_attr_string(sg->get(), "toml").value_or("");
    if (const auto seed = h5::read_attr_int(sg->get(), "seed")) r.seed = static_cast<std::uint64_t>(*seed);
    r.code_version = h5::read_attr_string(sg->get(), "code_version").value_or("");
    s.scene = std::move(r);
  }
  return s;
}

}  // namespace cairn
