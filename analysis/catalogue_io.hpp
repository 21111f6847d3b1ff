#pragma once
// Writes a Catalogue as CSV tables and an HDF5 file, each atomically
// (all six written to temporaries first, renamed into place only when every write
// succeeded). Columns: the contract columns first (analysis/ANALYSIS.md "Files"), then extras
// (ANALYSIS.md C). Non-finite or undefined numbers are written as empty cells.
#include <string>
#include <vector>

#include "analysis/catalogue.hpp"
#include "analysis/output_provenance.hpp"

namespace cairn {

inline constexpr const char* kCatalogueFormat = "cairn-catalogue";
inline constexpr int kCatalogueFormatVersion = 1;

std::string aggregates_csv(const Catalogue& c);
std::string systems_csv(const Catalogue& c);
std::string binaries_csv(const Catalogue& c);
std::string orbits_csv(const Catalogue& c);
std::string summary_csv(const Catalogue& c);

// Creates `dir` if needed and writes aggregates.csv, systems.csv, binaries.csv,
// orbits.csv, summary.csv and catalogue.h5 into it, and provenance.json listing them
// (analysis/output_provenance.hpp; catalogue.h5 also carries the command_line, git_commit
// and source attributes). Throws FileError.
void write_catalogue(const std::string& dir, const Catalogue& c, const OutputProvenance& made_by = {});
// The files write_catalogue writes, in that order.
std::vector<std::string> catalogue_file_names();

// One line of DIR/growth.csv (the run's time series).
struct GrowthRow {
  double time_s = 0.0;
  std::uint64_t step = 0;
  double largest_mass_kg = 0.0;
  double largest_mass_fraction = 0.0;
  std::size_t n_planetesimals = 0;
  std::size_t n_aggregates = 0;
};
GrowthRow growth_row(const Catalogue& c);
// Header exactly: time_s,step,largest_mass_kg,largest_mass_fraction,n_planetesimals,n_aggregates
std::string growth_csv(const std::vector<GrowthRow>& rows);

// Formats a double for a CSV cell: shortest form that reads back exactly (std::to_chars), "" if not finite.
std::string csv_number(double x);

}  // namespace cairn
