// Shape classes: beta, gamma from the inertia ellipsoid plus ridge and end-asymmetry features.
#include "shapes/classify.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "core/units.hpp"

namespace cairn {

namespace {

void check_params(const ShapeClassifierParams& p) {
  const bool ok = p.oblate_gamma_min >= 0.0 && p.flattened_gamma_min >= p.oblate_gamma_min &&
                  p.prolate_beta_min >= 0.0 && p.prolate_gamma_min >= 0.0 && p.egg_beta_min >= 0.0 &&
                  p.egg_gamma_min >= 0.0 && p.egg_skewness_min >= 0.0 && p.ridge_min >= 0.0 &&
                  p.ridge_equator_half_width_deg > 0.0 &&
                  p.ridge_mid_lat_lo_deg >= p.ridge_equator_half_width_deg &&
                  p.ridge_mid_lat_hi_deg > p.ridge_mid_lat_lo_deg && p.ridge_mid_lat_hi_deg <= 90.0 &&
                  p.ridge_n_sectors >= 1;
  if (!ok) {
    throw Error("ShapeClassifierParams: need thresholds >= 0, flattened_gamma_min >= oblate_gamma_min, "
                "0 < ridge_equator_half_width_deg <= ridge_mid_lat_lo_deg < ridge_mid_lat_hi_deg <= 90 "
                "and ridge_n_sectors >= 1");
  }
}

// Mean over non-empty longitude sectors of the largest value in each.
double sector_envelope(const std::vector<double>& max_per_sector) {
  double sum = 0.0;
  int n = 0;
  for (const double v : max_per_sector) {
    if (v >= 0.0) {
      sum += v;
      ++n;
    }
  }
  return n > 0 ? sum / n : -1.0;
}

}  // namespace

ShapeFeatures shape_features(const InertiaEllipsoid& e, std::span<const Vec3> position_m,
                             std::span<const double> radius_m, const ShapeClassifierParams& params) {
  check_params(params);
  if (position_m.empty()) throw Error("shape_features: no particles");
  if (radius_m.size() != position_m.size()) {
    throw Error("shape_features: position and radius arrays differ in length");
  }
  ShapeFeatures f;
  f.beta = e.beta;
  f.gamma = e.gamma;
  const std::size_t n = position_m.size();

  // Body frame: columns of e.axes are a, b, c.
  std::vector<Vec3> body(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (!position_m[i].allFinite() || !std::isfinite(radius_m[i]) || radius_m[i] < 0.0) {
      throw Error("shape_features: particle " + std::to_string(i) + " has a non-finite position or a bad radius");
    }
    body[i] = e.axes.transpose() * (position_m[i] - e.com_m);
  }

  // End asymmetry: skewness of the volume distribution along a; each ball of radius r
  // about x_i adds <xi^2> = r^2/5 and <xi^3> = 0 (DERIVATION.md sec. 6).
  std::vector<double> w(n);
  double w_sum = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    w[i] = radius_m[i] * radius_m[i] * radius_m[i];
    w_sum += w[i];
  }
  if (w_sum == 0.0) {
    std::fill(w.begin(), w.end(), 1.0);
    w_sum = static_cast<double>(n);
  }
  double mean = 0.0;
  for (std::size_t i = 0; i < n; ++i) mean += w[i] * body[i].x();
  mean /= w_sum;
  double m2 = 0.0, m3 = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double d = body[i].x() - mean;
    const double own = radius_m[i] * radius_m[i] / 5.0;
    m2 += w[i] * (d * d + own);
    m3 += w[i] * (d * d * d + 3.0 * d * own);
  }
  m2 /= w_sum;
  m3 /= w_sum;
  f.end_skewness = m2 > 0.0 ? m3 / std::pow(m2, 1.5) : 0.0;

  // Equatorial ridge: outer envelope (|x| + r over the ellipsoid's radius along the same
  // ray) in an equatorial band against a mid-latitude band, latitudes in coordinates
  // normalised by a, b, c so that the ellipsoid itself gives 0.
  if (e.a_m > 0.0 && e.b_m > 0.0 && e.c_m > 0.0) {
    const int ns = params.ridge_n_sectors;
    std::vector<double> eq(static_cast<std::size_t>(ns), -1.0), mid(static_cast<std::size_t>(ns), -1.0);
    for (std::size_t i = 0; i < n; ++i) {
      const double dist = body[i].norm();
      if (dist == 0.0) continue;
      const Vec3 u(body[i].x() / e.a_m, body[i].y() / e.b_m, body[i].z() / e.c_m);
      const double un = u.norm();
      const double rho = un * (1.0 + radius_m[i] / dist);
      const double lat_deg = std::asin(std::clamp(u.z() / un, -1.0, 1.0)) * 180.0 / units::pi;
      const double lon = std::atan2(u.y(), u.x());
      int k = static_cast<int>(std::floor((lon + units::pi) / (2.0 * units::pi) * ns));
      k = std::clamp(k, 0, ns - 1);
      const double alat = std::abs(lat_deg);
      if (alat < params.ridge_equator_half_width_deg) {
        eq[static_cast<std::size_t>(k)] = std::max(eq[static_cast<std::size_t>(k)], rho);
      } else if (alat >= params.ridge_mid_lat_lo_deg && alat <= params.ridge_mid_lat_hi_deg) {
        mid[static_cast<std::size_t>(k)] = std::max(mid[static_cast<std::size_t>(k)], rho);
      }
    }
    const double env_eq = sector_envelope(eq), env_mid = sector_envelope(mid);
    if (env_eq > 0.0 && env_mid > 0.0) f.ridge = env_eq / env_mid - 1.0;
  }
  return f;
}

ShapeClass classify_features(const ShapeFeatures& f, const ShapeClassifierParams& params) {
  check_params(params);
  if (f.gamma < params.oblate_gamma_min) return ShapeClass::spherical;
  // The paper's prolate box first: its prolate bodies are "the most prolate", and its
  // egg range (beta <~ 0.5, gamma <~ 0.6) only grazes that box.
  if (f.beta >= params.prolate_beta_min && f.gamma >= params.prolate_gamma_min) return ShapeClass::prolate;
  if (std::abs(f.end_skewness) >= params.egg_skewness_min && f.beta >= params.egg_beta_min &&
      f.gamma >= params.egg_gamma_min)
    return ShapeClass::egg_shaped;
  if (f.beta >= params.prolate_beta_min) return ShapeClass::prolate;  // elongated, symmetric ends
  if (f.gamma >= params.flattened_gamma_min) return ShapeClass::flattened;
  if (f.ridge >= params.ridge_min) return ShapeClass::top_shaped;
  return ShapeClass::oblate;
}

ShapeClass classify_shape(const InertiaEllipsoid& e, std::span<const Vec3> position_m,
                          std::span<const double> radius_m, const ShapeClassifierParams& params) {
  return classify_features(shape_features(e, position_m, radius_m, params), params);
}

ShapeClass classify_shape(const InertiaEllipsoid& e, std::span<const Vec3> position_m,
                          std::span<const double> radius_m) {
  return classify_shape(e, position_m, radius_m, ShapeClassifierParams{});
}

const char* shape_class_name(ShapeClass c) {
  switch (c) {
    case ShapeClass::spherical: return "spherical";
    case ShapeClass::oblate: return "oblate";
    case ShapeClass::top_shaped: return "top-shaped";
    case ShapeClass::flattened: return "flattened";
    case ShapeClass::egg_shaped: return "egg-shaped";
    case ShapeClass::prolate: return "prolate";
  }
  return "unknown";
}

}  // namespace cairn
