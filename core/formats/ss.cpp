#include "core/formats/ss.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/formats/code_units.hpp"
#include "core/units.hpp"

namespace cairn::formats {

namespace {

struct SsLayout {
  std::string variant;
  ByteOrder order = ByteOrder::big;
  bool reduced = false;
  std::size_t header_bytes = kSsHeaderBytes;
  std::int64_t n = 0;
  std::int32_t word = 0;
};

std::string order_tag(ByteOrder o) { return o == ByteOrder::big ? "be" : "le"; }

// Where a file of `size` bytes departs from header + n * record bytes.
std::string size_mismatch(std::uint64_t size, std::uint64_t header, std::uint64_t record,
                          std::int64_t n, std::uint64_t& where) {
  const std::uint64_t expected = header + static_cast<std::uint64_t>(n) * record;
  std::string s = "expected " + std::to_string(expected) + " bytes (" + std::to_string(header) +
                  " + " + std::to_string(record) + " x " + std::to_string(n) + "), file has " +
                  std::to_string(size);
  if (size < expected) {
    where = size;
    if (size >= header) {
      const std::uint64_t k = (size - header) / record;
      s += ": truncated inside record " + std::to_string(k) + " at offset " +
           std::to_string(header + k * record);
    } else {
      s += ": truncated inside the header";
    }
  } else {
    where = expected;
    s += ": " + std::to_string(size - expected) + " unexpected bytes after the last record, from offset " +
         std::to_string(expected);
  }
  return s;
}

Detection<SsLayout> detect(std::span<const std::uint8_t> bytes) {
  const std::uint64_t size = bytes.size();
  if (auto too_short = shorter_than_header<SsLayout>(size, kSsHeaderBytes, "ss")) return *too_short;
  Detection<SsLayout> d;
  const ByteReader r(bytes, "");
  // Signature: a known magic number at offset 12, XDR (big-endian) first.
  std::vector<std::string> mismatches;
  std::uint64_t best_gap = std::numeric_limits<std::uint64_t>::max();
  for (const ByteOrder order : {ByteOrder::big, ByteOrder::little}) {
    const std::int32_t n = r.i32(8, order);
    const std::int32_t magic = r.i32(12, order);
    if (magic != kSsMagicStandard && magic != kSsMagicReduced) continue;
    const bool reduced = magic == kSsMagicReduced;
    const std::uint64_t record = reduced ? kSsReducedRecordBytes : kSsStandardRecordBytes;
    const std::string kind = reduced ? "reduced" : "standard";
    d.signature = true;
    if (n < 0) {
      mismatches.push_back(kind + " " + byte_order_name(order) + " header: N = " +
                           std::to_string(n) + " at offset 8 is negative");
      continue;
    }
    const std::uint64_t expected = kSsHeaderBytes + static_cast<std::uint64_t>(n) * record;
    if (expected == size) {
      d.layout = SsLayout{kind + "-" + order_tag(order), order, reduced, kSsHeaderBytes, n, magic};
      return d;
    }
    std::uint64_t where = 0;
    const std::string m = size_mismatch(size, kSsHeaderBytes, record, n, where);
    const std::uint64_t gap = expected > size ? expected - size : size - expected;
    const std::string text = kind + " " + byte_order_name(order) + " header (magic " +
                             std::to_string(magic) + ", N = " + std::to_string(n) + "): " + m;
    if (gap < best_gap) {  // most plausible byte order first
      best_gap = gap;
      d.where = where;
      mismatches.insert(mismatches.begin(), text);
    } else {
      mismatches.push_back(text);
    }
  }
  if (d.signature) {
    for (std::size_t k = 0; k < mismatches.size(); ++k) d.reason += (k ? "; " : "") + mismatches[k];
    return d;
  }
  // No magic: legacy headers (pad word in place of the magic), big-endian only.
  const std::int32_t n = r.i32(8, ByteOrder::big);
  const std::int32_t word = r.i32(12, ByteOrder::big);
  if (n >= 0 && size == kSsHeaderBytes + static_cast<std::uint64_t>(n) * kSsStandardRecordBytes) {
    d.layout = SsLayout{"legacy-be", ByteOrder::big, false, kSsHeaderBytes, n, word};
    return d;
  }
  if (n >= 0 &&
      size == kSsLegacy24HeaderBytes + static_cast<std::uint64_t>(n) * kSsStandardRecordBytes) {
    d.layout = SsLayout{"legacy24-be", ByteOrder::big, false, kSsLegacy24HeaderBytes, n, word};
    return d;
  }
  d.where = 12;
  d.reason = "word at offset 12 is " + std::to_string(word) + " (big-endian) / " +
             std::to_string(r.i32(12, ByteOrder::little)) +
             " (little-endian), not magic -1 or -10101; as a legacy header N = " +
             std::to_string(n) + " needs " +
             (n >= 0 ? std::to_string(kSsHeaderBytes + static_cast<std::uint64_t>(n) * 96) + " or " +
                           std::to_string(kSsLegacy24HeaderBytes + static_cast<std::uint64_t>(n) * 96)
                     : std::string("a non-negative N, not")) +
             " bytes, file has " + std::to_string(size);
  return d;
}

}  // namespace

SsProbe probe_ss(std::span<const std::uint8_t> bytes) {
  const Detection<SsLayout> d = detect(bytes);
  SsProbe p;
  p.matched = d.layout.has_value();
  p.signature = d.signature;
  p.reason = d.reason;
  return p;
}

SsFile parse_ss(std::span<const std::uint8_t> bytes, const std::string& file) {
  const Detection<SsLayout> d = detect(bytes);
  if (!d.layout)
    throw FileError(file, "offset " + std::to_string(d.where), "not a valid PKDGRAV ss file: " + d.reason);
  const SsLayout& L = *d.layout;
  const ByteReader r(bytes, file);
  SsFile out;
  out.variant = L.variant;
  out.order = L.order;
  out.reduced = L.reduced;
  out.time = r.f64(0, L.order);
  out.header_word = L.word;
  if (L.header_bytes == kSsLegacy24HeaderBytes) out.d_ecoll = r.f64(16, L.order);
  const std::size_t n = static_cast<std::size_t>(L.n);  // n * record == size - header: checked
  out.particles.resize(n);
  out.color.resize(n);
  out.org_idx.resize(n);
  Particles& p = out.particles;
  const ByteOrder o = L.order;
  for (std::size_t i = 0; i < n; ++i) {
    p.id[i] = i;
    if (L.reduced) {
      const std::size_t b = L.header_bytes + i * kSsReducedRecordBytes;
      p.mass_kg[i] = r.f32(b, o);
      p.radius_m[i] = r.f32(b + 4, o);
      p.position_m[i] = Vec3(r.f32(b + 8, o), r.f32(b + 12, o), r.f32(b + 16, o));
      out.color[i] = r.i32(b + 20, o);
      out.org_idx[i] = r.i32(b + 24, o);
    } else {
      const std::size_t b = L.header_bytes + i * kSsStandardRecordBytes;
      p.mass_kg[i] = r.f64(b, o);
      p.radius_m[i] = r.f64(b + 8, o);
      p.position_m[i] = Vec3(r.f64(b + 16, o), r.f64(b + 24, o), r.f64(b + 32, o));
      p.velocity_m_s[i] = Vec3(r.f64(b + 40, o), r.f64(b + 48, o), r.f64(b + 56, o));
      p.spin_rad_s[i] = Vec3(r.f64(b + 64, o), r.f64(b + 72, o), r.f64(b + 80, o));
      out.color[i] = r.i32(b + 88, o);
      out.org_idx[i] = r.i32(b + 92, o);
    }
  }
  return out;
}

SsDemFile parse_ss_dem(std::span<const std::uint8_t> bytes, const std::string& file,
                       std::size_t n_particles) {
  constexpr std::size_t kHeader = 24;
  constexpr std::size_t kParticlePart = 48;   // vPred[3], wPred[3]
  constexpr std::size_t kSlotPlain = 56;      // i32 iOrder, vShear[3], vnOld[3], i32 counter
  constexpr std::size_t kSlotDashpot = 32;    // + vRoll[3], dTwist
  const ByteReader r(bytes, file);
  r.require(0, kHeader, "the 24-byte .dem header");
  SsDemFile out;
  const ByteOrder o = ByteOrder::big;
  out.time = r.f64(0, o);
  const std::int32_t n = r.i32(8, o);
  out.n_max_overlaps = r.i32(12, o);
  out.n_max_wall_overlaps = r.i32(16, o);
  const std::int32_t dashpot = r.i32(20, o);
  if (n < 0 || static_cast<std::uint64_t>(n) != n_particles)
    throw FileError(file, "offset 8", "N = " + std::to_string(n) + ", but the ss file has " +
                                          std::to_string(n_particles) + " particles");
  if (out.n_max_overlaps < 0)
    throw FileError(file, "offset 12", "overlap slots per particle = " +
                                           std::to_string(out.n_max_overlaps) + " is negative");
  if (out.n_max_wall_overlaps < -1)
    throw FileError(file, "offset 16", "wall slots per particle = " +
                                           std::to_string(out.n_max_wall_overlaps) + " is below -1");
  if (dashpot != 0 && dashpot != 1)
    throw FileError(file, "offset 20", "rotation-dashpot flag = " + std::to_string(dashpot) +
                                           " is neither 0 nor 1");
  out.rotation_dashpot = dashpot == 1;
  const std::uint64_t slot = kSlotPlain + (out.rotation_dashpot ? kSlotDashpot : 0);
  const std::uint64_t n_slots = static_cast<std::uint64_t>(out.n_max_overlaps) +
                                static_cast<std::uint64_t>(std::max(out.n_max_wall_overlaps, 0));
  const std::uint64_t record = kParticlePart + checked_product(n_slots, slot, file, ".dem slots");
  const std::uint64_t expected =
      kHeader + checked_product(static_cast<std::uint64_t>(n), record, file, ".dem records");
  if (bytes.size() != expected) {
    std::uint64_t where = 0;
    const std::string m = size_mismatch(bytes.size(), kHeader, record, n, where);
    throw FileError(file, "offset " + std::to_string(where),
                    ".dem sidecar with N = " + std::to_string(n) + " and " +
                        std::to_string(record) + "-byte records: " + m);
  }
  for (std::uint64_t i = 0; i < static_cast<std::uint64_t>(n); ++i) {
    const std::uint64_t base = kHeader + i * record + kParticlePart;
    for (std::int32_t s = 0; s < out.n_max_overlaps; ++s) {
      const std::uint64_t at = base + static_cast<std::uint64_t>(s) * slot;
      const std::int32_t j = r.i32(at, o);
      if (j < 0) continue;  // empty slot
      if (j >= n)
        throw FileError(file, "offset " + std::to_string(at),
                        "particle " + std::to_string(i) + " overlaps partner " + std::to_string(j) +
                            ", outside 0.." + std::to_string(n - 1));
      if (static_cast<std::uint64_t>(j) == i)
        throw FileError(file, "offset " + std::to_string(at),
                        "particle " + std::to_string(i) + " lists itself as an overlap partner");
      const auto a = static_cast<std::uint32_t>(std::min<std::uint64_t>(i, j));
      const auto b = static_cast<std::uint32_t>(std::max<std::uint64_t>(i, j));
      out.pairs.emplace_back(a, b);
    }
  }
  std::sort(out.pairs.begin(), out.pairs.end());
  out.pairs.erase(std::unique(out.pairs.begin(), out.pairs.end()), out.pairs.end());
  return out;
}

CodeUnits ss_write_units(const Snapshot& snap, const SsWriteOptions& options) {
  CodeUnits u;
  u.G_code = 1.0;
  u.length_m = options.length_unit_m.value_or(units::AU_m);
  u.mass_kg = options.mass_unit_kg.value_or(units::M_sun_kg);
  const double L = u.length_m;
  // Same expression as resolve_units with G_code = 1, so reading back uses the same T.
  u.time_s = options.time_unit_s.value_or(std::sqrt(1.0 * L * L * L / (snap.G * u.mass_kg)));
  return u;
}

std::vector<std::uint8_t> encode_ss(const Snapshot& snap, const SsWriteOptions& options,
                                    const std::string& file) {
  const Particles& p = snap.particles;
  const std::size_t n = p.size();
  if (n > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max()))
    throw FileError(file, "", std::to_string(n) + " particles do not fit the ss header's i32 N");
  if (!options.color.empty() && options.color.size() != n)
    throw FileError(file, "color", "has " + std::to_string(options.color.size()) +
                                       " entries for " + std::to_string(n) + " particles");
  if (!options.org_idx.empty() && options.org_idx.size() != n)
    throw FileError(file, "org_idx", "has " + std::to_string(options.org_idx.size()) +
                                         " entries for " + std::to_string(n) + " particles");
  const UnitScales s = unit_scales(ss_write_units(snap, options));
  ByteWriter w(options.order);
  w.bytes().reserve(kSsHeaderBytes + n * kSsStandardRecordBytes);
  w.f64(si_to_code(snap.time_s, s.time_s));
  w.i32(static_cast<std::int32_t>(n));
  w.i32(kSsMagicStandard);
  constexpr std::int32_t kPlanetesimalColor = 3;
  for (std::size_t i = 0; i < n; ++i) {
    w.f64(si_to_code(p.mass_kg[i], s.mass_kg));
    w.f64(si_to_code(p.radius_m[i], s.length_m));
    for (int k = 0; k < 3; ++k) w.f64(si_to_code(p.position_m[i][k], s.length_m));
    for (int k = 0; k < 3; ++k) w.f64(si_to_code(p.velocity_m_s[i][k], s.velocity_m_s));
    for (int k = 0; k < 3; ++k) w.f64(si_to_code(p.spin_rad_s[i][k], s.spin_rad_s));
    w.i32(options.color.empty() ? kPlanetesimalColor : options.color[i]);
    if (options.org_idx.empty()) {
      if (p.id[i] > static_cast<std::uint64_t>(std::numeric_limits<std::int32_t>::max()))
        throw FileError(file, "particle index " + std::to_string(i),
                        "id " + std::to_string(p.id[i]) + " does not fit ss org_idx (i32)");
      w.i32(static_cast<std::int32_t>(p.id[i]));
    } else {
      w.i32(options.org_idx[i]);
    }
  }
  return std::move(w.bytes());
}

void write_ss(const std::string& path, const Snapshot& snap, const SsWriteOptions& options) {
  const std::vector<std::uint8_t> bytes = encode_ss(snap, options, path);
  // One checked write: a full disk is "cannot write PATH: ... (disk full?)", temporary removed.
  write_file_atomically(path, [&](const std::string& tmp) { write_bytes_to_file(tmp, path, bytes.data(), bytes.size()); });
}

}  // namespace cairn::formats
