#include "render/view.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <sstream>

#include "analysis/spin.hpp"
#include "core/error.hpp"
#include "core/units.hpp"
#include "core/text.hpp"
#include "render/text.hpp"

namespace cairn::render {

ColourBy parse_colour_by(const std::string& text) {
  if (text == "aggregate") return ColourBy::aggregate;
  if (text == "speed") return ColourBy::speed;
  if (text == "spin") return ColourBy::spin;
  if (text == "column") return ColourBy::column;
  throw Error("--colour-by: expected aggregate, speed, spin or column, got '" + text + "'");
}

std::vector<std::string> catalogue_columns() {
  return {"mass_kg", "n_particles", "diameter_m", "beta", "gamma", "Omega", "period_s", "phi_min_deg",
          "non_rigidity"};
}

std::optional<double> catalogue_value(const AggregateRecord& a, const std::string& column) {
  if (column == "mass_kg") return a.spin.mass_kg;
  if (column == "n_particles") return static_cast<double>(a.spin.n_particles);
  if (column == "diameter_m") return a.diameter_m;
  if (column == "beta") return a.beta;
  if (column == "gamma") return a.gamma;
  if (column == "Omega") return a.Omega;
  if (column == "period_s") return std::isfinite(a.spin.period_s) ? std::optional<double>(a.spin.period_s) : std::nullopt;
  if (column == "phi_min_deg") return a.phi_min_deg;
  if (column == "non_rigidity") return a.spin.non_rigidity;
  std::string list;
  for (const std::string& c : catalogue_columns()) list += (list.empty() ? "" : ", ") + c;
  throw Error("--column: unknown catalogue column '" + column + "' (one of " + list + ")");
}

void validate(const ViewOptions& o) {
  if (!(o.fov_deg > 0.0 && o.fov_deg < 170.0)) throw Error("--fov-deg: must be in (0, 170)");
  if (!(o.fit_mass_fraction > 0.0 && o.fit_mass_fraction <= 1.0)) throw Error("--fit-fraction: must be in (0, 1]");
  if (!(o.margin > 0.0) || !std::isfinite(o.margin)) throw Error("margin must be positive");
  if (o.half_width_m && !(*o.half_width_m > 0.0 && std::isfinite(*o.half_width_m)))
    throw Error("--half-width-km: must be positive");
  if (o.colour_by == ColourBy::column) {
    if (o.column.empty()) throw Error("--colour-by column needs --column NAME");
    catalogue_value(AggregateRecord{}, o.column);  // throws for an unknown name
  }
  if (o.colour_min && o.colour_max && !(*o.colour_max > *o.colour_min))
    throw Error("--range: the maximum must exceed the minimum");
  validate(o.aggregates);
  Vec3 f, u;
  view_axes(o.view, Vec3::UnitZ(), Vec3::Zero(), f, u);  // throws for a bad view name
}

Vec3 spin_angular_momentum(const Particles& p, std::span<const std::uint32_t> members) {
  std::vector<std::uint32_t> all;
  if (members.empty()) {
    all.resize(p.size());
    std::iota(all.begin(), all.end(), 0u);
    members = all;
  }
  if (members.empty()) return Vec3::Zero();
  return rigid_spin(p, members).angular_momentum_kg_m2_s;
}

namespace {

// A unit vector perpendicular to a (unit) n, from the world axis least aligned with it.
Vec3 any_perpendicular(const Vec3& n) {
  Vec3 e = Vec3::UnitX();
  if (std::abs(n.y()) < std::abs(n.dot(e))) e = Vec3::UnitY();
  if (std::abs(n.z()) < std::abs(n.dot(e))) e = Vec3::UnitZ();
  return n.cross(e).normalized();
}

struct MassWeighted {
  double mass_kg;  // sum m_i
  Vec3 mean;       // sum m_i x_i / sum m_i
};

// The members' total mass and mass-weighted mean of x, summed in member order.
MassWeighted mass_weighted_mean(const Particles& p, std::span<const std::uint32_t> members,
                                const std::vector<Vec3>& x) {
  MassWeighted w{0.0, Vec3::Zero()};
  for (const std::uint32_t i : members) {
    w.mass_kg += p.mass_kg[i];
    w.mean += p.mass_kg[i] * x[i];
  }
  w.mean /= w.mass_kg;
  return w;
}

// A direction a,b,c (unit length), the --view option's last form.
Vec3 parse_direction(const std::string& text) {
  return parse_vec3(text, "--view", "x, y, z, -x, -y, -z, pole, equator or three finite numbers a,b,c not all zero")
      .normalized();
}

}  // namespace

void view_axes(const std::string& view, const Vec3& axis_in, const Vec3& long_axis, Vec3& forward, Vec3& up) {
  const Vec3 axis = axis_in.norm() > 0.0 ? Vec3(axis_in.normalized()) : Vec3(Vec3::UnitZ());
  if (view == "x" || view == "+x") { forward = -Vec3::UnitX(); up = Vec3::UnitZ(); return; }
  if (view == "-x") { forward = Vec3::UnitX(); up = Vec3::UnitZ(); return; }
  if (view == "y" || view == "+y") { forward = -Vec3::UnitY(); up = Vec3::UnitZ(); return; }
  if (view == "-y") { forward = Vec3::UnitY(); up = Vec3::UnitZ(); return; }
  if (view == "z" || view == "+z") { forward = -Vec3::UnitZ(); up = Vec3::UnitY(); return; }
  if (view == "-z") { forward = Vec3::UnitZ(); up = Vec3::UnitY(); return; }
  // The long axis with its component along the pole removed: lies in the equatorial plane.
  Vec3 across = long_axis - long_axis.dot(axis) * axis;
  across = across.norm() > 1e-9 * std::max(1.0, long_axis.norm()) ? Vec3(across.normalized()) : any_perpendicular(axis);
  if (view == "pole") {
    forward = -axis;                 // from the +L side
    up = across.cross(forward);      // so that right = forward x up = across: the long axis lies across
    up.normalize();
    return;
  }
  if (view == "equator") {
    forward = axis.cross(across).normalized();   // perpendicular to the pole and to the long axis
    up = axis;
    return;
  }
  const Vec3 from = parse_direction(view);
  forward = -from;
  Vec3 u = Vec3::UnitZ() - Vec3::UnitZ().dot(forward) * forward;
  if (u.norm() < 1e-6) u = Vec3::UnitY() - Vec3::UnitY().dot(forward) * forward;
  up = u.normalized();
}

Camera fit_camera(const Particles& p, std::span<const std::uint32_t> members, const ViewOptions& o) {
  std::vector<std::uint32_t> all;
  if (members.empty()) {
    all.resize(p.size());
    std::iota(all.begin(), all.end(), 0u);
    members = all;
  }
  if (members.empty()) throw Error("render: no particles to draw");
  const MassWeighted centre = mass_weighted_mean(p, members, p.position_m);
  const double m = centre.mass_kg;
  const Vec3 com = centre.mean;
  Vec3 axis = Vec3::Zero(), long_axis = Vec3::Zero();
  if (o.view == "pole" || o.view == "equator") {
    const RigidSpin spin = rigid_spin(p, members);
    axis = spin.angular_momentum_kg_m2_s;
    if (spin.principal_moments_kg_m2(2) - spin.principal_moments_kg_m2(0) >
        1e-6 * spin.principal_moments_kg_m2(2))
      long_axis = spin.principal_axes.col(0);   // smallest moment: the long axis
  }
  Camera cam;
  view_axes(o.view, axis, long_axis, cam.forward, cam.up);
  cam.target_m = com;
  cam.projection = o.projection;
  const double aspect = static_cast<double>(o.raster.width) / o.raster.height;
  double extent_m;
  if (o.half_width_m) {
    extent_m = *o.half_width_m;
    cam.half_height_m = extent_m / aspect;
  } else {
    // Radius about the COM holding fit_mass_fraction of the mass (reach |x - com| + r).
    std::vector<std::pair<double, double>> reach;
    reach.reserve(members.size());
    for (const std::uint32_t i : members) reach.emplace_back((p.position_m[i] - com).norm() + p.radius_m[i], p.mass_kg[i]);
    std::sort(reach.begin(), reach.end());
    double acc = 0.0;
    extent_m = reach.back().first;
    for (const auto& [r, mi] : reach) {
      acc += mi;
      if (acc >= o.fit_mass_fraction * m * (1.0 - 1e-12)) {
        extent_m = r;
        break;
      }
    }
    extent_m *= o.margin;
    cam.half_height_m = aspect >= 1.0 ? extent_m : extent_m / aspect;
  }
  if (o.projection == Projection::perspective) {
    // A sphere of radius R at distance D subtends asin(R/D): it fits the smaller field when
    // R/D = sin(fov_min/2); the target plane then shows D tan(fov/2).
    const double half_fov = 0.5 * o.fov_deg * units::pi / 180.0;
    const double half_min = aspect >= 1.0 ? half_fov : std::atan(std::tan(half_fov) * aspect);
    const double reach_m = o.half_width_m ? std::min(cam.half_height_m, cam.half_height_m * aspect) : extent_m;
    cam.distance_m = reach_m / std::sin(half_min);
    cam.half_height_m = cam.distance_m * std::tan(half_fov);
  }
  return cam;
}

SphereSet make_spheres(const Particles& p, std::span<const std::uint32_t> members, const ViewOptions& o,
                       const Aggregates* aggregates, const Catalogue* catalogue, double& cmin, double& cmax) {
  std::vector<std::uint32_t> all;
  if (members.empty()) {
    all.resize(p.size());
    std::iota(all.begin(), all.end(), 0u);
    members = all;
  }
  SphereSet s;
  s.centre_m.reserve(members.size());
  s.radius_m.reserve(members.size());
  for (const std::uint32_t i : members) {
    s.centre_m.push_back(p.position_m[i]);
    s.radius_m.push_back(p.radius_m[i]);
  }
  s.colour.assign(members.size(), kLooseGrey);
  cmin = 0.0;
  cmax = 1.0;
  if (o.colour_by == ColourBy::aggregate) {
    if (!aggregates) throw Error("render: colouring by aggregate needs the aggregates");
    std::vector<Colour> per_aggregate(aggregates->size(), kLooseGrey);
    for (std::size_t a = 0; a < aggregates->size(); ++a)
      if (aggregates->members[a].size() >= o.aggregates.min_particles)
        per_aggregate[a] = categorical(p.id[aggregates->members[a].front()]);  // smallest particle id
    for (std::size_t k = 0; k < members.size(); ++k) s.colour[k] = per_aggregate[aggregates->aggregate_of[members[k]]];
    return s;
  }
  std::vector<double> value(members.size(), std::numeric_limits<double>::quiet_NaN());
  if (o.colour_by == ColourBy::speed) {
    const Vec3 v = mass_weighted_mean(p, members, p.velocity_m_s).mean;  // centre-of-mass velocity
    for (std::size_t k = 0; k < members.size(); ++k) value[k] = (p.velocity_m_s[members[k]] - v).norm();
  } else if (o.colour_by == ColourBy::spin) {
    for (std::size_t k = 0; k < members.size(); ++k) value[k] = p.spin_rad_s[members[k]].norm();
  } else {
    if (!catalogue) throw Error("render: colouring by a catalogue column needs the catalogue");
    std::vector<double> per_aggregate(catalogue->aggregate_mass_kg.size(), std::numeric_limits<double>::quiet_NaN());
    for (const AggregateRecord& a : catalogue->planetesimals)
      if (const auto x = catalogue_value(a, o.column)) per_aggregate[a.aggregate_id] = *x;
    for (std::size_t k = 0; k < members.size(); ++k) value[k] = per_aggregate[catalogue->particle_aggregate[members[k]]];
  }
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const double x : value)
    if (std::isfinite(x)) lo = std::min(lo, x), hi = std::max(hi, x);
  if (!(hi >= lo)) lo = 0.0, hi = 1.0;
  if (o.colour_min) lo = *o.colour_min;
  if (o.colour_max) hi = *o.colour_max;
  if (!(hi > lo)) hi = lo + (lo == 0.0 ? 1.0 : std::abs(lo));
  cmin = lo;
  cmax = hi;
  for (std::size_t k = 0; k < members.size(); ++k)
    if (std::isfinite(value[k])) s.colour[k] = viridis((value[k] - lo) / (hi - lo));
  return s;
}

