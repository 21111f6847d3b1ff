#include "core/scene.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <vector>

#include <toml.hpp>

#include "core/error.hpp"
#include "core/resolution.hpp"
#include "core/text.hpp"

namespace cairn {

namespace {

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string did_you_mean(const std::string& key, const std::vector<std::string>& known) {
  std::string best;
  std::size_t best_d = std::max<std::size_t>(2, key.size() / 3) + 1;
  for (const auto& k : known) {
    const std::size_t d = edit_distance(key, k);
    if (d < best_d) {
      best_d = d;
      best = k;
    }
  }
  return best;
}

std::string format_number(double v) {
  std::ostringstream s;
  s.precision(12);
  s << v;
  return s.str();
}

std::string show(const toml::value& v) {
  if (v.is_string()) return "\"" + v.as_string().str + "\"";
  if (v.is_floating()) return format_number(v.as_floating());
  if (v.is_integer()) {
    // toml11 saturates an integer literal past 64 bits at INT64_MAX / INT64_MIN: never echo that.
    const auto i = v.as_integer();
    if (i == std::numeric_limits<std::int64_t>::max() || i == std::numeric_limits<std::int64_t>::min())
      return "(an integer beyond the 64-bit range)";
    return std::to_string(i);
  }
  if (v.is_boolean()) return v.as_boolean() ? "true" : "false";
  if (v.is_table()) return "{...}";
  if (v.is_array()) return "[...]";
  return "(value)";
}

// What a key is for, written beside its read: the unit ("" when dimensionless), one line
// of text, and a default text when the default is not a plain value (e.g. "t_end_s").
struct KeyDoc {
  const char* unit = "";
  const char* text = "";
  const char* default_text = nullptr;
};

// Reads the keys of one TOML table against a declared schema; every key read
// is remembered so that finish() can reject the unknown ones. In describe mode
// (a non-null `describe`) every read also records the key's type, default, range and
// doc, which is how docs/scene.md is generated (describe_scene).
class SectionReader {
 public:
  SectionReader(const toml::table& table, std::string section, std::string origin,
                std::vector<SceneKeyInfo>* describe = nullptr)
      : table_(table), section_(std::move(section)), origin_(std::move(origin)), describe_(describe) {}

  bool describing() const { return describe_ != nullptr; }

  double number(const std::string& key, double fallback, const KeyRange& range, const KeyDoc& doc) {
    record(key, "number", doc, format_number(fallback), range.describe(key), false);
    return read_number(key, range).value_or(fallback);
  }

  std::optional<double> optional_number(const std::string& key, const KeyRange& range, const KeyDoc& doc) {
    record(key, "number", doc, "", range.describe(key), false);
    return read_number(key, range);
  }

  double required_number(const std::string& key, const KeyRange& range, const KeyDoc& doc) {
    record(key, "number", doc, "", range.describe(key), true);
    const auto x = read_number(key, range);
    if (!x && describing()) return range.lo;  // describe mode reads an empty table
    if (!x) throw SceneError(where() + " missing required key \"" + key + "\"");
    return *x;
  }

  std::uint64_t integer(const std::string& key, std::uint64_t fallback, const KeyRange& range, const KeyDoc& doc) {
    record(key, "integer", doc, std::to_string(fallback), range.describe(key), false);
    const toml::value* v = find(key);
    if (!v) return fallback;
    double x = 0.0;
    if (v->is_integer())
      x = static_cast<double>(v->as_integer());
    else if (v->is_floating() && std::isfinite(v->as_floating()) &&
             v->as_floating() == std::floor(v->as_floating()))
      x = v->as_floating();
    else
      fail(key, *v, "has the wrong type: expected an integer");
    if (v->is_integer() && (v->as_integer() == std::numeric_limits<std::int64_t>::max() ||
                            v->as_integer() == std::numeric_limits<std::int64_t>::min()))
      fail(key, *v, "is out of range (allowed " + range.describe(key) + ")");
    check_range(key, *v, x, range);
    if (v->is_integer()) return static_cast<std::uint64_t>(v->as_integer());
    return static_cast<std::uint64_t>(x);
  }

  bool boolean(const std::string& key, bool fallback, const KeyDoc& doc) {
    record(key, "boolean", doc, fallback ? "true" : "false", "true, false", false);
    const toml::value* v = find(key);
    if (!v) return fallback;
    if (!v->is_boolean()) fail(key, *v, "has the wrong type: expected true or false");
    return v->as_boolean();
  }

