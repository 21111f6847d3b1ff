#pragma once
// The command line as typed (kept by main for provenance records), and the record of a
// converted file: its source, format and every unit decision (core/snapshot.hpp).
#include <string>

#include "core/formats.hpp"
#include "core/snapshot.hpp"

namespace cairn::cli {

void set_command_line(int argc, const char* const* argv);
// Every argument, shell-quoted where needed: "cairn convert 'my file.ss' out.h5".
const std::string& command_line();

// Which flags overrode the units (named in the record instead of "user override").
struct UnitFlags {
  bool length = false, mass = false, time = false;
};

// The record of `cairn convert`: source file, format, snapshot index, the code units
// with where each came from, the reader's notes, this command and the code version.
ProvenanceRecord conversion_provenance(const std::string& source_path, const LoadedSnapshot& loaded,
                                       const std::optional<CodeUnits>& units, const UnitFlags& flags);

// The record as one JSON object (the sidecar OUT.provenance.json of an ss output).
std::string provenance_json(const ProvenanceRecord& p);

}  // namespace cairn::cli
