// Dual-tree (falcON-style) gravity: mutual cell-cell interactions with Taylor
// expansions of the far field, exact softened sums between near leaves.
//
// 1. Build: Morton sort, octree of key ranges (leaves of at most fmm_leaf_size),
//    per cell mass, centre of mass z, traceless quadrupole Q, r_b (bound on
//    |x - z|), bounding box and largest radius, all in the tree's frame.
// 2. Walk (tasks on disjoint subtrees, deterministic): interact(A, B) accepts the pair when
//    r_b(A) + r_b(B) < theta |z_A - z_B| and the boxes are farther apart than
//    r_max(A) + r_max(B) (no accepted pair can touch); then one set of derivatives
//    of 1/r gives the Taylor coefficients of both fields (equal and opposite forces).
//    Otherwise the larger cell is split; two leaves become a near pair.
// 3. Down: coefficients are shifted from parent to child centres (exact polynomial
//    re-centring) and evaluated at the particles of each leaf.
// 4. Near field: each walk task sums its near pairs mutually (each particle pair's
//    kernel once, added to both particles with opposite signs; spline softening while
//    overlapping), so the near forces cancel to round-off.
// Derivation: integrator/GRAVITY.md section 7.
#include "integrator/gravity_fmm.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "core/error.hpp"
#include "integrator/gravity_cell.hpp"
#include "integrator/gravity_lists.hpp"

namespace cairn {
namespace {

constexpr std::size_t kMinParticlesForThreads = 20000;
// A pair of cells that fails the acceptance test and has at most this many particle
// pairs is summed exactly instead of being split further (a split costs opening tests
// and expansions worth about as much as ~200 vectorised mutual pair terms; 512 measured
// faster and more accurate than 256 or 1024 at theta = 0.5 and 0.6, N = 1e5, GRAVITY.md 7.6).
constexpr std::uint64_t kDirectPairs = 512;

// Packed symmetric tensors: rank 2 as xx xy xz yy yz zz, rank 3 as
// xxx xxy xxz xyy xyz xzz yyy yyz yzz zzz.
constexpr int kIdx2[3][3] = {{0, 1, 2}, {1, 3, 4}, {2, 4, 5}};
constexpr int kIdx3[3][3][3] = {{{0, 1, 2}, {1, 3, 4}, {2, 4, 5}},
                                {{1, 3, 4}, {3, 6, 7}, {4, 7, 8}},
                                {{2, 4, 5}, {4, 7, 8}, {5, 8, 9}}};
constexpr int kTrip[10][3] = {{0, 0, 0}, {0, 0, 1}, {0, 0, 2}, {0, 1, 1}, {0, 1, 2},
                              {0, 2, 2}, {1, 1, 1}, {1, 1, 2}, {1, 2, 2}, {2, 2, 2}};

// Taylor coefficients of psi(u) = sum_b m_b / |z + u - x_b| about a cell centre z:
// psi(u) = c0 + c1.u + u.c2.u / 2 + c3[u,u,u] / 6; acceleration G grad psi,
// potential -G psi.
struct Taylor {
  double c0;
  double c1[3];
  double c2[6];
  double c3[10];
};

struct Cell {
  double com[3];
  double mass;
  double quad[6];       // traceless, about com, kg m^2
  double lo[3], hi[3];  // box of particle centres
  double b_max;         // bound on |x - com|
  double r_max;         // largest radius
  std::uint32_t begin, end, first_child, n_children;
  std::uint32_t parent;  // the root is its own parent
};

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

struct FmmGravity::Impl {
  GravityOptions options;
  bool avx512 = false;

  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed;
  std::vector<std::uint32_t> original;
  std::vector<double> x, y, z, m, r;
  std::vector<Cell> cells;
  std::vector<Taylor> taylor;
  std::vector<std::uint32_t> leaves;                 // leaf cell indices
  std::vector<double> sum_ax, sum_ay, sum_az, sum_phi;  // near + far, unit-free, sorted order
  // A thread's scratch for the near pairs of its tasks: the sources of one cell's pairs
  // and their reactions.
  struct NearScratch {
    gravity_lists::ParticleList list;
    gravity_lists::Reactions reactions;
  };
  std::vector<NearScratch> scratch;
  double theta2 = 0.0;
  bool want_potential = false;
  // Output of one walk task: its near pairs, in the order found, and counts.
  struct WalkOut {
    std::vector<std::pair<std::uint32_t, std::uint32_t>> near;
    std::uint64_t n_cc = 0, n_tested = 0, n_pp = 0;
  };
  std::vector<std::uint32_t> frontier;
  std::vector<WalkOut> tasks;
  std::uint64_t n_cc = 0, n_tested = 0, n_pp = 0;

