#include "stats/suite.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <toml.hpp>

#include "core/error.hpp"
#include "core/text.hpp"
#include "stats/csv_table.hpp"

namespace cairn::stats {

namespace {

// Sections in the order docs/scene.md lists them; others follow alphabetically.
const std::vector<std::string> known_section_order = {"run", "cloud", "gravity", "contacts", "tides"};

SceneValue from_toml(const toml::value& v, const std::string& origin, const std::string& key) {
  if (v.is_integer()) return {static_cast<long long>(v.as_integer())};
  if (v.is_floating()) return {v.as_floating()};
  if (v.is_boolean()) return {v.as_boolean()};
  if (v.is_string()) return {std::string(v.as_string().str)};
  if (v.is_array()) {
    std::vector<SceneValue> items;
    for (const auto& item : v.as_array()) items.push_back(from_toml(item, origin, key));
    return {items};
  }
  throw FileError(origin, key, "only numbers, booleans, strings and arrays of them are supported here");
}

std::vector<std::string> sorted_keys(const toml::table& t) {
  std::vector<std::string> keys;
  for (const auto& [k, v] : t) keys.push_back(k);
  std::sort(keys.begin(), keys.end());
  return keys;
}

FlatScene flat_scene_from_table(const toml::table& table, const std::string& origin) {
  FlatScene scene;
  std::vector<std::string> section_names;
  for (const auto& key : sorted_keys(table)) {
    const toml::value& v = table.at(key);
    if (v.is_table()) {
      section_names.push_back(key);
    } else {
      scene.top_level.emplace_back(key, from_toml(v, origin, key));
    }
  }
  std::stable_sort(section_names.begin(), section_names.end(), [](const std::string& a, const std::string& b) {
    auto rank = [](const std::string& s) {
      auto it = std::find(known_section_order.begin(), known_section_order.end(), s);
      return static_cast<std::size_t>(it - known_section_order.begin());
    };
    return rank(a) < rank(b);
  });
  for (const auto& name : section_names) {
    std::vector<std::pair<std::string, SceneValue>> entries;
    const toml::table& section = table.at(name).as_table();
    for (const auto& key : sorted_keys(section)) {
      const toml::value& v = section.at(key);
      if (v.is_table()) throw FileError(origin, "[" + name + "] " + key, "nested tables are not scene keys");
      entries.emplace_back(key, from_toml(v, origin, "[" + name + "] " + key));
    }
    scene.sections.emplace_back(name, std::move(entries));
  }
  return scene;
}

toml::value parse_toml(const std::string& text, const std::string& origin) {
  require_utf8(text, origin);
  std::istringstream in(text);
  try {
    return toml::parse(in, origin);
  } catch (const std::exception& e) {
    throw FileError(origin, "", std::string("not valid TOML: ") + e.what());
  }
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(path, "", "cannot open for reading");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string sanitize(const std::string& s) {
  std::string out;
  for (char c : s) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
                    c == '_';
    out += ok ? c : '_';
  }
  return out;
}

std::string name_fragment(const SceneValue& v) {
  if (auto* d = std::get_if<double>(&v.value)) return format_number(*d);
  if (auto* i = std::get_if<long long>(&v.value)) return std::to_string(*i);
  if (auto* b = std::get_if<bool>(&v.value)) return *b ? "on" : "off";
  if (auto* s = std::get_if<std::string>(&v.value)) return *s;
  return "arr";
}

bool same_value(const SceneValue& a, const SceneValue& b) { return toml_literal(a) == toml_literal(b); }

std::uint64_t positive_integer(const toml::value& v, const std::string& origin, const std::string& key) {
  if (!v.is_integer() || v.as_integer() < 1) throw FileError(origin, key, "must be an integer >= 1");
  return static_cast<std::uint64_t>(v.as_integer());
}

const std::set<std::string> known_suite_keys = {"name", "description", "caveat", "seed_base", "runs_per_point",
                                                "base_scene", "base", "group"};
const std::set<std::string> known_group_keys = {"suite", "runs_per_point", "set", "axis"};
const std::set<std::string> known_axis_keys = {"keys", "label", "values"};

void reject_unknown(const toml::table& t, const std::set<std::string>& known, const std::string& origin,
                    const std::string& where) {
  for (const auto& [k, v] : t) {
    if (!known.count(k)) {
      std::string allowed;
      for (const auto& a : known) allowed += (allowed.empty() ? "" : ", ") + a;
      throw FileError(origin, where + k, "unknown key (allowed: " + allowed + ")");
    }
  }
}

}  // namespace

std::string toml_literal(const SceneValue& v) {
  if (auto* d = std::get_if<double>(&v.value)) {
    std::string s = format_number(*d);
    if (s == "inf") return "inf";
    if (s == "-inf") return "-inf";
    if (s.empty()) return "nan";
    if (s.find_first_of(".eE") == std::string::npos) s += ".0";  // keep it a TOML float
    return s;
  }
  if (auto* i = std::get_if<long long>(&v.value)) return std::to_string(*i);
  if (auto* b = std::get_if<bool>(&v.value)) return *b ? "true" : "false";
  if (auto* s = std::get_if<std::string>(&v.value)) {
    std::string out = "\"";
    for (char c : *s) {
      if (c == '"' || c == '\\') out += '\\';
      out += c;
    }
    return out + "\"";
  }
  const auto& items = std::get<std::vector<SceneValue>>(v.value);
  std::string out = "[";
  for (std::size_t i = 0; i < items.size(); ++i) out += (i ? ", " : "") + toml_literal(items[i]);
  return out + "]";
}

void set_scene_value(FlatScene& scene, const std::string& dotted_key, const SceneValue& value) {
  const auto dot = dotted_key.find('.');
  auto set_in = [&](std::vector<std::pair<std::string, SceneValue>>& entries, const std::string& key) {
    for (auto& [k, v] : entries) {
      if (k == key) {
        v = value;
        return;
      }
    }
    entries.emplace_back(key, value);
  };
  if (dot == std::string::npos) {
    set_in(scene.top_level, dotted_key);
    return;
  }
  const std::string section = dotted_key.substr(0, dot);
  const std::string key = dotted_key.substr(dot + 1);
  if (section.empty() || key.empty() || key.find('.') != std::string::npos)
    throw Error("scene key '" + dotted_key + "' must be 'section.key'");
  for (auto& [name, entries] : scene.sections) {
    if (name == section) {
      set_in(entries, key);
      return;
    }
  }
  scene.sections.push_back({section, {{key, value}}});
}

std::string scene_to_toml(const FlatScene& scene) {
  std::string out;
  for (const auto& [k, v] : scene.top_level) out += k + " = " + toml_literal(v) + "\n";
  for (const auto& [name, entries] : scene.sections) {
    out += (out.empty() ? "" : "\n") + std::string("[") + name + "]\n";
    for (const auto& [k, v] : entries) out += k + " = " + toml_literal(v) + "\n";
  }
  return out;
}

FlatScene flat_scene_from_toml_text(const std::string& text, const std::string& origin) {
  const toml::value root = parse_toml(text, origin);
  return flat_scene_from_table(root.as_table(), origin);
}

namespace {

// One [[group.axis]] table, named `aw` in messages ("group[1].axis[2]").
SuiteAxis parse_axis(const toml::value& value, const std::string& origin, const std::string& aw) {
  if (!value.is_table()) throw FileError(origin, aw, "must be a table");
  const toml::table& at = value.as_table();
  reject_unknown(at, known_axis_keys, origin, aw + ".");
  SuiteAxis axis;
  if (!at.count("keys") || !at.at("keys").is_array() || at.at("keys").as_array().empty())
    throw FileError(origin, aw + ".keys", "required: an array of \"section.key\" strings");
  for (const auto& k : at.at("keys").as_array()) {
    if (!k.is_string()) throw FileError(origin, aw + ".keys", "entries must be strings");
    const std::string key = k.as_string().str;
    if (key == "run.seed") throw FileError(origin, aw + ".keys", "run.seed is set per run from seed_base");
    axis.keys.push_back(key);
  }
  if (at.count("label")) {
    if (!at.at("label").is_string()) throw FileError(origin, aw + ".label", "must be a string");
    axis.label = sanitize(at.at("label").as_string().str);
  } else {
    const std::string& k = axis.keys.front();
    axis.label = sanitize(k.substr(k.find('.') == std::string::npos ? 0 : k.find('.') + 1));
  }
  if (!at.count("values") || !at.at("values").is_array() || at.at("values").as_array().empty())
    throw FileError(origin, aw + ".values", "required: a non-empty array");
  for (const auto& v : at.at("values").as_array()) {
    std::vector<SceneValue> tuple;
    if (axis.keys.size() == 1) {
      tuple.push_back(from_toml(v, origin, aw + ".values"));
    } else {
      if (!v.is_array() || v.as_array().size() != axis.keys.size())
        throw FileError(origin, aw + ".values",
                        "each value must be an array of " + std::to_string(axis.keys.size()) +
                            " entries, one per key");
      for (const auto& item : v.as_array()) tuple.push_back(from_toml(item, origin, aw + ".values"));
    }
    axis.values.push_back(std::move(tuple));
  }
  return axis;
}

}  // namespace

Suite parse_suite_text(const std::string& text, const std::string& origin, const std::string& base_directory) {
  const toml::value root = parse_toml(text, origin);
  const toml::table& t = root.as_table();
  reject_unknown(t, known_suite_keys, origin, "");
  Suite suite;
  suite.source_text = text;
  suite.origin = origin;
  if (t.count("name")) {
    if (!t.at("name").is_string()) throw FileError(origin, "name", "must be a string");
    suite.name = t.at("name").as_string().str;
  }
  if (t.count("description") && t.at("description").is_string())
    suite.description = t.at("description").as_string().str;
  if (t.count("caveat")) {
    if (!t.at("caveat").is_string()) throw FileError(origin, "caveat", "must be a string");
    suite.caveat = t.at("caveat").as_string().str;
  }
  if (t.count("seed_base")) suite.seed_base = positive_integer(t.at("seed_base"), origin, "seed_base");
  std::uint64_t default_runs = 1;
  if (t.count("runs_per_point")) default_runs = positive_integer(t.at("runs_per_point"), origin, "runs_per_point");

  const bool has_inline = t.count("base") > 0;
  const bool has_path = t.count("base_scene") > 0;
  if (has_inline == has_path)
    throw FileError(origin, "base / base_scene", "give exactly one: an inline [base] scene or base_scene = \"path\"");
  if (has_inline) {
    if (!t.at("base").is_table()) throw FileError(origin, "base", "must be a table (the base scene)");
    suite.base = flat_scene_from_table(t.at("base").as_table(), origin);
  } else {
    if (!t.at("base_scene").is_string()) throw FileError(origin, "base_scene", "must be a path string");
    std::filesystem::path p(std::string(t.at("base_scene").as_string().str));
    if (p.is_relative()) p = std::filesystem::path(base_directory) / p;
    suite.base = flat_scene_from_toml_text(read_text(p.string()), p.string());
  }

  if (!t.count("group") || !t.at("group").is_array() || t.at("group").as_array().empty())
    throw FileError(origin, "group", "at least one [[group]] is required");
  const auto& groups = t.at("group").as_array();
  for (std::size_t g = 0; g < groups.size(); ++g) {
    const std::string where = "group[" + std::to_string(g + 1) + "]";
    if (!groups[g].is_table()) throw FileError(origin, where, "must be a table");
    const toml::table& gt = groups[g].as_table();
    reject_unknown(gt, known_group_keys, origin, where + ".");
    SuiteGroup group;
    group.runs_per_point = default_runs;
    group.suite_label = std::to_string(g + 1);
    if (gt.count("suite")) {
      const toml::value& s = gt.at("suite");
      if (s.is_string()) group.suite_label = s.as_string().str;
      else if (s.is_integer()) group.suite_label = std::to_string(s.as_integer());
      else throw FileError(origin, where + ".suite", "must be a string or an integer");
      if (group.suite_label.empty() || sanitize(group.suite_label) != group.suite_label ||
          group.suite_label.find('_') != std::string::npos)
        throw FileError(origin, where + ".suite", "use letters, digits and '.' only");
    }
    if (gt.count("runs_per_point"))
      group.runs_per_point = positive_integer(gt.at("runs_per_point"), origin, where + ".runs_per_point");
    if (gt.count("set")) {
      if (!gt.at("set").is_table()) throw FileError(origin, where + ".set", "must be a table of scene sections");
      const FlatScene fixed = flat_scene_from_table(gt.at("set").as_table(), origin);
      for (const auto& [k, v] : fixed.top_level) group.fixed.emplace_back(k, v);
      for (const auto& [section, entries] : fixed.sections)
        for (const auto& [k, v] : entries) group.fixed.emplace_back(section + "." + k, v);
    }
    if (gt.count("axis")) {
      if (!gt.at("axis").is_array()) throw FileError(origin, where + ".axis", "must be an array of tables");
      const auto& axes = gt.at("axis").as_array();
      for (std::size_t a = 0; a < axes.size(); ++a)
        group.axes.push_back(parse_axis(axes[a], origin, where + ".axis[" + std::to_string(a + 1) + "]"));
    }
    suite.groups.push_back(std::move(group));
  }
  // The number of runs, before anything is expanded: a suite past the cap is refused at
  // once (runs_per_point = 1e9 would otherwise expand for hours and then exhaust memory).
  std::uint64_t total = 0;
  for (std::size_t g = 0; g < suite.groups.size(); ++g) {
    std::uint64_t n = suite.groups[g].runs_per_point;
    for (const auto& axis : suite.groups[g].axes)
      n = n > kMaxSuiteRuns ? n : n * static_cast<std::uint64_t>(axis.values.size());  // no overflow: both capped
    total = std::min<std::uint64_t>(total + std::min<std::uint64_t>(n, kMaxSuiteRuns + 1), kMaxSuiteRuns + 1);
    if (total > kMaxSuiteRuns)
      throw FileError(origin, "group " + std::to_string(g + 1),
                      "the suite expands to more than " + std::to_string(kMaxSuiteRuns) +
                          " runs (runs_per_point x grid points, summed over the groups); split it into several suites");
  }
  return suite;
}

Suite parse_suite_file(const std::string& path) {
  const std::string dir = std::filesystem::path(path).parent_path().string();
  return parse_suite_text(read_text(path), path, dir.empty() ? "." : dir);
}

std::vector<SuiteRun> expand_suite(const Suite& suite) {
  std::uint64_t total = 0;  // a Suite built by hand is held to the parser's cap too
  for (const SuiteGroup& group : suite.groups) {
    std::uint64_t n = std::min<std::uint64_t>(group.runs_per_point, kMaxSuiteRuns + 1);
    for (const auto& axis : group.axes) n = std::min<std::uint64_t>(n * axis.values.size(), kMaxSuiteRuns + 1);
    total = std::min<std::uint64_t>(total + n, kMaxSuiteRuns + 1);
  }
  if (total > kMaxSuiteRuns)
    throw FileError(suite.origin, "group", "the suite expands to more than " + std::to_string(kMaxSuiteRuns) + " runs");
  std::vector<SuiteRun> runs;
  std::set<std::string> names;
  std::uint64_t global_index = 0;
  for (const SuiteGroup& group : suite.groups) {
    std::size_t n_points = 1;
    for (const auto& axis : group.axes) n_points *= axis.values.size();
    for (std::size_t point = 0; point < n_points; ++point) {
      // Mixed-radix index: the last axis varies fastest.
      std::vector<std::size_t> choice(group.axes.size());
      std::size_t rest = point;
      for (std::size_t a = group.axes.size(); a-- > 0;) {
        choice[a] = rest % group.axes[a].values.size();
        rest /= group.axes[a].values.size();
      }
      FlatScene scene = suite.base;
      std::vector<std::pair<std::string, std::string>> parameters;
      for (const auto& [k, v] : group.fixed) {
        set_scene_value(scene, k, v);
        parameters.emplace_back(k, toml_literal(v));
      }
      std::string stem = "s" + group.suite_label;
      for (std::size_t a = 0; a < group.axes.size(); ++a) {
        const SuiteAxis& axis = group.axes[a];
        const auto& tuple = axis.values[choice[a]];
        for (std::size_t k = 0; k < axis.keys.size(); ++k) {
          set_scene_value(scene, axis.keys[k], tuple[k]);
          parameters.emplace_back(axis.keys[k], toml_literal(tuple[k]));
        }
        const bool all_same =
            std::all_of(tuple.begin(), tuple.end(), [&](const SceneValue& v) { return same_value(v, tuple[0]); });
        std::string fragment = name_fragment(tuple[0]);
        if (!all_same)
          for (std::size_t k = 1; k < tuple.size(); ++k) fragment += "_" + name_fragment(tuple[k]);
        stem += "-" + axis.label + sanitize(fragment);
      }
      for (std::uint64_t r = 1; r <= group.runs_per_point; ++r) {
        SuiteRun run;
        run.suite_label = group.suite_label;
        run.point_index = point;
        run.run_index = r;
        run.seed = suite.seed_base + global_index++;
        char index[16];
        std::snprintf(index, sizeof index, "-r%02llu", static_cast<unsigned long long>(r));
        run.name = stem + index;
        run.parameters = parameters;
        FlatScene with_seed = scene;
        set_scene_value(with_seed, "run.seed", SceneValue{static_cast<long long>(run.seed)});
        run.scene_text = "# run " + run.name + " of suite " + (suite.name.empty() ? "(unnamed)" : suite.name) +
                         ", written by cairn suite\n" + scene_to_toml(with_seed);
        if (!names.insert(run.name).second)
          throw FileError(suite.origin, "group", "two runs would both be named '" + run.name +
                                                     "' (give the groups different suite labels or axes labels)");
        runs.push_back(std::move(run));
      }
    }
  }
  return runs;
}

std::string suite_label_from_run_name(const std::string& name) {
  const auto dash = name.find('-');
  if (name.size() >= 3 && name[0] == 's' && dash != std::string::npos && dash > 1) return name.substr(1, dash - 1);
  return "1";
}

}  // namespace cairn::stats
