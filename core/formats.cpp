// One entry point for every snapshot format: detection by content (signatures,
// header words and exact file sizes), never by extension. Byte layouts live in
// core/formats/*; this file turns what they decode into SI Cairn state.
#include "core/formats.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>

#include "core/error.hpp"
#include "core/file_checks.hpp"
#include "core/hdf5_util.hpp"
#include "core/formats/byte_io.hpp"
#include "core/formats/code_units.hpp"
#include "core/formats/rebound.hpp"
#include "core/formats/ss.hpp"
#include "core/formats/tipsy.hpp"
#include "core/units.hpp"

namespace cairn {

namespace {

namespace fs = std::filesystem;
using namespace cairn::formats;

constexpr unsigned char kHdf5Signature[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};

// HDF5 superblock signature at offset 0 (or after a user block of 512, 1024, ... bytes).
bool has_hdf5_signature(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  unsigned char buf[8];
  for (std::uint64_t off = 0; off <= (1u << 20); off = off == 0 ? 512 : off * 2) {
    in.clear();
    in.seekg(static_cast<std::streamoff>(off));
    if (!in.read(reinterpret_cast<char*>(buf), 8)) return false;
    if (std::memcmp(buf, kHdf5Signature, 8) == 0) return true;
  }
  return false;
}

// PKDGRAV output names end in the step: ss.000100000 (or ss.000100000.r).
std::optional<std::uint64_t> step_from_name(const std::string& path) {
  static const std::regex numbered(R"(.*\.(\d{1,18})(\.r)?)");
  std::smatch m;
  const std::string name = fs::path(path).filename().string();
  if (!std::regex_match(name, m, numbered)) return std::nullopt;
  return std::stoull(m[1]);
}

// Shared by every foreign format: validation that accepts point masses, and notes.
// A foreign file's result so far: its format, variant and which optional arrays it holds.
LoadedSnapshot loaded_as(const std::string& format, const std::string& variant, bool has_velocity,
                         bool has_spin) {
  LoadedSnapshot out;
  out.format = format;
  out.variant = variant;
  out.has_velocity = has_velocity;
  out.has_spin = has_spin;
  return out;
}

void finish_foreign(LoadedSnapshot& out, const std::string& path) {
  const Particles& p = out.snapshot.particles;
  check_particles(p, path, ParticleChecks{.require_positive_radius = false});
  out.n_point_masses = static_cast<std::size_t>(
      std::count(p.radius_m.begin(), p.radius_m.end(), 0.0));
  if (out.n_point_masses > 0)
    out.notes.push_back(std::to_string(out.n_point_masses) + " of " + std::to_string(p.size()) +
                        " particles have zero radius (point masses): no contacts can form between them");
}

LoadedSnapshot from_ss(const std::string& path, std::span<const std::uint8_t> bytes,
                       const LoadOptions& options) {
  SsFile f = parse_ss(bytes, path);
  LoadedSnapshot out = loaded_as("pkdgrav-ss", f.variant, !f.reduced, !f.reduced);
  out.notes.push_back("PKDGRAV ss, " + f.variant + " (" + std::string(byte_order_name(f.order)) + ", " +
                      std::to_string(f.particles.size()) + " records); ids are record indices (iOrder)");
  if (f.reduced)
    out.notes.push_back("reduced records (f32): velocity and spin are absent, not zero (arrays hold zeros)");
  if (f.variant.starts_with("legacy"))
    out.notes.push_back("legacy header: the word at offset 12 (" + std::to_string(f.header_word) +
                        ") is padding, not a magic number; records read as standard");
  if (f.variant == "legacy24-be") out.notes.push_back("24-byte header: dEcoll = " + exact_number(f.d_ecoll));
  const ResolvedUnits u = resolve_units(1.0, units::AU_m, "PKDGRAV convention: 1 AU", units::M_sun_kg,
                                        "PKDGRAV convention: 1 M_sun", options, out.notes);
  const UnitScales s = unit_scales(u.units);
  out.code_units = u.units;
  Snapshot& snap = out.snapshot;
  snap.time_s = f.time * s.time_s;
  snap.G = u.G_SI;
  if (auto step = step_from_name(path)) snap.step = *step;
  snap.particles = std::move(f.particles);
  scale_particles_to_si(snap.particles, u.units);
  out.color = f.color;
  out.original_index.assign(f.org_idx.begin(), f.org_idx.end());
  out.aggregate_id.resize(f.org_idx.size());
  std::size_t n_members = 0;
  std::map<std::int64_t, std::size_t> aggregates;
  for (std::size_t i = 0; i < f.org_idx.size(); ++i) {
    const std::int64_t org = f.org_idx[i];
    out.aggregate_id[i] = org < 0 ? -1 - org : -1;
    if (org < 0) {
      ++n_members;
      ++aggregates[-1 - org];
    }
  }
  if (n_members > 0)
    out.notes.push_back(std::to_string(n_members) + " particles belong to " + std::to_string(aggregates.size()) +
                        " rigid aggregates (negative org_idx; aggregate id = -1 - org_idx)");
  const std::string dem = path + ".dem";
  std::error_code ec;
  if (options.read_sidecars && !f.reduced && fs::is_regular_file(dem, ec)) {
    const std::vector<std::uint8_t> dem_bytes = read_file_bytes(dem);
    SsDemFile d = parse_ss_dem(dem_bytes, dem, snap.particles.size());
    out.notes.push_back("contacts from the SSDEM sidecar " + dem + ": " + std::to_string(d.pairs.size()) +
                        " touching pairs");
    if (d.time != f.time)
      out.notes.push_back("the .dem sidecar's time " + exact_number(d.time) + " differs from the ss time " +
                          exact_number(f.time));
    out.contact_pairs = std::move(d.pairs);
  }
  finish_foreign(out, path);
  return out;
}

LoadedSnapshot from_tipsy(const std::string& path, std::span<const std::uint8_t> bytes,
                          const LoadOptions& options) {
  TipsyFile t = parse_tipsy(bytes, path);
  LoadedSnapshot out = loaded_as("tipsy", t.variant, true, false);
  out.notes.push_back("tipsy " + t.variant + ": " + std::to_string(t.n_gas) + " gas, " +
                      std::to_string(t.n_dark) + " dark, " + std::to_string(t.n_star) +
                      " star records (in that order; ids are record indices); radius = eps (dark, star) "
                      "or hsmooth (gas); spin absent");
  if (t.precision_ambiguous)
    out.notes.push_back(std::string("file size fits double positions or double velocities alike: read as ") +
                        (t.double_pos ? "double positions" : "double velocities") +
                        " (the other reading gave implausible values or none was better)");
  out.notes.push_back("tipsy files hold no units: assumed PKDGRAV's (as written by ss2bin); in cosmological "
                      "runs the time is the expansion factor");
  const ResolvedUnits u = resolve_units(1.0, units::AU_m, "assumed: 1 AU", units::M_sun_kg,
                                        "assumed: 1 M_sun", options, out.notes);
  out.code_units = u.units;
  Snapshot& snap = out.snapshot;
  snap.time_s = t.time * unit_scales(u.units).time_s;
  snap.G = u.G_SI;
  snap.particles = std::move(t.particles);
  scale_particles_to_si(snap.particles, u.units);
  finish_foreign(out, path);
  return out;
}

LoadedSnapshot from_rebound(const std::string& path, std::span<const std::uint8_t> bytes,
                            const ReboundIndex& idx, std::size_t k, const LoadOptions& options) {
  ReboundSnapshot s = decode_rebound(bytes, path, idx, k);
  LoadedSnapshot out = loaded_as("rebound", "sa-v" + std::to_string(idx.sa_version), true, false);
  out.snapshot_index = k;
  out.n_snapshots_in_file = idx.snapshots.size();
  out.notes.push_back("REBOUND " + idx.version + " " + (idx.named_fields ? "named" : "typed") +
                      " fields, simulationarchive version " + std::to_string(idx.sa_version) + "; snapshot " +
                      std::to_string(k) + " of " + std::to_string(idx.snapshots.size()) +
                      (k > 0 ? " (its fields overlaid on snapshot 0)" : "") + "; spin absent");
  if (!s.has_G) out.notes.push_back("the file stores no G: assumed G = 1");
  if (s.n_var > 0) out.notes.push_back(std::to_string(s.n_var) + " variational particles skipped");
  if (s.n_massless_dropped > 0)
    out.notes.push_back(std::to_string(s.n_massless_dropped) +
                        " massless (test) particles dropped; ids keep the file's particle indices");
  if (s.n_active)
    out.notes.push_back("N_active = " + std::to_string(*s.n_active) + ": particles from that index on are test particles");
  out.notes.push_back(s.ids_from_hash ? "ids are the particles' REBOUND hashes"
                                      : "ids are the particles' indices in the file");
  // Units: the Python unit hashes when present; else SI when G is G_SI; else AU, M_sun.
  double L = units::AU_m, M = units::M_sun_kg;
  std::string l_src = "assumed: 1 AU (no unit names in the file)", m_src = "assumed: 1 M_sun (no unit names in the file)";
  if (std::fabs(s.G / units::G_SI - 1.0) < 1e-3) {
    L = 1.0;
    M = 1.0;
    l_src = "assumed: the file's G is G_SI";
    m_src = l_src;
  }
  for (const std::uint32_t h : s.unit_hashes) {
    const auto unit = rebound_unit_from_hash(h);
    if (!unit) {
      out.notes.push_back("unknown REBOUND unit hash " + std::to_string(h) + " ignored");
      continue;
    }
    const std::string src = "the file's unit '" + unit->name + "'";
    if (unit->dimension == 'L') {
      L = unit->si;
      l_src = src;
    } else if (unit->dimension == 'M') {
      M = unit->si;
      m_src = src;
    } else {
      out.notes.push_back("the file names time unit '" + unit->name + "' = " + exact_number(unit->si) +
                          " s; the time unit below is derived from G instead (override it to use '" +
                          unit->name + "')");
    }
  }
  const ResolvedUnits u = resolve_units(s.G, L, l_src, M, m_src, options, out.notes);
  const UnitScales sc = unit_scales(u.units);
  out.code_units = u.units;
  Snapshot& snap = out.snapshot;
  snap.time_s = s.t * sc.time_s;
  snap.G = u.G_SI;
  if (s.dt) out.timestep_s = *s.dt * sc.time_s;
  snap.particles = std::move(s.particles);
  scale_particles_to_si(snap.particles, u.units);
  out.particle_names = std::move(s.names);
  finish_foreign(out, path);
  return out;
}

std::size_t pick_snapshot(const std::string& path, const ReboundIndex& idx, const LoadOptions& options) {
  const std::size_t n = idx.snapshots.size();
  if (!options.snapshot_index) return n - 1;
  if (*options.snapshot_index >= n)
    throw FileError(path, "", "snapshot index " + std::to_string(*options.snapshot_index) +
                                  " requested, the file holds " + std::to_string(n) + " snapshots (0.." +
                                  std::to_string(n - 1) + ")");
  return *options.snapshot_index;
}

LoadedSnapshot load_cairn(const std::string& path) {
  // A cut-short file says so (the superblock's end-of-file address beyond its size) before
  // the root attributes, which a truncated file may lack, are looked at.
  if (const auto problem = h5::truncation_problem(path)) throw FileError(path, "", *problem);
  if (!is_cairn_snapshot(path))
    throw FileError(path, "", "an HDF5 file, but not a Cairn snapshot (its root lacks format = \"" +
                                  std::string(kSnapshotFormat) + "\"); tried: Cairn HDF5");
  LoadedSnapshot out;
  out.snapshot = read_snapshot(path);
  out.format = "cairn-hdf5";
  out.variant = "v" + std::to_string(kSnapshotFormatVersion);
  return out;
}

// Every snapshot (all = true) or the chosen one of a file.
std::vector<LoadedSnapshot> load_any(const std::string& path, const LoadOptions& options, bool all) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw FileError(path, "", "no such file");
  if (fs::is_directory(path, ec)) throw FileError(path, "", "is a folder, not a snapshot file");
  require_regular_file(path);
  if (has_hdf5_signature(path)) return {load_cairn(path)};
  const std::vector<std::uint8_t> bytes = read_file_bytes(path);
  if (looks_like_rebound(bytes)) {
    const ReboundIndex idx = index_rebound(bytes, path);
    std::vector<LoadedSnapshot> out;
    if (all) {
      for (std::size_t k = 0; k < idx.snapshots.size(); ++k) out.push_back(from_rebound(path, bytes, idx, k, options));
    } else {
      out.push_back(from_rebound(path, bytes, idx, pick_snapshot(path, idx, options), options));
    }
    return out;
  }
  const SsProbe ss = probe_ss(bytes);
  if (ss.matched && ss.signature) return {from_ss(path, bytes, options)};
  const TipsyProbe tipsy = probe_tipsy(bytes);
  if (tipsy.matched) return {from_tipsy(path, bytes, options)};
  if (ss.matched) return {from_ss(path, bytes, options)};  // legacy header (no magic)
  if (ss.signature) parse_ss(bytes, path);                  // throws the precise size error
  if (tipsy.signature) parse_tipsy(bytes, path);            // likewise
  throw FileError(path, "", "unrecognised snapshot format (" + std::to_string(bytes.size()) +
                                " bytes); tried: Cairn HDF5 (no HDF5 signature), REBOUND (no '" +
                                kReboundMagic + "' text at offset 0), PKDGRAV ss (" + ss.reason +
                                "), tipsy (" + tipsy.reason + ")");
}

}  // namespace

