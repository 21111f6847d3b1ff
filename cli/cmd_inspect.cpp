// cairn inspect FILE [--json]: validate one snapshot and summarise it.
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "cli/commands.hpp"
#include "core/formats.hpp"

#include <nlohmann/json.hpp>

namespace cairn::cli {

namespace {

// JSON through nlohmann-json in key order; a non-finite number is written as null.
std::string inspect_json(const std::string& path, const LoadedSnapshot& loaded, const Vec3& com, double mass,
                         double bound, const std::vector<std::string>& groups) {
  const Snapshot& s = loaded.snapshot;
  nlohmann::ordered_json j;
  j["file"] = path;
  j["format"] = loaded.format;
  j["variant"] = loaded.variant;
  j["n_particles"] = s.particles.size();
  j["time_s"] = s.time_s;
  j["step"] = s.step;
  j["total_mass_kg"] = mass;
  j["centre_of_mass_m"] = {com.x(), com.y(), com.z()};
  j["bounding_radius_m"] = bound;
  j["has_velocity"] = loaded.has_velocity;
  j["has_spin"] = loaded.has_spin;
  j["optional_groups"] = groups;
  j["n_contacts"] = s.contacts ? s.contacts->size() : 0;
  j["notes"] = loaded.notes;
  return j.dump() + "\n";
}

void inspect(const std::string& path, bool as_json) {
  const LoadedSnapshot loaded = load_snapshot_any(path);
  const Snapshot& s = loaded.snapshot;
  const Particles& p = s.particles;
  const Vec3 com = centre_of_mass_m(p);
  const double mass = total_mass_kg(p);
  const double bound = bounding_radius_m(p);
  std::vector<std::string> groups;
  if (s.contacts) groups.push_back("contacts");
  if (s.integrator) groups.push_back("integrator");
  if (s.cloud) groups.push_back("cloud");
  if (s.frame) groups.push_back("frame");
  if (s.scene) groups.push_back("scene");

  if (as_json) {
    std::cout << inspect_json(path, loaded, com, mass, bound, groups);
    return;
  }
  std::printf("file              %s\n", path.c_str());
  std::printf("format            %s (%s)\n", loaded.format.c_str(), loaded.variant.c_str());
  std::printf("particles         %zu\n", p.size());
  std::printf("time              %.6g s (step %llu)\n", s.time_s, static_cast<unsigned long long>(s.step));
  std::printf("total mass        %.6g kg\n", mass);
  std::printf("centre of mass    (%.6g, %.6g, %.6g) m\n", com.x(), com.y(), com.z());
  std::printf("bounding radius   %.6g m\n", bound);
  std::string list;
  for (const auto& g : groups) list += (list.empty() ? "" : ", ") + g;
  std::printf("optional groups   %s\n", list.empty() ? "(none)" : list.c_str());
  if (s.contacts) std::printf("contacts          %zu persistent\n", s.contacts->size());
  if (!loaded.has_velocity) std::printf("velocities        absent in the file (shown as zero)\n");
  if (!loaded.has_spin) std::printf("spins             absent in the file (shown as zero)\n");
  for (const auto& n : loaded.notes) std::printf("note              %s\n", n.c_str());
}

}  // namespace

void add_inspect_command(CLI::App& app) {
  auto* sub = app.add_subcommand(
      "inspect",
      "Validate a snapshot (Cairn HDF5 or another code's file) and print N, time, total mass,\n"
      "centre of mass, bounding radius and which optional groups it holds.");
  auto file = std::make_shared<std::string>();
  auto as_json = std::make_shared<bool>(false);
  sub->add_option("FILE", *file, "snapshot file")->required();
  sub->add_flag("--json", *as_json, "machine-readable output (one JSON object)");
  sub->callback([file, as_json] { inspect(*file, *as_json); });
}

}  // namespace cairn::cli
