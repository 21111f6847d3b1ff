#include "integrator/contact_search.hpp"

#include <algorithm>
#include <cmath>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace cairn {

namespace {
constexpr std::size_t kParallelMinParticles = 4096;

inline bool overlapping(const Vec3& a, const Vec3& b, double ra, double rb) {
  const double reach = ra + rb;
  return (a - b).squaredNorm() < reach * reach;
}
}  // namespace

std::vector<IndexPair> find_overlapping_pairs_brute(std::span<const Vec3> x,
                                                    std::span<const double> r) {
  std::vector<IndexPair> pairs;
  for (std::uint32_t i = 0; i < x.size(); ++i)
    for (std::uint32_t j = i + 1; j < x.size(); ++j)
      if (overlapping(x[i], x[j], r[i], r[j])) pairs.emplace_back(i, j);
  return pairs;
}

// Sparse sets (escapers far from a dense aggregate): cells of side `cell` hashed
// into ~2N slots, so the cells keep their size however far the set extends.
void find_pairs_hashed(std::span<const Vec3> x, std::span<const double> r, const Vec3& lo,
                       double cell, ContactSearchBuffers& buf, std::vector<IndexPair>& pairs) {
  const std::size_t n = x.size();
  // Cells of side 2 r_max (the largest reach), so partners lie in the 27 cells
  // around. The cells are hashed into a table of ~2N slots: a few escapers far
  // away cannot widen the cells (a dense grid over the whole extent would) and pile
  // a whole aggregate into one cell. Slots shared by several cells only add
  // candidates, which the overlap test rejects.
  const double inv_cell = 1.0 / cell;
  std::size_t n_slots = 1;
  while (n_slots < 2 * n) n_slots <<= 1;
  const std::uint64_t slot_mask = n_slots - 1;
  auto cell_coord = [&](double v, double origin) {
    return static_cast<std::int64_t>(std::floor((v - origin) * inv_cell));
  };
  auto slot_of = [&](std::int64_t cx, std::int64_t cy, std::int64_t cz) {
    std::uint64_t h = static_cast<std::uint64_t>(cx) * 0x9E3779B97F4A7C15ull;
    h ^= static_cast<std::uint64_t>(cy) * 0xC2B2AE3D27D4EB4Full + (h << 6) + (h >> 2);
    h ^= static_cast<std::uint64_t>(cz) * 0x165667B19E3779F9ull + (h << 6) + (h >> 2);
    return static_cast<std::uint32_t>((h ^ (h >> 29)) & slot_mask);
  };

  // Counting sort of particle indices by slot (ascending index within a slot).
  buf.cell_of.resize(n);
  buf.cell_start.assign(n_slots + 1, 0);
  buf.members.resize(n);
  buf.coords.resize(3 * n);  // integer cell coordinates of each particle
  std::int64_t* coords = buf.coords.data();
  for (std::size_t i = 0; i < n; ++i) {
    coords[3 * i] = cell_coord(x[i].x(), lo.x());
    coords[3 * i + 1] = cell_coord(x[i].y(), lo.y());
    coords[3 * i + 2] = cell_coord(x[i].z(), lo.z());
    const std::uint32_t c = slot_of(coords[3 * i], coords[3 * i + 1], coords[3 * i + 2]);
    buf.cell_of[i] = c;
    ++buf.cell_start[c + 1];
  }
  for (std::size_t c = 0; c < n_slots; ++c) buf.cell_start[c + 1] += buf.cell_start[c];
  buf.fill.assign(buf.cell_start.begin(), buf.cell_start.end() - 1);
  for (std::uint32_t i = 0; i < n; ++i) buf.members[buf.fill[buf.cell_of[i]]++] = i;
  // Slot-ordered copies, so the candidate scan reads memory in sequence.
  buf.sorted_x.resize(n);
  buf.sorted_r.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    buf.sorted_x[k] = x[buf.members[k]];
    buf.sorted_r[k] = r[buf.members[k]];
  }

  int n_threads = 1;
