#pragma once
// The paper's shape figure: the largest aggregates of a snapshot seen from the
// equator and from the pole, each captioned with its computed shape class, beta,
// gamma, spin period and phi_min (analysis/catalogue.hpp).
#include <optional>
#include <string>
#include <vector>

#include "analysis/catalogue.hpp"
#include "core/snapshot.hpp"
#include "render/view.hpp"

namespace cairn::render {

struct GalleryOptions {
  std::size_t n_largest = 6;          // at most this many planetesimals, largest first
  int size_px = 480;                  // each picture is size_px square
  std::string prefix = "gallery";     // file names: <prefix>_agg<ID>_{equator,pole}.png
  ViewOptions view;                   // base options (view, aggregate and size are set per picture)
};

struct GalleryEntry {
  std::uint32_t aggregate_id = 0;
  std::size_t n_particles = 0;
  std::string shape_class;
  double beta = 0.0, gamma = 0.0;
  double period_s = 0.0;              // +inf when not rotating
  std::optional<double> phi_min_deg;
  std::string equator_png, pole_png;  // file names inside out_dir
  std::string caption;                // "aggregate 0 (392 particles): prolate, β = 0.52, γ = 0.48, P = 5.3 h, φ_min = 12°"
};

// Renders into out_dir (created) and returns the entries in catalogue order (by
// decreasing mass). The snapshot must be the one the catalogue was computed from
// (same particle ids in the same order); throws cairn::Error otherwise.
std::vector<GalleryEntry> render_gallery(const Snapshot& snapshot, const Catalogue& catalogue,
                                         const std::string& out_dir, const GalleryOptions& options);

// For a report: the last snapshot of `run_dir` (list_snapshot_series), its catalogue
// computed with `params` and the snapshot's /cloud (a snapshot without /cloud is an
// error naming it), then render_gallery. Throws FileError for a folder without snapshots.
std::vector<GalleryEntry> render_run_gallery(const std::string& run_dir, const std::string& out_dir,
                                             const GalleryOptions& options, const AnalysisParams& params = {});

// The caption of one planetesimal (numbers to 2 decimals, period in hours to 3 digits).
std::string gallery_caption(const AggregateRecord& record);

// A Markdown table of the gallery for a report: one row per body, the two pictures
// (paths `relative_dir`/<file>) and the caption.
std::string gallery_markdown(const std::vector<GalleryEntry>& entries, const std::string& relative_dir);

}  // namespace cairn::render
