// libFuzzer: PKDGRAV ss reader, and the writer on whatever it decoded.
#include <cstdint>
#include <cstdlib>
#include <span>

#include "core/error.hpp"
#include "core/formats/ss.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  try {
    const cairn::formats::SsFile f = cairn::formats::parse_ss(bytes, "fuzz");
    if (f.reduced) return 0;
    // Standard records in unit 1 re-encode to the same number of bytes.
    cairn::Snapshot snap;
    snap.time_s = f.time;
    snap.particles = f.particles;
    cairn::formats::SsWriteOptions w;
    w.length_unit_m = w.mass_unit_kg = w.time_unit_s = 1.0;
    w.color = f.color;
    w.org_idx = f.org_idx;
    if (f.variant == "standard-be" &&
        cairn::formats::encode_ss(snap, w, "fuzz").size() != size)
      std::abort();
  } catch (const cairn::Error&) {
  }
  return 0;
}
