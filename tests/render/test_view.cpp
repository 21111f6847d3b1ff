// From particles to a picture: aggregate colours that depend only on the body's
// identity (stable across runs, input orders and renumbering), view axes (pole =
// spin angular momentum), fitting, colour ranges, decorations.
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>

#include "core/error.hpp"
#include "render/colour.hpp"
#include "render/image.hpp"
#include "render/text.hpp"
#include "render/view.hpp"
#include "render_testing.hpp"

namespace cairn::render {
namespace {

// Colour of each particle by id.
std::map<std::uint64_t, std::array<float, 3>> colour_by_id(const Particles& p, const ViewOptions& o) {
  const Aggregates agg = find_aggregates(p, o.aggregates);
  double lo = 0, hi = 0;
  const SphereSet s = make_spheres(p, {}, o, &agg, nullptr, lo, hi);
  std::map<std::uint64_t, std::array<float, 3>> out;
  for (std::size_t i = 0; i < p.size(); ++i) out[p.id[i]] = {s.colour[i].r, s.colour[i].g, s.colour[i].b};
  return out;
}

Particles permuted(const Particles& p, std::uint64_t seed) {
  std::vector<std::size_t> order(p.size());
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), std::mt19937_64(seed));
  Particles q;
  for (const std::size_t i : order)
    q.push_back(p.id[i], p.mass_kg[i], p.radius_m[i], p.position_m[i], p.velocity_m_s[i], p.spin_rad_s[i]);
  return q;
}

TEST(View, CategoricalColourIsAFixedFunctionOfTheKey) {
  // Pinned values: a change in the mix or the HSV conversion (or any per-process
  // hashing) would change every published picture's colours.
  // Independent values: Python's colorsys.hsv_to_rgb of the SplitMix64 mix (RENDER.md).
  const Colour c = categorical(1);
  EXPECT_NEAR(c.r, 0.307983545, 1e-6);
  EXPECT_NEAR(c.g, 0.694422848, 1e-6);
  EXPECT_NEAR(c.b, 0.951372549, 1e-6);
  const Colour big = categorical(123456789);
  EXPECT_NEAR(big.r, 0.894901961, 1e-6);
  EXPECT_NEAR(big.g, 0.769010212, 1e-6);
  EXPECT_NEAR(big.b, 0.257766859, 1e-6);
  const Colour d = categorical(2);
  EXPECT_GT(std::abs(c.r - d.r) + std::abs(c.g - d.g) + std::abs(c.b - d.b), 0.05f);
  // Saturated and bright enough to stand out from the loose-particle grey.
  for (std::uint64_t key = 1; key < 200; ++key) {
    const Colour k = categorical(key);
    const float mx = std::max({k.r, k.g, k.b}), mn = std::min({k.r, k.g, k.b});
    EXPECT_GE(mx, 0.79f);
    EXPECT_GE(mx - mn, 0.40f * mx);
  }
  // Endpoints of viridis are matplotlib's.
  EXPECT_NEAR(viridis(0.0).r, 0.267004f, 1e-6);
  EXPECT_NEAR(viridis(1.0).g, 0.906157f, 1e-6);
  EXPECT_NEAR(viridis(2.0).g, 0.906157f, 1e-6);
}

