#pragma once
// Scene file (TOML) mapped one to one onto structs (every key: docs/scene.md, generated
// from describe_scene()).
// A section that is absent switches that physics off (the optional is empty).
// Every key is checked for type and range; unknown keys are errors with a
// "did you mean" suggestion.
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace cairn {

// The allowed range of a numeric scene key (integers too): lo <= x <= hi, or strict at
// an open end. The one home of every bound: the parser checks these, and code that
// validates parameters built without the parser (GravityOptions, ContactModel) uses
// the same constants.
struct KeyRange {
  double lo = 0.0;
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false;
  bool hi_open = false;
  bool contains(double x) const;
  std::string describe(const std::string& key) const;  // e.g. "0 < max_overlap <= 0.5"
};

namespace scene_range {
inline constexpr double inf = std::numeric_limits<double>::infinity();
inline constexpr KeyRange positive{0.0, inf, true};  // > 0, finite
// [run]
inline constexpr KeyRange t_end_s = positive, dt_s = positive, output_every_s = positive;
inline constexpr KeyRange seed{0.0, static_cast<double>(std::numeric_limits<std::int64_t>::max())};
inline constexpr KeyRange diagnostics_every_steps{1.0, 1.0e9};
// [cloud]
inline constexpr KeyRange n_particles{1.0, 1.0e8};
inline constexpr KeyRange mass_kg = positive, particle_density_kg_m3 = positive, a_sun_au = positive;
inline constexpr KeyRange radius_over_rhill{0.0, 10.0, true};
inline constexpr KeyRange f_rotation{0.0, 10.0}, spacing_margin{0.0, 10.0};
inline constexpr KeyRange reference_n_particles{1.0, 1.0e12}, reference_k_n = positive;
// [gravity]
inline constexpr KeyRange theta{0.0, 1.0};
inline constexpr KeyRange every_steps{1.0, 1000.0};
// The near list's memory grows as near_reach^3 (~1.1 kB per particle at 3 in a dense
// aggregate, GRAVITY.md sec. 8.2): 4 (~2.6 kB) is the most a scene may ask for.
inline constexpr KeyRange near_reach{0.0, 4.0};
inline constexpr KeyRange near_taper{0.05, 4.0};
// [contacts]
inline constexpr KeyRange k_n = positive, reference_speed_m_s = positive;
inline constexpr KeyRange max_overlap{0.0, 0.5, true};
inline constexpr KeyRange eps_n{0.0, 1.0}, eps_t{0.0, 1.0};
inline constexpr KeyRange mu_s{0.0, 10.0}, mu_r{0.0, 10.0}, mu_t{0.0, 10.0};
inline constexpr KeyRange beta{0.0, 1.0, true};
inline constexpr KeyRange k_t_over_k_n{0.0, 10.0, true};
inline constexpr KeyRange steps_per_collision{1.0, 1.0e6}, min_steps_per_collision{1.0, 1.0e6};
inline constexpr KeyRange overlap_warn_fraction{0.0, 1.0, true}, overlap_stop_fraction{0.0, 1.0, true};
}  // namespace scene_range

struct RunParams {
  double t_end_s = 0.0;                  // required, > 0
  std::optional<double> dt_s;            // empty = "auto" (from the contact collision time)
  double output_every_s = 0.0;           // default: t_end_s
  std::uint64_t seed = 1;
  std::uint64_t diagnostics_every_steps = 100;
};

struct CloudParams {
  std::uint64_t n_particles = 2000;
  double mass_kg = 4.19e18;
  double particle_density_kg_m3 = 1000.0;
  double a_sun_au = 1.0;
  double radius_over_rhill = 0.6;
  double f_rotation = 0.6;
  double spacing_margin = 0.05;          // centres kept >= (1 + margin)(r_i + r_j) apart
  // Resolution scaling (core/resolution.hpp): [contacts] k_n derived from n_particles.
  bool scale_contacts_with_n = false;
  double reference_n_particles = 1.0e5;  // N at which k_n = reference_k_n (the paper's N)
  double reference_k_n = 1.0e11;         // kg/s^2 (the paper's k_n)
};

// How a multi-rate outer step applies gravity (integrator/GRAVITY.md sec. 8): spread = the
// outer step's opening gravity at every inner step, then a closing kick K/2 (a_end - a_start)
// (default); impulse = two kicks K/2 a (r-RESPA).
enum class MultirateScheme { spread, impulse };

struct GravityParams {
  double theta = 0.5;                    // opening angle; 0 = exact
  bool use_direct = false;               // method = "direct" (O(N^2), tests and small N)
  bool use_fmm = false;                  // method = "fmm" (dual tree, momentum exact)
  std::uint64_t every_steps = 1;         // multi-rate: gravity once per this many steps (1 = every step)
  bool every_steps_given = false;        // the scene set every_steps (else the default above)
  MultirateScheme multirate = MultirateScheme::spread;  // how an outer step applies gravity (k > 1)
  bool multirate_given = false;          // the scene set multirate (else the default above)
  double near_reach = 0.0;               // k > 1: near part of gravity within this x (r_i + r_j); 0 = none
  double near_taper = 1.0;               // its switch falls from 1 to 0 over the last this x (r_i + r_j)
};

enum class SlipRule { pkdgrav, coulomb };
// How the contact springs and dashpots are integrated (integrator/SSDEM.md sec. 5):
// trapezoid = half-step velocities, per-contact trapezoidal damping (default);
// pkdgrav = predicted velocities, as PKDGRAV (reproduces the paper bit for bit).
enum class ContactScheme { trapezoid, pkdgrav };

struct ContactParams {
  std::optional<double> k_n;             // kg/s^2; or derived from max_overlap
  std::optional<double> max_overlap;     // target max overlap / radius at reference speed
  std::optional<double> reference_speed_m_s;
  double eps_n = 0.5;
  double eps_t = 1.0;
  double mu_s = 0.0;
  double mu_r = 0.0;
  double mu_t = 0.0;
  double beta = 0.5;
  double k_t_over_k_n = 2.0 / 7.0;
  double steps_per_collision = 20.0;     // used by dt_s = "auto"
  double min_steps_per_collision = 10.0; // floor on tau/dt
  bool accept_unresolved = false;        // allow tau/dt below the floor
  SlipRule slip_rule = SlipRule::pkdgrav;
  ContactScheme scheme = ContactScheme::trapezoid;
  double overlap_warn_fraction = 0.15;
  double overlap_stop_fraction = 0.5;
  // initial = "file" with overlapping spheres: refused (false) or accepted as a settled
  // state, springs from the file's /contacts when present (integrator/SSDEM.md sec. 10).
  bool accept_initial_overlaps = false;
};

struct TidesParams {
  bool enabled = false;
};

struct Scene {
  std::optional<std::string> initial;    // snapshot file to start from (instead of [cloud])
  RunParams run;
  std::optional<CloudParams> cloud;
  std::optional<GravityParams> gravity;
  std::optional<ContactParams> contacts;
  std::optional<TidesParams> tides;      // present and enabled = Hill terms on
  std::string source_text;               // the TOML text as given
  std::string origin;                    // file name (for messages)
};

// Throws SceneError: "FILE: [section] key = value: problem (allowed ...)".
Scene parse_scene_text(const std::string& toml_text, const std::string& origin);
// Reads and parses a scene file (e.g. a run folder's scene.toml): the way every
// consumer gets a scene's values and defaults. Throws SceneError.
Scene parse_scene_file(const std::string& path);

// One key as the parser reads it: docs/scene.md is generated from these (`cairn docs scene`).
struct SceneKeyInfo {
  std::string key;
  std::string type;           // "number", "integer", "boolean", "string", "number or \"auto\""
  std::string unit;           // "" when dimensionless
  std::string default_value;  // as written in TOML; "" when absent means "not given"
  std::string allowed;        // the range or the choices the parser checks
  std::string description;    // one line
  bool required = false;
};
struct SceneSectionInfo {
  std::string name;           // "" for the keys outside any section
  std::string description;    // what the section does and the rules across its keys
  std::vector<SceneKeyInfo> keys;
};
// Every section and key in the parser's reading order, recorded by running each section
// reader on an empty table in describe mode: the defaults, ranges and one-line docs are
// the ones the parser itself uses.
std::vector<SceneSectionInfo> describe_scene();

// The scene compiled into the binary: the main job's default run.
const char* default_scene_text();

}  // namespace cairn