  std::string choice(const std::string& key, const std::string& fallback,
                     const std::vector<std::string>& options, const KeyDoc& doc) {
    std::string allowed;
    for (const auto& o : options) allowed += (allowed.empty() ? "\"" : ", \"") + o + "\"";
    record(key, "string", doc, "\"" + fallback + "\"", allowed, false);
    const auto s = string(key);
    if (!s) return fallback;
    if (std::find(options.begin(), options.end(), *s) == options.end())
      throw SceneError(where() + " " + key + " = \"" + *s + "\" is not allowed (allowed: " + allowed + ")");
    return *s;
  }

  // Marks a key as known without reading it (handled by the caller, which describes it).
  const toml::value* raw(const std::string& key, const std::string& type, const std::string& default_value,
                         const std::string& allowed, const KeyDoc& doc) {
    record(key, type, doc, default_value, allowed, false);
    return find(key);
  }

  void finish() const {
    std::vector<std::string> keys;
    for (const auto& [k, _] : table_) keys.push_back(k);
    std::sort(keys.begin(), keys.end());
    for (const auto& k : keys) {
      if (known_.count(k)) continue;
      std::string msg = where() + " unknown key \"" + k + "\"";
      const std::string guess = did_you_mean(k, std::vector<std::string>(known_.begin(), known_.end()));
      if (!guess.empty()) msg += " (did you mean \"" + guess + "\"?)";
      throw SceneError(msg);
    }
  }

  std::string where() const {
    return origin_ + ":" + (section_.empty() ? std::string() : " [" + section_ + "]");
  }

 private:
  void record(const std::string& key, const std::string& type, const KeyDoc& doc, const std::string& default_value,
              const std::string& allowed, bool required) {
    if (!describe_) return;
    describe_->push_back({key, type, doc.unit, doc.default_text ? std::string(doc.default_text) : default_value,
                          allowed, doc.text, required});
  }

  std::optional<std::string> string(const std::string& key) {
    const toml::value* v = find(key);
    if (!v) return std::nullopt;
    if (!v->is_string()) fail(key, *v, "has the wrong type: expected a string");
    return v->as_string().str;
  }

  std::optional<double> read_number(const std::string& key, const KeyRange& range) {
    const toml::value* v = find(key);
    if (!v) return std::nullopt;
    double x = 0.0;
    if (v->is_floating())
      x = v->as_floating();
    else if (v->is_integer())
      x = static_cast<double>(v->as_integer());
    else
      fail(key, *v, "has the wrong type: expected a number");
    check_range(key, *v, x, range);
    return x;
  }

  const toml::value* find(const std::string& key) {
    known_.insert(key);
    const auto it = table_.find(key);
    return it == table_.end() ? nullptr : &it->second;
  }

  [[noreturn]] void fail(const std::string& key, const toml::value& v, const std::string& what) const {
    throw SceneError(where() + " " + key + " = " + show(v) + " " + what);
  }

  void check_range(const std::string& key, const toml::value& v, double x, const KeyRange& range) const {
    if (range.contains(x)) return;
    fail(key, v, "is out of range (allowed " + range.describe(key) + ")");
  }

