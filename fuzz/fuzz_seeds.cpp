// Writes the fuzzers' seed corpus: tiny byte-level fixtures of every variant,
// from the same layout-table writers the tests use. Usage: fuzz_seeds DIR
#include <cstdio>
#include <filesystem>
#include <limits>
#include <string>

#include "tests/core/format_fixtures.hpp"

using namespace cairn::fixtures;

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_seeds DIR\n");
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  for (const char* sub : {"ss", "ss_dem", "tipsy", "rebound"}) std::filesystem::create_directories(dir / sub);
  auto put = [&](const char* sub, const std::string& name, const std::vector<std::uint8_t>& bytes) {
    save((dir / sub / name).string(), bytes);
  };
  const std::vector<SsRecord> recs = {
      {1e-12, 3e-9, {0.1, -0.2, 0.3}, {1e-3, 2e-3, -3e-3}, {1, 2, 3}, 3, 0},
      {2e-12, 4e-9, {0.4, 0.5, 0.6}, {4e-3, 5e-3, 6e-3}, {0, 0, 1}, 8, -2}};
  put("ss", "standard-be", ss_standard(Endian::big, 0.5, recs));
  put("ss", "standard-le", ss_standard(Endian::little, 0.5, recs));
  put("ss", "reduced-be", ss_reduced(Endian::big, 0.5, recs));
  put("ss", "legacy-be", ss_standard(Endian::big, 0.5, recs, 0));
  put("ss_dem", "plain", ss_dem(0.5, {{1}, {0}}, 2, false));
  put("ss_dem", "dashpot-walls", ss_dem(0.5, {{1}, {}}, 1, true, 1));
  const std::vector<TipsyParticle> gas = {{0.5f, {1, 2, 3}, {0, 1, 0}, 0.1f}};
  const std::vector<TipsyParticle> dark = {{0.25f, {4, 5, 6}, {1, 0, 0}, 0.2f}};
  const std::vector<TipsyParticle> star = {{1.0f, {7, 8, 9}, {0, 0, 1}, 0.3f}};
  put("tipsy", "standard", tipsy(Endian::big, 1.0, gas, dark, star, false, false));
  put("tipsy", "native", tipsy(Endian::little, 1.0, gas, dark, star, false, false));
  put("tipsy", "native-double", tipsy(Endian::little, 1.0, gas, dark, star, true, true));
  put("tipsy", "standard-double-pos", tipsy(Endian::big, 1.0, {}, dark, {}, true, false));
  const std::vector<RebParticle> ps = {{0, 0, 0, 0, 0, 0, 1.0, 0.0, 7, 0x10}, {1, 0, 0, 0, 1, 0, 1e-3, 0.0, 9, 0}};
  put("rebound", "v4", rebound_archive("4.0.0", false,
                                       {{{"", 0, le_f64(0.0)}, {"", 1, le_f64(1.0)}, {"", 4, le_u32(2)},
                                         {"", 85, reb_particles_v3(ps)}, {"", 125, le_u32(3)}},
                                        {{"", 0, le_f64(1.0)}},
                                        {{"", 0, le_f64(2.0)}, {"", 85, reb_particles_v3(ps)}}}));
  Bytes names{Endian::little, {}};
  names.text("Sun");
  names.data.push_back(0);
  names.u64(0x10);
  put("rebound", "v5", rebound_archive("5.0.0", true,
                                       {{{"t", 0, le_f64(0.0)}, {"G", 0, le_f64(1.0)}, {"N", 0, le_u64(2)},
                                         {"N_active", 0, le_u64(std::numeric_limits<std::uint64_t>::max())},
                                         {"name_list", 0, names.data}, {"particles", 0, reb_particles_v5(ps)}},
                                        {{"t", 0, le_f64(1.0)}},
                                        {{"t", 0, le_f64(2.0)}, {"particles", 0, reb_particles_v5(ps)}}}));
  return 0;
}
