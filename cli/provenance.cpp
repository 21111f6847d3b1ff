#include "cli/provenance.hpp"

#include <cmath>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "core/version.hpp"

namespace cairn::cli {

namespace {

std::string& stored_command_line() {
  static std::string line;
  return line;
}

// POSIX shell quoting: 'it'\''s' for anything beyond plain word characters.
std::string shell_word(const std::string& s) {
  const bool plain = !s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                                       "0123456789_-+=./:,@%") == std::string::npos;
  if (plain) return s;
  std::string out = "'";
  for (const char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string unit_source(const std::string& source, bool flag_given, const char* flag) {
  if (flag_given) return std::string("user override (") + flag + ")";
  return source;
}

}  // namespace

void set_command_line(int argc, const char* const* argv) {
  std::string line;
  for (int i = 0; i < argc; ++i) line += (i ? " " : "") + shell_word(argv[i]);
  stored_command_line() = line;
}

const std::string& command_line() { return stored_command_line(); }

ProvenanceRecord conversion_provenance(const std::string& source_path, const LoadedSnapshot& loaded,
                                       const std::optional<CodeUnits>& units, const UnitFlags& flags) {
  ProvenanceRecord p;
  p.command_line = command_line();
  p.code_version = version_line();
  std::error_code ec;
  const auto absolute = std::filesystem::weakly_canonical(std::filesystem::absolute(source_path), ec);
  p.source_path = ec ? source_path : absolute.string();
  p.source_format = loaded.format;
  p.source_variant = loaded.variant;
  p.source_snapshot_index = loaded.snapshot_index;
  p.source_n_snapshots = loaded.n_snapshots_in_file;
  if (units) {
    p.length_unit_m = units->length_m;
    p.mass_unit_kg = units->mass_kg;
    p.time_unit_s = units->time_s;
    p.G_code = units->G_code;
    p.length_unit_source = unit_source(units->length_source, flags.length, "--length-unit-m");
    p.mass_unit_source = unit_source(units->mass_source, flags.mass, "--mass-unit-kg");
    p.time_unit_source = unit_source(units->time_source, flags.time, "--time-unit-s");
  }
  p.notes = loaded.notes;
  if (const auto& earlier = loaded.snapshot.provenance)
    p.notes.push_back("the source was itself converted from " + earlier->source_path + " (" + earlier->source_format +
                      ") by: " + earlier->command_line);
  return p;
}

std::string provenance_json(const ProvenanceRecord& p) {
  // JSON has no inf or NaN: a missing or non-finite number is written as null (the unit
  // flags refuse non-finite values, so a null means "not known").
  const auto number = [](const std::optional<double>& x) {
    return x && std::isfinite(*x) ? nlohmann::ordered_json(*x) : nlohmann::ordered_json(nullptr);
  };
  const nlohmann::ordered_json j = {
      {"command_line", p.command_line}, {"code_version", p.code_version}, {"source_path", p.source_path},
      {"source_format", p.source_format}, {"source_variant", p.source_variant},
      {"source_snapshot_index", p.source_snapshot_index}, {"source_n_snapshots", p.source_n_snapshots},
      {"length_unit_m", number(p.length_unit_m)}, {"mass_unit_kg", number(p.mass_unit_kg)},
      {"time_unit_s", number(p.time_unit_s)}, {"G_code", number(p.G_code)},
      {"length_unit_source", p.length_unit_source}, {"mass_unit_source", p.mass_unit_source},
      {"time_unit_source", p.time_unit_source}, {"notes", p.notes}};
  // A file name that is not UTF-8 is written with U+FFFD for its bad bytes instead of
  // nlohmann-json's exception (an "internal error").
  return j.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n";
}

}  // namespace cairn::cli
