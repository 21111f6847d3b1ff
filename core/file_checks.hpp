#pragma once
// Checks made before a file is opened or read whole, shared by every reader (snapshot,
// foreign formats, catalogues): a FIFO, device or socket would block or never end, and
// a (sparse) file larger than the machine's memory would end in bad_alloc.
#include <optional>
#include <string>

namespace cairn {

// Throws FileError "no such file", "is a folder, not a file" or "is not a regular file
// (a FIFO, device or socket); refused so that reading it cannot block".
void require_regular_file(const std::string& path);

// MemAvailable of /proc/meminfo in bytes; nullopt when it cannot be read.
std::optional<double> available_memory_bytes();

// Throws FileError naming `what` when `bytes` exceed the available memory.
void require_fits_in_memory(const std::string& path, double bytes, const std::string& what);

}  // namespace cairn
