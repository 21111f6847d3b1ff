#include "core/neighbours.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace cairn {

namespace {
constexpr std::size_t kParallelMinParticles = 4096;

// |a - b| < reach (overlap) or <= reach (touching), reach = (ra + rb) * factor + pad
// (pad = 0 and factor = 1 leave ra + rb bit for bit: x * 1 + 0 = x).
template <PairReach Reach>
inline bool within(const Vec3& a, const Vec3& b, double ra, double rb, double factor, double pad) {
  const double reach = (ra + rb) * factor + pad;
  const double d2 = (a - b).squaredNorm();
  if constexpr (Reach == PairReach::overlap) return d2 < reach * reach;
  else return d2 <= reach * reach;
}

template <PairReach Reach>
std::vector<IndexPair> brute_pairs(std::span<const Vec3> x, std::span<const double> r, double factor,
                                   double pad) {
  std::vector<IndexPair> pairs;
  for (std::uint32_t i = 0; i < x.size(); ++i)
    for (std::uint32_t j = i + 1; j < x.size(); ++j)
      if (within<Reach>(x[i], x[j], r[i], r[j], factor, pad)) pairs.emplace_back(i, j);
  return pairs;
}

// A run of `members` (cell-sorted particle indices) holding candidate partners.
struct Range {
  std::uint32_t begin, end;
};

// Counting sort of the particle indices by buf.cell_of (ascending index within a
// cell), plus cell-ordered copies of x and r so the scan reads memory in sequence.
void sort_by_cell(std::span<const Vec3> x, std::span<const double> r, std::size_t n_cells,
                  NeighbourSearchBuffers& buf) {
  const std::size_t n = x.size();
  buf.cell_start.assign(n_cells + 1, 0);
  buf.members.resize(n);
  for (std::size_t i = 0; i < n; ++i) ++buf.cell_start[buf.cell_of[i] + 1];
  for (std::size_t c = 0; c < n_cells; ++c) buf.cell_start[c + 1] += buf.cell_start[c];
  buf.fill.assign(buf.cell_start.begin(), buf.cell_start.end() - 1);
  for (std::uint32_t i = 0; i < n; ++i) buf.members[buf.fill[buf.cell_of[i]]++] = i;
  CAIRN_ASSERT(buf.cell_start[n_cells] == n);
  buf.sorted_x.resize(n);
  buf.sorted_r.resize(n);
  const std::ptrdiff_t n_i = static_cast<std::ptrdiff_t>(n);
#pragma omp parallel for schedule(static) if (n_i >= static_cast<std::ptrdiff_t>(kParallelMinParticles))
  for (std::ptrdiff_t k = 0; k < n_i; ++k) {
    buf.sorted_x[k] = x[buf.members[k]];
    buf.sorted_r[k] = r[buf.members[k]];
  }
}

// Tests every candidate of every particle; candidates_of(i, ranges) fills at most
// 27 disjoint ranges of `members` and returns their number. Each thread scans one
// contiguous block of i; blocks are concatenated in order and each i's partners
// are sorted, so the output is sorted by (i, j) whatever the number of threads.
template <PairReach Reach, class CandidatesOf>
void scan_candidates(std::span<const Vec3> x, std::span<const double> r, double factor, double pad,
                     NeighbourSearchBuffers& buf, std::vector<IndexPair>& pairs,
                     const CandidatesOf& candidates_of) {
  const std::size_t n = x.size();
  int n_threads = 1;
#ifdef _OPENMP
  // Small sets are not worth waking the team (the result is the same either way).
  if (n >= kParallelMinParticles) n_threads = omp_get_max_threads();
#endif
  if (buf.per_thread.size() < static_cast<std::size_t>(n_threads))
    buf.per_thread.resize(static_cast<std::size_t>(n_threads));
  for (auto& local : buf.per_thread) local.clear();
  const std::uint32_t* members = buf.members.data();
  const Vec3* sx = buf.sorted_x.data();
  const double* sr = buf.sorted_r.data();

#ifdef _OPENMP
#pragma omp parallel num_threads(n_threads)
#endif
  {
    int t = 0, nt = 1;
#ifdef _OPENMP
    t = omp_get_thread_num();
    nt = omp_get_num_threads();
#endif
    std::vector<IndexPair>& local = buf.per_thread[static_cast<std::size_t>(t)];
    const std::size_t begin = n * static_cast<std::size_t>(t) / static_cast<std::size_t>(nt);
    const std::size_t end = n * static_cast<std::size_t>(t + 1) / static_cast<std::size_t>(nt);
    Range ranges[27];
    for (std::size_t ii = begin; ii < end; ++ii) {
      const std::uint32_t i = static_cast<std::uint32_t>(ii);
      const int n_ranges = candidates_of(i, ranges);
      const std::size_t first = local.size();
      const Vec3 xi = x[i];
      const double ri = r[i];
      for (int q = 0; q < n_ranges; ++q)
        for (std::uint32_t k = ranges[q].begin; k < ranges[q].end; ++k) {
          const std::uint32_t j = members[k];
          // Both tests evaluated (no early branch on j > i, which mispredicts half the time).
          const bool hit = (j > i) & within<Reach>(xi, sx[k], ri, sr[k], factor, pad);
          if (hit) local.emplace_back(i, j);
        }
      // Insertion sort of this particle's few partners by j.
      for (std::size_t a = first + 1; a < local.size(); ++a) {
        const IndexPair v = local[a];
        std::size_t b = a;
        for (; b > first && local[b - 1].second > v.second; --b) local[b] = local[b - 1];
        local[b] = v;
      }
    }
  }
  std::size_t total = 0;
  for (int t = 0; t < n_threads; ++t) total += buf.per_thread[static_cast<std::size_t>(t)].size();
  pairs.reserve(total);
  for (int t = 0; t < n_threads; ++t) {
    const auto& local = buf.per_thread[static_cast<std::size_t>(t)];
    pairs.insert(pairs.end(), local.begin(), local.end());
  }
}

template <PairReach Reach>
void search_grid(std::span<const Vec3> x, std::span<const double> r, double factor, double pad,
                 NeighbourSearchBuffers& buf, std::vector<IndexPair>& pairs) {
  const std::size_t n = x.size();
  const double r_max = *std::max_element(r.begin(), r.end());
  Vec3 lo = x[0], hi = x[0];
  for (const Vec3& p : x) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  // Cell side = the largest reach 2 r_max (1 + tolerance) + pad, so partners lie in the 27 cells around.
  const double cell = 2.0 * r_max * factor + pad;
  if (!(cell > 0.0) || !std::isfinite(cell)) {
    pairs = brute_pairs<Reach>(x, r, factor, pad);
    return;
  }
  const double inv_cell = 1.0 / cell;
  // A cell index along one axis, clamped to [0, 2^40] before the cast: positions that blew up
  // (1e30 m) or are not finite must not overflow the integer; past the clamp they share the
  // last cell, which only adds candidates that the overlap test rejects.
  auto cell_coord = [&](double v, double origin) {
    const double c = std::floor((v - origin) * inv_cell);
    return c >= 0.0 ? static_cast<std::int64_t>(std::min(c, 0x1.0p40)) : std::int64_t{0};
  };
  const std::int64_t nx = cell_coord(hi.x(), lo.x()) + 1, ny = cell_coord(hi.y(), lo.y()) + 1,
                     nz = cell_coord(hi.z(), lo.z()) + 1;
  buf.cell_of.resize(n);

  if (static_cast<double>(nx) * static_cast<double>(ny) * static_cast<double>(nz) <=
      8.0 * static_cast<double>(n)) {
    // Compact set: a dense grid, whose three cells of a row are contiguous in `members`.
    auto clamp = [](std::int64_t c, std::int64_t n_cells) { return std::min(c, n_cells - 1); };
    const std::ptrdiff_t n_i = static_cast<std::ptrdiff_t>(n);
#pragma omp parallel for schedule(static) if (n_i >= static_cast<std::ptrdiff_t>(kParallelMinParticles))
    for (std::ptrdiff_t i = 0; i < n_i; ++i)
      buf.cell_of[i] = static_cast<std::uint32_t>(
          (clamp(cell_coord(x[i].z(), lo.z()), nz) * ny + clamp(cell_coord(x[i].y(), lo.y()), ny)) * nx +
          clamp(cell_coord(x[i].x(), lo.x()), nx));
    sort_by_cell(x, r, static_cast<std::size_t>(nx * ny * nz), buf);
    const std::uint32_t* start = buf.cell_start.data();
    const std::uint32_t* cell_of = buf.cell_of.data();
    scan_candidates<Reach>(x, r, factor, pad, buf, pairs, [&](std::uint32_t i, Range* ranges) {
      const std::int64_t c = cell_of[i];
      const std::int64_t cx = c % nx, cy = (c / nx) % ny, cz = c / (nx * ny);
      const std::int64_t x0 = std::max<std::int64_t>(cx - 1, 0), x1 = std::min(cx + 1, nx - 1);
      int count = 0;
      for (std::int64_t z = std::max<std::int64_t>(cz - 1, 0); z <= std::min(cz + 1, nz - 1); ++z)
        for (std::int64_t y = std::max<std::int64_t>(cy - 1, 0); y <= std::min(cy + 1, ny - 1); ++y) {
          const std::int64_t row = (z * ny + y) * nx;
          ranges[count++] = Range{start[row + x0], start[row + x1 + 1]};
        }
      return count;
    });
    return;
  }

  // Extended set (escapers far from a dense aggregate): the same cells hashed into
  // ~2N slots, so however far the set reaches the cells keep their size and an
  // aggregate is never piled into one cell. A slot shared by several cells only
  // adds candidates, which the overlap test rejects.
  std::size_t n_slots = 1;
  while (n_slots < 2 * n) n_slots <<= 1;
  const std::uint64_t slot_mask = n_slots - 1;
  auto slot_of = [slot_mask](std::int64_t cx, std::int64_t cy, std::int64_t cz) {
    std::uint64_t h = static_cast<std::uint64_t>(cx) * 0x9E3779B97F4A7C15ull;
    h ^= static_cast<std::uint64_t>(cy) * 0xC2B2AE3D27D4EB4Full + (h << 6) + (h >> 2);
    h ^= static_cast<std::uint64_t>(cz) * 0x165667B19E3779F9ull + (h << 6) + (h >> 2);
    return static_cast<std::uint32_t>((h ^ (h >> 29)) & slot_mask);
  };
  buf.coords.resize(3 * n);
  std::int64_t* coords = buf.coords.data();
  const std::ptrdiff_t n_i = static_cast<std::ptrdiff_t>(n);
#pragma omp parallel for schedule(static) if (n_i >= static_cast<std::ptrdiff_t>(kParallelMinParticles))
  for (std::ptrdiff_t i = 0; i < n_i; ++i) {
    coords[3 * i] = cell_coord(x[i].x(), lo.x());
    coords[3 * i + 1] = cell_coord(x[i].y(), lo.y());
    coords[3 * i + 2] = cell_coord(x[i].z(), lo.z());
    buf.cell_of[i] = slot_of(coords[3 * i], coords[3 * i + 1], coords[3 * i + 2]);
  }
  sort_by_cell(x, r, n_slots, buf);
  const std::uint32_t* start = buf.cell_start.data();
  scan_candidates<Reach>(x, r, factor, pad, buf, pairs, [&](std::uint32_t i, Range* ranges) {
    const std::int64_t cx = coords[3 * i], cy = coords[3 * i + 1], cz = coords[3 * i + 2];
    std::uint32_t slots[27];
    int count = 0;
    for (std::int64_t dz = -1; dz <= 1; ++dz)
      for (std::int64_t dy = -1; dy <= 1; ++dy)
        for (std::int64_t dx = -1; dx <= 1; ++dx) {
          const std::uint32_t s = slot_of(cx + dx, cy + dy, cz + dz);
          bool seen = false;  // a slot serving several neighbour cells is scanned once
          for (int q = 0; q < count; ++q) seen |= (slots[q] == s);
          if (!seen) {
            slots[count] = s;
            ranges[count++] = Range{start[s], start[s + 1]};
          }
        }
    return count;
  });
}

}  // namespace

