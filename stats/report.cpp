#include "stats/report.hpp"

#include <filesystem>

#include "core/error.hpp"
#include "core/version.hpp"
#include "stats/report_sections.hpp"

namespace cairn::stats {

namespace {

using namespace report_detail;

// The report, in order: each section appends to report.md and writes its own files.
// A new table or figure is one more function here (declared in stats/report_sections.hpp).
// The largest bodies of every analysed run, from the equator and the pole, with their shape
// class, beta, gamma, period and phi_min (the paper's gallery of planetesimal shapes).
void write_gallery(ReportContext& c) {
  c.md += "\n## Gallery: the largest bodies of each run\n\n";
  if (!c.o.make_gallery) {
    c.md += "No gallery: this build draws no pictures of bodies.\n";
    return;
  }
  c.md += "Each body from its equator (left) and its pole (right: down the spin axis); shape class, "
          "β, γ, rotation period and φ_min from the run's final catalogue.\n\n";
  for (const RunData* run : c.runs) {
    const std::string relative = "gallery/" + run->name;
    const std::filesystem::path out = c.report_dir / relative;
    std::filesystem::create_directories(out);
    const std::string block = c.o.make_gallery(run->directory, out.string(), relative);
    c.md += "### " + run->name + "\n\n" + (block.empty() ? "No planetesimal in the final snapshot.\n" : block) + "\n";
    for (const auto& entry : std::filesystem::directory_iterator(out))
      if (entry.is_regular_file()) c.files.push_back(relative + "/" + entry.path().filename().string());
  }
}

using Section = void (*)(ReportContext&);
constexpr Section report_sections[] = {
    write_title,
    write_caveat,                // stats/report_comparability.cpp
    write_resolution,
    write_table2_planetesimals,
    write_table3_binaries,
    write_table4_shapes,
    write_table5_orbit_classes,
    write_convergence,           // stats/report_convergence.cpp
    write_fig_growth_largest,
    write_fig_size_distribution,
    write_fig_mf_hmf_per_f,
    write_fig_mf_hmf_per_mass_cut,
    write_fig_accretion_vs_mass_ratio,
    write_fig_orbits_vs_a_over_rhill,
    write_fig_radius_ratio_cdf,
    write_fig_inclination_cdf,
    write_fig_period_vs_accretion_largest,
    write_fig_spin_vs_diameter,
    write_fig_period_distribution,
    write_fig_shape_frequency_per_f,
    write_fig_shape_frequency_per_contact,
    write_fig_beta_gamma_by_shape,
    write_fig_phi_contours,
    write_runs_csv,
    write_figures_and_pictures,  // after every figure section: draws and lists them
    write_headline_numbers,
    write_gallery,
    write_runs_markdown,
};

}  // namespace

namespace report_detail {

std::string provenance_sentence(const std::string& command_line) {
  const std::string by = command_line.empty() ? std::string("a library call (stats::write_report)")
                                              : "`" + command_line + "`";
  return "Written by " + by + " with " + version_line() + "; `provenance.json` lists every file of this folder.\n\n";
}

std::vector<RunData> load_report_runs(const std::string& directory, bool single_run) {
  if (!single_run) return load_suite_runs(directory);
  std::error_code ec;
  const auto canonical = std::filesystem::weakly_canonical(std::filesystem::absolute(directory), ec);
  RunData run = load_run(ec ? directory : canonical.string());  // "runs/x/" and "." still name the run
  if (!run.analysed)
    throw Error(directory + ": " + run.problem + "; run `cairn analyze " + directory +
                "` first (a run folder needs scene.toml and catalogue/ with aggregates.csv, systems.csv, "
                "binaries.csv)");
  std::vector<RunData> runs;
  runs.push_back(std::move(run));
  return runs;
}

}  // namespace report_detail

bool is_single_run_folder(const std::string& directory) {
  namespace fs = std::filesystem;
  const fs::path d(directory);
  std::error_code ec;
  if (fs::is_directory(d / "runs", ec)) return false;
  return fs::exists(d / "scene.toml", ec) || fs::is_directory(d / "catalogue", ec);
}

ReportSummary write_report(const std::string& suite_directory, const ReportOptions& options) {
  ReportContext context(suite_directory, options);
  for (Section section : report_sections) section(context);
  context.text("report.md", context.md);
  const OutputProvenance provenance{options.command_line, suite_directory};
  write_output_provenance(context.report_dir.string(), provenance, context.files);
  ReportSummary summary;
  summary.provenance = provenance;
  summary.single_run = context.single_run;
  summary.n_runs = context.all_runs.size();
  summary.n_analysed = context.runs.size();
  summary.report_path = (context.report_dir / "report.md").string();
  summary.files = context.files;
  return summary;
}

}  // namespace cairn::stats
