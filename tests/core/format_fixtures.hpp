#pragma once
// Byte-level fixtures for the foreign-format tests, written from the layout
// tables of core/FORMATS.md with explicit byte-order writes. Deliberately
// independent of Cairn's own encoder (core/formats/byte_io.hpp).
#include <array>
#include <bit>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

namespace cairn::fixtures {

enum class Endian { big, little };

struct Bytes {
  Endian endian = Endian::big;
  std::vector<std::uint8_t> data;

  void raw(std::uint64_t v, int n) {
    for (int k = 0; k < n; ++k) {
      const int shift = endian == Endian::big ? (n - 1 - k) : k;
      data.push_back(static_cast<std::uint8_t>((v >> (8 * shift)) & 0xffu));
    }
  }
  void i32(std::int32_t v) { raw(static_cast<std::uint32_t>(v), 4); }
  void u32(std::uint32_t v) { raw(v, 4); }
  void i16(std::int16_t v) { raw(static_cast<std::uint16_t>(v), 2); }
  void u64(std::uint64_t v) { raw(v, 8); }
  void f64(double v) { raw(std::bit_cast<std::uint64_t>(v), 8); }
  void f32(float v) { raw(std::bit_cast<std::uint32_t>(v), 4); }
  void text(const std::string& s) { data.insert(data.end(), s.begin(), s.end()); }
  void zeros(std::size_t n) { data.insert(data.end(), n, 0); }
  std::size_t size() const { return data.size(); }
};

inline void save(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

// ---- PKDGRAV ss ---------------------------------------------------------------
struct SsRecord {
  double mass, radius;
  std::array<double, 3> pos, vel, spin;
  std::int32_t color, org_idx;
};

// Header (f64 time, i32 N, i32 magic-or-pad) then 96-byte standard records.
inline std::vector<std::uint8_t> ss_standard(Endian e, double time, const std::vector<SsRecord>& recs,
                                             std::int32_t word = -1) {
  Bytes b{e, {}};
  b.f64(time);
  b.i32(static_cast<std::int32_t>(recs.size()));
  b.i32(word);
  for (const SsRecord& r : recs) {
    b.f64(r.mass);
    b.f64(r.radius);
    for (double v : r.pos) b.f64(v);
    for (double v : r.vel) b.f64(v);
    for (double v : r.spin) b.f64(v);
    b.i32(r.color);
    b.i32(r.org_idx);
  }
  return b.data;
}

// Reduced: magic -10101, 28-byte records (f32 mass, radius, pos[3]; i32 color, org_idx).
inline std::vector<std::uint8_t> ss_reduced(Endian e, double time, const std::vector<SsRecord>& recs) {
  Bytes b{e, {}};
  b.f64(time);
  b.i32(static_cast<std::int32_t>(recs.size()));
  b.i32(-10101);
  for (const SsRecord& r : recs) {
    b.f32(static_cast<float>(r.mass));
    b.f32(static_cast<float>(r.radius));
    for (double v : r.pos) b.f32(static_cast<float>(v));
    b.i32(r.color);
    b.i32(r.org_idx);
  }
  return b.data;
}

// .dem sidecar: 24-byte header, per particle vPred[3], wPred[3] then slots of
// {i32 iOrder, f64 vShear[3], f64 vnOld[3], [f64 vRoll[3], f64 dTwist], i32 counter}.
inline std::vector<std::uint8_t> ss_dem(double time, const std::vector<std::vector<std::int32_t>>& partners,
                                        std::int32_t n_slots, bool dashpot, std::int32_t n_wall_slots = -1) {
  Bytes b{Endian::big, {}};
  b.f64(time);
  b.i32(static_cast<std::int32_t>(partners.size()));
  b.i32(n_slots);
  b.i32(n_wall_slots);
  b.i32(dashpot ? 1 : 0);
  auto slot = [&](std::int32_t who) {
    b.i32(who);
    for (int k = 0; k < 6; ++k) b.f64(0.25 * k);
    if (dashpot)
      for (int k = 0; k < 4; ++k) b.f64(-0.5 * k);
    b.i32(7);
  };
  for (const auto& list : partners) {
    for (int k = 0; k < 6; ++k) b.f64(1.0 + k);
    for (std::int32_t s = 0; s < n_slots; ++s) slot(s < static_cast<std::int32_t>(list.size()) ? list[s] : -1);
    for (std::int32_t s = 0; s < n_wall_slots; ++s) slot(-1);
  }
  return b.data;
}

// ---- tipsy ----------------------------------------------------------------------
struct TipsyParticle {
  float mass;
  std::array<double, 3> pos, vel;
  float softening;  // hsmooth (gas) or eps (dark, star)
};

inline std::vector<std::uint8_t> tipsy(Endian e, double time, const std::vector<TipsyParticle>& gas,
                                       const std::vector<TipsyParticle>& dark,
                                       const std::vector<TipsyParticle>& star, bool double_pos,
                                       bool double_vel, std::uint32_t pad = 0) {
  Bytes b{e, {}};
  b.f64(time);
  b.i32(static_cast<std::int32_t>(gas.size() + dark.size() + star.size()));
  b.i32(3);
  b.i32(static_cast<std::int32_t>(gas.size()));
  b.i32(static_cast<std::int32_t>(dark.size()));
  b.i32(static_cast<std::int32_t>(star.size()));
  b.u32(pad);
  auto common = [&](const TipsyParticle& p) {
    b.f32(p.mass);
    for (double v : p.pos) double_pos ? b.f64(v) : b.f32(static_cast<float>(v));
    for (double v : p.vel) double_vel ? b.f64(v) : b.f32(static_cast<float>(v));
  };
  for (const auto& p : gas) {  // rho, temp, hsmooth, metals, phi
    common(p);
    b.f32(1.5f);
    b.f32(100.0f);
    b.f32(p.softening);
    b.f32(0.02f);
    b.f32(-1.0f);
  }
  for (const auto& p : dark) {  // eps, phi
    common(p);
    b.f32(p.softening);
    b.f32(-2.0f);
  }
  for (const auto& p : star) {  // metals, tform, eps, phi
    common(p);
    b.f32(0.01f);
    b.f32(0.5f);
    b.f32(p.softening);
    b.f32(-3.0f);
  }
  return b.data;
}

// ---- REBOUND ----------------------------------------------------------------------
struct RebParticle {
  double x, y, z, vx, vy, vz, m, r;
  std::uint32_t hash = 0;     // 4.x
  std::uint64_t name_ptr = 0; // 5.x
};

// One field's payload.
struct RebField {
  std::string name;       // 5.x name
  std::uint32_t id = 0;   // 4.x type id
  std::vector<std::uint8_t> data;
};

inline std::vector<std::uint8_t> le_f64(double v) {
  Bytes b{Endian::little, {}};
  b.f64(v);
  return b.data;
}
inline std::vector<std::uint8_t> le_u32(std::uint32_t v) {
  Bytes b{Endian::little, {}};
  b.u32(v);
  return b.data;
}
inline std::vector<std::uint8_t> le_u64(std::uint64_t v) {
  Bytes b{Endian::little, {}};
  b.u64(v);
  return b.data;
}

// 4.x particle: 128 bytes (x..vz, ax..az, m, r, last_collision, c*, hash u32 + pad, ap*, sim*).
inline std::vector<std::uint8_t> reb_particles_v3(const std::vector<RebParticle>& ps) {
  Bytes b{Endian::little, {}};
  for (const auto& p : ps) {
    for (double v : {p.x, p.y, p.z, p.vx, p.vy, p.vz}) b.f64(v);
    for (double v : {0.1, 0.2, 0.3}) b.f64(v);  // accelerations (ignored)
    b.f64(p.m);
    b.f64(p.r);
    b.f64(0.0);                  // last_collision
    b.u64(0xdeadbeef00000000u);  // c (pointer)
    b.u32(p.hash);
    b.u32(0);
    b.u64(0x1111);               // ap
    b.u64(0x2222);               // sim
  }
  return b.data;
}

// 5.x particle: 112 bytes (x..vz, ax..az, m, r, name*, ap*, sim*).
inline std::vector<std::uint8_t> reb_particles_v5(const std::vector<RebParticle>& ps) {
  Bytes b{Endian::little, {}};
  for (const auto& p : ps) {
    for (double v : {p.x, p.y, p.z, p.vx, p.vy, p.vz}) b.f64(v);
    for (double v : {0.1, 0.2, 0.3}) b.f64(v);
    b.f64(p.m);
    b.f64(p.r);
    b.u64(p.name_ptr);
    b.u64(0x1111);
    b.u64(0x2222);
  }
  return b.data;
}

inline void reb_header(Bytes& b, const std::string& version) {
  b.text("REBOUND Binary File. Version: " + version);
  b.data.push_back(0);
  b.text("0123456789abcdef0123456789abcdef01234567");  // git hash
  b.data.resize(64, 0);
}

// Archive of snapshots: each a list of fields (snapshot 0 complete, later ones diffs).
// Blobs {i32 index, i32 offset_prev, i32 offset_next}; offset_prev = bytes of the
// snapshot's fields including end; offset_next = the next snapshot's.
inline std::vector<std::uint8_t> rebound_archive(const std::string& version, bool named,
                                                 const std::vector<std::vector<RebField>>& snaps) {
  Bytes b{Endian::little, {}};
  reb_header(b, version);
  std::vector<std::size_t> sizes;
  std::vector<std::size_t> blob_at;
  for (std::size_t k = 0; k < snaps.size(); ++k) {
    const std::size_t begin = b.size();
    auto field = [&](const RebField& f) {
      if (named) {
        b.u64(f.name.size() + 1);
        b.u64(f.data.size());
        b.text(f.name);
        b.data.push_back(0);
      } else {
        b.u32(f.id);
        b.u32(0);
        b.u64(f.data.size());
      }
      b.data.insert(b.data.end(), f.data.begin(), f.data.end());
    };
    for (const auto& f : snaps[k]) field(f);
    field(RebField{"end", 9999, {}});
    sizes.push_back(b.size() - begin);
    blob_at.push_back(b.size());
    b.i32(static_cast<std::int32_t>(k));
    b.i32(k == 0 ? 0 : static_cast<std::int32_t>(sizes[k]));
    b.i32(0);
  }
  for (std::size_t k = 0; k + 1 < snaps.size(); ++k) {  // offset_next, as REBOUND rewrites it
    Bytes nb{Endian::little, {}};
    nb.i32(static_cast<std::int32_t>(sizes[k + 1]));
    std::memcpy(b.data.data() + blob_at[k] + 8, nb.data.data(), 4);
  }
  return b.data;
}

// A 4.x archive of three snapshots (t = 0, 1, 2; G = 1) of two point masses (radius 0):
// a unit mass at rest and a 1e-3 mass at x = 1 moving at 1 along y.
inline std::vector<std::uint8_t> point_mass_archive() {
  const std::vector<RebParticle> ps = {{0, 0, 0, 0, 0, 0, 1.0, 0.0}, {1, 0, 0, 0, 1, 0, 1e-3, 0.0}};
  const std::vector<std::vector<RebField>> snaps = {
      {{"", 0, le_f64(0.0)}, {"", 1, le_f64(1.0)}, {"", 4, le_u32(2)}, {"", 85, reb_particles_v3(ps)},
       {"", 125, le_u32(3)}},
      {{"", 0, le_f64(1.0)}},
      {{"", 0, le_f64(2.0)}}};
  return rebound_archive("4.0.0", false, snaps);
}

}  // namespace cairn::fixtures