std::string format_number(double x, int significant) {
  if (!std::isfinite(x)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", significant, x);
  return buf;
}

void decorate(Image& image, const Camera& cam, const ViewOptions& o, double cmin, double cmax) {
  const int scale = std::max(1, static_cast<int>(std::lround(image.height / 320.0)));
  const int pad = 8 * scale;
  const Rgb white{235, 235, 235};
  if (o.scale_bar) {
    // A round length (1, 2 or 5 times a power of ten km) near a fifth of the width.
    const double pixel_m = 2.0 * cam.half_height_m / image.height;
    const double target_m = 0.2 * image.width * pixel_m;
    const double decade = std::pow(10.0, std::floor(std::log10(target_m)));
    double bar_m = decade;
    for (const double f : {2.0, 5.0, 10.0})
      if (f * decade <= target_m) bar_m = f * decade;
    const int bar_px = std::max(1, static_cast<int>(std::lround(bar_m / pixel_m)));
    const int y = image.height - pad - 2 * scale;
    fill_rect(image, pad - scale, y - scale, pad + bar_px + scale, y + 3 * scale, Rgb{0, 0, 0});
    fill_rect(image, pad, y, pad + bar_px, y + 2 * scale, white);
    const std::string label = format_number(bar_m / 1000.0, 6) + " km" +
                              (cam.projection == Projection::perspective ? " (at centre)" : "");
    draw_text(image, pad, y - text_height(scale) - 3 * scale, label, white, scale);
  }
  int line_y = pad;
  for (const std::string& line : o.stamp) {
    draw_text(image, pad, line_y, line, white, scale);
    line_y += text_height(scale) + 4 * scale;
  }
  if (o.colour_bar && o.colour_by != ColourBy::aggregate) {
    const int bar_w = std::min(image.width / 4, 256 * scale), bar_h = 4 * scale;
    const int x0 = image.width - pad - bar_w, y0 = image.height - pad - bar_h;
    fill_rect(image, x0 - scale, y0 - scale, x0 + bar_w + scale, y0 + bar_h + scale, Rgb{0, 0, 0});
    for (int x = 0; x < bar_w; ++x) {
      const Colour c = viridis(bar_w > 1 ? static_cast<double>(x) / (bar_w - 1) : 0.0);
      fill_rect(image, x0 + x, y0, x0 + x + 1, y0 + bar_h,
                Rgb{static_cast<std::uint8_t>(255 * c.r), static_cast<std::uint8_t>(255 * c.g),
                    static_cast<std::uint8_t>(255 * c.b)});
    }
    const std::string name = o.colour_by == ColourBy::speed ? "speed (m/s)"
                             : o.colour_by == ColourBy::spin ? "spin (rad/s)"
                                                             : o.column;
    const int ty = y0 - text_height(scale) - 3 * scale;
    draw_text(image, x0, ty, format_number(cmin, 3), white, scale);
    const std::string hi = format_number(cmax, 3);
    draw_text(image, x0 + bar_w - text_width(hi, scale), ty, hi, white, scale);
    draw_text(image, x0, ty - text_height(scale) - 3 * scale, name, white, scale);
  }
}

Image render_snapshot(const Snapshot& snapshot, const ViewOptions& o) {
  validate(o);
  const Particles p = inertial_particles(snapshot);
  if (p.empty()) throw Error("render: the snapshot holds no particles");
  std::optional<Aggregates> aggregates;
  std::optional<Catalogue> catalogue;
  if (o.colour_by == ColourBy::column) {
    CloudReference cloud;
    cloud.mass_kg = snapshot.cloud ? snapshot.cloud->mass_kg : total_mass_kg(p);
    cloud.a_sun_m = snapshot.cloud && snapshot.cloud->a_sun_m > 0 ? snapshot.cloud->a_sun_m : units::AU_m;
    if (!(cloud.mass_kg > 0.0)) cloud.mass_kg = total_mass_kg(p);
    AnalysisParams params;
    params.aggregates = o.aggregates;
    catalogue = analyze_snapshot(snapshot, cloud, params);
  } else if (o.colour_by == ColourBy::aggregate || o.aggregate) {
    aggregates = find_aggregates(p, o.aggregates);
  }
  std::vector<std::uint32_t> members;
  if (o.aggregate) {
    const std::size_t n_agg = catalogue ? catalogue->aggregate_mass_kg.size() : aggregates->size();
    if (*o.aggregate >= n_agg)
      throw Error("--aggregate: no aggregate " + std::to_string(*o.aggregate) + " (the snapshot has " +
                  std::to_string(n_agg) + ", numbered from 0 by decreasing mass)");
    if (catalogue) {
      for (std::uint32_t i = 0; i < catalogue->particle_aggregate.size(); ++i)
        if (catalogue->particle_aggregate[i] == *o.aggregate) members.push_back(i);
    } else {
      members = aggregates->members[*o.aggregate];
    }
  }
  const Camera cam = fit_camera(p, members, o);
  double cmin = 0, cmax = 1;
  const SphereSet spheres = make_spheres(p, members, o, aggregates ? &*aggregates : nullptr,
                                         catalogue ? &*catalogue : nullptr, cmin, cmax);
  Image image = render_spheres(spheres, cam, o.raster);
  decorate(image, cam, o, cmin, cmax);
  return image;
}

}  // namespace cairn::render
