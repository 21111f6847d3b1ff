#include "integrator/contact_search.hpp"

namespace cairn {

void find_overlapping_pairs(std::span<const Vec3> x, std::span<const double> r,
                            ContactSearchBuffers& buffers, std::vector<IndexPair>& pairs) {
  find_pairs_within(x, r, PairReach::overlap, 0.0, buffers, pairs);
}

std::vector<IndexPair> find_overlapping_pairs_brute(std::span<const Vec3> x, std::span<const double> r) {
  return find_pairs_within_brute(x, r, PairReach::overlap, 0.0);
}

}  // namespace cairn
