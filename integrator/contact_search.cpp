#include "integrator/contact_search.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace cairn {

namespace {

// Below these sizes the loops run on one thread (waking the team costs more); the
// result is the same either way.
constexpr std::size_t kParallelMinParticles = 4096;
constexpr std::size_t kParallelMinCandidates = 16384;

int threads_for(std::size_t items, std::size_t min_items) {
#ifdef _OPENMP
  if (items >= min_items) return omp_get_max_threads();
#endif
  (void)items;
  (void)min_items;
  return 1;
}

int thread_id() {
#ifdef _OPENMP
  return omp_get_thread_num();
#else
  return 0;
#endif
}

// The team's actual size (it may be smaller than asked for): the blocks are split by it.
int team_size() {
#ifdef _OPENMP
  return omp_get_num_threads();
#else
  return 1;
#endif
}

// The two largest of a set of non-negative values (NaN counts as +inf).
struct TopTwo {
  double first = 0.0, second = 0.0;
  void add(double v) {
    if (std::isnan(v)) v = std::numeric_limits<double>::infinity();  // forces a rebuild
    if (v > first) {
      second = first;
      first = v;
    } else if (v > second) {
      second = v;
    }
  }
};

// Squared displacement of the two particles that moved most since the reference,
// or +inf when a radius changed.
TopTwo largest_displacements_sq(std::span<const Vec3> x, std::span<const double> r,
                                const ContactSearchBuffers& buf) {
  const std::size_t n = x.size();
  const int n_threads = threads_for(n, kParallelMinParticles);
  std::vector<TopTwo> local(static_cast<std::size_t>(n_threads));
  const Vec3* x0 = buf.reference_m.data();
  const double* r0 = buf.reference_radius_m.data();
#ifdef _OPENMP
#pragma omp parallel num_threads(n_threads)
#endif
  {
    const int t = thread_id();
    const int nt = team_size();
    TopTwo top;
    const std::size_t begin = n * static_cast<std::size_t>(t) / static_cast<std::size_t>(nt);
    const std::size_t end = n * static_cast<std::size_t>(t + 1) / static_cast<std::size_t>(nt);
    bool radius_changed = false;
    for (std::size_t i = begin; i < end; ++i) {
      top.add((x[i] - x0[i]).squaredNorm());
      radius_changed |= (r[i] != r0[i]);
    }
    if (radius_changed) top.add(std::numeric_limits<double>::infinity());
    local[static_cast<std::size_t>(t)] = top;
  }
  TopTwo all;
  for (const TopTwo& t : local) {
    all.add(t.first);
    all.add(t.second);
  }
  return all;
}

// pairs_out = the candidates that overlap now, in the candidates' order. The test is
// the neighbour search's own (core/neighbours.cpp `within`, overlap, tolerance 0):
// |x_i - x_j|^2 < (r_i + r_j)^2 with the same operands, so the pairs are the same bits.
void filter_overlapping(std::span<const Vec3> x, std::span<const double> r, ContactSearchBuffers& buf,
                        std::vector<IndexPair>& pairs) {
  const std::vector<IndexPair>& cand = buf.candidates;
  const std::size_t m = cand.size();
  const int n_threads = threads_for(m, kParallelMinCandidates);
  if (buf.per_thread.size() < static_cast<std::size_t>(n_threads))
    buf.per_thread.resize(static_cast<std::size_t>(n_threads));
  for (auto& l : buf.per_thread) l.clear();
#ifdef _OPENMP
#pragma omp parallel num_threads(n_threads)
#endif
  {
    const int t = thread_id();
    const int nt = team_size();
    std::vector<IndexPair>& local = buf.per_thread[static_cast<std::size_t>(t)];
    const std::size_t begin = m * static_cast<std::size_t>(t) / static_cast<std::size_t>(nt);
    const std::size_t end = m * static_cast<std::size_t>(t + 1) / static_cast<std::size_t>(nt);
    for (std::size_t k = begin; k < end; ++k) {
      const auto [i, j] = cand[k];
      const double reach = (r[i] + r[j]) * 1.0 + 0.0;  // as `within` (factor 1, pad 0)
      if ((x[i] - x[j]).squaredNorm() < reach * reach) local.push_back(cand[k]);
    }
  }
  // Blocks in order: the output keeps the candidates' (i, j) order for any thread count.
  pairs.clear();
  for (int t = 0; t < n_threads; ++t) {
    const auto& local = buf.per_thread[static_cast<std::size_t>(t)];
    pairs.insert(pairs.end(), local.begin(), local.end());
  }
}

void rebuild(std::span<const Vec3> x, std::span<const double> r, double r_max, ContactSearchBuffers& buf) {
  buf.skin_m = buf.skin_over_radius * r_max;
  find_pairs_within_skin(x, r, buf.skin_m, buf.grid, buf.candidates);
  buf.reference_m.assign(x.begin(), x.end());
  buf.reference_radius_m.assign(r.begin(), r.end());
  // SEARCH.md sec. 2: reuse is safe while d_1 + d_2 <= s, less a rounding margin far
  // above the few ulps of relative error the distance tests carry.
  buf.allowed_m = buf.skin_m - 1e-9 * (buf.skin_m + 2.0 * r_max);
  ++buf.rebuilds;
}

}  // namespace

bool update_pair_candidates(std::span<const Vec3> x, std::span<const double> r, ContactSearchBuffers& buf) {
  CAIRN_ASSERT(x.size() == r.size() && x.size() < (std::size_t{1} << 32));
  if (x.size() < 2) {
    buf.candidates.clear();
    buf.reset();
    return true;
  }
  if (!(buf.skin_over_radius > 0.0)) {  // no list: a fresh search
    find_pairs_within(x, r, PairReach::overlap, 0.0, buf.grid, buf.candidates);
    buf.reset();
    return true;
  }
  bool need = buf.reference_m.size() != x.size();
  if (!need) {
    const TopTwo d = largest_displacements_sq(x, r, buf);
    // Pair (i, j) overlaps now and |x_i - x0_i| + |x_j - x0_j| <= s  =>  it was within
    // r_i + r_j + s at the rebuild (triangle inequality), so it is a candidate.
    need = !(std::sqrt(d.first) + std::sqrt(d.second) <= buf.allowed_m);
  }
  if (!need) return false;
  const double r_max = *std::max_element(r.begin(), r.end());
  if (!(r_max > 0.0) || !std::isfinite(r_max)) {  // degenerate radii: the plain search
    find_pairs_within(x, r, PairReach::overlap, 0.0, buf.grid, buf.candidates);
    buf.reset();
    return true;
  }
  rebuild(x, r, r_max, buf);
  return true;
}

void find_overlapping_pairs(std::span<const Vec3> x, std::span<const double> r, ContactSearchBuffers& buf,
                            std::vector<IndexPair>& pairs) {
  ++buf.searches;
  if (x.size() < 2 || !(buf.skin_over_radius > 0.0)) {  // no list: a fresh search, nothing kept
    pairs.clear();
    if (x.size() >= 2) find_pairs_within(x, r, PairReach::overlap, 0.0, buf.grid, pairs);
    buf.candidates.clear();
    buf.reset();
    return;
  }
  update_pair_candidates(x, r, buf);
  // (Where the list is the plain search's overlaps, filtering keeps every one: the test is
  // the same, with the same operands.)
  filter_overlapping(x, r, buf, pairs);
}

std::vector<IndexPair> find_overlapping_pairs_brute(std::span<const Vec3> x, std::span<const double> r) {
  return find_pairs_within_brute(x, r, PairReach::overlap, 0.0);
}

}  // namespace cairn
