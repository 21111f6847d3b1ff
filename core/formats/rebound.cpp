#include "core/formats/rebound.hpp"

#include <algorithm>
#include <cstring>
#include <set>

#include "core/error.hpp"
#include "core/units.hpp"

namespace cairn::formats {

namespace {

constexpr ByteOrder kLE = ByteOrder::little;
constexpr std::uint32_t kEndTypeV3 = 9999;
constexpr std::size_t kFieldHeaderBytes = 16;
constexpr std::size_t kMaxNameBytes = 256;

// Field ids of 3.x-4.x files that the reader uses (FORMATS.md table).
const char* v3_name(std::uint32_t id) {
  switch (id) {
    case 0: return "t";
    case 1: return "G";
    case 2: return "softening";
    case 3: return "dt";
    case 4: return "N";
    case 5: return "N_var";
    case 7: return "N_active";
    case 8: return "testparticle_type";
    case 85: return "particles";
    case 125: return "simulationarchive_version";
    case 130: return "python_unit_l";
    case 131: return "python_unit_m";
    case 132: return "python_unit_t";
    default: return nullptr;
  }
}

std::string at(std::size_t off) { return "offset " + std::to_string(off); }

// Parses fields from `off` up to and including the end field; returns the offset after it.
std::size_t parse_fields(const ByteReader& r, std::size_t off, bool named, ReboundFields& fields,
                         std::size_t snapshot) {
  const std::string& file = r.file();
  for (;;) {
    if (r.remaining(off) < kFieldHeaderBytes)
      throw FileError(file, at(off),
                      "snapshot " + std::to_string(snapshot) + ": a 16-byte field header needs the file to hold at least " +
                          std::to_string(off + kFieldHeaderBytes) + " bytes, it has " + std::to_string(r.size()) +
                          " (truncated before the end field)");
    std::string name;
    std::uint64_t size_data = 0;
    std::size_t data = 0;
    if (named) {
      const std::uint64_t size_name = r.u64(off, kLE);
      size_data = r.u64(off + 8, kLE);
      if (size_name == 0 || size_name > kMaxNameBytes)
        throw FileError(file, at(off), "field name size " + std::to_string(size_name) +
                                           " is outside 1.." + std::to_string(kMaxNameBytes));
      const std::uint8_t* s = r.data(off + kFieldHeaderBytes, size_name, "a field name");
      const void* nul = std::memchr(s, 0, size_name);
      if (nul == nullptr)
        throw FileError(file, at(off + kFieldHeaderBytes), "field name is not NUL-terminated");
      name.assign(reinterpret_cast<const char*>(s), static_cast<const std::uint8_t*>(nul) - s);
      data = off + kFieldHeaderBytes + size_name;
      if (name == "end") return data;
    } else {
      const std::uint32_t type = r.u32(off, kLE);
      size_data = r.u64(off + 8, kLE);
      data = off + kFieldHeaderBytes;
      if (type == kEndTypeV3) return data;
      const char* known = v3_name(type);
      if (known) {
        name = known;
      } else {
        name.assign(1, '#');
        name += std::to_string(type);
      }
    }
    if (size_data > r.remaining(data))
      throw FileError(file, at(off),
                      "snapshot " + std::to_string(snapshot) + ": field '" + name + "' declares " +
                          std::to_string(size_data) + " bytes of data from offset " + std::to_string(data) +
                          ": expected file size at least " + std::to_string(data) + " + " +
                          std::to_string(size_data) + ", file has " + std::to_string(r.size()) +
                          " (truncated)");
    fields[name] = ReboundFieldRef{data, static_cast<std::size_t>(size_data)};
    off = data + static_cast<std::size_t>(size_data);
  }
}

std::uint64_t read_uint(const ByteReader& r, const ReboundFieldRef& f, const std::string& name) {
  if (f.size == 4) return r.u32(f.offset, kLE);
  if (f.size == 8) return r.u64(f.offset, kLE);
  throw FileError(r.file(), at(f.offset), "field '" + name + "' has " + std::to_string(f.size) +
                                              " bytes, expected 4 or 8");
}

double read_double(const ByteReader& r, const ReboundFieldRef& f, const std::string& name) {
  if (f.size != 8)
    throw FileError(r.file(), at(f.offset), "field '" + name + "' has " + std::to_string(f.size) +
                                                " bytes, expected 8 (a double)");
  return r.f64(f.offset, kLE);
}

// 5.x name_list: per name a NUL-terminated string, then the 8-byte original pointer.
std::map<std::uint64_t, std::string> parse_name_list(const ByteReader& r, const ReboundFieldRef& f) {
  std::map<std::uint64_t, std::string> out;
  std::size_t off = f.offset;
  const std::size_t end = f.offset + f.size;
  while (off < end) {
    const std::uint8_t* s = r.data(off, end - off, "name_list");
    const void* nul = std::memchr(s, 0, end - off);
    if (nul == nullptr || static_cast<const std::uint8_t*>(nul) + 1 + 8 > s + (end - off))
      throw FileError(r.file(), at(off), "name_list entry is not a NUL-terminated name and an 8-byte pointer");
    const std::size_t len = static_cast<const std::uint8_t*>(nul) - s;
    std::string name(reinterpret_cast<const char*>(s), len);
    const std::uint64_t ptr = r.u64(off + len + 1, kLE);
    out[ptr] = std::move(name);
    off += len + 1 + 8;
  }
  return out;
}

}  // namespace

bool looks_like_rebound(std::span<const std::uint8_t> bytes) {
  const std::size_t n = std::strlen(kReboundMagic);
  return bytes.size() >= n && std::memcmp(bytes.data(), kReboundMagic, n) == 0;
}

ReboundIndex index_rebound(std::span<const std::uint8_t> bytes, const std::string& file) {
  const ByteReader r(bytes, file);
  if (!looks_like_rebound(bytes))
    throw FileError(file, "offset 0", std::string("no '") + kReboundMagic + "' header");
  r.require(0, kReboundHeaderBytes, "the 64-byte REBOUND header");
  ReboundIndex idx;
  const std::size_t prefix = std::strlen(kReboundMagic);
  const char* h = reinterpret_cast<const char*>(bytes.data());
  std::size_t len = prefix;
  while (len < kReboundHeaderBytes && h[len] != '\0') ++len;
  idx.version.assign(h + prefix, len - prefix);
  if (std::sscanf(idx.version.c_str(), "%d.%d.%d", &idx.major, &idx.minor, &idx.patch) < 2)
    throw FileError(file, at(prefix), "unreadable version '" + idx.version + "' in the header");
  idx.named_fields = idx.major >= 5;

  std::size_t off = kReboundHeaderBytes;
  std::size_t blob_bytes = 12;
  for (std::size_t k = 0; off < bytes.size() || k == 0; ++k) {
    const std::size_t begin = off;
    ReboundFields fields;
    off = parse_fields(r, off, idx.named_fields, fields, k);
    if (k == 0) {
      auto v = fields.find("simulationarchive_version");
      if (v != fields.end()) idx.sa_version = static_cast<int>(read_uint(r, v->second, v->first));
      else idx.sa_version = (idx.major > 3 || (idx.major == 3 && idx.minor >= 18)) ? 3 : 2;
      blob_bytes = idx.sa_version == 2 ? 8 : 12;
    }
    idx.snapshots.push_back(std::move(fields));
    if (off == bytes.size()) break;  // a plain binary file: no blob
    r.require(off, blob_bytes, "snapshot " + std::to_string(k) + "'s " + std::to_string(blob_bytes) +
                                   "-byte archive blob");
    const std::int32_t index = r.i32(off, kLE);
    const std::int64_t prev = blob_bytes == 8 ? r.i16(off + 4, kLE) : r.i32(off + 4, kLE);
    if (index < 0 || static_cast<std::size_t>(index) != k)
      throw FileError(file, at(off), "archive blob index " + std::to_string(index) + ", expected " +
                                         std::to_string(k) + " (inconsistent archive)");
    const std::size_t fields_bytes = off - begin;
    const bool checkable = blob_bytes == 12 || fields_bytes < 32768;
    if (k > 0 && checkable && prev != static_cast<std::int64_t>(fields_bytes))
      throw FileError(file, at(off + 4), "archive blob " + std::to_string(k) + " says the snapshot holds " +
                                             std::to_string(prev) + " bytes of fields, they span " +
                                             std::to_string(fields_bytes) + " (from offset " +
                                             std::to_string(begin) + "): inconsistent archive");
    off += blob_bytes;
  }
  return idx;
}

ReboundSnapshot decode_rebound(std::span<const std::uint8_t> bytes, const std::string& file,
                               const ReboundIndex& idx, std::size_t k) {
  if (k >= idx.snapshots.size())
    throw FileError(file, "", "snapshot " + std::to_string(k) + " requested, the archive holds " +
                                  std::to_string(idx.snapshots.size()));
  const ByteReader r(bytes, file);
  ReboundFields merged = idx.snapshots[0];
  for (const auto& [name, ref] : idx.snapshots[k]) merged[name] = ref;
  auto find = [&](const char* name) -> const ReboundFieldRef* {
    auto it = merged.find(name);
    return it == merged.end() ? nullptr : &it->second;
  };
  ReboundSnapshot s;
  if (auto* f = find("t")) s.t = read_double(r, *f, "t");
  if (auto* f = find("G")) {
    s.G = read_double(r, *f, "G");
    s.has_G = true;
  }
  if (auto* f = find("dt")) s.dt = read_double(r, *f, "dt");
  for (const char* u : {"python_unit_l", "python_unit_m", "python_unit_t"})
    if (auto* f = find(u)) {
      const auto h = static_cast<std::uint32_t>(read_uint(r, *f, u));
      if (h != 0) s.unit_hashes.push_back(h);
    }
  const std::size_t record = idx.named_fields ? kReboundParticleBytesV5 : kReboundParticleBytesV3;
  const ReboundFieldRef* pf = find("particles");
  const std::size_t particle_bytes = pf ? pf->size : 0;
  std::uint64_t n = 0;
  if (auto* f = find("N")) {
    n = read_uint(r, *f, "N");
  } else if (pf != nullptr) {
    if (particle_bytes % record != 0)
      throw FileError(file, at(pf->offset), "field 'particles' holds " + std::to_string(particle_bytes) +
                                                " bytes, not a multiple of " + std::to_string(record));
    n = particle_bytes / record;
  }
  if (checked_product(n, record, file, "particles") != particle_bytes)
    throw FileError(file, pf ? at(pf->offset) : std::string(),
                    "snapshot " + std::to_string(k) + ": N = " + std::to_string(n) + " needs a particles field of " +
                        std::to_string(n) + " x " + std::to_string(record) + " = " + std::to_string(n * record) +
                        " bytes (REBOUND " + idx.version + "), the file holds " + std::to_string(particle_bytes) +
                        " (a 32-bit or foreign build?)");
  s.n_total = static_cast<std::size_t>(n);
  if (auto* f = find("N_var")) {
    const std::uint64_t v = read_uint(r, *f, "N_var");
    s.n_var = static_cast<std::size_t>(f->size == 4 ? static_cast<std::uint32_t>(v) : v);
    if (f->size == 4 && static_cast<std::int32_t>(v) < 0) s.n_var = 0;
    if (s.n_var > n)
      throw FileError(file, at(f->offset), "N_var = " + std::to_string(s.n_var) + " exceeds N = " + std::to_string(n));
  }
  if (auto* f = find("N_active")) {
    const std::uint64_t v = read_uint(r, *f, "N_active");
    const bool all = (f->size == 4 && static_cast<std::int32_t>(v) < 0) || v == ~std::uint64_t{0};
    if (!all) s.n_active = v;
  }
  std::map<std::uint64_t, std::string> names;
  if (idx.named_fields)
    if (auto* f = find("name_list")) names = parse_name_list(r, *f);

  const std::size_t n_real = s.n_total - s.n_var;
  std::vector<std::uint32_t> hashes;
  for (std::size_t i = 0; i < n_real; ++i) {
    const std::size_t b = pf->offset + i * record;
    const double m = r.f64(b + 72, kLE);
    if (m == 0.0) {
      ++s.n_massless_dropped;
      continue;
    }
    const Vec3 x(r.f64(b, kLE), r.f64(b + 8, kLE), r.f64(b + 16, kLE));
    const Vec3 v(r.f64(b + 24, kLE), r.f64(b + 32, kLE), r.f64(b + 40, kLE));
    s.particles.push_back(i, m, r.f64(b + 80, kLE), x, v);
    s.index_in_file.push_back(i);
    if (idx.named_fields) {
      const std::uint64_t ptr = r.u64(b + 88, kLE);
      auto it = ptr ? names.find(ptr) : names.end();
      s.names.push_back(it == names.end() ? std::string() : it->second);
    } else {
      hashes.push_back(r.u32(b + 104, kLE));
    }
  }
  if (!hashes.empty()) {
    const std::set<std::uint32_t> unique(hashes.begin(), hashes.end());
    s.ids_from_hash = unique.size() == hashes.size() && !unique.contains(0);
    if (s.ids_from_hash)
      for (std::size_t i = 0; i < hashes.size(); ++i) s.particles.id[i] = hashes[i];
  }
  return s;
}

std::uint32_t rebound_hash(const std::string& name) {
  // MurmurHash3_x86_32 (public domain algorithm), seed 1983.
  constexpr std::uint32_t c1 = 0xcc9e2d51u, c2 = 0x1b873593u;
  auto rotl = [](std::uint32_t x, int r) { return (x << r) | (x >> (32 - r)); };
  std::uint32_t h = 1983u;
  const auto* d = reinterpret_cast<const std::uint8_t*>(name.data());
  const std::size_t len = name.size();
  const std::size_t blocks = len / 4;
  for (std::size_t i = 0; i < blocks; ++i) {
    std::uint32_t k = static_cast<std::uint32_t>(d[4 * i]) | (static_cast<std::uint32_t>(d[4 * i + 1]) << 8) |
                      (static_cast<std::uint32_t>(d[4 * i + 2]) << 16) | (static_cast<std::uint32_t>(d[4 * i + 3]) << 24);
    k *= c1;
    k = rotl(k, 15);
    k *= c2;
    h ^= k;
    h = rotl(h, 13);
    h = h * 5 + 0xe6546b64u;
  }
  std::uint32_t k = 0;
  const std::uint8_t* tail = d + 4 * blocks;
  switch (len & 3) {
    case 3: k ^= static_cast<std::uint32_t>(tail[2]) << 16; [[fallthrough]];
    case 2: k ^= static_cast<std::uint32_t>(tail[1]) << 8; [[fallthrough]];
    case 1:
      k ^= tail[0];
      k *= c1;
      k = rotl(k, 15);
      k *= c2;
      h ^= k;
  }
  h ^= static_cast<std::uint32_t>(len);
  h ^= h >> 16;
  h *= 0x85ebca6bu;
  h ^= h >> 13;
  h *= 0xc2b2ae35u;
  h ^= h >> 16;
  return h;
}

std::optional<ReboundUnit> rebound_unit_from_hash(std::uint32_t hash) {
  static const ReboundUnit table[] = {
      {"m", 'L', 1.0},          {"cm", 'L', 1e-2},        {"km", 'L', 1e3},
      {"au", 'L', units::AU_m}, {"pc", 'L', 3.0856775814913673e16},
      {"kg", 'M', 1.0},         {"g", 'M', 1e-3},         {"msun", 'M', units::M_sun_kg},
      {"mearth", 'M', 5.9722e24}, {"mjupiter", 'M', 1.89813e27},
      {"s", 'T', 1.0},          {"hr", 'T', units::hour_s}, {"day", 'T', units::day_s},
      {"days", 'T', units::day_s}, {"yr", 'T', units::year_s},
      {"yr2pi", 'T', units::year_s / (2.0 * units::pi)}, {"kyr", 'T', 1e3 * units::year_s},
      {"myr", 'T', 1e6 * units::year_s}, {"gyr", 'T', 1e9 * units::year_s},
  };
  for (const ReboundUnit& u : table)
    if (rebound_hash(u.name) == hash) return u;
  return std::nullopt;
}

}  // namespace cairn::formats
