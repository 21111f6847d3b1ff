#include "analysis/output_provenance.hpp"

#include <filesystem>

#include <nlohmann/json.hpp>

#include "core/atomic_file.hpp"
#include "core/version.hpp"

namespace cairn {

std::string recorded_input_path(const std::string& input) {
  if (input.empty()) return input;
  std::error_code ec;
  const auto absolute = std::filesystem::weakly_canonical(std::filesystem::absolute(input), ec);
  return ec ? input : absolute.string();
}

std::string output_provenance_json(const OutputProvenance& p, const std::vector<std::string>& files) {
  nlohmann::ordered_json j;
  j["command_line"] = p.command_line;
  j["code_version"] = version_line();
  j["version"] = version();
  j["git_commit"] = git_commit();
  j["input"] = recorded_input_path(p.input);
  j["files"] = files;
  // Paths and command lines are bytes: one that is not UTF-8 is written as U+FFFD, not thrown.
  return j.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n";
}

void write_output_provenance(const std::string& directory, const OutputProvenance& p,
                             const std::vector<std::string>& files) {
  write_text_file_atomically((std::filesystem::path(directory) / kProvenanceFileName).string(),
                             output_provenance_json(p, files));
}

}  // namespace cairn
