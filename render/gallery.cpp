#include "render/gallery.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "core/error.hpp"
#include "core/formats.hpp"
#include "render/image.hpp"

namespace cairn::render {

namespace fs = std::filesystem;

namespace {

std::string fixed(double x, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, x);
  return buf;
}

}  // namespace

std::string gallery_caption(const AggregateRecord& a) {
  std::string c = "aggregate " + std::to_string(a.aggregate_id) + " (" + std::to_string(a.spin.n_particles) +
                  " particles): " + (a.shape_class.empty() ? std::string("unclassified") : a.shape_class) +
                  ", β = " + fixed(a.beta, 2) + ", γ = " + fixed(a.gamma, 2) + ", P = ";
  c += std::isfinite(a.spin.period_s) ? format_number(a.spin.period_s / 3600.0, 3) + " h" : std::string("none");
  c += ", φ_min = ";
  c += a.phi_min_deg ? fixed(*a.phi_min_deg, 1) + "°" : std::string("none");
  return c;
}

std::vector<GalleryEntry> render_gallery(const Snapshot& snapshot, const Catalogue& catalogue,
                                         const std::string& out_dir, const GalleryOptions& o) {
  if (o.size_px < 16 || o.size_px > 8192) throw Error("gallery: size_px must be 16 to 8192");
  if (snapshot.particles.id != catalogue.particle_id)
    throw Error("gallery: the catalogue was not computed from this snapshot (particle ids differ)");
  fs::create_directories(out_dir);
  const Particles p = inertial_particles(snapshot);
  std::vector<const AggregateRecord*> bodies;
  for (const AggregateRecord& a : catalogue.planetesimals) bodies.push_back(&a);
  std::sort(bodies.begin(), bodies.end(), [](const AggregateRecord* x, const AggregateRecord* y) {
    return x->aggregate_id < y->aggregate_id;   // ids are by decreasing mass
  });
  if (bodies.size() > o.n_largest) bodies.resize(o.n_largest);
  // Members of each aggregate from the catalogue, in particle-id order (as aggregates.hpp).
  std::vector<std::vector<std::uint32_t>> members(catalogue.aggregate_mass_kg.size());
  for (std::uint32_t i = 0; i < catalogue.particle_aggregate.size(); ++i) members[catalogue.particle_aggregate[i]].push_back(i);
  for (auto& m : members)
    std::sort(m.begin(), m.end(), [&](std::uint32_t a, std::uint32_t b) { return p.id[a] < p.id[b]; });

  std::vector<GalleryEntry> out;
  for (const AggregateRecord* a : bodies) {
    GalleryEntry e;
    e.aggregate_id = a->aggregate_id;
    e.n_particles = a->spin.n_particles;
    e.shape_class = a->shape_class;
    e.beta = a->beta;
    e.gamma = a->gamma;
    e.period_s = a->spin.period_s;
    e.phi_min_deg = a->phi_min_deg;
    e.caption = gallery_caption(*a);
    const std::vector<std::uint32_t>& m = members[a->aggregate_id];
    // One colour for the body (from its smallest particle id), as in the cloud pictures.
    Aggregates single;
    single.members = {m};
    single.aggregate_of.assign(p.size(), 0);
    single.mass_kg = {a->spin.mass_kg};
    for (const std::string view : {"equator", "pole"}) {
      ViewOptions v = o.view;
      v.view = view;
      v.colour_by = ColourBy::aggregate;
      v.aggregates.min_particles = 1;
      v.raster.width = v.raster.height = o.size_px;
      v.raster.supersample = std::max(v.raster.supersample, 3);
      v.half_width_m.reset();
      v.stamp = {view};
      const Camera cam = fit_camera(p, m, v);
      double cmin = 0, cmax = 1;
      const SphereSet spheres = make_spheres(p, m, v, &single, nullptr, cmin, cmax);
      Image image = render_spheres(spheres, cam, v.raster);
      decorate(image, cam, v, cmin, cmax);
      const std::string file = o.prefix + "_agg" + std::to_string(a->aggregate_id) + "_" + view + ".png";
      write_png((fs::path(out_dir) / file).string(), image);
      (view == std::string("equator") ? e.equator_png : e.pole_png) = file;
    }
    out.push_back(std::move(e));
  }
  return out;
}

std::vector<GalleryEntry> render_run_gallery(const std::string& run_dir, const std::string& out_dir,
                                             const GalleryOptions& options, const AnalysisParams& params) {
  const std::vector<std::string> files = list_snapshot_series(run_dir);
  if (files.empty()) throw FileError(run_dir, "", "no snapshots found for the gallery");
  const Snapshot snap = load_snapshot_any(files.back()).snapshot;
  if (!snap.cloud || !(snap.cloud->mass_kg > 0.0) || !(snap.cloud->a_sun_m > 0.0))
    throw FileError(files.back(), "/cloud", "missing: the gallery needs the cloud mass and a_sun for the catalogue");
  const CloudReference cloud{snap.cloud->mass_kg, snap.cloud->a_sun_m, snap.cloud->angular_momentum_direction};
  return render_gallery(snap, analyze_snapshot(snap, cloud, params), out_dir, options);
}

std::string gallery_markdown(const std::vector<GalleryEntry>& entries, const std::string& dir) {
  if (entries.empty()) return "No planetesimal to draw.\n\n";
  const std::string prefix = dir.empty() ? "" : dir + "/";
  std::string md = "| equator | pole | body |\n|---|---|---|\n";
  for (const GalleryEntry& e : entries)
    md += "| ![equator view of aggregate " + std::to_string(e.aggregate_id) + "](" + prefix + e.equator_png +
          ") | ![pole view of aggregate " + std::to_string(e.aggregate_id) + "](" + prefix + e.pole_png + ") | " +
          e.caption + " |\n";
  return md + "\n";
}

}  // namespace cairn::render
