#pragma once
// The paper's six shape classes from the inertia ellipsoid (beta, gamma; its Fig. 14
// ranges) plus two features the ellipsoid cannot see: an equatorial ridge
// (top-shaped) and an asymmetry between the two ends of the long axis (egg-shaped).
// Definitions of the features: shapes/DERIVATION.md sec. 6.
#include <span>

#include "shapes/shapes.hpp"

namespace cairn {

// Decision, in this order (paper Sec. 3.7 ranges; each rule in shapes/DERIVATION.md 6):
//   gamma <  oblate_gamma_min                                  -> spherical
//   beta  >= prolate_beta_min and gamma >= prolate_gamma_min    -> prolate
//   |end_skewness| >= egg_skewness_min,
//       beta >= egg_beta_min and gamma >= egg_gamma_min         -> egg-shaped
//   beta  >= prolate_beta_min                                   -> prolate
//   gamma >= flattened_gamma_min                                -> flattened
//   ridge >= ridge_min                                          -> top-shaped
//   otherwise                                                   -> oblate
struct ShapeClassifierParams {
  double oblate_gamma_min = 0.2;     // paper: spheres gamma <~ 0.2, oblate/top-shaped 0.2..0.4
  double flattened_gamma_min = 0.4;  // paper: flattened 0.4 <~ gamma <~ 0.6
  double prolate_beta_min = 0.4;     // paper: prolate 0.4 <~ beta <~ 0.7, others beta <~ 0.4
  double prolate_gamma_min = 0.5;    // paper: prolate 0.5 <~ gamma <~ 0.8
  double egg_beta_min = 0.1;         // paper: egg-shaped 0.1 <~ beta <~ 0.5
  double egg_gamma_min = 0.3;        // paper: egg-shaped 0.3 <~ gamma <~ 0.6
  double egg_skewness_min = 0.1;     // |skewness| of volume along a; a 2:1 two-half egg has 0.18
  double ridge_min = 0.15;           // equatorial envelope over mid-latitude envelope, minus 1
  double ridge_equator_half_width_deg = 15.0;  // equatorial band |lat| < this (normalised latitude)
  double ridge_mid_lat_lo_deg = 30.0;          // mid-latitude band lo <= |lat| <= hi
  double ridge_mid_lat_hi_deg = 60.0;
  int ridge_n_sectors = 8;           // longitude sectors; envelope = mean over sectors of the max
};

// The numbers behind a classification.
struct ShapeFeatures {
  double beta = 0.0;
  double gamma = 0.0;
  double ridge = 0.0;         // 0 for an ellipsoid; > 0 where the equator sticks out
  double end_skewness = 0.0;  // third standardised moment of volume along the a axis (sign arbitrary)
};

// Throws cairn::Error on empty or mismatched input or invalid params.
// Particle weights are their volumes r^3 (uniform particle density); point particles
// (r = 0) weigh nothing for the skewness but still mark the envelope.
ShapeFeatures shape_features(const InertiaEllipsoid& e, std::span<const Vec3> position_m,
                             std::span<const double> radius_m, const ShapeClassifierParams& params = {});

ShapeClass classify_features(const ShapeFeatures& f, const ShapeClassifierParams& params = {});

ShapeClass classify_shape(const InertiaEllipsoid& e, std::span<const Vec3> position_m,
                          std::span<const double> radius_m, const ShapeClassifierParams& params);

}  // namespace cairn
