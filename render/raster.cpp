#include "render/raster.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/error.hpp"

namespace cairn::render {

namespace {

constexpr std::uint32_t kNoSphere = std::numeric_limits<std::uint32_t>::max();
constexpr int kBandRows = 32;   // sample rows per band: the unit of parallel work, fixed

struct CameraSpace {
  double x, y, z, r;   // centre in camera coordinates (z along forward from the target plane), radius
};

// Sample-plane extent of a sphere, in sample units (column and row ranges, inclusive).
struct Box {
  int x0, x1, y0, y1;
};

}  // namespace

void validate(const Camera& c, const RasterSettings& s) {
  const double tol = 1e-9;
  if (!c.target_m.allFinite()) throw Error("camera: target is not finite");
  if (!(std::abs(c.forward.norm() - 1.0) < tol)) throw Error("camera: forward must be a unit vector");
  if (!(std::abs(c.up.norm() - 1.0) < tol)) throw Error("camera: up must be a unit vector");
  if (!(std::abs(c.forward.dot(c.up)) < 1e-9)) throw Error("camera: up must be perpendicular to forward");
  if (!(c.half_height_m > 0.0) || !std::isfinite(c.half_height_m))
    throw Error("camera: half height must be positive and finite");
  if (c.projection == Projection::perspective && !(c.distance_m > 0.0 && std::isfinite(c.distance_m)))
    throw Error("camera: a perspective camera needs a positive distance");
  if (s.width < 1 || s.height < 1 || s.width > 16384 || s.height > 16384)
    throw Error("render: picture size must be within 1..16384 pixels, got " + std::to_string(s.width) + "x" +
                std::to_string(s.height));
  if (s.supersample < 1 || s.supersample > 4)
    throw Error("render: supersample must be 1 to 4, got " + std::to_string(s.supersample));
}

Eigen::Vector2d project_to_pixels(const Vec3& point_m, const Camera& c, int width, int height) {
  const Vec3 q = point_m - c.target_m;
  double u = q.dot(c.right()), v = q.dot(c.up);
  if (c.projection == Projection::perspective) {
    const double depth = q.dot(c.forward) + c.distance_m;
    u *= c.distance_m / depth;
    v *= c.distance_m / depth;
  }
  const double pixel_m = 2.0 * c.half_height_m / height;
  return {0.5 * width + u / pixel_m, 0.5 * height - v / pixel_m};
}

namespace {

// The supersampled sample plane: W x H samples of sample_m each, and the projection.
struct SampleGrid {
  int W, H;
  double sample_m;  // plane size of one sample
  bool persp;
  double D;         // camera distance (perspective)
  // Sample (col, row) has its centre at u = (col + 0.5 - W/2) s, v = (H/2 - row - 0.5) s.
  double u_of(int col) const { return (col + 0.5 - 0.5 * W) * sample_m; }
  double v_of(int row) const { return (0.5 * H - row - 0.5) * sample_m; }
};

// Each sphere in camera coordinates, its sample box, and the bands of kBandRows rows
// listing the spheres whose box reaches into them.
struct Binned {
  std::vector<CameraSpace> cs;
  std::vector<Box> box;
  std::vector<std::vector<std::uint32_t>> band;
};

Binned bin_spheres(const SphereSet& spheres, const Camera& cam, const SampleGrid& g) {
  const std::size_t n = spheres.size();
  const int W = g.W, H = g.H;
  const double sample_m = g.sample_m, D = g.D;
  const Vec3 right = cam.right();
  Binned out;
  std::vector<CameraSpace>& cs = out.cs;
  std::vector<Box>& box = out.box;
  cs.resize(n);
  box.resize(n);
  out.band.resize((H + kBandRows - 1) / kBandRows);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 q = spheres.centre_m[i] - cam.target_m;
    const double r = spheres.radius_m[i];
    cs[i] = {q.dot(right), q.dot(cam.up), q.dot(cam.forward), r};
    if (!(r > 0.0) || !std::isfinite(r) || !q.allFinite()) continue;
    double u0, u1, v0, v1;  // extent in the target plane (m)
    if (!g.persp) {
      u0 = cs[i].x - r, u1 = cs[i].x + r, v0 = cs[i].y - r, v1 = cs[i].y + r;
    } else {
      const double ze = cs[i].z + D;  // depth from the eye
      if (ze <= r) continue;          // the eye is inside or in front of the sphere's nearest point: skip
      // The set of x/z over a sphere equals that over its projection on the xz-plane,
      // a disc: bounded by the tangents at angles atan2(x, z) +- asin(r / |(x, z)|).
      auto range = [&](double a, double& lo, double& hi) {
        const double theta = std::atan2(a, ze), alpha = std::asin(std::min(1.0, r / std::hypot(a, ze)));
        const double lim = 1.5;  // radians; beyond this the sphere fills the view edge
        lo = theta - alpha < -lim ? -1e300 : D * std::tan(theta - alpha);
        hi = theta + alpha > lim ? 1e300 : D * std::tan(theta + alpha);
      };
      range(cs[i].x, u0, u1);
      range(cs[i].y, v0, v1);
    }
    // Inverse of SampleGrid::u_of / v_of.
    const double c0 = std::floor(u0 / sample_m + 0.5 * W - 0.5), c1 = std::ceil(u1 / sample_m + 0.5 * W - 0.5);
    const double r0 = std::floor(0.5 * H - v1 / sample_m - 0.5), r1 = std::ceil(0.5 * H - v0 / sample_m - 0.5);
    if (c1 < 0 || r1 < 0 || c0 > W - 1 || r0 > H - 1) continue;
    box[i] = {static_cast<int>(std::max(0.0, c0)), static_cast<int>(std::min<double>(W - 1, c1)),
              static_cast<int>(std::max(0.0, r0)), static_cast<int>(std::min<double>(H - 1, r1))};
    for (int b = box[i].y0 / kBandRows; b <= box[i].y1 / kBandRows; ++b)
      out.band[b].push_back(static_cast<std::uint32_t>(i));
  }
  return out;
}

// Per sample: the nearest sphere (kNoSphere where none) and its ray depth.
struct DepthBuffer {
  std::vector<float> depth;
  std::vector<std::uint32_t> owner;
};

DepthBuffer depth_pass(Binned& bins, const SampleGrid& g) {
  const int W = g.W, H = g.H;
  const double D = g.D;
  const bool persp = g.persp;
  const std::vector<CameraSpace>& cs = bins.cs;
  const std::vector<Box>& box = bins.box;
  DepthBuffer buf{std::vector<float>(static_cast<std::size_t>(W) * H, std::numeric_limits<float>::infinity()),
                  std::vector<std::uint32_t>(static_cast<std::size_t>(W) * H, kNoSphere)};
  std::vector<float>& depth = buf.depth;
  std::vector<std::uint32_t>& owner = buf.owner;
  const int n_bands = static_cast<int>(bins.band.size());
#pragma omp parallel for schedule(dynamic, 1)
  for (int b = 0; b < n_bands; ++b) {
    const int row_lo = b * kBandRows, row_hi = std::min(H - 1, row_lo + kBandRows - 1);
    // Front to back (nearest point first, then index): hidden samples are rejected before
    // the square root. The order is a function of the scene, not of the threads.
    std::vector<std::uint32_t>& list = bins.band[b];
    std::sort(list.begin(), list.end(), [&](std::uint32_t a, std::uint32_t c) {
      const double fa = cs[a].z - cs[a].r, fc = cs[c].z - cs[c].r;
      return fa < fc || (fa == fc && a < c);
    });
    for (const std::uint32_t i : list) {
      const CameraSpace& c = cs[i];
      const double r2 = c.r * c.r;
      // Nearest possible depth along any ray (ortho: z - r; perspective: from the eye).
      const float front = static_cast<float>(persp ? std::sqrt(c.x * c.x + c.y * c.y + (c.z + D) * (c.z + D)) - c.r
                                                   : c.z - c.r);
      const int y0 = std::max(row_lo, box[i].y0), y1 = std::min(row_hi, box[i].y1);
      for (int row = y0; row <= y1; ++row) {
        const double v = g.v_of(row);
        std::size_t k = static_cast<std::size_t>(row) * W + box[i].x0;
        for (int col = box[i].x0; col <= box[i].x1; ++col, ++k) {
          if (front >= depth[k]) continue;   // this sphere cannot be nearer here
          const double u = g.u_of(col);
          double t;
          if (!persp) {
            // Ray (u, v, z) along +z meets the sphere at z = zc - sqrt(r^2 - du^2 - dv^2).
            const double du = u - c.x, dv = v - c.y;
            const double h = r2 - du * du - dv * dv;
            if (h < 0.0) continue;
            t = c.z - std::sqrt(h);
          } else {
            // Ray from the eye along d = (u, v, D)/|.|: t = d.p - sqrt((d.p)^2 - |p|^2 + r^2).
            const double inv = 1.0 / std::sqrt(u * u + v * v + D * D);
            const double dx = u * inv, dy = v * inv, dz = D * inv;
            const double pz = c.z + D;
            const double bdot = dx * c.x + dy * c.y + dz * pz;
            const double h = bdot * bdot - (c.x * c.x + c.y * c.y + pz * pz) + r2;
            if (h < 0.0) continue;
            t = bdot - std::sqrt(h);
          }
          const float tf = static_cast<float>(t);
          if (tf < depth[k]) {
            depth[k] = tf;
            owner[k] = i;
          }
        }
      }
    }
  }
  return buf;
}

// Shades every sample (Blinn-Phong), then averages each supersample block into a pixel.
Image shade(const SphereSet& spheres, const std::vector<CameraSpace>& cs, const DepthBuffer& buf,
            const SampleGrid& g, const RasterSettings& s) {
  const int W = g.W;
  const double D = g.D;
  const std::vector<float>& depth = buf.depth;
  const Vec3 light = Vec3(-0.45, 0.55, -0.70).normalized();   // camera coordinates: up-left, towards the viewer
  const Vec3 half_vec = (light + Vec3(0, 0, -1)).normalized();  // Blinn-Phong half vector (viewer at -z)
  Image out = make_image(s.width, s.height, s.background);
  const int ss = s.supersample;
  const float bg[3] = {static_cast<float>(s.background.r), static_cast<float>(s.background.g),
                       static_cast<float>(s.background.b)};
#pragma omp parallel for schedule(static)
  for (int py = 0; py < s.height; ++py) {
    for (int px = 0; px < s.width; ++px) {
      float acc[3] = {0, 0, 0};
      for (int sy = 0; sy < ss; ++sy) {
        const int row = py * ss + sy;
        const double v = g.v_of(row);
        for (int sx = 0; sx < ss; ++sx) {
          const int col = px * ss + sx;
          const std::size_t k = static_cast<std::size_t>(row) * W + col;
          const std::uint32_t i = buf.owner[k];
          if (i == kNoSphere) {
            for (int ch = 0; ch < 3; ++ch) acc[ch] += bg[ch];
            continue;
          }
          const double u = g.u_of(col);
          const CameraSpace& c = cs[i];
          Vec3 hit;
          if (!g.persp) {
            hit = Vec3(u, v, depth[k]);
          } else {
            const Vec3 d = Vec3(u, v, D).normalized();
            hit = Vec3(0, 0, -D) + static_cast<double>(depth[k]) * d;
          }
          Vec3 normal = (hit - Vec3(c.x, c.y, c.z)) / c.r;
          const double len = normal.norm();
          normal = len > 0 ? Vec3(normal / len) : Vec3(0, 0, -1);
          const double nl = std::max(0.0, normal.dot(light));
          const double nh = std::max(0.0, normal.dot(half_vec));
          const double lit = s.ambient + s.diffuse * nl;
          // (n.h)^shininess is below 1e-3 of the highlight away from it: skip the pow there.
          const double spec = nh > 0.8 ? s.specular * std::pow(nh, s.shininess) : 0.0;
          const Colour& base = spheres.colour[i];
          acc[0] += static_cast<float>(255.0 * std::min(1.0, base.r * lit + spec));
          acc[1] += static_cast<float>(255.0 * std::min(1.0, base.g * lit + spec));
          acc[2] += static_cast<float>(255.0 * std::min(1.0, base.b * lit + spec));
        }
      }
      const float inv = 1.0f / static_cast<float>(ss * ss);
      const std::size_t o = 3 * (static_cast<std::size_t>(py) * s.width + px);
      for (int ch = 0; ch < 3; ++ch)
        out.rgb[o + ch] = static_cast<std::uint8_t>(std::clamp(std::lround(acc[ch] * inv), 0L, 255L));
    }
  }
  return out;
}

}  // namespace

Image render_spheres(const SphereSet& spheres, const Camera& cam, const RasterSettings& s) {
  validate(cam, s);
  const std::size_t n = spheres.size();
  if (spheres.radius_m.size() != n || spheres.colour.size() != n)
    throw Error("render: sphere arrays have different lengths");
  if (n >= kNoSphere) throw Error("render: too many spheres");
  const int W = s.width * s.supersample, H = s.height * s.supersample;
  const SampleGrid g{W, H, 2.0 * cam.half_height_m / H, cam.projection == Projection::perspective, cam.distance_m};
  Binned bins = bin_spheres(spheres, cam, g);
  const DepthBuffer buf = depth_pass(bins, g);
  return shade(spheres, bins.cs, buf, g, s);
}

}  // namespace cairn::render
