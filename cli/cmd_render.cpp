// `cairn render SNAPSHOT --out PNG | RUN_DIR --movie MP4 | RUN_DIR --xdmf | SNAPSHOT --gallery DIR
//  | --html REPORT_MD`: pictures of the particles (render/), a collapse movie, an XDMF
// file for ParaView/VisIt, the shape gallery and the HTML form of a report.
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "analysis/catalogue.hpp"
#include "cli/commands.hpp"
#include "cli/provenance.hpp"
#include "cli/option_checks.hpp"
#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/formats.hpp"
#include "core/units.hpp"
#include "render/gallery.hpp"
#include "render/html.hpp"
#include "render/movie.hpp"
#include "render/view.hpp"
#include "render/xdmf.hpp"

namespace cairn::cli {

namespace {

namespace fs = std::filesystem;

struct RenderArgs {
  std::string input;
  std::string out, movie, html, gallery;
  bool xdmf = false;
  std::string view = "z", projection = "orthographic", colour_by = "aggregate", column;
  double fov_deg = 30.0, fit_fraction = 1.0, half_width_km = 0.0, colour_min = 0.0, colour_max = 0.0;
  int width = 1600, height = 1200, aa = 2, fps = 5, frames_per_snapshot = 1, threads = 0;
  std::uint32_t aggregate = 0;
  std::size_t min_particles = 10, gallery_count = 6;
  int gallery_size = 480;
  double contact_tolerance = 1.0e-2;
  bool no_scale_bar = false;
  CLI::Option* aggregate_flag = nullptr;
  CLI::Option* half_width_flag = nullptr;
  CLI::Option* cmin_flag = nullptr;
  CLI::Option* cmax_flag = nullptr;
};

render::ViewOptions view_options(const RenderArgs& a) {
  render::ViewOptions v;
  v.view = a.view;
  if (a.projection == "orthographic" || a.projection == "ortho") v.projection = render::Projection::orthographic;
  else if (a.projection == "perspective") v.projection = render::Projection::perspective;
  else throw Error("--projection: expected orthographic or perspective, got '" + a.projection + "'");
  v.fov_deg = a.fov_deg;
  if (*a.aggregate_flag) v.aggregate = a.aggregate;
  v.colour_by = render::parse_colour_by(a.colour_by);
  v.column = a.column;
  if (*a.cmin_flag) v.colour_min = a.colour_min;
  if (*a.cmax_flag) v.colour_max = a.colour_max;
  if (*a.half_width_flag) v.half_width_m = a.half_width_km * 1000.0;
  v.fit_mass_fraction = a.fit_fraction;
  v.scale_bar = !a.no_scale_bar;
  v.raster.width = a.width;
  v.raster.height = a.height;
  v.raster.supersample = a.aa;
  v.aggregates.min_particles = a.min_particles;
  v.aggregates.contact_tolerance = a.contact_tolerance;
  render::validate(v);
  return v;
}

Snapshot load(const std::string& file) {
  if (fs::is_directory(file))
    throw FileError(file, "", "is a folder: give one snapshot file (or use --movie / --xdmf for a run folder)");
  return load_snapshot_any(file).snapshot;
}

void run_gallery(const RenderArgs& a, const render::ViewOptions& v) {
  std::string file = a.input;
  if (fs::is_directory(file)) {   // a run folder: its last snapshot
    const std::vector<std::string> files = list_snapshot_series(file);
    if (files.empty()) throw FileError(file, "", "no snapshots found (expected snap_NNNNNN.h5)");
    file = files.back();
  }
  const Snapshot snap = load(file);
  const Particles p = inertial_particles(snap);
  CloudReference cloud;
  cloud.mass_kg = snap.cloud && snap.cloud->mass_kg > 0 ? snap.cloud->mass_kg : total_mass_kg(p);
  cloud.a_sun_m = snap.cloud && snap.cloud->a_sun_m > 0 ? snap.cloud->a_sun_m : units::AU_m;
  if (snap.cloud) cloud.reference_axis = snap.cloud->angular_momentum_direction;
  AnalysisParams params;
  params.aggregates = v.aggregates;
  const Catalogue c = analyze_snapshot(snap, cloud, params);
  render::GalleryOptions g;
  g.view = v;
  g.n_largest = a.gallery_count;
  g.size_px = a.gallery_size;
  const auto entries = render::render_gallery(snap, c, a.gallery, g);
  write_text_file_atomically((fs::path(a.gallery) / "gallery.md").string(), render::gallery_markdown(entries, "."));
  for (const auto& e : entries) std::cerr << e.equator_png << ", " << e.pole_png << ": " << e.caption << "\n";
  std::cerr << entries.size() << " bodies drawn in " << a.gallery << " (gallery.md lists them)\n";
}

void run_render(const RenderArgs& a) {
#ifdef _OPENMP
  if (a.threads > 0) omp_set_num_threads(a.threads);
#endif
  const int n_modes = !a.out.empty() + !a.movie.empty() + a.xdmf + !a.html.empty() + !a.gallery.empty();
  if (n_modes != 1) throw Error("render: give exactly one of --out PNG, --movie MP4, --xdmf, --gallery DIR, --html REPORT_MD");
  if (!a.html.empty()) {
    if (!a.input.empty()) throw Error("render --html REPORT_MD takes no other input (got '" + a.input + "')");
    std::cerr << "HTML report written to " << render::write_html_report(a.html) << "\n";
    return;
  }
  if (a.input.empty()) throw Error("render: give a SNAPSHOT or RUN_DIR");
  if (!fs::exists(a.input)) throw FileError(a.input, "", "no such file or folder");
  if (a.xdmf) {
    AggregateParams p;
    p.min_particles = a.min_particles;
    p.contact_tolerance = a.contact_tolerance;
    const render::XdmfResult r = render::write_xdmf(a.input, p, command_line());
    std::cerr << r.path << ": " << r.n_snapshots << " snapshots; aggregate ids from the catalogue for "
              << r.n_from_catalogue << ", from sidecar files in xdmf/ for " << r.n_from_sidecar << "\n";
    return;
  }
  const render::ViewOptions v = view_options(a);
  if (!a.movie.empty()) {
    render::MovieOptions m;
    m.view = v;
    m.fps = a.fps;
    m.frames_per_snapshot = a.frames_per_snapshot;
    const render::MovieResult r = render::write_movie(a.input, a.movie, m);
    std::cerr << a.movie << ": " << r.n_frames << " frames from " << r.n_snapshots << " snapshots\n";
    return;
  }
  if (!a.gallery.empty()) {
    run_gallery(a, v);
    return;
  }
  const Snapshot snap = load(a.input);
  render::write_png(a.out, render::render_snapshot(snap, v));
  std::cerr << "picture written to " << a.out << "\n";
}

}  // namespace

void add_render_command(CLI::App& app) {
  auto a = std::make_shared<RenderArgs>();
  auto* sub = app.add_subcommand(
      "render", R"help(Pictures of the particles: shaded spheres of a SNAPSHOT (--out PNG), a movie of a RUN_DIR
(--movie MP4, needs ffmpeg), an XDMF file for ParaView/VisIt (RUN_DIR --xdmf), the shape
gallery of the largest bodies (SNAPSHOT or RUN_DIR --gallery DIR), or report.html from a report.md
(--html REPORT_MD). Options: render/RENDER.md.)help");
  sub->add_option("input", a->input, "snapshot file (any supported format) or run folder");
  sub->add_option("--out,-o", a->out, "PNG to write (one snapshot)");
  sub->add_option("--movie", a->movie, "MP4 to write from every snapshot of RUN_DIR (fixed camera)");
  sub->add_flag("--xdmf", a->xdmf, "write RUN_DIR/snapshots.xmf pointing into the HDF5 snapshots");
  sub->add_option("--gallery", a->gallery, "folder for the equator and pole pictures of the largest bodies (of a RUN_DIR: its last snapshot)");
  sub->add_option("--gallery-count", a->gallery_count, "bodies in the gallery (default 6)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{1000}));
  sub->add_option("--gallery-size", a->gallery_size, "gallery picture size in pixels (default 480)")
      ->check(CLI::Range(16, 8192));
  sub->add_option("--html", a->html, "report.md to turn into report.html beside it");
  sub->add_option("--view", a->view,
                  "x, y, z, -x, -y, -z (the side the camera looks from), pole (from the spin angular "
                  "momentum), equator, or a,b,c (default z)");
  sub->add_option("--projection", a->projection, "orthographic (default) or perspective");
  sub->add_option("--fov-deg", a->fov_deg, "perspective: vertical field of view (default 30)");
  a->aggregate_flag = sub->add_option("--aggregate", a->aggregate,
                                      "draw only this aggregate (0 = most massive), centred and scaled to fit");
  sub->add_option("--colour-by,--color-by", a->colour_by, "aggregate (default), speed, spin or column");
  sub->add_option("--column", a->column,
                  "catalogue column for --colour-by column: mass_kg, n_particles, diameter_m, beta, gamma, "
                  "Omega, period_s, phi_min_deg, non_rigidity");
  a->cmin_flag = sub->add_option("--colour-min", a->colour_min, "lower end of the colour map (default: data)")
                     ->default_str("data");
  a->cmax_flag = sub->add_option("--colour-max", a->colour_max, "upper end of the colour map (default: data)")
                     ->default_str("data");
  a->half_width_flag = sub->add_option("--half-width-km", a->half_width_km,
                                       "half the visible width (default: fit the particles drawn)")
                           ->check(positive_finite())
                           ->default_str("fit");
  sub->add_option("--fit-fraction", a->fit_fraction,
                  "fit the sphere about the centre of mass holding this mass fraction (default 1)");
  sub->add_option("--width", a->width, "picture width in pixels (default 1600)")->check(CLI::Range(1, 16384));
  sub->add_option("--height", a->height, "picture height in pixels (default 1200)")->check(CLI::Range(1, 16384));
  sub->add_option("--aa", a->aa, "anti-aliasing: aa x aa samples per pixel, 1 to 4 (default 2)")->check(CLI::Range(1, 4));
  sub->add_flag("--no-scale-bar", a->no_scale_bar, "leave out the scale bar");
  sub->add_option("--min-particles", a->min_particles, "aggregates below this are drawn grey (default 10)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{1000000000}));
  sub->add_option("--contact-tolerance", a->contact_tolerance, "as for cairn analyze (default 0.01)")
      ->check(non_negative_finite());
  sub->add_option("--fps", a->fps, "movie frames per second (default 5)")->check(CLI::Range(1, 120));
  sub->add_option("--frames-per-snapshot", a->frames_per_snapshot, "movie frames per snapshot (default 1)")
      ->check(CLI::Range(1, 1000));
  sub->add_option("--threads,-j", a->threads, "OpenMP threads (the picture does not depend on it)");
  sub->callback([a] { run_render(*a); });
}

}  // namespace cairn::cli
