// `cairn report SUITE|RUN`: tables 2-5, figure data, pictures and report.md from an
// analysed suite folder or one run folder (stats/report.hpp; file list in stats/REPORT.md).
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "analysis/output_provenance.hpp"
#include "cli/commands.hpp"
#include "cli/provenance.hpp"
#include "core/error.hpp"
#include "core/folder_lock.hpp"
#include "core/version.hpp"
#include "render/gallery.hpp"
#include "render/html.hpp"
#include "shapes/shapes.hpp"
#include "stats/report.hpp"
#include "suite/process.hpp"

namespace cairn::cli {

namespace {

namespace fs = std::filesystem;

// The interpreter tried when the configured one cannot draw (Debian's, with python3-matplotlib).
constexpr const char* kSystemPython = "/usr/bin/python3";

struct ReportCommandOptions {
  std::string suite_directory;
  std::string python;               // --python: exactly this interpreter; empty: the configured one, then kSystemPython
  std::string plot_script;          // default: scripts/plot_figures.py shipped with Cairn
  std::string paper_tables;         // default: data/paper shipped with Cairn
  bool no_plots = false;
  bool no_gallery = false;
  std::size_t gallery_count = 3;    // bodies per run in the gallery
  bool no_html = false;
  int ddof = stats::kPaperTableDdof;  // tables 2-3: 0 as the paper, 1 for the sample sd
  int grid_points = 41;             // per axis of each phi_min contour grid
};

// The last non-empty line the log gained after `offset` bytes ("" when none).
std::string last_line_after(const std::string& path, std::uintmax_t offset) {
  std::ifstream in(path);
  in.seekg(static_cast<std::streamoff>(offset));
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return last;
}

std::uintmax_t size_of(const std::string& path) {
  std::error_code ec;
  const auto n = fs::file_size(path, ec);
  return ec ? 0 : n;
}

// `name` looked up in $PATH as a shell would (the first executable regular file); "" when none.
std::string find_on_path(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    if (dir.empty()) continue;
    const fs::path candidate = fs::path(dir) / name;
    std::error_code ec;
    if (fs::is_regular_file(candidate, ec) && ::access(candidate.c_str(), X_OK) == 0) return candidate.string();
  }
  return "";
}

// An interpreter to try: how the user configured it (for report.md) and its path ("" when absent).
struct PythonCandidate {
  std::string how;   // "--python", "$CAIRN_PYTHON", "python3 on PATH", kSystemPython
  std::string path;
};

// --python given: exactly that one. Otherwise the configured interpreter ($CAIRN_PYTHON, else
// the python3 first on PATH), then kSystemPython when it is another file.
std::vector<PythonCandidate> python_candidates(const ReportCommandOptions& o) {
  if (!o.python.empty()) return {{"--python", o.python}};
  std::vector<PythonCandidate> out;
  const char* env = std::getenv("CAIRN_PYTHON");
  if (env && *env)
    out.push_back({"$CAIRN_PYTHON", env});
  else
    out.push_back({"python3 on PATH", find_on_path("python3")});
  std::error_code ec;  // equivalent() is false when either file is absent
  const bool same = !out[0].path.empty() && fs::equivalent(out[0].path, kSystemPython, ec);
  if (!same) out.push_back({kSystemPython, kSystemPython});
  return out;
}

std::string join(const std::vector<std::string>& parts, const std::string& separator) {
  std::string out;
  for (std::size_t i = 0; i < parts.size(); ++i) out += (i ? separator : "") + parts[i];
  return out;
}

std::string describe(const PythonCandidate& c) {
  if (c.how == c.path) return "`" + c.path + "`";
  return c.how + " (`" + (c.path.empty() ? std::string("none") : c.path) + "`)";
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

// Tries each interpreter of python_candidates with `plot_figures.py --check` (matplotlib and
// numpy import) and draws with the first that passes; report.md names it, the ones before
// it and why they failed, or why none could. Every attempt's output goes to report/plot_log.txt.
stats::PictureOutcome make_pictures(const ReportCommandOptions& o, const std::string& figures) {
  if (o.no_plots) return stats::PictureOutcome("--no-plots was given");
  const std::string script = o.plot_script.empty() ? suite::find_cairn_resource("scripts/plot_figures.py") : o.plot_script;
  if (script.empty() || !fs::exists(script)) return stats::PictureOutcome("scripts/plot_figures.py not found (give --plot-script)");
  const std::string log = (fs::path(figures).parent_path() / "plot_log.txt").string();
  std::error_code ec;
  fs::remove(log, ec);
  const std::vector<std::string> environment = {"MPLBACKEND=Agg", "CAIRN_COMMAND_LINE=" + command_line(),
                                                "CAIRN_VERSION=" + version_line()};
  std::vector<std::string> rejected;  // "how (path): why", in the order tried
  for (const PythonCandidate& c : python_candidates(o)) {
    if (c.path.empty()) {
      rejected.push_back(c.how + ": none");
      continue;
    }
    if (!fs::exists(c.path)) {
      rejected.push_back(describe(c) + ": not found");
      continue;
    }
    const auto before = size_of(log);
    const auto check = suite::run_process({c.path, script, "--check"}, log, environment);
    const std::string said = last_line_after(log, before);
    if (!check.started || check.exit_code != 0) {
      rejected.push_back(describe(c) + ": " +
                         (check.started ? "`plot_figures.py --check` exited " + std::to_string(check.exit_code)
                                        : check.error) +
                         (said.empty() ? "" : ": " + said));
      continue;
    }
    const std::string tried = rejected.empty() ? "" : ". Tried before it: " + join(rejected, "; ");
    const auto at = size_of(log);
    const auto r = suite::run_process({c.path, script, figures}, log, environment);
    if (!r.started || r.exit_code != 0) {
      const std::string why = r.started ? "exit " + std::to_string(r.exit_code) : r.error;
      return stats::PictureOutcome("plot_figures.py failed under " + describe(c) + " (" + why +
                                   "): " + last_line_after(log, at) + " (log: report/plot_log.txt)" + tried);
    }
    stats::PictureOutcome drawn;
    drawn.drawn_by = describe(c) + " (" + said + ")" + tried;
    return drawn;
  }
  return stats::PictureOutcome("no Python could draw them: " + join(rejected, "; ") +
                               " (install Debian's python3-matplotlib, set $CAIRN_PYTHON or give --python; "
                               "log: report/plot_log.txt)");
}

}  // namespace

void add_report_command(CLI::App& app) {
  auto o = std::make_shared<ReportCommandOptions>();
  auto* sub = app.add_subcommand(
      "report", R"help(Write SUITE/report/: the paper's tables 2-5 (CSV and Markdown beside the published values),
one CSV per results figure, the pictures (matplotlib) and report.md, from each run's
scene.toml and catalogue/. Given one run folder (RUN/scene.toml, RUN/catalogue/), the same
report of that run alone in RUN/report/ (n_runs = 1). report/provenance.json lists every file
with this command, the cairn version and commit.)help");
  sub->add_option("SUITE", o->suite_directory,
                  "suite folder with runs/NAME/scene.toml and runs/NAME/catalogue/, or one run folder")
      ->required();
  sub->add_option("--python", o->python,
                  "Python with matplotlib and numpy for the pictures, used alone (default: $CAIRN_PYTHON, else the\n"
                  "python3 first on PATH; when it cannot draw, /usr/bin/python3; report.md names the one used)");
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
    if (!stats::is_single_run_folder(o->suite_directory) && !fs::is_directory(fs::path(o->suite_directory) / "runs"))
      throw FileError(o->suite_directory, "",
                      "neither a suite folder (no runs/) nor a run folder (no scene.toml or catalogue/)");
    // One writer per report folder (SUITE/report, where stats::write_report writes), held
    // until report.html and provenance.json are written too.
    const fs::path locked = fs::path(o->suite_directory) / "report";
    fs::create_directories(locked);
    const FolderLock lock(locked.string(), "cairn report " + o->suite_directory);
    stats::ReportOptions options;
    options.command_line = command_line();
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
    auto summary = stats::write_report(o->suite_directory, options);
    const fs::path report_dir = fs::path(summary.report_path).parent_path();
    if (!o->no_html) {
      std::cout << "report: " << render::write_html_report(summary.report_path) << "\n";
      summary.files.push_back("report.html");
    }
    if (fs::exists(report_dir / "plot_log.txt")) summary.files.push_back("plot_log.txt");
    // Again, now with the files written after report.md.
    write_output_provenance(report_dir.string(), summary.provenance, summary.files);
    if (summary.single_run)
      std::cout << "report: one run; ";
    else
      std::cout << "report: " << summary.n_analysed << " of " << summary.n_runs << " runs analysed; ";
    std::cout << summary.files.size() + 1 << " files in " << report_dir.string() << "\n";
    std::cout << "report: " << summary.report_path << "\n";
  });
}

}  // namespace cairn::cli
