#include "analysis/catalogue_io.hpp"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <utility>

#include <unistd.h>

#include "analysis/csv_writer.hpp"
#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/hdf5_util.hpp"
#include "core/units.hpp"
#include "core/version.hpp"

namespace cairn {

namespace {

constexpr double kDeg = 180.0 / units::pi;

std::string ids(const std::vector<std::uint32_t>& v) {
  std::string s;
  for (std::size_t k = 0; k < v.size(); ++k) {
    if (k) s.push_back(';');
    s.append(std::to_string(v[k]));
  }
  return s;
}

// Degenerate-case flags of an orbit, ';'-separated (empty when none apply).
std::string orbit_flags(const OrbitalElements& o) {
  std::string f;
  auto add = [&](bool on, const char* name) {
    if (!on) return;
    if (!f.empty()) f.push_back(';');
    f.append(name);
  };
  add(o.circular, "circular");
  add(o.equatorial && !o.radial, "equatorial");
  add(o.radial, "radial");
  add(o.parabolic, "parabolic");
  add(o.hyperbolic, "hyperbolic");
  return f;
}

std::string opt(const std::optional<double>& x) { return x ? csv_number(*x) : std::string(); }

using Row = CsvRow;

std::uint64_t u64(std::size_t x) { return static_cast<std::uint64_t>(x); }

}  // namespace

std::string csv_number(double x) {
  if (!std::isfinite(x)) return "";
  char buf[40];
  const auto res = std::to_chars(buf, buf + sizeof buf, x);  // shortest form that reads back exactly
  return std::string(buf, res.ptr);
}

std::string aggregates_csv(const Catalogue& c) {
  std::string out =
      "aggregate_id,n_particles,mass_kg,diameter_km,period_h,rotation_mode,a_km,b_km,c_km,beta,"
      "gamma,Omega,phi_min_deg,shape_class,mass_fraction,system_id,spin_state,spin_rad_s,"
      "omega_x_rad_s,omega_y_rad_s,omega_z_rad_s,L_x_kg_m2_s,L_y_kg_m2_s,L_z_kg_m2_s,"
      "L_particle_spin_fraction,I1_kg_m2,I2_kg_m2,I3_kg_m2,I_d_kg_m2,I_d_over_I2,non_rigidity,"
      "bounding_radius_km,com_x_m,com_y_m,com_z_m,vel_x_m_s,vel_y_m_s,vel_z_m_s,hull_volume_m3,"
      "packing_fraction\n";
  for (const AggregateRecord& a : c.planetesimals) {
    const RigidSpin& s = a.spin;
    const double L = s.angular_momentum_kg_m2_s.norm();
    const bool rotating = s.state != SpinState::non_rotating && L > 0.0;
    Row r;
    r << a.aggregate_id << u64(s.n_particles) << s.mass_kg << a.diameter_m / units::km_m
      << s.period_s / units::hour_s << rotation_mode_name(s.state) << a.a_m / units::km_m
      << a.b_m / units::km_m << a.c_m / units::km_m << a.beta << a.gamma << a.Omega
      << opt(a.phi_min_deg) << a.shape_class << s.mass_kg / c.cloud.mass_kg << a.system_id
      << spin_state_name(s.state) << s.omega_rad_s.norm() << s.omega_rad_s.x()
      << s.omega_rad_s.y() << s.omega_rad_s.z() << s.angular_momentum_kg_m2_s.x()
      << s.angular_momentum_kg_m2_s.y() << s.angular_momentum_kg_m2_s.z()
      << (L > 0.0 ? s.particle_spin_angular_momentum_kg_m2_s.dot(s.angular_momentum_kg_m2_s) / (L * L)
                  : std::nan(""))
      << s.principal_moments_kg_m2[0] << s.principal_moments_kg_m2[1] << s.principal_moments_kg_m2[2]
      << (rotating ? s.I_d_kg_m2 : std::nan(""))
      << (rotating ? s.I_d_kg_m2 / s.principal_moments_kg_m2[1] : std::nan(""))
      << (rotating ? s.non_rigidity : std::nan("")) << s.bounding_radius_m / units::km_m
      << s.com_m.x() << s.com_m.y() << s.com_m.z() << s.velocity_m_s.x() << s.velocity_m_s.y()
      << s.velocity_m_s.z() << a.hull_volume_m3 << a.packing_fraction;
    out += r.str();
  }
  return out;
}

std::string systems_csv(const Catalogue& c) {
  std::string out =
      "system_id,multiplicity,primary_id,member_ids,primary_mass_fraction,total_mass_kg,"
      "total_mass_fraction,architecture,structure,bouncing_groups,n_rejections,rejections\n";
  for (const SystemRecord& s : c.systems) {
    std::string groups, rejections;  // groups: ';' between groups, ' ' within; rejections: ';'-separated
    for (const auto& g : s.bouncing_groups) {
      if (!groups.empty()) groups += ';';
      for (std::size_t k = 0; k < g.size(); ++k) {
        if (k) groups.push_back(' ');
        groups.append(std::to_string(g[k]));
      }
    }
    for (const std::string& line : s.rejections) {
      if (!rejections.empty()) rejections.push_back(';');
      rejections.append(line);
    }
    Row r;
    r << s.system_id << s.multiplicity << s.primary_id << ids(s.member_ids)
      << s.primary_mass_fraction << s.total_mass_kg << s.total_mass_kg / c.cloud.mass_kg
      << s.architecture << s.structure << groups << u64(s.rejections.size()) << rejections;
    out += r.str();
  }
  return out;
}

namespace {
std::string period_h(const OrbitalElements& o) { return csv_number(o.period_s / units::hour_s); }

// `header`, then one row per record, written by row(r, record, record.orbit).
template <class WriteRow>
std::string orbit_table(const char* header, const std::vector<OrbitRecord>& records, WriteRow row) {
  std::string out = header;
  for (const OrbitRecord& b : records) {
    Row r;
    row(r, b, b.orbit);
    out += r.str();
  }
  return out;
}
}  // namespace

std::string binaries_csv(const Catalogue& c) {
  const char* header =
      "system_id,primary_id,secondary_id,m1_kg,m2_kg,a_km,e,i_deg,a_over_RHill,periapsis_km,"
      "bouncing,category,mass_ratio,mass_fraction,Omega_deg,omega_deg,period_h,apoapsis_km,"
      "energy_J,primary_members,secondary_members,orbit_flags\n";
  return orbit_table(header, c.binaries, [&](Row& r, const OrbitRecord& b, const OrbitalElements& o) {
    r << b.system_id << b.primary_id << b.secondary_id << b.m1_kg << b.m2_kg << o.a_m / units::km_m
      << o.e << o.i_rad * kDeg << o.a_m / b.r_hill_m << o.periapsis_m / units::km_m
      << (b.bouncing ? 1 : 0) << b.category << b.m2_kg / b.m1_kg
      << (b.m1_kg + b.m2_kg) / c.cloud.mass_kg << o.Omega_rad * kDeg << o.omega_rad * kDeg
      << period_h(o) << o.apoapsis_m / units::km_m << b.energy_J << ids(b.primary_members)
      << ids(b.secondary_members) << orbit_flags(o);
  });
}

std::string orbits_csv(const Catalogue& c) {
  const char* header =
      "system_id,level,primary_id,secondary_id,primary_members,secondary_members,m1_kg,m2_kg,"
      "a_km,e,i_deg,Omega_deg,omega_deg,f_deg,a_over_RHill,periapsis_km,apoapsis_km,period_h,"
      "energy_J,mutual_inclination_deg,category,orbit_flags\n";
  return orbit_table(header, c.orbits, [](Row& r, const OrbitRecord& b, const OrbitalElements& o) {
    r << b.system_id << b.level << b.primary_id << b.secondary_id << ids(b.primary_members)
      << ids(b.secondary_members) << b.m1_kg << b.m2_kg << o.a_m / units::km_m << o.e
      << o.i_rad * kDeg << o.Omega_rad * kDeg << o.omega_rad * kDeg << o.f_rad * kDeg
      << o.a_m / b.r_hill_m << o.periapsis_m / units::km_m << o.apoapsis_m / units::km_m
      << period_h(o) << b.energy_J << opt(b.mutual_inclination_deg) << b.category << orbit_flags(o);
  });
}

std::string summary_csv(const Catalogue& c) {
  int n_multiple = 0;
  for (const SystemRecord& s : c.systems) n_multiple += s.multiplicity >= 2;
  int n_bouncing = 0;
  for (const OrbitRecord& b : c.binaries) n_bouncing += b.bouncing;
  std::string out =
      "time_s,step,n_particles_total,n_aggregates,n_planetesimals,n_systems,n_multiple_systems,"
      "n_bouncing_pairs,largest_mass_kg,largest_mass_fraction,cloud_mass_kg,a_sun_m,"
      "reference_axis_x,reference_axis_y,reference_axis_z,min_particles,contact_tolerance,"
      "hill_factor,max_multiplicity,bulk_density_kg_m3,pair_order,stability_test,frame,"
      "contacts_source,code_version,hill_cut,hill_cut_applied,planetesimal_criterion,"
      "planetesimal_min_mass_kg,persistence\n";
  const Vec3 axis = c.cloud.reference_axis.normalized();
  Row r;
  r << c.time_s << c.step << u64(c.n_particles) << u64(c.aggregate_mass_kg.size())
    << u64(c.planetesimals.size()) << u64(c.systems.size()) << n_multiple << n_bouncing
    << c.largest_mass_kg() << c.largest_mass_kg() / c.cloud.mass_kg << c.cloud.mass_kg
    << c.cloud.a_sun_m << axis.x() << axis.y() << axis.z() << u64(c.params.aggregates.min_particles)
    << c.params.aggregates.contact_tolerance << c.params.hill_factor
    << (c.params.max_multiplicity ? std::to_string(*c.params.max_multiplicity) : std::string())
    << c.params.bulk_density_kg_m3 << pair_order_name(c.params.pair_order)
    << (c.params.check_stability ? "mardling-aarseth-2001" : "none") << c.frame << c.contacts_source
    << version_line() << hill_cut_name(c.params.hill_cut) << (c.hill_cut_applied ? 1 : 0)
    << planetesimal_criterion_name(c.params.planetesimal_criterion) << c.params.planetesimal_min_mass_kg
    << c.persistence;
  return out + r.str();
}

GrowthRow growth_row(const Catalogue& c) {
  GrowthRow g;
  g.time_s = c.time_s;
  g.step = c.step;
  g.largest_mass_kg = c.largest_mass_kg();
  g.largest_mass_fraction = g.largest_mass_kg / c.cloud.mass_kg;
  g.n_planetesimals = c.planetesimals.size();
  g.n_aggregates = c.aggregate_mass_kg.size();
  return g;
}

std::string growth_csv(const std::vector<GrowthRow>& rows) {
  std::string out = "time_s,step,largest_mass_kg,largest_mass_fraction,n_planetesimals,n_aggregates\n";
  for (const GrowthRow& g : rows) {
    Row r;
    r << g.time_s << g.step << g.largest_mass_kg << g.largest_mass_fraction << u64(g.n_planetesimals)
      << u64(g.n_aggregates);
    out += r.str();
  }
  return out;
}

namespace {

// The catalogue's HDF5 file is built in memory (HDF5's core driver without a backing
// store) and its image written to disk by write_text_file_atomically, which checks every
// write. HDF5 itself never writes to the disk, so a full disk cannot leave a half-closed
// file inside the library (whose exit handler then crashes), and a failed write never
// renames a broken catalogue.h5 into place.
class MemoryH5File {
 public:
  explicit MemoryH5File(const std::string& final_path) : final_path_(final_path) {
    h5::Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
    if (!fapl.valid() || H5Pset_fapl_core(fapl.get(), 1 << 20, /*backing_store=*/0) < 0 ||
        H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG) < 0)
      throw FileError(final_path, "", "HDF5: cannot set up an in-memory file");
    id_ = H5Fcreate((final_path + ".in-memory").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get());
    if (id_ < 0) throw FileError(final_path, "", "HDF5: cannot create the in-memory file");
  }
  MemoryH5File(const MemoryH5File&) = delete;
  MemoryH5File& operator=(const MemoryH5File&) = delete;
  ~MemoryH5File() {
    if (id_ >= 0) H5Fclose(id_);  // strong close: every object still open in the file goes too
  }
  hid_t get() const { return id_; }
  // The bytes of the finished file.
  std::string image() const {
    if (H5Fflush(id_, H5F_SCOPE_GLOBAL) < 0) throw FileError(final_path_, "", "HDF5: flush of the in-memory file failed");
    const ssize_t n = H5Fget_file_image(id_, nullptr, 0);
    if (n <= 0) throw FileError(final_path_, "", "HDF5: cannot get the file image");
    std::string bytes(static_cast<std::size_t>(n), '\0');
    if (H5Fget_file_image(id_, bytes.data(), bytes.size()) != n)
      throw FileError(final_path_, "", "HDF5: cannot get the file image");
    return bytes;
  }

