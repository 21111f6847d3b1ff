#pragma once
// Write-then-rename, so that no partial output ever appears under a final name.
#include <functional>
#include <string>

namespace cairn {

// Calls write(tmp_path) with a temporary path next to `final_path`, then renames
// it onto `final_path`. On any exception the temporary file is removed and the
// exception propagates; `final_path` is untouched.
void write_file_atomically(const std::string& final_path,
                           const std::function<void(const std::string& tmp_path)>& write);

// Convenience: atomically write a whole text file.
void write_text_file_atomically(const std::string& final_path, const std::string& text);

}  // namespace cairn