#ifdef _OPENMP
  // Small sets are not worth waking the team (the result is the same either way).
  if (n >= kParallelMinParticles) n_threads = omp_get_max_threads();
#endif
  if (buf.per_thread.size() < static_cast<std::size_t>(n_threads))
    buf.per_thread.resize(static_cast<std::size_t>(n_threads));
  for (auto& local : buf.per_thread) local.clear();

  const std::uint32_t* start = buf.cell_start.data();
  const std::uint32_t* members = buf.members.data();
  const Vec3* sx = buf.sorted_x.data();
  const double* sr = buf.sorted_r.data();

  // Each thread scans one contiguous block of i; blocks are concatenated in
  // order, and each i's partners are sorted, so the output is sorted by (i, j)
  // whatever the number of threads.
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
    local.clear();
    const std::size_t begin = n * static_cast<std::size_t>(t) / static_cast<std::size_t>(nt);
    const std::size_t end = n * static_cast<std::size_t>(t + 1) / static_cast<std::size_t>(nt);
    std::uint32_t slots[27];
    for (std::size_t ii = begin; ii < end; ++ii) {
      const std::uint32_t i = static_cast<std::uint32_t>(ii);
      const std::int64_t cx = coords[3 * ii], cy = coords[3 * ii + 1], cz = coords[3 * ii + 2];
      // The distinct slots of the 27 neighbouring cells (a slot may serve several).
      int n_distinct = 0;
      for (std::int64_t dz = -1; dz <= 1; ++dz)
        for (std::int64_t dy = -1; dy <= 1; ++dy)
          for (std::int64_t dx = -1; dx <= 1; ++dx) {
            const std::uint32_t s_ = slot_of(cx + dx, cy + dy, cz + dz);
            bool seen = false;
            for (int q = 0; q < n_distinct; ++q) seen |= (slots[q] == s_);
            if (!seen) slots[n_distinct++] = s_;
          }
      const std::size_t first = local.size();
      const Vec3 xi = x[i];
      const double ri = r[i];
      for (int q = 0; q < n_distinct; ++q)
        for (std::uint32_t k = start[slots[q]]; k < start[slots[q] + 1]; ++k) {
          const std::uint32_t j = members[k];
          // Both tests evaluated (no early branch on j > i, which mispredicts half the time).
          const bool hit = (j > i) & overlapping(xi, sx[k], ri, sr[k]);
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


void find_overlapping_pairs(std::span<const Vec3> x, std::span<const double> r,
                            ContactSearchBuffers& buf, std::vector<IndexPair>& pairs) {
  pairs.clear();
  const std::size_t n = x.size();
  if (n < 2) return;
  const double r_max = *std::max_element(r.begin(), r.end());
  Vec3 lo = x[0], hi = x[0];
  for (const Vec3& p : x) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  // Cell side = the largest reach 2 r_max, so partners lie in the 27 cells around.
  // Compact sets use a dense grid (at most ~8N cells, rows contiguous in memory);
  // extended ones hash their cells, so escapers never widen the cells.
  const double cell = 2.0 * r_max;
  if (!(cell > 0.0) || !std::isfinite(cell)) {
    pairs = find_overlapping_pairs_brute(x, r);
    return;
  }
  const Vec3 extent = hi - lo;
  const double dense_cells = (std::floor(extent.x() / cell) + 1.0) *
                             (std::floor(extent.y() / cell) + 1.0) *
                             (std::floor(extent.z() / cell) + 1.0);
  if (dense_cells > 8.0 * static_cast<double>(n)) {
    find_pairs_hashed(x, r, lo, cell, buf, pairs);
    return;
  }
  const double inv_cell = 1.0 / cell;
  auto cells_along = [&](double e) {
    return static_cast<std::int64_t>(std::floor(e * inv_cell)) + 1;
  };
  const std::int64_t nx = cells_along(extent.x()), ny = cells_along(extent.y()),
                     nz = cells_along(extent.z());
  auto coord = [&](double v, double origin, std::int64_t n_cells) {
    return std::min<std::int64_t>(static_cast<std::int64_t>((v - origin) * inv_cell), n_cells - 1);
  };
  const std::size_t n_cells = static_cast<std::size_t>(nx * ny * nz);

  // Counting sort of particle indices by cell (ascending index within a cell).
  buf.cell_of.resize(n);
  buf.cell_start.assign(n_cells + 1, 0);
  buf.members.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::int64_t c = (coord(x[i].z(), lo.z(), nz) * ny + coord(x[i].y(), lo.y(), ny)) * nx +
                           coord(x[i].x(), lo.x(), nx);
    buf.cell_of[i] = static_cast<std::uint32_t>(c);
    ++buf.cell_start[c + 1];
  }
  for (std::size_t c = 0; c < n_cells; ++c) buf.cell_start[c + 1] += buf.cell_start[c];
  buf.fill.assign(buf.cell_start.begin(), buf.cell_start.end() - 1);
  for (std::uint32_t i = 0; i < n; ++i) buf.members[buf.fill[buf.cell_of[i]]++] = i;
  // Cell-ordered copies, so the candidate scan reads memory in sequence.
  buf.sorted_x.resize(n);
  buf.sorted_r.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    buf.sorted_x[k] = x[buf.members[k]];
    buf.sorted_r[k] = r[buf.members[k]];
  }

  int n_threads = 1;
#ifdef _OPENMP
  // Small sets are not worth waking the team (the result is the same either way).
  if (n >= kParallelMinParticles) n_threads = omp_get_max_threads();
#endif
  if (buf.per_thread.size() < static_cast<std::size_t>(n_threads))
    buf.per_thread.resize(static_cast<std::size_t>(n_threads));
  for (auto& local : buf.per_thread) local.clear();

  const std::uint32_t* start = buf.cell_start.data();
  const std::uint32_t* members = buf.members.data();
  const std::uint32_t* cell_of = buf.cell_of.data();
  const Vec3* sx = buf.sorted_x.data();
  const double* sr = buf.sorted_r.data();

  // Each thread scans one contiguous block of i; blocks are concatenated in
  // order, and each i's partners are sorted, so the output is sorted by (i, j)
  // whatever the number of threads.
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
    local.clear();
    const std::size_t begin = n * static_cast<std::size_t>(t) / static_cast<std::size_t>(nt);
    const std::size_t end = n * static_cast<std::size_t>(t + 1) / static_cast<std::size_t>(nt);
    for (std::size_t ii = begin; ii < end; ++ii) {
      const std::uint32_t i = static_cast<std::uint32_t>(ii);
      const std::int64_t c = cell_of[i];
      const std::int64_t cx = c % nx, cy = (c / nx) % ny, cz = c / (nx * ny);
      const std::size_t first = local.size();
      const Vec3 xi = x[i];
      const double ri = r[i];
      for (std::int64_t z = std::max<std::int64_t>(cz - 1, 0); z <= std::min(cz + 1, nz - 1); ++z)
        for (std::int64_t y = std::max<std::int64_t>(cy - 1, 0); y <= std::min(cy + 1, ny - 1); ++y) {
          const std::int64_t row = (z * ny + y) * nx;
          const std::int64_t x0 = std::max<std::int64_t>(cx - 1, 0), x1 = std::min(cx + 1, nx - 1);
          // Cells x0..x1 of one row are contiguous in `members`.
          for (std::uint32_t k = start[row + x0]; k < start[row + x1 + 1]; ++k) {
            const std::uint32_t j = members[k];
            // Both tests evaluated (no early branch on j > i, which mispredicts half the time).
            const bool hit = (j > i) & overlapping(xi, sx[k], ri, sr[k]);
            if (hit) local.emplace_back(i, j);
          }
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

}  // namespace cairn
