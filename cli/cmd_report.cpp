// `cairn report SUITE`: tables 2-5, figure data, pictures and report.md from an
// analysed suite folder (stats/report.hpp; file list in stats/REPORT.md).
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include "cli/commands.hpp"
#include "core/error.hpp"
#include "render/gallery.hpp"
#include "render/html.hpp"
#include "shapes/shapes.hpp"
#include "stats/report.hpp"
#include "suite/process.hpp"

namespace cairn::cli {

namespace {

namespace fs = std::filesystem;

struct ReportCommandOptions {
  std::string suite_directory;
  std::string python = "/usr/bin/python3";
  std::string plot_script;          // default: scripts/plot_figures.py shipped with Cairn
  std::string paper_tables;         // default: data/paper shipped with Cairn
  bool no_plots = false;
  bool no_gallery = false;
  std::size_t gallery_count = 3;    // bodies per run in the gallery
  bool no_html = false;
  int ddof = stats::kPaperTableDdof;  // tables 2-3: 0 as the paper, 1 for the sample sd
  int grid_points = 41;             // per axis of each phi_min contour grid
};

std::string last_line_of(const std::string& path) {
  std::ifstream in(path);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return last;
}

void write_phi_grids(const std::string& figures, int n) {
  // The paper's six panels: gamma grids at beta = 0.1, 0.3, 0.5 and beta grids at gamma = 0.1, 0.3, 0.5.
  for (const char* value : {"0.1", "0.3", "0.5"}) {
    const double v = std::stod(value);
    write_phi_grid_omega_gamma_csv((fs::path(figures) / ("phi_grid_omega_gamma_beta" + std::string(value) + ".csv")).string(),
                                   v, n, n);
    write_phi_grid_omega_beta_csv((fs::path(figures) / ("phi_grid_omega_beta_gamma" + std::string(value) + ".csv")).string(),
                                  v, n, n);
  }
}

std::string make_pictures(const ReportCommandOptions& o, const std::string& figures) {
  if (o.no_plots) return "--no-plots was given";
  if (!fs::exists(o.python)) return o.python + " not found (install Debian's python3-matplotlib, or give --python)";
  const std::string script = o.plot_script.empty() ? suite::find_cairn_resource("scripts/plot_figures.py") : o.plot_script;
  if (script.empty() || !fs::exists(script)) return "scripts/plot_figures.py not found (give --plot-script)";
  const std::string log = (fs::path(figures).parent_path() / "plot_log.txt").string();
  std::error_code ec;
  fs::remove(log, ec);
  const auto r = suite::run_process({o.python, script, figures}, log, {"MPLBACKEND=Agg"});
  if (!r.started) return r.error;
  if (r.exit_code != 0)
    return "plot_figures.py failed (exit " + std::to_string(r.exit_code) + "): " + last_line_of(log) +
           " (log: report/plot_log.txt)";
  return "";
}

}  // namespace

void add_report_command(CLI::App& app) {
  auto o = std::make_shared<ReportCommandOptions>();
  auto* sub = app.add_subcommand(
      "report",
      "Write SUITE/report/: the paper's tables 2-5 (CSV and Markdown beside the published values),\n"
      "one CSV per results figure, the pictures (matplotlib) and report.md, from each run's\n"
      "scene.toml and catalogue/.");
  sub->add_option("SUITE", o->suite_directory, "suite folder with runs/NAME/scene.toml and runs/NAME/catalogue/")
      ->required();
  sub->add_option("--python", o->python, "Python with matplotlib for the pictures")->capture_default_str();
  sub->add_option("--plot-script", o->plot_script, "plotting script (default: scripts/plot_figures.py)");
  sub->add_option("--paper-tables", o->paper_tables, "folder of the published tables (default: data/paper)");
  sub->add_flag("--no-plots", o->no_plots, "write every CSV and report.md but no pictures");
  sub->add_flag("--no-gallery", o->no_gallery, "leave out the gallery of rendered bodies");
  sub->add_option("--gallery-count", o->gallery_count, "largest bodies per run in the gallery")
      ->capture_default_str()->check(CLI::Range(1, 100));
  sub->add_option("--ddof", o->ddof, "tables 2-3 standard errors: 0 (the paper's convention) or 1 (sample sd)")
      ->capture_default_str()->check(CLI::IsMember({0, 1}));
  sub->add_flag("--no-html", o->no_html, "write report.md only (no report.html beside it)");
  sub->callback([o] {
    if (!fs::is_directory(o->suite_directory)) throw Error(o->suite_directory + ": no such suite folder");
    stats::ReportOptions options;
    options.standard_error_ddof = o->ddof;
    options.paper_tables_directory = o->paper_tables.empty() ? suite::find_cairn_resource("data/paper") : o->paper_tables;
    const int n = o->grid_points;
    options.write_phi_grids = [n](const std::string& figures) { write_phi_grids(figures, n); };
    options.make_pictures = [o](const std::string& figures) { return make_pictures(*o, figures); };
    if (!o->no_gallery && !o->no_plots) {
      options.make_gallery = [o](const std::string& run, const std::string& out, const std::string& relative) {
        render::GalleryOptions g;
        g.n_largest = o->gallery_count;
        g.size_px = 320;
        try {
          return render::gallery_markdown(render::render_run_gallery(run, out, g), relative);
        } catch (const std::exception& e) {  // one run without a drawable body must not stop the report
          return std::string("No gallery for this run: ") + e.what() + "\n";
        }
      };
    }
    const auto summary = stats::write_report(o->suite_directory, options);
    if (!o->no_html) std::cout << "report: " << render::write_html_report(summary.report_path) << "\n";
    std::cout << "report: " << summary.n_analysed << " of " << summary.n_runs << " runs analysed; "
              << summary.files.size() << " files in " << (fs::path(o->suite_directory) / "report").string() << "\n";
    std::cout << "report: " << summary.report_path << "\n";
  });
}

}  // namespace cairn::cli
