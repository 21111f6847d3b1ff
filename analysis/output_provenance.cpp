#include "analysis/output_provenance.hpp"

#include <filesystem>

#include <nlohmann/json.hpp>

#include "core/atomic_file.hpp"
#include "core/version.hpp"

namespace cairn {

std::string output_provenance_json(const OutputProvenance& p, const std::vector<std::string>& files) {
  nlohmann::ordered_json j;
  j["command_line"] = p.command_line;
  j["code_version"] = version_line();
  j["version"] = version();
  j["git_commit"] = git_commit();
  std::error_code ec;  // the input as an absolute path when it exists, as given otherwise
  const auto absolute = std::filesystem::weakly_canonical(std::filesystem::absolute(p.input), ec);
  j["input"] = p.input.empty() || ec ? p.input : absolute.string();
  j["files"] = files;
  return j.dump(2) + "\n";
}

void write_output_provenance(const std::string& directory, const OutputProvenance& p,
                             const std::vector<std::string>& files) {
  write_text_file_atomically((std::filesystem::path(directory) / kProvenanceFileName).string(),
                             output_provenance_json(p, files));
}

}  // namespace cairn
