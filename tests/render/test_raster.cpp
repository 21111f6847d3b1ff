// The sphere rasteriser against closed forms: disc centres and radii in pixels,
// occlusion by depth, perspective sizes, anti-aliased edges, lighting direction,
// and a picture that does not depend on the thread count or the sphere order.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "core/error.hpp"
#include "render/raster.hpp"

namespace cairn::render {
namespace {

const Colour kRed{1, 0, 0}, kGreen{0, 1, 0};
constexpr double kPixelTolerance = 1.0;   // the acceptance bound: discs at the right pixels within 1 px

Camera top_camera(double half_height_m) {
  Camera c;
  c.forward = -Vec3::UnitZ();   // looking from +z: larger z is nearer
  c.up = Vec3::UnitY();
  c.half_height_m = half_height_m;
  return c;
}

bool is_background(Rgb c, Rgb bg) { return c == bg; }

// Extent along the row through (cx, cy) and along its column of pixels that are not background.
struct Extent {
  int left = -1, right = -1, top = -1, bottom = -1;
};
Extent extent_through(const Image& im, int cx, int cy, Rgb bg) {
  Extent e;
  for (int x = cx; x >= 0 && !is_background(im.at(x, cy), bg); --x) e.left = x;
  for (int x = cx; x < im.width && !is_background(im.at(x, cy), bg); ++x) e.right = x;
  for (int y = cy; y >= 0 && !is_background(im.at(cx, y), bg); --y) e.top = y;
  for (int y = cy; y < im.height && !is_background(im.at(cx, y), bg); ++y) e.bottom = y;
  return e;
}

TEST(Raster, TwoSpheresLandAtTheirPixelsWithTheirRadii) {
  RasterSettings s;
  s.width = 240;
  s.height = 200;
  s.supersample = 2;
  const Camera cam = top_camera(10.0);           // 0.1 m per pixel
  SphereSet spheres;
  spheres.centre_m = {Vec3(-4.0, 2.0, 0.0), Vec3(5.0, -3.0, 3.0)};
  spheres.radius_m = {2.0, 1.5};
  spheres.colour = {kRed, kGreen};
  const Image im = render_spheres(spheres, cam, s);
  const double pixel_m = 0.1;
  for (std::size_t i = 0; i < 2; ++i) {
    // Closed form: centre at (W/2 + x/p, H/2 - y/p), radius r/p pixels.
    const double cx = 120.0 + spheres.centre_m[i].x() / pixel_m, cy = 100.0 - spheres.centre_m[i].y() / pixel_m;
    const double r_px = spheres.radius_m[i] / pixel_m;
    const Eigen::Vector2d projected = project_to_pixels(spheres.centre_m[i], cam, s.width, s.height);
    EXPECT_NEAR(projected.x(), cx, 1e-9);
    EXPECT_NEAR(projected.y(), cy, 1e-9);
    const Extent e = extent_through(im, static_cast<int>(cx), static_cast<int>(cy), s.background);
    // Pixel k covers [k, k+1): the disc spans [cx - r, cx + r).
    EXPECT_NEAR(e.left, cx - r_px, kPixelTolerance) << "sphere " << i;
    EXPECT_NEAR(e.right + 1, cx + r_px, kPixelTolerance) << "sphere " << i;
    EXPECT_NEAR(e.top, cy - r_px, kPixelTolerance) << "sphere " << i;
    EXPECT_NEAR(e.bottom + 1, cy + r_px, kPixelTolerance) << "sphere " << i;
    const Rgb centre = im.at(static_cast<int>(cx), static_cast<int>(cy));
    if (i == 0) EXPECT_GT(centre.r, 4 * (centre.g + 1));
    else EXPECT_GT(centre.g, 4 * (centre.r + 1));
  }
  // Far from both: background.
  EXPECT_EQ(im.at(5, 5), s.background);
}

TEST(Raster, TheNearerSphereIsInFrontWhateverTheOrder) {
  RasterSettings s;
  s.width = s.height = 160;
  s.supersample = 1;
  const Camera cam = top_camera(8.0);   // 0.1 m per pixel
  SphereSet a;
  a.centre_m = {Vec3(0, 0, 0), Vec3(1.0, 0, 2.0)};   // the green one is nearer (z larger)
  a.radius_m = {3.0, 2.0};
  a.colour = {kRed, kGreen};
  SphereSet b;   // same spheres, reversed order
  b.centre_m = {a.centre_m[1], a.centre_m[0]};
  b.radius_m = {a.radius_m[1], a.radius_m[0]};
  b.colour = {a.colour[1], a.colour[0]};
  const Image ia = render_spheres(a, cam, s), ib = render_spheres(b, cam, s);
  EXPECT_EQ(ia.rgb, ib.rgb);
  // The red sphere's centre (80, 80) is covered by the nearer green one (x in [-1, 3] m).
  const Rgb at_red_centre = ia.at(80, 80);
  EXPECT_GT(at_red_centre.g, 4 * (at_red_centre.r + 1));
  // At x = -2 m only red is there.
  const Rgb left = ia.at(80 - 20, 80);
  EXPECT_GT(left.r, 4 * (left.g + 1));
  // Seen from the other side (-z), red is nearer and hides green's centre at x = 1 m.
  Camera below = cam;
  below.forward = Vec3::UnitZ();
  const Image ic = render_spheres(a, below, s);
  // Looking along +z with up = y, screen right = forward x up = -x: x = 1 m is 10 px left.
  const Rgb green_centre = ic.at(80 - 10, 80);
  EXPECT_GT(green_centre.r, 4 * (green_centre.g + 1));
}

TEST(Raster, PerspectiveDiscRadiusMatchesTheTangentCone) {
  RasterSettings s;
  s.width = s.height = 200;
  s.supersample = 2;
  Camera cam = top_camera(10.0);
  cam.projection = Projection::perspective;
  cam.distance_m = 40.0;   // eye at z = +40
  for (const double z : {0.0, 15.0}) {
    SphereSet one;
    one.centre_m = {Vec3(0, 0, z)};
    one.radius_m = {3.0};
    one.colour = {kRed};
    const Image im = render_spheres(one, cam, s);
    // Silhouette half-angle asin(r/d) seen from distance d; on the target plane at
    // distance D it has radius D tan(asin(r/d)).
    const double d = cam.distance_m - z;
    const double r_px = cam.distance_m * std::tan(std::asin(3.0 / d)) / 0.1;
    const Extent e = extent_through(im, 100, 100, s.background);
    EXPECT_NEAR(e.right + 1 - 100, r_px, kPixelTolerance) << "z = " << z;
    EXPECT_NEAR(100 - e.left, r_px, kPixelTolerance) << "z = " << z;
  }
  // An off-axis centre projects to D x / (distance from the eye).
  const Vec3 p(6.0, 0.0, 10.0);
  const Eigen::Vector2d px = project_to_pixels(p, cam, s.width, s.height);
  EXPECT_NEAR(px.x(), 100.0 + 40.0 * 6.0 / 30.0 / 0.1, 1e-9);
}

TEST(Raster, PerspectiveCoverageMatchesABruteForceRayTest) {
  // Off-axis spheres project to ellipses; the rasteriser's bounding boxes must not clip
  // them. Oracle: for every pixel centre, the ray from the eye through that point of the
  // target plane hits the sphere iff the line passes within r of its centre.
  RasterSettings s;
  s.width = 160;
  s.height = 120;
  s.supersample = 1;
  Camera cam;
  cam.target_m = Vec3(1.0, -2.0, 0.5);
  cam.forward = Vec3(0.3, -0.2, -1.0).normalized();
  cam.up = (Vec3::UnitY() - Vec3::UnitY().dot(cam.forward) * cam.forward).normalized();
  cam.half_height_m = 6.0;
  cam.projection = Projection::perspective;
  cam.distance_m = 12.0;   // wide angle: strong distortion at the edges
  const Vec3 eye = cam.target_m - cam.distance_m * cam.forward;
  const Vec3 right = cam.right();
  const double pixel_m = 2.0 * cam.half_height_m / s.height;
  for (const Vec3 offset : {Vec3(6.5, 4.0, 0.0), Vec3(-7.0, -3.5, 2.0), Vec3(0.5, 0.5, -3.0)}) {
    SphereSet one;
    one.centre_m = {cam.target_m + offset.x() * right + offset.y() * cam.up - offset.z() * cam.forward};
    one.radius_m = {1.7};
    one.colour = {kRed};
    const Image im = render_spheres(one, cam, s);
    int mismatches = 0, covered = 0;
    for (int j = 0; j < s.height; ++j)
      for (int i = 0; i < s.width; ++i) {
        const Vec3 on_plane = cam.target_m + (i + 0.5 - 0.5 * s.width) * pixel_m * right +
                              (0.5 * s.height - j - 0.5) * pixel_m * cam.up;
        const Vec3 dir = (on_plane - eye).normalized();
        const Vec3 to_centre = one.centre_m[0] - eye;
        const double along = to_centre.dot(dir);
        const bool hit = along > 0.0 && (to_centre - along * dir).norm() < one.radius_m[0];
        const bool drawn = im.at(i, j) != s.background;
        mismatches += hit != drawn;
        covered += hit;
      }
    EXPECT_GT(covered, 100) << offset.transpose();
    EXPECT_LE(mismatches, 2) << offset.transpose();   // only pixels whose centre is on the rim
  }
}

TEST(Raster, EdgesAreAntiAliasedAndTheLitSideIsBrighter) {
  RasterSettings s;
  s.width = s.height = 120;
  s.supersample = 4;
  SphereSet one;
  one.centre_m = {Vec3::Zero()};
  one.radius_m = {4.0};
  one.colour = {Colour{1, 1, 1}};
  const Image im = render_spheres(one, top_camera(6.0), s);
  int partial = 0;
  for (int x = 0; x < im.width; ++x) {
    const Rgb c = im.at(x, 60);
    const int v = c.r;
    if (v > s.background.r + 2 && c != im.at(60, 60) && x < 25) ++partial;
  }
  // Along the centre row, the left edge has at least one pixel blended with the background.
  EXPECT_GE(partial, 1);
  // The light comes from the upper left: that side is brighter than the lower right.
  const int upper_left = im.at(60 - 25, 60 - 25).r, lower_right = im.at(60 + 25, 60 + 25).r;
  EXPECT_GT(upper_left, lower_right + 40);
}

TEST(Raster, ThreadCountDoesNotChangeThePicture) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  SphereSet many;
  for (int i = 0; i < 20000; ++i) {
    many.centre_m.push_back(Vec3(u(rng), u(rng), u(rng)) * 100.0);
    many.radius_m.push_back(0.5 + 0.5 * (u(rng) + 1.0));
    many.colour.push_back(viridis(0.5 * (u(rng) + 1.0)));
  }
  RasterSettings s;
  s.width = 400;
  s.height = 300;
  for (const Projection proj : {Projection::orthographic, Projection::perspective}) {
    Camera cam = top_camera(110.0);
    cam.projection = proj;
    cam.distance_m = 400.0;
#ifdef _OPENMP
    omp_set_num_threads(1);
#endif
    const Image one = render_spheres(many, cam, s);
#ifdef _OPENMP
    omp_set_num_threads(2);
#endif
    const Image two = render_spheres(many, cam, s);
    EXPECT_EQ(encode_png(one), encode_png(two));
  }
}

TEST(Raster, BadCameraAndSettingsAreErrors) {
  SphereSet none;
  RasterSettings s;
  Camera c = top_camera(1.0);
  c.up = Vec3(0, 1, 1).normalized();
  EXPECT_THROW(render_spheres(none, c, s), Error);
  c = top_camera(1.0);
  c.projection = Projection::perspective;
  EXPECT_THROW(render_spheres(none, c, s), Error);
  s.supersample = 0;
  EXPECT_THROW(render_spheres(none, top_camera(1.0), s), Error);
}

}  // namespace
}  // namespace cairn::render