TEST(View, AggregateColoursAreStableAcrossRunsOrdersAndRenumbering) {
  const Snapshot s = testing::rods_snapshot();
  ViewOptions o;
  const auto base = colour_by_id(s.particles, o);
  // Same particles in another order: same colour per particle.
  EXPECT_EQ(colour_by_id(permuted(s.particles, 3), o), base);
  // Each rod is one colour, distinct rods differ, loose particles are grey.
  EXPECT_EQ(base.at(1), base.at(24));
  EXPECT_EQ(base.at(25), base.at(40));
  EXPECT_NE(base.at(1), base.at(25));
  const auto grey = std::array<float, 3>{kLooseGrey.r, kLooseGrey.g, kLooseGrey.b};
  EXPECT_EQ(base.at(53), grey);
  // Add a bigger body: the aggregate numbering shifts (the new one is 0), but the
  // existing bodies keep their colours, which come from their smallest particle id.
  Particles more = s.particles;
  std::uint64_t id = 1000;
  testing::add_rod(more, Vec3(-200e3, 0, 0), Vec3::UnitX(), 40, 1000.0, Vec3::Zero(), id);
  const Aggregates agg = find_aggregates(more, o.aggregates);
  ASSERT_EQ(agg.members[0].size(), 40u);
  const auto shifted = colour_by_id(more, o);
  for (const auto& [pid, colour] : base) EXPECT_EQ(shifted.at(pid), colour) << "particle " << pid;
  // The colour of a rod is categorical(smallest id).
  const Colour expect = categorical(25);
  EXPECT_EQ(base.at(30), (std::array<float, 3>{expect.r, expect.g, expect.b}));
}

TEST(View, PoleLooksDownTheSpinAxisAndEquatorAcrossIt) {
  Vec3 f, u;
  const Vec3 axis = Vec3(1, 2, 2).normalized(), long_axis = Vec3(0, 1, -1).normalized();
  view_axes("pole", 3.0 * axis, long_axis, f, u);
  EXPECT_NEAR((f + axis).norm(), 0.0, 1e-12);       // from the +L side
  EXPECT_NEAR(f.dot(u), 0.0, 1e-12);
  // The long axis (here perpendicular to L) lies across the screen.
  EXPECT_NEAR(std::abs(f.cross(u).dot(long_axis)), 1.0, 1e-12);
  view_axes("equator", axis, long_axis, f, u);
  EXPECT_NEAR(f.dot(axis), 0.0, 1e-12);
  EXPECT_NEAR(f.dot(long_axis), 0.0, 1e-12);
  EXPECT_NEAR((u - axis).norm(), 0.0, 1e-12);       // the pole points up
  view_axes("-x", axis, long_axis, f, u);
  EXPECT_EQ(f, Vec3::UnitX());
  view_axes("0,0,2", axis, long_axis, f, u);
  EXPECT_EQ(f, -Vec3::UnitZ());
  EXPECT_THROW(view_axes("sideways", axis, long_axis, f, u), Error);
  EXPECT_THROW(view_axes("1,0", axis, long_axis, f, u), Error);
}

TEST(View, SpinAngularMomentumOfARigidRodIsIOmega) {
  Particles p;
  std::uint64_t id = 1;
  const Vec3 w(0, 0, 1e-3);
  testing::add_rod(p, Vec3(5, 5, 5), Vec3::UnitX(), 10, 1.0, w, id);
  // L = sum m |d|^2 w (orbital about the COM) + sum 2/5 m r^2 w (particle spins).
  double expect = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i)
    expect += p.mass_kg[i] * ((p.position_m[i] - Vec3(5, 5, 5)).squaredNorm() + 0.4 * p.radius_m[i] * p.radius_m[i]);
  const Vec3 L = spin_angular_momentum(p, {});
  EXPECT_NEAR(L.z(), expect * 1e-3, 1e-9 * expect * 1e-3);
  EXPECT_NEAR(L.head<2>().norm(), 0.0, 1e-9 * std::abs(L.z()));
}