  void build(std::span<const Vec3> position_m, std::span<const double> mass_kg,
             std::span<const double> radius_m);
  void split(std::uint32_t index, int level);
  void finish(std::uint32_t index);
  void self(std::uint32_t a, WalkOut& out);
  void interact(std::uint32_t a, std::uint32_t b, WalkOut& out);
  void mutual(std::uint32_t a, std::uint32_t b);
  void near_pairs(WalkOut& out, NearScratch& s);
  void walk();
  void down_and_evaluate();
  std::size_t bytes() const;
};

void FmmGravity::Impl::build(std::span<const Vec3> position_m, std::span<const double> mass_kg,
                             std::span<const double> radius_m) {
  const std::size_t n = position_m.size();
  gravity_cell::sort_morton(position_m, mass_kg, radius_m, {keyed, original, x, y, z, m, r});
  cells.clear();
  cells.reserve(n / 4 + 16);
  cells.push_back(Cell{});
  cells[0].begin = 0;
  cells[0].end = static_cast<std::uint32_t>(n);
  cells[0].parent = 0;
  split(0, 0);
  leaves.clear();
  for (std::uint32_t c = 0; c < cells.size(); ++c)
    if (cells[c].n_children == 0) leaves.push_back(c);
}

// Children of `index` are contiguous and created before their own children, so a
// parent's index is always below its children's (the downward pass runs in order).
void FmmGravity::Impl::split(std::uint32_t index, int level) {
  const std::uint32_t b = cells[index].begin, e = cells[index].end;
  cells[index].n_children = 0;
  cells[index].first_child = 0;
  if ((e - b) > static_cast<std::uint32_t>(options.fmm_leaf_size) && level < gravity_cell::kMortonBits) {
    const int shift = 3 * (gravity_cell::kMortonBits - 1 - level);
    std::array<std::uint32_t, 9> bound{};
    bound[0] = b;
    std::uint32_t k = b;
    for (std::uint32_t oct = 0; oct < 8; ++oct) {
      while (k < e && ((keyed[k].first >> shift) & 7u) == oct) ++k;
      bound[oct + 1] = k;
    }
    const std::uint32_t first = static_cast<std::uint32_t>(cells.size());
    std::uint32_t count = 0;
    for (int oct = 0; oct < 8; ++oct) {
      if (bound[oct + 1] == bound[oct]) continue;
      Cell c{};
      c.begin = bound[oct];
      c.end = bound[oct + 1];
      c.parent = index;
      cells.push_back(c);
      ++count;
    }
    cells[index].first_child = first;
    cells[index].n_children = count;
    for (std::uint32_t c = first; c < first + count; ++c) split(c, level + 1);
  }
  finish(index);
}

void FmmGravity::Impl::finish(std::uint32_t index) {
  gravity_cell::finish(cells[index], cells, {x, y, z, m, r}, false);
}

// Mutual far-field interaction of cells a and b (GRAVITY.md 7.2). With R = z_a - z_b and
// D^n the n-th derivative tensor of 1/|R|, the field of b at z_a + u is, to total order 3,
//   psi_a(u) = M_b D0 + D2:Q_b/6 + (M_b D1 + D3:Q_b/6).u + M_b D2[u,u]/2 + M_b D3[u,u,u]/6,
// and that of a at z_b + u the same with R -> -R (D^n -> (-1)^n D^n) and a <-> b.
void FmmGravity::Impl::mutual(std::uint32_t ia, std::uint32_t ib) {
  const Cell& A = cells[ia];
  const Cell& B = cells[ib];
  const double R[3] = {A.com[0] - B.com[0], A.com[1] - B.com[1], A.com[2] - B.com[2]};
  const double r2 = R[0] * R[0] + R[1] * R[1] + R[2] * R[2];
  const double i1 = 1.0 / std::sqrt(r2);
  const double i2 = i1 * i1;
  const double i3 = i1 * i2;
  const double i5 = i3 * i2;
  const double i7 = i5 * i2;
  // D1_a = -R_a / r^3
  double d1[3];
  for (int a = 0; a < 3; ++a) d1[a] = -R[a] * i3;
  // D2_ab = 3 R_a R_b / r^5 - delta_ab / r^3
  double d2[6];
  for (int a = 0; a < 3; ++a)
    for (int b = a; b < 3; ++b) d2[kIdx2[a][b]] = 3.0 * R[a] * R[b] * i5 - (a == b ? i3 : 0.0);
  // D3_abc = -15 R_a R_b R_c / r^7 + 3 (R_a d_bc + R_b d_ac + R_c d_ab) / r^5
  double d3[10];
  for (int t = 0; t < 10; ++t) {
    const int a = kTrip[t][0], b = kTrip[t][1], c = kTrip[t][2];
    const double delta = (b == c ? R[a] : 0.0) + (a == c ? R[b] : 0.0) + (a == b ? R[c] : 0.0);
    d3[t] = -15.0 * R[a] * R[b] * R[c] * i7 + 3.0 * delta * i5;
  }
  // Quadrupole terms: D2:Q/6 = (R.Q.R) / (2 r^5); D3:Q/6 = Q.R / r^5 - 5/2 (R.Q.R) R / r^7.
  // The source quadrupole's gradient term (order 2 in u, total order 4) is kept as well:
  // D4:Q/6 = [105 R_a R_b (R.Q.R)/r^9 - 15 (2 R_a (QR)_b + 2 R_b (QR)_a + d_ab R.Q.R)/r^7
  // + 6 Q_ab/r^5] / 6. It acts on a cell's dipole about its centre of mass, which is zero,
  // so it adds nothing to the cell's total force and momentum stays exact (GRAVITY.md 7.3).
  const double i9 = i7 * i2;
  auto quad_terms = [&](const double* q, double& p0, double* g, double* h) {
    const double qr[3] = {q[0] * R[0] + q[1] * R[1] + q[2] * R[2],
                          q[1] * R[0] + q[3] * R[1] + q[4] * R[2],
                          q[2] * R[0] + q[4] * R[1] + q[5] * R[2]};
    const double rqr = R[0] * qr[0] + R[1] * qr[1] + R[2] * qr[2], rqr_i9 = rqr * i9;
    p0 = 0.5 * rqr * i5;
    for (int a = 0; a < 3; ++a) g[a] = qr[a] * i5 - 2.5 * rqr * i7 * R[a];
    for (int a = 0; a < 3; ++a)
      for (int b = a; b < 3; ++b) {
        const int k = kIdx2[a][b];
        // the bracket above over 6, term by term (105/6 = 17.5, 30/6 = 5, 15/6 = 2.5)
        h[k] = 17.5 * R[a] * R[b] * rqr_i9 - 5.0 * (R[a] * qr[b] + R[b] * qr[a]) * i7 -
               (a == b ? 2.5 * rqr * i7 : 0.0) + q[k] * i5;
      }
  };
  double pb0, gb[3], hb[6], pa0, ga[3], ha[6];
  quad_terms(B.quad, pb0, gb, hb);
  quad_terms(A.quad, pa0, ga, ha);
  Taylor& ta = taylor[ia];
  Taylor& tb = taylor[ib];
  const double ma = A.mass, mb = B.mass;
  ta.c0 += mb * i1 + pb0;
  tb.c0 += ma * i1 + pa0;
  for (int a = 0; a < 3; ++a) {
    ta.c1[a] += mb * d1[a] + gb[a];
    tb.c1[a] -= ma * d1[a] + ga[a];
  }
  for (int k = 0; k < 6; ++k) {
    ta.c2[k] += mb * d2[k] + hb[k];
    tb.c2[k] += ma * d2[k] + ha[k];
  }
  for (int k = 0; k < 10; ++k) {
    ta.c3[k] += mb * d3[k];
    tb.c3[k] -= ma * d3[k];
  }
}

// The walk self(root) split into tasks that touch disjoint subtrees: a frontier F of
// kFrontier cells (the most populous cell split first; fixed, not set by the thread
// count) covering all particles; self(f) for every f in parallel, then the pairs
// interact(f, g), f < g, in the rounds of a round-robin tournament (each cell in at most
// one pair per round, so no two threads write the same expansion). Every cell therefore
// receives its terms in one fixed order (its self task, then round by round), and the
// near pairs are joined in task order: the result is independent of the thread count.
void FmmGravity::Impl::walk() {
  constexpr std::size_t kFrontier = 24;
  frontier.assign(1, 0);
  while (frontier.size() < kFrontier) {
    std::size_t best = frontier.size();
    std::uint32_t most = 0;
    for (std::size_t f = 0; f < frontier.size(); ++f) {
      const Cell& c = cells[frontier[f]];
      if (c.n_children > 0 && c.end - c.begin > most) {
        most = c.end - c.begin;
        best = f;
      }
    }
    if (best == frontier.size()) break;  // all leaves
    const Cell c = cells[frontier[best]];
    frontier.erase(frontier.begin() + static_cast<std::ptrdiff_t>(best));
    for (std::uint32_t q = c.first_child; q < c.first_child + c.n_children; ++q) frontier.push_back(q);
  }
  std::sort(frontier.begin(), frontier.end());
  const std::size_t nf = frontier.size();
  const std::size_t slots = nf + (nf % 2);  // a bye when odd
  const std::size_t rounds = slots - 1, per_round = slots / 2;
  tasks.resize(nf + rounds * per_round);
  for (WalkOut& t : tasks) {
    t.near.clear();
    t.n_cc = t.n_tested = t.n_pp = 0;
  }
  const bool threaded = x.size() >= kMinParticlesForThreads;
  const long long n_self = static_cast<long long>(nf);
  int n_threads = 1;
#ifdef _OPENMP
  if (threaded) n_threads = omp_get_max_threads();
#endif
  if (scratch.size() < static_cast<std::size_t>(n_threads)) scratch.resize(static_cast<std::size_t>(n_threads));
  // A task's near pairs are summed when its walk ends, by the thread that walked it: the
  // tasks of one phase touch disjoint particles.
  auto run = [&](auto&& task_walk, WalkOut& out) {
    task_walk();
    int thread = 0;
#ifdef _OPENMP
    thread = omp_get_thread_num();
#endif
    near_pairs(out, scratch[static_cast<std::size_t>(thread)]);
  };
#pragma omp parallel num_threads(n_threads)
  {
#pragma omp for schedule(dynamic, 1)
    for (long long f = 0; f < n_self; ++f) {
      WalkOut& out = tasks[static_cast<std::size_t>(f)];
      run([&] { self(frontier[static_cast<std::size_t>(f)], out); }, out);
    }
    // Circle method: slot 0 fixed, the others rotate; pair k of round q joins
    // slots (q + k) and (q - k) mod (slots - 1), with k = 0 pairing slot 0.
    for (std::size_t q = 0; q < rounds; ++q) {
#pragma omp for schedule(dynamic, 1)
      for (long long kk = 0; kk < static_cast<long long>(per_round); ++kk) {
        const std::size_t k = static_cast<std::size_t>(kk);
        std::size_t a, b;
        if (k == 0) {
          a = 0;
          b = 1 + q;
        } else {
          a = 1 + (q + k) % rounds;
          b = 1 + (q + rounds - k) % rounds;
        }
        if (a >= nf || b >= nf) continue;  // the bye
        WalkOut& out = tasks[nf + q * per_round + k];
        run([&] { interact(frontier[std::min(a, b)], frontier[std::max(a, b)], out); }, out);
      }
    }
  }
  n_cc = n_tested = n_pp = 0;
  for (const WalkOut& t : tasks) {
    n_cc += t.n_cc;
    n_tested += t.n_tested;
    n_pp += t.n_pp;
  }
}

// The near pairs of one task, mutually (GRAVITY.md 7.4), grouped by their first cell C in
// the order found: the sources are C's own particles when (C, C) is among them (particle
// a of C then meets only those after it), then the particles of every other D of C's
// pairs. Each source's reaction is added to its sums once C's particles are done.
void FmmGravity::Impl::near_pairs(WalkOut& out, NearScratch& s) {
  std::stable_sort(out.near.begin(), out.near.end(),
                   [](const auto& p, const auto& q) { return p.first < q.first; });
  gravity_lists::ParticleList& list = s.list;
  for (std::size_t g = 0; g < out.near.size();) {
    const std::uint32_t ci = out.near[g].first;
    std::size_t g_end = g;
    bool with_self = false;
    while (g_end < out.near.size() && out.near[g_end].first == ci) with_self |= out.near[g_end++].second == ci;
    const Cell& c = cells[ci];
    list.clear();
    auto push_cell = [&](const Cell& d) {
      for (std::uint32_t k = d.begin; k < d.end; ++k) list.push(x[k], y[k], z[k], m[k], r[k], k);
    };
    if (with_self) push_cell(c);
    for (std::size_t q = g; q < g_end; ++q)
      if (out.near[q].second != ci) push_cell(cells[out.near[q].second]);
    s.reactions.zero(list.size());
    for (std::uint32_t k = c.begin; k < c.end; ++k) {
      const std::size_t begin = with_self ? k - c.begin + 1 : 0;
      const gravity_lists::Target target{x[k], y[k], z[k], r[k], static_cast<std::int64_t>(k)};
      const gravity_lists::Sums t =
          avx512 ? gravity_lists::sum_particles_mutual_avx512(list, begin, target, m[k], s.reactions, want_potential)
                 : gravity_lists::sum_particles_mutual_scalar(list, begin, target, m[k], s.reactions, want_potential);
      sum_ax[k] += t.ax;
      sum_ay[k] += t.ay;
      sum_az[k] += t.az;
      if (want_potential) sum_phi[k] += t.phi;
      out.n_pp += list.size() - begin;
    }
    for (std::size_t q = 0; q < list.size(); ++q) {
      const std::size_t k = static_cast<std::size_t>(list.index[q]);
      sum_ax[k] += s.reactions.ax[q];
      sum_ay[k] += s.reactions.ay[q];
      sum_az[k] += s.reactions.az[q];
      if (want_potential) sum_phi[k] += s.reactions.phi[q];
    }
    g = g_end;
  }
  out.near.clear();
}

void FmmGravity::Impl::self(std::uint32_t a, WalkOut& out) {
  const Cell& c = cells[a];
  const std::uint64_t n_a = c.end - c.begin;
  if (c.n_children == 0 || n_a * n_a <= kDirectPairs) {
    out.near.emplace_back(a, a);
    return;
  }
  const std::uint32_t f = c.first_child, e = c.first_child + c.n_children;
  for (std::uint32_t i = f; i < e; ++i) self(i, out);
  for (std::uint32_t i = f; i < e; ++i)
    for (std::uint32_t j = i + 1; j < e; ++j) interact(i, j, out);
}

void FmmGravity::Impl::interact(std::uint32_t ia, std::uint32_t ib, WalkOut& out) {
  ++out.n_tested;
  const Cell& A = cells[ia];
  const Cell& B = cells[ib];
  double r2 = 0.0, gap2 = 0.0;
  for (int a = 0; a < 3; ++a) {
    const double d = A.com[a] - B.com[a];
    r2 += d * d;
    const double g = std::max({0.0, A.lo[a] - B.hi[a], B.lo[a] - A.hi[a]});
    gap2 += g * g;
  }
  const double rsum = A.b_max + B.b_max;
  const double contact = A.r_max + B.r_max;
  // Accept: (r_b(A) + r_b(B)) < theta |z_A - z_B|, and no particle pair of A x B can touch.
  if (rsum * rsum < theta2 * r2 && gap2 > contact * contact) {
    mutual(ia, ib);
    ++out.n_cc;
    return;
  }
  const bool leaf_a = A.n_children == 0, leaf_b = B.n_children == 0;
  const std::uint64_t n_pairs = static_cast<std::uint64_t>(A.end - A.begin) * (B.end - B.begin);
  if ((leaf_a && leaf_b) || n_pairs <= kDirectPairs) {
    out.near.emplace_back(std::min(ia, ib), std::max(ia, ib));
    return;
  }
  // Split the larger cell (a leaf is never split).
  if (!leaf_a && (leaf_b || A.b_max >= B.b_max)) {
    for (std::uint32_t c = A.first_child; c < A.first_child + A.n_children; ++c) interact(c, ib, out);
  } else {
    for (std::uint32_t c = B.first_child; c < B.first_child + B.n_children; ++c) interact(ia, c, out);
  }
}

// Shifts every cell's expansion to its children's centres, parents first, and evaluates
// the leaves' expansions at their particles: psi(s + u) re-expanded about the child
// centre (s = z_child - z_parent) is a polynomial identity, exact to round-off.
void FmmGravity::Impl::down_and_evaluate() {
  for (std::uint32_t p = 0; p < cells.size(); ++p) {
    const Cell& c = cells[p];
    if (c.n_children == 0) continue;
    const Taylor& tp = taylor[p];
    for (std::uint32_t q = c.first_child; q < c.first_child + c.n_children; ++q) {
      const double s[3] = {cells[q].com[0] - c.com[0], cells[q].com[1] - c.com[1],
                           cells[q].com[2] - c.com[2]};
      Taylor& t = taylor[q];
      // c2'_ab = c2_ab + c3_abc s_c
      double c2s[3][3], c3ss[3] = {0.0, 0.0, 0.0}, c2ss = 0.0;
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) {
          double v = 0.0;
          for (int k = 0; k < 3; ++k) v += tp.c3[kIdx3[a][b][k]] * s[k];
          c2s[a][b] = v;  // c3_abk s_k
        }
      for (int a = 0; a < 3; ++a)
        for (int b = a; b < 3; ++b) t.c2[kIdx2[a][b]] += tp.c2[kIdx2[a][b]] + c2s[a][b];
      // c1'_a = c1_a + c2_ab s_b + c3_abc s_b s_c / 2
      for (int a = 0; a < 3; ++a) {
        double v = tp.c1[a];
        for (int b = 0; b < 3; ++b) v += tp.c2[kIdx2[a][b]] * s[b] + 0.5 * c2s[a][b] * s[b];
        t.c1[a] += v;
        c3ss[a] = 0.0;
        for (int b = 0; b < 3; ++b) c3ss[a] += c2s[a][b] * s[b];  // c3_abc s_b s_c
      }
      // c0' = c0 + c1.s + s.c2.s / 2 + c3[s,s,s] / 6
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) c2ss += tp.c2[kIdx2[a][b]] * s[a] * s[b];
      t.c0 += tp.c0 + tp.c1[0] * s[0] + tp.c1[1] * s[1] + tp.c1[2] * s[2] + 0.5 * c2ss +
              (c3ss[0] * s[0] + c3ss[1] * s[1] + c3ss[2] * s[2]) / 6.0;
      for (int k = 0; k < 10; ++k) t.c3[k] += tp.c3[k];
    }
  }
  const long long n_leaves = static_cast<long long>(leaves.size());
#pragma omp parallel for schedule(static) if (x.size() >= kMinParticlesForThreads)
  for (long long l = 0; l < n_leaves; ++l) {
    const std::uint32_t ci = leaves[static_cast<std::size_t>(l)];
    const Cell& c = cells[ci];
    const Taylor& t = taylor[ci];
    for (std::uint32_t k = c.begin; k < c.end; ++k) {
      const double u[3] = {x[k] - c.com[0], y[k] - c.com[1], z[k] - c.com[2]};
      // grad psi(u)_a = c1_a + c2_ab u_b + c3_abc u_b u_c / 2
      double g[3];
      double psi2 = 0.0, psi3 = 0.0;
      for (int a = 0; a < 3; ++a) {
        double v2 = 0.0, v3 = 0.0;
        for (int b = 0; b < 3; ++b) {
          v2 += t.c2[kIdx2[a][b]] * u[b];
          double w = 0.0;
          for (int cc = 0; cc < 3; ++cc) w += t.c3[kIdx3[a][b][cc]] * u[cc];
          v3 += w * u[b];
        }
        g[a] = t.c1[a] + v2 + 0.5 * v3;
        psi2 += v2 * u[a];
        psi3 += v3 * u[a];
      }
      sum_ax[k] += g[0];
      sum_ay[k] += g[1];
      sum_az[k] += g[2];
      // psi(u) = c0 + c1.u + u.c2.u / 2 + c3[u,u,u] / 6
      if (want_potential)
        sum_phi[k] += t.c0 + t.c1[0] * u[0] + t.c1[1] * u[1] + t.c1[2] * u[2] + 0.5 * psi2 + psi3 / 6.0;
    }
  }
}

