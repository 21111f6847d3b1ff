#pragma once
// Who wrote an output folder of `cairn analyze` or `cairn report`: DIR/provenance.json,
// a sidecar beside the files it lists (their column layouts stay as they are, so every
// CSV reader keeps working). docs/README.md "Provenance" lists what each folder records.
#include <string>
#include <vector>

namespace cairn {

struct OutputProvenance {
  std::string command_line;  // the command that wrote the files, as typed ("" from a library call)
  std::string input;         // what they were made from: a snapshot, a run folder, a suite folder
};

inline constexpr const char* kProvenanceFileName = "provenance.json";

// The input as recorded: made absolute (symbolic links resolved) when it exists, else as given.
std::string recorded_input_path(const std::string& input);

// The record as JSON: command_line, code_version ("cairn 0.1.0 (commit abc123)"), version,
// git_commit, input (recorded_input_path), and `files` (names relative to the folder, in the order given).
std::string output_provenance_json(const OutputProvenance& p, const std::vector<std::string>& files);

// Writes directory/provenance.json atomically. Throws FileError.
void write_output_provenance(const std::string& directory, const OutputProvenance& p,
                             const std::vector<std::string>& files);

}  // namespace cairn
