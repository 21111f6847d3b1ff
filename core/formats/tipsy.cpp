#include "core/formats/tipsy.hpp"

#include <cmath>
#include <optional>

#include "core/error.hpp"

namespace cairn::formats {

namespace {

struct Counts {
  std::uint64_t n_body = 0, n_gas = 0, n_dark = 0, n_star = 0;
  bool extended = false;
};

struct TipsyLayout {
  ByteOrder order = ByteOrder::big;
  Counts counts;
  bool double_pos = false, double_vel = false, ambiguous = false;
  std::int32_t ndim = 3;
};

std::uint64_t expected_size(const Counts& c, bool dp, bool dv) {
  const std::uint64_t extra = 12 * (static_cast<std::uint64_t>(dp) + static_cast<std::uint64_t>(dv));
  // Counts are below 2^40 and records below 100 bytes: no overflow in 64 bits.
  return kTipsyHeaderBytes + c.n_gas * (kTipsyGasBytes + extra) +
         c.n_dark * (kTipsyDarkBytes + extra) + c.n_star * (kTipsyStarBytes + extra);
}

Detection<TipsyLayout> detect(std::span<const std::uint8_t> bytes) {
  const std::uint64_t size = bytes.size();
  if (auto too_short = shorter_than_header<TipsyLayout>(size, kTipsyHeaderBytes, "tipsy")) return *too_short;
  Detection<TipsyLayout> d;
  const ByteReader r(bytes, "");
  // Byte order from ndim (1..3), big-endian ("standard", XDR) first.
  std::optional<ByteOrder> order;
  for (const ByteOrder o : {ByteOrder::big, ByteOrder::little}) {
    const std::int32_t ndim = r.i32(12, o);
    if (ndim >= 1 && ndim <= 3) {
      order = o;
      break;
    }
  }
  if (!order) {
    d.where = 12;
    d.reason = "ndim at offset 12 is " + std::to_string(r.i32(12, ByteOrder::big)) +
               " (big-endian) / " + std::to_string(r.i32(12, ByteOrder::little)) +
               " (little-endian), not 1..3";
    return d;
  }
  const ByteOrder o = *order;
  Counts plain{r.u32(8, o), r.u32(16, o), r.u32(20, o), r.u32(24, o), false};
  const std::uint32_t pad = r.u32(28, o);
  std::vector<Counts> candidates;
  if (plain.n_body == plain.n_gas + plain.n_dark + plain.n_star) candidates.push_back(plain);
  if (pad != 0) {  // PKDGRAV3: 8 high bits per count in the pad word
    Counts ext = plain;
    ext.extended = true;
    ext.n_body += static_cast<std::uint64_t>(pad & 0xffu) << 32;
    ext.n_gas += static_cast<std::uint64_t>((pad >> 8) & 0xffu) << 32;
    ext.n_dark += static_cast<std::uint64_t>((pad >> 16) & 0xffu) << 32;
    ext.n_star += static_cast<std::uint64_t>((pad >> 24) & 0xffu) << 32;
    if (ext.n_body == ext.n_gas + ext.n_dark + ext.n_star) candidates.push_back(ext);
  }
  if (candidates.empty()) {
    d.where = 8;
    d.reason = std::string(byte_order_name(o)) + " header: nbodies = " + std::to_string(plain.n_body) +
               " at offset 8 is not nsph + ndark + nstar = " + std::to_string(plain.n_gas) + " + " +
               std::to_string(plain.n_dark) + " + " + std::to_string(plain.n_star);
    return d;
  }
  d.signature = true;
  std::string tried;
  for (const Counts& c : candidates) {
    for (int variant = 0; variant < 4; ++variant) {
      const bool dp = variant == 1 || variant == 3;
      const bool dv = variant == 2 || variant == 3;
      const std::uint64_t e = expected_size(c, dp, dv);
      if (e == size) {
        TipsyLayout L{o, c, dp, dv, false, r.i32(12, o)};
        // Double positions alone and double velocities alone give the same size.
        L.ambiguous = (dp != dv) && (c.n_body > 0);
        d.layout = L;
        return d;
      }
      if (variant == 2) continue;  // same size as variant 1
      tried += std::string(tried.empty() ? "" : ", ") + std::to_string(e) +
               (variant == 0 ? " (float)" : variant == 1 ? " (double pos or vel)" : " (double pos and vel)") +
               (c.extended ? " with 40-bit counts" : "");
    }
  }
  const Counts& c = candidates.front();
  const std::uint64_t e0 = expected_size(c, false, false);
  d.where = std::min<std::uint64_t>(size, e0);
  d.reason = std::string(byte_order_name(o)) + " header: nsph = " + std::to_string(c.n_gas) +
             ", ndark = " + std::to_string(c.n_dark) + ", nstar = " + std::to_string(c.n_star) +
             ": expected file size " + tried + " bytes, file has " + std::to_string(size) +
             (size < e0 ? ": truncated" : "");
  return d;
}

TipsyFile decode(std::span<const std::uint8_t> bytes, const std::string& file, const TipsyLayout& L,
                 bool dp, bool dv) {
  const ByteReader r(bytes, file);
  const ByteOrder o = L.order;
  TipsyFile t;
  t.order = o;
  t.double_pos = dp;
  t.double_vel = dv;
  t.precision_ambiguous = L.ambiguous;
  t.extended_counts = L.counts.extended;
  t.time = r.f64(0, o);
  t.ndim = L.ndim;
  t.n_gas = L.counts.n_gas;
  t.n_dark = L.counts.n_dark;
  t.n_star = L.counts.n_star;
  t.variant = std::string(o == ByteOrder::big ? "standard" : "native") + (dp ? "+double-pos" : "") +
              (dv ? "+double-vel" : "") + (t.extended_counts ? "+40-bit-counts" : "");
  const std::size_t n = static_cast<std::size_t>(L.counts.n_body);  // size-checked
  t.particles.resize(n);
  Particles& p = t.particles;
  auto flt = [&](std::size_t& at) {
    const double v = r.f32(at, o);
    at += 4;
    return v;
  };
  auto vec = [&](std::size_t& at, bool dbl) {
    Vec3 v;
    for (int k = 0; k < 3; ++k) {
      v[k] = dbl ? r.f64(at, o) : static_cast<double>(r.f32(at, o));
      at += dbl ? 8 : 4;
    }
    return v;
  };
  std::size_t at = kTipsyHeaderBytes;
  for (std::size_t i = 0; i < n; ++i) {
    p.id[i] = i;
    p.mass_kg[i] = flt(at);
    p.position_m[i] = vec(at, dp);
    p.velocity_m_s[i] = vec(at, dv);
    if (i < t.n_gas) {  // rho, temp, hsmooth, metals, phi
      at += 8;
      p.radius_m[i] = flt(at);
      at += 8;
    } else if (i < t.n_gas + t.n_dark) {  // eps, phi
      p.radius_m[i] = flt(at);
      at += 4;
    } else {  // metals, tform, eps, phi
      at += 8;
      p.radius_m[i] = flt(at);
      at += 4;
    }
  }
  return t;
}

// Values that no simulation writes: non-finite, subnormal, or beyond 1e30 in magnitude.
std::size_t implausible_values(const TipsyFile& t) {
  std::size_t bad = 0;
  auto check = [&](double v) {
    const double a = std::fabs(v);
    if (!std::isfinite(v) || a > 1e30 || (a != 0.0 && a < 1e-300)) ++bad;
  };
  for (std::size_t i = 0; i < t.particles.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      check(t.particles.position_m[i][k]);
      check(t.particles.velocity_m_s[i][k]);
    }
  return bad;
}

}  // namespace

TipsyProbe probe_tipsy(std::span<const std::uint8_t> bytes) {
  const Detection<TipsyLayout> d = detect(bytes);
  return TipsyProbe{d.layout.has_value(), d.signature, d.reason};
}

TipsyFile parse_tipsy(std::span<const std::uint8_t> bytes, const std::string& file) {
  const Detection<TipsyLayout> d = detect(bytes);
  if (!d.layout)
    throw FileError(file, "offset " + std::to_string(d.where), "not a valid tipsy file: " + d.reason);
  const TipsyLayout& L = *d.layout;
  TipsyFile t = decode(bytes, file, L, L.double_pos, L.double_vel);
  if (L.ambiguous) {  // prefer double positions (bDoublePos) unless its values are implausible
    TipsyFile alt = decode(bytes, file, L, !L.double_pos, !L.double_vel);
    if (implausible_values(alt) < implausible_values(t)) t = std::move(alt);
  }
  return t;
}

}  // namespace cairn::formats