std::size_t FmmGravity::Impl::bytes() const {
  std::size_t total = keyed.capacity() * sizeof(keyed[0]) + original.capacity() * sizeof(std::uint32_t) +
                      (x.capacity() + y.capacity() + z.capacity() + m.capacity() + r.capacity()) * sizeof(double) +
                      cells.capacity() * sizeof(Cell) + taylor.capacity() * sizeof(Taylor) +
                      leaves.capacity() * sizeof(std::uint32_t) + frontier.capacity() * sizeof(std::uint32_t) +
                      (sum_ax.capacity() + sum_ay.capacity() + sum_az.capacity() + sum_phi.capacity()) *
                          sizeof(double);
  for (const NearScratch& sc : scratch) {
    total += sc.list.bytes();
    for (const auto* v : {&sc.reactions.ax, &sc.reactions.ay, &sc.reactions.az, &sc.reactions.phi})
      total += v->capacity() * sizeof(double);
  }
  for (const WalkOut& t : tasks) total += t.near.capacity() * sizeof(t.near[0]);
  return total;
}

FmmGravity::FmmGravity(const GravityOptions& options) : impl_(std::make_unique<Impl>()) {
  if (options.fmm_leaf_size < 1 || options.fmm_leaf_size > 1024)
    throw Error("gravity: fmm_leaf_size = " + std::to_string(options.fmm_leaf_size) +
                " is outside [1, 1024]");
  impl_->options = options;
  impl_->avx512 = options.simd && gravity_lists::cpu_has_avx512();
}
FmmGravity::~FmmGravity() = default;
FmmGravity::FmmGravity(FmmGravity&&) noexcept = default;
FmmGravity& FmmGravity::operator=(FmmGravity&&) noexcept = default;