LoadedSnapshot load_snapshot_any(const std::string& path, const LoadOptions& options) {
  return std::move(load_any(path, options, false).front());
}

std::vector<LoadedSnapshot> load_snapshot_series_any(const std::string& path, const LoadOptions& options) {
  return load_any(path, options, true);
}

std::size_t count_snapshots_any(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw FileError(path, "", "no such file");
  require_regular_file(path);
  if (has_hdf5_signature(path)) return 1;
  const std::vector<std::uint8_t> bytes = read_file_bytes(path);
  if (looks_like_rebound(bytes)) return index_rebound(bytes, path).snapshots.size();
  return 1;
}

std::vector<std::string> list_snapshot_series(const std::string& dir) {
  static const std::regex cairn_name(R"(snap_(\d+)\.h5)");
  static const std::regex numbered(R"((.+)\.(\d+))");
  static const std::regex reduced(R"((.+)\.(\d+)\.r)");
  // Numeric order on digit strings of any length: strip leading zeros, then by length.
  auto key = [](const std::string& digits) {
    const std::size_t nz = digits.find_first_not_of('0');
    const std::string v = nz == std::string::npos ? "0" : digits.substr(nz);
    return std::make_pair(v.size(), v);
  };
  using Entry = std::pair<std::pair<std::size_t, std::string>, std::string>;
  std::vector<Entry> cairn_files;
  std::map<std::string, std::vector<Entry>> full, red;  // by prefix
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (!entry.is_regular_file()) continue;
    const std::string name = entry.path().filename().string();
    std::smatch m;
    if (std::regex_match(name, m, cairn_name)) cairn_files.emplace_back(key(m[1]), entry.path().string());
    else if (std::regex_match(name, m, reduced)) red[m[1]].emplace_back(key(m[2]), entry.path().string());
    else if (std::regex_match(name, m, numbered)) full[m[1]].emplace_back(key(m[2]), entry.path().string());
  }
  if (ec) throw FileError(dir, "", "cannot list folder: " + ec.message());
  auto sorted_paths = [](std::vector<Entry> v) {
    std::sort(v.begin(), v.end());
    std::vector<std::string> out;
    for (auto& e : v) out.push_back(std::move(e.second));
    return out;
  };
  if (!cairn_files.empty()) return sorted_paths(std::move(cairn_files));
  const auto& series = full.empty() ? red : full;  // .r companions only when no full output exists
  if (series.empty()) return {};
  if (series.size() > 1) {
    std::string names;
    for (const auto& [prefix, files] : series) names += (names.empty() ? "" : ", ") + prefix + ".N";
    throw FileError(dir, "", "several numbered output series (" + names + "): pass one file instead");
  }
  return sorted_paths(series.begin()->second);
}

}  // namespace cairn
