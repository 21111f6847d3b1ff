// Every public header of every library, included together in one translation unit:
// each must compile on its own terms and none may clash with another (the Hill radius
// once was defined twice, and a file including both headers did not compile). The test
// below keeps this list complete: a header added to a library folder must be added here.
#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "analysis/aggregate_shape.hpp"
#include "analysis/aggregates.hpp"
#include "analysis/catalogue.hpp"
#include "analysis/catalogue_io.hpp"
#include "analysis/csv_writer.hpp"
#include "analysis/hierarchy.hpp"
#include "analysis/orbits.hpp"
#include "analysis/output_provenance.hpp"
#include "analysis/persistence.hpp"
#include "analysis/run_folder.hpp"
#include "analysis/spin.hpp"
#include "core/astro.hpp"
#include "core/atomic_file.hpp"
#include "core/error.hpp"
#include "core/file_checks.hpp"
#include "core/folder_lock.hpp"
#include "core/formats.hpp"
#include "core/formats/byte_io.hpp"
#include "core/formats/code_units.hpp"
#include "core/formats/rebound.hpp"
#include "core/formats/ss.hpp"
#include "core/formats/tipsy.hpp"
#include "core/hdf5_util.hpp"
#include "core/neighbours.hpp"
#include "core/particles.hpp"
#include "core/resolution.hpp"
#include "core/scene.hpp"
#include "core/snapshot.hpp"
#include "core/text.hpp"
#include "core/units.hpp"
#include "core/version.hpp"
#include "integrator/contact_guards.hpp"
#include "integrator/contact_search.hpp"
#include "integrator/contacts.hpp"
#include "integrator/diagnostics.hpp"
#include "integrator/gravity.hpp"
#include "integrator/gravity_cell.hpp"
#include "integrator/gravity_fmm.hpp"
#include "integrator/gravity_kernel.hpp"
#include "integrator/gravity_lists.hpp"
#include "integrator/gravity_near.hpp"
#include "integrator/initial_conditions.hpp"
#include "integrator/leapfrog.hpp"
#include "integrator/simulation.hpp"
#include "integrator/tides.hpp"
#include "render/colour.hpp"
#include "render/gallery.hpp"
#include "render/html.hpp"
#include "render/image.hpp"
#include "render/movie.hpp"
#include "render/raster.hpp"
#include "render/text.hpp"
#include "render/view.hpp"
#include "render/xdmf.hpp"
#include "shapes/classify.hpp"
#include "shapes/shapes.hpp"
#include "stats/csv_table.hpp"
#include "stats/report.hpp"
#include "stats/report_sections.hpp"
#include "stats/statistics.hpp"
#include "stats/suite.hpp"
#include "stats/suite_data.hpp"
#include "suite/command.hpp"
#include "suite/process.hpp"
#include "suite/scheduler.hpp"
#include "suite/slurm.hpp"
#include "suite/suite_runner.hpp"

namespace {

const std::vector<std::string> kIncluded = {
    "analysis/aggregate_shape.hpp",
    "analysis/aggregates.hpp",
    "analysis/catalogue.hpp",
    "analysis/catalogue_io.hpp",
    "analysis/csv_writer.hpp",
    "analysis/hierarchy.hpp",
    "analysis/orbits.hpp",
    "analysis/output_provenance.hpp",
    "analysis/persistence.hpp",
    "analysis/run_folder.hpp",
    "analysis/spin.hpp",
    "core/astro.hpp",
    "core/atomic_file.hpp",
    "core/error.hpp",
    "core/file_checks.hpp",
    "core/folder_lock.hpp",
    "core/formats.hpp",
    "core/formats/byte_io.hpp",
    "core/formats/code_units.hpp",
    "core/formats/rebound.hpp",
    "core/formats/ss.hpp",
    "core/formats/tipsy.hpp",
    "core/hdf5_util.hpp",
    "core/neighbours.hpp",
    "core/particles.hpp",
    "core/resolution.hpp",
    "core/scene.hpp",
    "core/snapshot.hpp",
    "core/text.hpp",
    "core/units.hpp",
    "core/version.hpp",
    "integrator/contact_guards.hpp",
    "integrator/contact_search.hpp",
    "integrator/contacts.hpp",
    "integrator/diagnostics.hpp",
    "integrator/gravity.hpp",
    "integrator/gravity_cell.hpp",
    "integrator/gravity_fmm.hpp",
    "integrator/gravity_kernel.hpp",
    "integrator/gravity_lists.hpp",
    "integrator/gravity_near.hpp",
    "integrator/initial_conditions.hpp",
    "integrator/leapfrog.hpp",
    "integrator/simulation.hpp",
    "integrator/tides.hpp",
    "render/colour.hpp",
    "render/gallery.hpp",
    "render/html.hpp",
    "render/image.hpp",
    "render/movie.hpp",
    "render/raster.hpp",
    "render/text.hpp",
    "render/view.hpp",
    "render/xdmf.hpp",
    "shapes/classify.hpp",
    "shapes/shapes.hpp",
    "stats/csv_table.hpp",
    "stats/report.hpp",
    "stats/report_sections.hpp",
    "stats/statistics.hpp",
    "stats/suite.hpp",
    "stats/suite_data.hpp",
    "suite/command.hpp",
    "suite/process.hpp",
    "suite/scheduler.hpp",
    "suite/slurm.hpp",
    "suite/suite_runner.hpp",
};

// The library folders whose headers are public .
const std::vector<std::string> kLibraryFolders = {"core", "core/formats", "integrator", "shapes",
                                                  "analysis", "stats", "suite", "render"};

}  // namespace

TEST(AllHeaders, EveryPublicHeaderIsIncludedHere) {
  namespace fs = std::filesystem;
  const fs::path root(CAIRN_SOURCE_DIR);
  std::vector<std::string> on_disk;
  for (const std::string& folder : kLibraryFolders) {
    if (!fs::is_directory(root / folder)) continue;
    for (const auto& entry : fs::directory_iterator(root / folder))
      if (entry.is_regular_file() && entry.path().extension() == ".hpp")
        on_disk.push_back(folder + "/" + entry.path().filename().string());
  }
  std::sort(on_disk.begin(), on_disk.end());
  std::vector<std::string> included = kIncluded;
  std::sort(included.begin(), included.end());
  EXPECT_GT(on_disk.size(), 30u);
  EXPECT_EQ(included, on_disk) << "add the new header to tests/core/test_all_headers.cpp";
}

// The headers compiled together; a few of their names resolve without ambiguity.
TEST(AllHeaders, NamesFromEveryLibraryResolve) {
  // r_H = a (m / 3 M)^(1/3): m = 3e-9 M gives r_H = 1e-3 a.
  EXPECT_NEAR(cairn::hill_radius_m(3.0e-9 * cairn::units::M_sun_kg, cairn::units::AU_m),
              1.0e-3 * cairn::units::AU_m, 1e-9 * cairn::units::AU_m);
  EXPECT_EQ(cairn::GravityOptions{}.theta, cairn::GravityParams{}.theta);
}