void FmmGravity::compute(std::span<const Vec3> position_m, std::span<const double> mass_kg,
                         std::span<const double> radius_m, std::span<Vec3> acc_out,
                         std::span<double> potential_out, GravityCounters& counters) {
  Impl& im = *impl_;
  const auto t0 = std::chrono::steady_clock::now();
  im.build(position_m, mass_kg, radius_m);
  counters.build_s += seconds_since(t0);
  counters.tree_builds += 1;

  const auto t1 = std::chrono::steady_clock::now();
  const std::size_t n = position_m.size();
  // theta = 0 accepts nothing: every pair is a near pair (the exact sum).
  im.theta2 = im.options.theta * im.options.theta;
  im.taylor.assign(im.cells.size(), Taylor{});
  im.want_potential = !potential_out.empty();
  im.sum_ax.assign(n, 0.0);
  im.sum_ay.assign(n, 0.0);
  im.sum_az.assign(n, 0.0);
  if (im.want_potential) im.sum_phi.assign(n, 0.0);
  im.walk();  // the far field's coefficients; the near field summed into sum_*
  im.down_and_evaluate();
  const double G = im.options.G;
  const long long n_all = static_cast<long long>(n);
#pragma omp parallel for schedule(static) if (n >= kMinParticlesForThreads)
  for (long long kk = 0; kk < n_all; ++kk) {
    const std::size_t k = static_cast<std::size_t>(kk);
    const std::uint32_t i = im.original[k];
    acc_out[i] = Vec3(G * im.sum_ax[k], G * im.sum_ay[k], G * im.sum_az[k]);
    if (im.want_potential) potential_out[i] = -G * im.sum_phi[k];
  }
  const std::uint64_t n_pp = im.n_pp;
  counters.walk_s += seconds_since(t1);
  counters.particle_interactions += n_pp;
  counters.cell_interactions += im.n_cc;
  counters.cells_tested += im.n_tested;
  counters.groups += im.leaves.size();
}

std::size_t FmmGravity::memory_bytes() const { return impl_->bytes(); }

}  // namespace cairn