 private:
  std::string final_path_;
  hid_t id_ = -1;
};

std::string catalogue_h5_image(const std::string& final_path, const Catalogue& c, const OutputProvenance& made_by) {
  h5::QuietErrors quiet;  // failures become one FileError, not HDF5's error stack
  MemoryH5File file(final_path);
  const hid_t root = file.get();
  h5::write_attr(root, "format", std::string(kCatalogueFormat));
  h5::write_attr(root, "format_version", static_cast<std::int64_t>(kCatalogueFormatVersion));
  h5::write_attr(root, "time_s", c.time_s);
  h5::write_attr(root, "step", c.step);
  h5::write_attr(root, "cloud_mass_kg", c.cloud.mass_kg);
  h5::write_attr(root, "a_sun_m", c.cloud.a_sun_m);
  h5::write_attr(root, "min_particles", static_cast<std::uint64_t>(c.params.aggregates.min_particles));
  h5::write_attr(root, "contact_tolerance", c.params.aggregates.contact_tolerance);
  h5::write_attr(root, "frame", c.frame);
  h5::write_attr(root, "contacts_source", c.contacts_source);
  h5::write_attr(root, "code_version", version_line());
  h5::write_attr(root, "git_commit", git_commit());
  h5::write_attr(root, "command_line", made_by.command_line);
  h5::write_attr(root, "source", recorded_input_path(made_by.input));
  {
    h5::Handle g = h5::create_group(root, "particles", final_path);
    h5::write_dataset(g.get(), "id", c.particle_id, "1", final_path);
    std::vector<std::int64_t> agg(c.particle_aggregate.begin(), c.particle_aggregate.end());
    h5::write_dataset(g.get(), "aggregate_id", agg, "1", final_path);
  }
  {
    h5::Handle g = h5::create_group(root, "aggregates", final_path);
    std::vector<std::int64_t> n(c.aggregate_n_particles.begin(), c.aggregate_n_particles.end());
    h5::write_dataset(g.get(), "n_particles", n, "1", final_path);
    h5::write_dataset(g.get(), "mass", c.aggregate_mass_kg, "kg", final_path);
    std::vector<std::int64_t> sys(c.aggregate_mass_kg.size(), -1);
    for (const AggregateRecord& a : c.planetesimals) sys[a.aggregate_id] = a.system_id;
    h5::write_dataset(g.get(), "system_id", sys, "1", final_path);
  }
  return file.image();
}

}  // namespace

