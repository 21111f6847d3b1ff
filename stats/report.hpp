#pragma once
// `cairn report SUITE|RUN`: the paper's tables 2-5, one CSV per results figure and
// report.md from an analysed suite folder or one analysed run folder. What each file holds and the
// conventions chosen: stats/REPORT.md.
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "analysis/output_provenance.hpp"
#include "stats/statistics.hpp"

namespace cairn::stats {

// What the plotting step did. Built from a string, that string is the problem (why no
// picture was drawn); an empty problem means the pictures were drawn, by `drawn_by`.
struct PictureOutcome {
  PictureOutcome(std::string why_not = {}) : problem(std::move(why_not)) {}  // NOLINT: implicit on purpose
  std::string problem;   // empty: drawn
  std::string drawn_by;  // the interpreter that drew them and the ones tried before it (report.md says so)
};

struct ReportOptions {
  long long planetesimal_min_particles = 10;   // a planetesimal: >= this many particles (paper sec. 3.1)
  long long shape_min_particles = 50;          // shapes are counted from this size (paper sec. 3.7)
  std::vector<long long> mass_cuts_particles = {10, 30, 100, 300};
  double multiplicity_z = 1.0;                 // Wilson z for the MF/HMF bands
  double shape_z = 1.0;                        // Wilson z for shape frequencies (paper: 1 sigma)
  double standard_error_multiple = 3.0;        // tables 2-3 quote mean +- 3 SE
  int standard_error_ddof = kPaperTableDdof;   // tables 2-3: 0 as the paper (1: sample sd); printed in report.md
  std::string fig5_pool_suite = "1";           // Fig. 5 pools this suite's runs at f = 0.8 and 1.0
  double moving_average_sigma = 0.75;          // window D sigma <= D' <= D / sigma (Fig. 11)
  double tight_inclination_a_over_rhill = 0.1; // the second inclination CDF: a/R_Hill <= this
  double period_histogram_max_h = 30.0;        // period distributions: 0 .. this (Fig. 12)
  double period_histogram_bin_h = 2.0;
  std::string paper_tables_directory;          // data/paper; empty: no published column; a folder that does not exist: FileError
  std::string command_line;                    // the command, recorded in report.md and report/provenance.json
  // Writes the phi_min contour grids into the figures folder (cli passes shapes'
  // writers); empty: the grids are left out and report.md says so.
  std::function<void(const std::string& figures_directory)> write_phi_grids;
  // Draws the PNGs from the figure CSVs; returns who drew them, or the problem (report.md
  // says which). Empty function: no pictures.
  std::function<PictureOutcome(const std::string& figures_directory)> make_pictures;
  // Draws the largest bodies of one run (equator and pole) into out_directory and returns a
  // Markdown block naming the pictures as relative_directory/FILE, with their captions (cli
  // passes render's gallery). Empty function: the report says there is no gallery.
  std::function<std::string(const std::string& run_directory, const std::string& out_directory,
                            const std::string& relative_directory)>
      make_gallery;
};

struct ReportSummary {
  bool single_run = false;                     // the folder was one run folder (is_single_run_folder)
  std::size_t n_runs = 0;                      // run folders found
  std::size_t n_analysed = 0;                  // with a complete catalogue
  std::string report_path;                     // SUITE/report/report.md
  std::vector<std::string> files;              // every file written, relative to SUITE/report (but provenance.json)
  OutputProvenance provenance;                 // what report/provenance.json records besides the file list
};

// True for one run's folder (RUN/scene.toml or RUN/catalogue/, and no RUN/runs/): the report
// of RUN covers that run alone (n_runs = 1 in every table) and goes to RUN/report/.
bool is_single_run_folder(const std::string& directory);

// The report of a suite folder (every SUITE/runs/NAME) or of one run folder. Writes
// report.md last, then report/provenance.json listing every file (the command line of
// ReportOptions, the cairn version and commit). Throws cairn::FileError for unreadable or
// malformed inputs (naming file, column, row) and cairn::Error when no run is analysed.
ReportSummary write_report(const std::string& suite_directory, const ReportOptions& options);

}  // namespace cairn::stats