TEST(View, AnAggregateIsCentredAndFitted) {
  const Snapshot s = testing::rods_snapshot();
  ViewOptions o;
  o.raster.width = 400;
  o.raster.height = 300;
  o.aggregate = 1;
  o.colour_by = ColourBy::aggregate;
  o.scale_bar = false;
  const Image im = render_snapshot(s, o);
  // The 16-sphere rod fills the picture to within the margin: ink touches a band near
  // the left or right edge and the middle pixel is drawn.
  EXPECT_NE(im.at(200, 150), o.raster.background);
  int left = im.width, right = -1, top = im.height, bottom = -1;
  for (int y = 0; y < im.height; ++y)
    for (int x = 0; x < im.width; ++x)
      if (im.at(x, y) != o.raster.background)
        left = std::min(left, x), right = std::max(right, x), top = std::min(top, y), bottom = std::max(bottom, y);
  // Fitted: the body's reach R times the margin is half the height (aspect > 1).
  const int span = std::max(right - left + 1, bottom - top + 1);
  EXPECT_GT(span, 0.6 * 2 * 150 / o.margin);
  EXPECT_LE(span, 2 * 150 + 2);
  o.aggregate = 99;
  EXPECT_THROW(render_snapshot(s, o), Error);
}

TEST(View, ColourByColumnUsesTheCatalogueAndLabelsTheRange) {
  const Snapshot s = testing::rods_snapshot();
  ViewOptions o;
  o.raster.width = 320;
  o.raster.height = 240;
  o.colour_by = ColourBy::column;
  o.column = "n_particles";
  const Image im = render_snapshot(s, o);
  EXPECT_EQ(im.width, 320);
  o.column = "no_such_column";
  EXPECT_THROW(render_snapshot(s, o), Error);
  // The range spans the planetesimals' values: 12 to 24 particles.
  o.column = "n_particles";
  AnalysisParams params;
  CloudReference cloud{s.cloud->mass_kg, s.cloud->a_sun_m, Vec3::UnitZ()};
  const Catalogue c = analyze_snapshot(s, cloud, params);
  double lo = 0, hi = 0;
  const SphereSet spheres = make_spheres(s.particles, {}, o, nullptr, &c, lo, hi);
  EXPECT_EQ(lo, 12.0);
  EXPECT_EQ(hi, 24.0);
  // The largest rod is at the top of the map, the smallest at the bottom.
  const Colour top = viridis(1.0), bottom = viridis(0.0);
  EXPECT_EQ(spheres.colour[0].g, top.g);
  EXPECT_EQ(spheres.colour[24 + 16].g, bottom.g);
}

TEST(Image, PngRoundTripAndBase64) {
  Image im = make_image(7, 5, Rgb{1, 2, 3});
  im.set(6, 4, Rgb{250, 128, 0});
  draw_text(im, 0, 0, "Hi", Rgb{255, 255, 255}, 1, false);
  const auto dir = testing::fresh_dir("png");
  write_png((dir / "a.png").string(), im);
  const Image back = read_png((dir / "a.png").string());
  EXPECT_EQ(back.width, 7);
  EXPECT_EQ(back.height, 5);
  EXPECT_EQ(back.rgb, im.rgb);
  EXPECT_EQ(encode_png(im), encode_png(back));   // same picture, same bytes
  EXPECT_THROW(read_png((dir / "missing.png").string()), FileError);
  EXPECT_EQ(base64({'M', 'a', 'n'}), "TWFu");
  EXPECT_EQ(base64({'M', 'a'}), "TWE=");
  EXPECT_EQ(base64({'M'}), "TQ==");
  EXPECT_EQ(base64({}), "");
}

TEST(Image, TextStaysInsideItsBox) {
  Image im = make_image(100, 30, Rgb{0, 0, 0});
  draw_text(im, 10, 10, "t = 3.5 d", Rgb{255, 255, 255}, 2, false);
  const int w = text_width("t = 3.5 d", 2), h = text_height(2);
  EXPECT_EQ(w, 9 * 12 - 2);
  int inked = 0;
  for (int y = 0; y < im.height; ++y)
    for (int x = 0; x < im.width; ++x)
      if (im.at(x, y).r) {
        ++inked;
        EXPECT_GE(x, 10);
        EXPECT_LT(x, 10 + w);
        EXPECT_GE(y, 10);
        EXPECT_LT(y, 10 + h);
      }
  EXPECT_GT(inked, 40);
}

}  // namespace
}  // namespace cairn::render