  const toml::table& table_;
  std::string section_;
  std::string origin_;
  std::set<std::string> known_;
  std::vector<SceneKeyInfo>* describe_;
};

const toml::table& section_table(const toml::value& v, const std::string& name, const std::string& origin) {
  if (!v.is_table()) throw SceneError(origin + ": [" + name + "] must be a table (a [section])");
  return v.as_table();
}

RunParams read_run(const toml::table& t, const std::string& origin, bool has_contacts,
                   std::vector<SceneKeyInfo>* describe = nullptr) {
  SectionReader r(t, "run", origin, describe);
  RunParams run;
  run.t_end_s = r.required_number("t_end_s", scene_range::t_end_s,
                                  {"s", "end time, reached exactly: the run takes ceil(t_end_s / dt) steps, the last "
                                        "one shortened so that it ends at t_end_s, where the final snapshot is written"});
  const toml::value* dt = r.raw("dt_s", "number or \"auto\"", "\"auto\" with [contacts], else required",
                                scene_range::dt_s.describe("dt_s") + ", or \"auto\"",
                                {"s", "time step; \"auto\" = the contact collision time of the lightest pair / "
                                      "steps_per_collision (needs [contacts])"});
  if (dt) {
    if (dt->is_string()) {
      if (dt->as_string().str != "auto")
        throw SceneError(r.where() + " dt_s = " + show(*dt) + " is not allowed (a number > 0 or \"auto\")");
      if (!has_contacts)
        throw SceneError(r.where() + " dt_s = \"auto\" needs a [contacts] section: the step comes from "
                         "the contact collision time; give dt_s in seconds instead");
    } else {
      run.dt_s = r.optional_number("dt_s", scene_range::dt_s, {});
    }
  } else if (!has_contacts) {
    throw SceneError(r.where() + " missing required key \"dt_s\" (\"auto\" needs a [contacts] section)");
  }
  run.output_every_s = r.number("output_every_s", run.t_end_s, scene_range::output_every_s,
                                {"s", "snapshot interval, rounded to a whole number of steps; snapshots are also "
                                      "written at the start and at the end (a regular one less than half an "
                                      "interval before the end is left out: one last snapshot)", "t_end_s"});
  run.seed = r.integer("seed", run.seed, scene_range::seed,
                       {"", "seed of the initial conditions' random numbers: a run is a pure function of its scene"});
  run.diagnostics_every_steps =
      r.integer("diagnostics_every_steps", run.diagnostics_every_steps, scene_range::diagnostics_every_steps,
                {"steps", "steps between rows of diagnostics.csv (energies, momenta, contacts, overlaps)"});
  r.finish();
  return run;
}

// obj.key = r.number("key", obj.key, scene_range::key, KeyDoc{...}): the field, the key and
// its range share one name, the field's initialiser is the default.
#define CAIRN_READ_NUMBER(reader, obj, key, ...) \
  (obj).key = (reader).number(#key, (obj).key, scene_range::key, KeyDoc{__VA_ARGS__})

CloudParams read_cloud(const toml::table& t, const std::string& origin, std::vector<SceneKeyInfo>* describe = nullptr) {
  SectionReader r(t, "cloud", origin, describe);
  CloudParams c;
  c.n_particles = r.integer("n_particles", c.n_particles, scene_range::n_particles,
                            {"", "number of equal spheres (mass mass_kg / n_particles each)"});
  CAIRN_READ_NUMBER(r, c, mass_kg, "kg", "total mass of the cloud");
  CAIRN_READ_NUMBER(r, c, particle_density_kg_m3, "kg/m^3",
                    "material density of each sphere: sets the radius from its mass");
  CAIRN_READ_NUMBER(r, c, a_sun_au, "AU", "heliocentric distance: sets the Hill radius R_Hill = a (M / 3 M_sun)^(1/3)");
  CAIRN_READ_NUMBER(r, c, radius_over_rhill, "", "cloud radius in Hill radii");
  CAIRN_READ_NUMBER(r, c, f_rotation, "",
                    "solid-body rotation about +z, Omega = f_rotation sqrt(G M / R_cloud^3) (the circular rate "
                    "at the cloud's edge)");
  CAIRN_READ_NUMBER(r, c, spacing_margin, "",
                    "sphere centres are placed at least (1 + spacing_margin)(r_i + r_j) apart");
  c.scale_contacts_with_n = r.boolean("scale_contacts_with_n", c.scale_contacts_with_n,
                                      {"", "derive [contacts] k_n from n_particles (core/RESOLUTION.md): "
                                           "k_n = reference_k_n (reference_n_particles / n_particles)^(1/3)"});
  CAIRN_READ_NUMBER(r, c, reference_n_particles, "", "the resolution the scaled k_n refers to");
  CAIRN_READ_NUMBER(r, c, reference_k_n, "kg/s^2", "k_n at reference_n_particles");
  r.finish();
  return c;
}

GravityParams read_gravity(const toml::table& t, const std::string& origin,
                           std::vector<SceneKeyInfo>* describe = nullptr) {
  SectionReader r(t, "gravity", origin, describe);
  GravityParams g;
  g.every_steps_given = t.count("every_steps") > 0;
  CAIRN_READ_NUMBER(r, g, theta, "", "tree opening angle (integrator/GRAVITY.md); 0 opens every node (exact)");
  const std::string method =
      r.choice("method", g.use_fmm ? "fmm" : (g.use_direct ? "direct" : "tree"), {"tree", "direct", "fmm"},
               {"", "\"tree\" (Barnes-Hut), \"direct\" (O(N^2) sum, for tests and small N) or \"fmm\" (dual "
                    "tree, momentum exact); integrator/GRAVITY.md"});
  g.use_direct = method == "direct";
  g.use_fmm = method == "fmm";
  g.every_steps = r.integer("every_steps", g.every_steps, scene_range::every_steps,
                            {"steps", "multi-rate stepping: gravity is evaluated once every this many steps (an "
                                      "outer step, applied as multirate says), contacts every step; 1 = "
                                      "gravity every step. k > 1 saves gravity but heats dense moving "
                                      "aggregates (with spread ~8 % of the dissipated energy at k = 2-10; "
                                      "integrator/GRAVITY.md sec. 8)"});
  g.multirate_given = t.count("multirate") > 0;
  const std::string multirate =
      r.choice("multirate", g.multirate == MultirateScheme::spread ? "spread" : "impulse", {"spread", "impulse"},
               {"", "how an outer step of every_steps > 1 applies gravity: \"spread\" (its opening gravity at "
                    "every step, then a kick of every_steps dt / 2 times the change of gravity over the outer "
                    "step) or \"impulse\" (two kicks of every_steps dt / 2 times gravity, r-RESPA); "
                    "integrator/GRAVITY.md sec. 8"});
  g.multirate = multirate == "spread" ? MultirateScheme::spread : MultirateScheme::impulse;
  CAIRN_READ_NUMBER(r, g, near_reach, "r_i + r_j",
                    "every_steps > 1: pairs closer than this take their gravity at every step (the near part, "
                    "which changes as fast as contacts vibrate), the rest on the outer step; 0 = all on the outer "
                    "step. 3 removes the heating of every_steps > 1, at more cost than the gravity it saves "
                    "(integrator/GRAVITY.md sec. 8.2)");
  CAIRN_READ_NUMBER(r, g, near_taper, "r_i + r_j",
                    "the near part's weight falls smoothly from 1 to 0 over this last stretch of near_reach");
  if (g.near_reach > 0.0 && !(g.near_taper < g.near_reach))
    throw SceneError(origin + ": [gravity] near_taper = " + std::to_string(g.near_taper) +
                     " must be below near_reach = " + std::to_string(g.near_reach));
  r.finish();
  return g;
}

ContactParams read_contacts(const toml::table& t, const std::string& origin, bool k_n_from_cloud = false,
                            std::vector<SceneKeyInfo>* describe = nullptr) {
  SectionReader r(t, "contacts", origin, describe);
  ContactParams c;
  c.k_n = r.optional_number("k_n", scene_range::k_n, {"kg/s^2", "normal spring constant"});
  c.max_overlap = r.optional_number("max_overlap", scene_range::max_overlap,
                                    {"", "instead of k_n: the largest overlap / radius of a head-on impact at "
                                         "reference_speed_m_s, from which k_n is derived"});
  c.reference_speed_m_s = r.optional_number("reference_speed_m_s", scene_range::reference_speed_m_s,
                                            {"m/s", "the impact speed max_overlap refers to"});
  CAIRN_READ_NUMBER(r, c, eps_n, "", "normal coefficient of restitution");
  CAIRN_READ_NUMBER(r, c, eps_t, "", "tangential coefficient of restitution (1 = no tangential damping)");
  CAIRN_READ_NUMBER(r, c, mu_s, "", "static (sliding) friction coefficient; 0 = no tangential force");
  CAIRN_READ_NUMBER(r, c, mu_r, "", "rolling friction coefficient");
  CAIRN_READ_NUMBER(r, c, mu_t, "", "twisting friction coefficient");
  CAIRN_READ_NUMBER(r, c, beta, "", "rolling and twisting lever as a fraction of the reduced radius, L = beta R*");
  CAIRN_READ_NUMBER(r, c, k_t_over_k_n, "", "tangential spring constant / k_n");
  CAIRN_READ_NUMBER(r, c, steps_per_collision, "", "dt_s = \"auto\" resolves the collision time in this many steps");
  CAIRN_READ_NUMBER(r, c, min_steps_per_collision, "",
                    "fewest steps per collision accepted (a smaller collision time / dt is an error)");
  c.accept_unresolved = r.boolean("accept_unresolved", c.accept_unresolved,
                                  {"", "run anyway when collision time / dt < min_steps_per_collision"});
  c.slip_rule = r.choice("slip_rule", c.slip_rule == SlipRule::coulomb ? "coulomb" : "pkdgrav", {"pkdgrav", "coulomb"},
                         {"", "sliding: \"pkdgrav\" (spring reset, PKDGRAV's rule) or \"coulomb\" (force held at "
                              "mu_s N); integrator/SSDEM.md"}) == "coulomb"
                    ? SlipRule::coulomb
                    : SlipRule::pkdgrav;
  c.scheme = r.choice("scheme", c.scheme == ContactScheme::pkdgrav ? "pkdgrav" : "trapezoid", {"trapezoid", "pkdgrav"},
                      {"", "integration of springs and dashpots: \"trapezoid\" (half-step velocities) or "
                           "\"pkdgrav\" (predicted velocities, as PKDGRAV); integrator/SSDEM.md sec. 5"}) == "pkdgrav"
                 ? ContactScheme::pkdgrav
                 : ContactScheme::trapezoid;
  CAIRN_READ_NUMBER(r, c, overlap_warn_fraction, "", "warn when an overlap exceeds this fraction of the smaller radius");
  CAIRN_READ_NUMBER(r, c, overlap_stop_fraction, "", "stop the run when an overlap exceeds this fraction");
  c.accept_initial_overlaps =
      r.choice("initial_overlaps", c.accept_initial_overlaps ? "accept" : "refuse", {"refuse", "accept"},
               {"", "overlapping spheres in the initial snapshot: \"refuse\" (an error naming the pair) or "
                    "\"accept\" (a settled state: the contact springs start from the snapshot's /contacts "
                    "when it has them, else from zero; an overlap past overlap_stop_fraction is still "
                    "refused); integrator/SSDEM.md sec. 10"}) == "accept";
  r.finish();
  if (r.describing()) return c;  // the rules below are stated in the section's description
  if (c.k_n && c.max_overlap)
    throw SceneError(r.where() + " give either k_n or max_overlap (with reference_speed_m_s), not both");
  if (!c.k_n && !c.max_overlap && !k_n_from_cloud)
    throw SceneError(r.where() + " missing stiffness: give k_n (kg/s^2) or max_overlap with "
                     "reference_speed_m_s");
  if (c.max_overlap && !c.reference_speed_m_s)
    throw SceneError(r.where() + " max_overlap needs reference_speed_m_s (the impact speed it refers to)");
  if (c.k_n && c.reference_speed_m_s)
    throw SceneError(r.where() + " reference_speed_m_s is only used with max_overlap; remove it or "
                     "replace k_n by max_overlap");
  if (c.overlap_warn_fraction > c.overlap_stop_fraction)
    throw SceneError(r.where() + " overlap_warn_fraction must not exceed overlap_stop_fraction");
  return c;
}

TidesParams read_tides(const toml::table& t, const std::string& origin, std::vector<SceneKeyInfo>* describe = nullptr) {
  SectionReader r(t, "tides", origin, describe);
  TidesParams p;
  p.enabled = r.boolean("enabled", p.enabled,
                        {"", "Hill's equations: the frame rotates with the orbit at a_sun_au, with the solar tide "
                             "and Coriolis terms; snapshots carry /frame"});
  r.finish();
  return p;
}

#undef CAIRN_READ_NUMBER

}  // namespace

bool KeyRange::contains(double x) const {
  return std::isfinite(x) && (lo_open ? x > lo : x >= lo) && (hi_open ? x < hi : x <= hi);
}

std::string KeyRange::describe(const std::string& key) const {
  std::string text = format_number(lo) + (lo_open ? " < " : " <= ") + key;
  if (std::isfinite(hi)) text += (hi_open ? " < " : " <= ") + format_number(hi);
  return text;
}

Scene parse_scene_text(const std::string& text, const std::string& origin) {
  try {
    require_utf8(text, origin);
  } catch (const FileError& e) {
    throw SceneError(e.what());  // every scene-text error is a SceneError
  }
  toml::value data;
  try {
    std::istringstream in(text);
    data = toml::parse(in, origin);
  } catch (const std::exception& e) {
    // toml11 messages span several lines; keep the first meaningful one.
    std::string msg = e.what();
    std::replace(msg.begin(), msg.end(), '\n', ' ');
    throw SceneError(origin + ": not valid TOML: " + msg);
  }
  const toml::table& top = data.as_table();
  static const std::vector<std::string> sections = {"initial", "run", "cloud", "gravity", "contacts", "tides"};
  {
    std::vector<std::string> keys;
    for (const auto& [k, _] : top) keys.push_back(k);
    std::sort(keys.begin(), keys.end());
    for (const auto& k : keys)
      if (std::find(sections.begin(), sections.end(), k) == sections.end()) {
        std::string msg = origin + ": unknown section or key \"" + k + "\"";
        const std::string guess = did_you_mean(k, sections);
        if (!guess.empty()) msg += " (did you mean \"" + guess + "\"?)";
        throw SceneError(msg + "; known: initial, [run], [cloud], [gravity], [contacts], [tides]");
      }
  }

  Scene s;
  s.source_text = text;
  s.origin = origin;
  if (const auto it = top.find("initial"); it != top.end()) {
    if (!it->second.is_string() || it->second.as_string().str.empty())
      throw SceneError(origin + ": initial = " + show(it->second) + " must be a snapshot file name");
    s.initial = it->second.as_string().str;
  }
  if (const auto it = top.find("cloud"); it != top.end())
    s.cloud = read_cloud(section_table(it->second, "cloud", origin), origin);
  if (const auto it = top.find("contacts"); it != top.end())
    s.contacts = read_contacts(section_table(it->second, "contacts", origin), origin,
                               s.cloud && s.cloud->scale_contacts_with_n);
  const auto run = top.find("run");
  if (run == top.end()) throw SceneError(origin + ": missing section [run] (t_end_s, dt_s, ...)");
  s.run = read_run(section_table(run->second, "run", origin), origin, s.contacts.has_value());
  if (const auto it = top.find("gravity"); it != top.end())
    s.gravity = read_gravity(section_table(it->second, "gravity", origin), origin);
  if (const auto it = top.find("tides"); it != top.end()) {
    const TidesParams t = read_tides(section_table(it->second, "tides", origin), origin);
    if (t.enabled) s.tides = t;
  }
  if (!s.initial && !s.cloud)
    throw SceneError(origin + ": no particles: give a [cloud] section or initial = \"snapshot.h5\"");
  apply_resolution_scaling(s);  // [cloud] scale_contacts_with_n: k_n from N
  return s;
}

std::vector<SceneSectionInfo> describe_scene() {
  const toml::table empty;
  const std::string origin = "(describe)";
  std::vector<SceneSectionInfo> out;
  out.push_back({"", "Keys outside any section.",
                 {{"initial", "string", "", "", "a snapshot file",
                   "start from this snapshot (any format `cairn inspect` reads; a relative name is looked for "
                   "beside the scene file first) instead of a generated [cloud]",
                   false}}});
  out.push_back({"run", "Required: the time span, the step and the outputs.", {}});
  read_run(empty, origin, true, &out.back().keys);
  out.push_back({"cloud",
                 "The generated initial cloud (the paper's Sec. 2.3): N equal spheres at uniform number density "
                 "inside R_cloud = radius_over_rhill R_Hill, in solid-body rotation about +z, centre of mass at "
                 "rest at the origin. A scene needs [cloud] or initial.",
                 {}});
  read_cloud(empty, origin, &out.back().keys);
  out.push_back({"gravity", "Self-gravity. Without this section there is none.", {}});
  read_gravity(empty, origin, &out.back().keys);
  out.push_back({"contacts",
                 "Soft-sphere contacts (integrator/SSDEM.md). Without this section spheres pass through each "
                 "other. Give k_n, or max_overlap with reference_speed_m_s (not both; reference_speed_m_s only "
                 "with max_overlap); overlap_warn_fraction must not exceed overlap_stop_fraction.",
                 {}});
  read_contacts(empty, origin, false, &out.back().keys);
  out.push_back({"tides", "The solar tide. Without this section, or with enabled = false, there is none.", {}});
  read_tides(empty, origin, &out.back().keys);
  return out;
}

Scene parse_scene_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SceneError(path + ": cannot open scene file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_scene_text(text.str(), path);
}

const char* default_scene_text() {
  return R"(# Cairn's embedded default scene: a small rotating cloud collapsing under
# self-gravity with soft-sphere contacts (the paper's physics, reduced resolution).
[run]
t_end_s = 2.0e5
dt_s = "auto"
output_every_s = 5.0e4
seed = 1

[cloud]
n_particles = 2000
mass_kg = 4.19e18
particle_density_kg_m3 = 1000.0
a_sun_au = 1.0
radius_over_rhill = 0.6
f_rotation = 0.6

[gravity]
theta = 0.5

[contacts]
max_overlap = 0.2
reference_speed_m_s = 10.0
eps_n = 0.5
eps_t = 1.0
steps_per_collision = 20
)";
}

}  // namespace cairn
