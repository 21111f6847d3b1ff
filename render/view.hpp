#pragma once
// From a snapshot to a picture: which spheres, which colours, which camera, and the
// scale bar / time stamp / colour bar drawn over it. Options: render/RENDER.md.
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "analysis/aggregates.hpp"
#include "analysis/catalogue.hpp"
#include "core/snapshot.hpp"
#include "render/raster.hpp"

namespace cairn::render {

enum class ColourBy { aggregate, speed, spin, column };
// "aggregate", "speed", "spin" or "column"; throws cairn::Error naming the value.
ColourBy parse_colour_by(const std::string& text);

struct ViewOptions {
  std::string view = "z";          // x, y, z, -x, -y, -z, pole, equator, or "a,b,c": the side the camera looks from
  Projection projection = Projection::orthographic;
  double fov_deg = 30.0;           // perspective: vertical field of view
  std::optional<std::uint32_t> aggregate;   // draw only this aggregate (catalogue numbering), centred on its COM
  ColourBy colour_by = ColourBy::aggregate;
  std::string column;              // catalogue column for ColourBy::column (see catalogue_columns())
  std::optional<double> colour_min, colour_max;   // range of the colour map (default: data range)
  std::optional<double> half_width_m;  // half the visible width; default: fit the bodies drawn
  double fit_mass_fraction = 1.0;  // whole cloud: fit the sphere about the COM holding this mass fraction (0, 1]
  double margin = 1.08;            // fitted extent times this
  bool scale_bar = true;
  bool colour_bar = true;          // for speed, spin and column colours
  std::vector<std::string> stamp;  // lines of text in the top-left corner
  RasterSettings raster;
  AggregateParams aggregates;      // contact tolerance and the planetesimal threshold (coloured vs grey)
};
// Throws cairn::Error naming the option.
void validate(const ViewOptions& options);

// Columns of the planetesimal catalogue that --colour-by column can use.
std::vector<std::string> catalogue_columns();
// The column's value for one planetesimal; nullopt when undefined (phi_min without a state).
std::optional<double> catalogue_value(const AggregateRecord& record, const std::string& column);

// Total spin angular momentum of the particles `members` about their centre of mass
// (orbital part plus particle spins, analysis/spin.hpp); all particles when empty.
Vec3 spin_angular_momentum(const Particles& particles, std::span<const std::uint32_t> members);

// Unit viewing direction and screen-up for a view name. `axis` is the pole (angular
// momentum; +z when zero), `long_axis` the body's long axis (zero when none): the
// equator view looks perpendicular to both, the pole view lays the long axis across.
void view_axes(const std::string& view, const Vec3& axis, const Vec3& long_axis, Vec3& forward, Vec3& up);

// The camera for these particles (all when `members` is empty): centred on their
// centre of mass, fitted to them (or to options.half_width_m).
Camera fit_camera(const Particles& particles, std::span<const std::uint32_t> members,
                  const ViewOptions& options);

// Spheres and colours. `aggregates` is needed for ColourBy::aggregate, `catalogue`
// for ColourBy::column. Colours by aggregate come from the aggregate's smallest
// particle id (render/colour.hpp), so a body keeps its colour across runs and frames;
// aggregates below options.aggregates.min_particles are grey.
SphereSet make_spheres(const Particles& particles, std::span<const std::uint32_t> members,
                       const ViewOptions& options, const Aggregates* aggregates, const Catalogue* catalogue,
                       double& colour_min, double& colour_max);

// Draws the scale bar (bottom-left, a round number of km near a fifth of the width),
// the stamp lines (top-left) and, for quantities, a colour bar with its range (bottom-right).
void decorate(Image& image, const Camera& camera, const ViewOptions& options, double colour_min,
              double colour_max);

// The whole chain for one snapshot: aggregates (and the catalogue when colouring by a
// column) from the analysis library, camera, spheres, raster and decorations.
Image render_snapshot(const Snapshot& snapshot, const ViewOptions& options);

// Shortest decimal with `significant` digits ("2.5", "10", "0.004").
std::string format_number(double x, int significant);

}  // namespace cairn::render
