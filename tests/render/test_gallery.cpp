// The shape gallery: the right number of pictures (equator and pole for each of the
// largest planetesimals), readable PNGs of the requested size, and captions whose
// numbers are the catalogue's.
#include <gtest/gtest.h>

#include <cmath>
#include <regex>

#include "core/error.hpp"
#include "render/gallery.hpp"
#include "render/image.hpp"
#include "render_testing.hpp"

namespace cairn::render {
namespace {

namespace fs = std::filesystem;

Catalogue catalogue_of(const Snapshot& s) {
  const CloudReference cloud{s.cloud->mass_kg, s.cloud->a_sun_m, Vec3::UnitZ()};
  return analyze_snapshot(s, cloud, AnalysisParams{});
}

TEST(Gallery, RendersTheLargestBodiesWithTheCataloguesNumbers) {
  const Snapshot s = testing::rods_snapshot();
  const Catalogue c = catalogue_of(s);
  ASSERT_EQ(c.planetesimals.size(), 3u);   // three rods of >= 10 spheres
  const fs::path dir = testing::fresh_dir("gallery");
  GalleryOptions o;
  o.n_largest = 2;
  o.size_px = 160;
  const std::vector<GalleryEntry> g = render_gallery(s, c, dir.string(), o);
  ASSERT_EQ(g.size(), 2u);
  std::size_t n_png = 0;
  for (const auto& e : fs::directory_iterator(dir)) n_png += e.path().extension() == ".png";
  EXPECT_EQ(n_png, 4u);
  const std::regex numbers(
      R"(aggregate (\d+) \((\d+) particles\): ([a-z-]+), β = ([0-9.]+), γ = ([0-9.]+), P = ([0-9.e+]+) h, φ_min = (none|[0-9.]+°))");
  for (std::size_t k = 0; k < g.size(); ++k) {
    const GalleryEntry& e = g[k];
    const AggregateRecord& a = c.planetesimals[k];   // by id = by decreasing mass
    EXPECT_EQ(e.aggregate_id, k);
    EXPECT_EQ(a.aggregate_id, k);
    for (const std::string& f : {e.equator_png, e.pole_png}) {
      const Image im = read_png((dir / f).string());
      EXPECT_EQ(im.width, 160);
      EXPECT_EQ(im.height, 160);
      EXPECT_NE(im.at(80, 80), ViewOptions{}.raster.background) << f << ": the body is centred";
    }
    std::smatch m;
    ASSERT_TRUE(std::regex_search(e.caption, m, numbers)) << e.caption;
    EXPECT_EQ(std::stoul(m[1]), a.aggregate_id);
    EXPECT_EQ(std::stoul(m[2]), a.spin.n_particles);
    EXPECT_EQ(m[3].str(), a.shape_class);
    EXPECT_NEAR(std::stod(m[4]), a.beta, 0.005 + 1e-12);     // 2 decimals
    EXPECT_NEAR(std::stod(m[5]), a.gamma, 0.005 + 1e-12);
    ASSERT_TRUE(std::isfinite(a.spin.period_s));
    EXPECT_NEAR(std::stod(m[6]) * 3600.0, a.spin.period_s, 0.005 * a.spin.period_s);   // 3 digits
    if (a.phi_min_deg) EXPECT_NEAR(std::stod(m[7]), *a.phi_min_deg, 0.05 + 1e-12);
    else EXPECT_EQ(m[7].str(), "none");
    EXPECT_EQ(e.beta, a.beta);
    EXPECT_EQ(e.period_s, a.spin.period_s);
  }
  // A rod is prolate: beta = 1 - b/a near 1.
  EXPECT_GT(c.planetesimals[0].beta, 0.5);
  EXPECT_EQ(c.planetesimals[0].shape_class, "prolate");
  // The Markdown lists every picture with its caption.
  const std::string md = gallery_markdown(g, "gallery");
  for (const GalleryEntry& e : g) {
    EXPECT_NE(md.find("(gallery/" + e.equator_png + ")"), std::string::npos);
    EXPECT_NE(md.find("(gallery/" + e.pole_png + ")"), std::string::npos);
    EXPECT_NE(md.find(e.caption), std::string::npos);
  }
}

TEST(Gallery, ASnapshotThatDoesNotMatchTheCatalogueIsAnError) {
  const Snapshot s = testing::rods_snapshot();
  const Catalogue c = catalogue_of(s);
  Snapshot other = s;
  other.particles.id[0] = 999;
  EXPECT_THROW(render_gallery(other, c, testing::fresh_dir("gallery_bad").string(), GalleryOptions{}), Error);
}

TEST(Gallery, ARunFolderUsesItsLastSnapshot) {
  const fs::path run = testing::fresh_dir("gallery_run");
  Snapshot early = testing::rods_snapshot(0.0);
  early.particles.position_m[0] += Vec3(1e5, 0, 0);   // first rod broken in the early snapshot
  write_snapshot((run / snapshot_file_name(0)).string(), early);
  Snapshot late = testing::rods_snapshot(500.0);
  late.step = 50;
  write_snapshot((run / snapshot_file_name(50)).string(), late);
  GalleryOptions o;
  o.n_largest = 10;
  o.size_px = 64;
  const auto g = render_run_gallery(run.string(), (run / "gallery").string(), o);
  ASSERT_EQ(g.size(), 3u);
  EXPECT_EQ(g[0].n_particles, 24u);   // the late snapshot's whole rod
  late.cloud.reset();
  write_snapshot((run / snapshot_file_name(50)).string(), late);
  EXPECT_THROW(render_run_gallery(run.string(), (run / "gallery").string(), o), FileError);
  EXPECT_THROW(render_run_gallery((run / "none").string(), (run / "gallery").string(), o), Error);
}

}  // namespace
}  // namespace cairn::render