namespace {

// Writes every file to a temporary name beside it, checking each write, and renames
// them into place only when all were written: a failed write (full disk, quota) leaves
// the folder's previous files as they were and no temporary behind.
void write_files_together(const std::filesystem::path& dir,
                          const std::vector<std::pair<std::string, std::string>>& files) {
  std::vector<std::string> temporaries;
  auto remove_temporaries = [&] {
    std::error_code ignored;
    for (const auto& t : temporaries) std::filesystem::remove(t, ignored);
  };
  for (const auto& [name, bytes] : files) {
    const std::string final_path = (dir / name).string();
    const std::string tmp = (dir / ("." + name + ".tmp." + std::to_string(::getpid()))).string();
    temporaries.push_back(tmp);
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) {
      const std::string why = std::strerror(errno);
      remove_temporaries();
      throw FileError(final_path, "", "cannot open for writing: " + why);
    }
    errno = 0;
    const bool written = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
    const bool flushed = std::fflush(f) == 0;
    const int saved_errno = errno;
    const bool closed = std::fclose(f) == 0;
    if (!(written && flushed && closed)) {
      const int e = saved_errno != 0 ? saved_errno : errno;
      const std::string why = e != 0 ? std::strerror(e) : "short write";
      remove_temporaries();
      throw FileError(final_path, "", "write failed (disk full?): " + why);
    }
  }
  for (std::size_t k = 0; k < files.size(); ++k) {
    std::error_code ec;
    std::filesystem::rename(temporaries[k], dir / files[k].first, ec);
    if (ec) {
      remove_temporaries();
      throw FileError((dir / files[k].first).string(), "", "cannot rename the temporary file into place: " + ec.message());
    }
  }
}

}  // namespace

std::vector<std::string> catalogue_file_names() {
  return {"aggregates.csv", "systems.csv", "binaries.csv", "orbits.csv", "summary.csv", "catalogue.h5"};
}

void write_catalogue(const std::string& dir, const Catalogue& c, const OutputProvenance& made_by) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw FileError(dir, "", "cannot create the catalogue folder: " + ec.message());
  const std::filesystem::path d(dir);
  write_files_together(d, {{"aggregates.csv", aggregates_csv(c)},
                           {"systems.csv", systems_csv(c)},
                           {"binaries.csv", binaries_csv(c)},
                           {"orbits.csv", orbits_csv(c)},
                           {"summary.csv", summary_csv(c)},
                           {"catalogue.h5", catalogue_h5_image((d / "catalogue.h5").string(), c, made_by)}});
  write_output_provenance(dir, made_by, catalogue_file_names());

}

}  // namespace cairn