std::vector<IndexPair> find_pairs_within_brute(std::span<const Vec3> x, std::span<const double> r,
                                               PairReach reach, double tolerance) {
  const double factor = 1.0 + tolerance;
  return reach == PairReach::overlap ? brute_pairs<PairReach::overlap>(x, r, factor, 0.0)
                                     : brute_pairs<PairReach::touching>(x, r, factor, 0.0);
}

void find_pairs_within(std::span<const Vec3> x, std::span<const double> r, PairReach reach,
                       double tolerance, NeighbourSearchBuffers& buf, std::vector<IndexPair>& pairs) {
  CAIRN_ASSERT(x.size() == r.size() && x.size() < (std::size_t{1} << 32));
  pairs.clear();
  if (x.size() < 2) return;
  // (r_i + r_j) * 1.0 is exact, so tolerance 0 tests the plain sum of radii.
  const double factor = 1.0 + tolerance;
  if (reach == PairReach::overlap) search_grid<PairReach::overlap>(x, r, factor, 0.0, buf, pairs);
  else search_grid<PairReach::touching>(x, r, factor, 0.0, buf, pairs);
}

void find_pairs_within_skin(std::span<const Vec3> x, std::span<const double> r, double skin_m,
                            NeighbourSearchBuffers& buf, std::vector<IndexPair>& pairs) {
  CAIRN_ASSERT(x.size() == r.size() && x.size() < (std::size_t{1} << 32));
  CAIRN_ASSERT(skin_m >= 0.0 && std::isfinite(skin_m));
  pairs.clear();
  if (x.size() < 2) return;
  search_grid<PairReach::overlap>(x, r, 1.0, skin_m, buf, pairs);
}

std::vector<IndexPair> find_pairs_within_skin_brute(std::span<const Vec3> x, std::span<const double> r,
                                                    double skin_m) {
  return brute_pairs<PairReach::overlap>(x, r, 1.0, skin_m);
}

std::vector<IndexPair> find_touching_pairs(std::span<const Vec3> x, std::span<const double> r,
                                           double tolerance) {
  NeighbourSearchBuffers buf;
  std::vector<IndexPair> pairs;
  find_pairs_within(x, r, PairReach::touching, tolerance, buf, pairs);
  return pairs;
}

std::vector<IndexPair> find_touching_pairs_brute(std::span<const Vec3> x, std::span<const double> r,
                                                 double tolerance) {
  return find_pairs_within_brute(x, r, PairReach::touching, tolerance);
}

}  // namespace cairn
