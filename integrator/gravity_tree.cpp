// Barnes-Hut octree gravity with quadrupoles, rebuilt on every compute().
//
// Build: particles are sorted along a Morton (Z-order) curve and copied into
// structure-of-arrays buffers in the tree's frame (origin at the root centre);
// cells are contiguous ranges of that order. Walk: targets are grouped into the
// largest cells holding at most group_size particles; each group walks the tree
// once and collects an interaction list of accepted cells and of particles from
// opened leaves, which every target of the group then sums (gravity_lists.hpp).
// A cell is accepted only if (a) d_com * theta > b_max, where d_com is the
// distance from the group's bounding box to the cell's centre of mass and b_max
// bounds the distance from that centre to any of the cell's particles, and
// (b) the gap between the two bounding boxes exceeds r_max(group) + r_max(cell),
// so no accepted cell can hold a particle overlapping a target (softening
// stays exact) nor the target itself. Details: integrator/GRAVITY.md.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "core/error.hpp"
#include "integrator/gravity.hpp"
#include "integrator/gravity_cell.hpp"
#include "integrator/gravity_fmm.hpp"
#include "integrator/gravity_lists.hpp"

namespace cairn {
namespace {

using gravity_cell::kMortonBits;
// An accepted cell with this few particles is summed particle by particle: a
// quadrupole term costs about three pair terms.
constexpr std::uint32_t kCellAsParticles = 2;
// Below this size the walk runs on one thread (same results either way).
constexpr std::size_t kMinGroupsForThreads = 32;

struct Node {
  double com[3];            // centre of mass in the tree frame, m
  double mass;              // kg
  double quad[6];           // traceless quadrupole xx xy xz yy yz zz about com, kg m^2
  double lo[3], hi[3];      // bounding box of the particle centres, m
  double b_max;             // bound on |x - com| over the cell's particles, m
  double r_max;             // largest particle radius in the cell, m
  std::uint32_t begin, end; // particle range in Morton order
  std::uint32_t first_child;
  std::uint32_t n_children; // 0 for a leaf
};

// The part of a cell the walk reads for every opening test (multipoles stay in Node).
struct WalkNode {
  double com[3];            // centre of mass, m
  double open_dist2;        // accept only beyond this squared distance: (b_max/theta)^2, m^2
  double lo[3], hi[3];      // bounding box of the particle centres, m
  double r_max;             // largest radius, m
  std::uint32_t begin, end, first_child, n_children;
};

double elapsed_s(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

}  // namespace

struct Gravity::Impl {
  GravityOptions options;
  GravityCounters counters;
  bool avx512 = false;

  // Morton-ordered state in the tree frame.
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed;  // (key, original index)
  std::vector<std::uint32_t> original;                          // sorted -> original index
  std::vector<double> x, y, z, m, r;
  std::vector<Node> nodes;
  std::vector<WalkNode> walk_nodes;  // same indices as nodes
  // A group: consecutive sibling subtrees, together at most group_size particles.
  struct Group {
    std::uint32_t begin, end;  // particle range in Morton order
    double lo[3], hi[3];       // bounding box of the particle centres, m
    double r_max;              // largest radius, m
  };
  std::vector<Group> groups;
  struct ThreadLists {
    gravity_lists::ParticleList particles;
    gravity_lists::CellList cells;
    std::vector<std::uint32_t> stack;
  };
  std::vector<ThreadLists> lists;
  std::unique_ptr<FmmGravity> fmm;  // options.fmm: the dual-tree method (gravity_fmm.cpp)

  void build(std::span<const Vec3> position_m, std::span<const double> mass_kg,
             std::span<const double> radius_m);
  void build_node(std::uint32_t index, int level);
  void finish_node(std::uint32_t index);
  void collect_groups(std::uint32_t index);
  void add_group(std::uint32_t first_node, std::uint32_t end_node);
  void walk(std::span<Vec3> acc_out, std::span<double> potential_out);
  void walk_group(const Group& group, ThreadLists& tl, std::span<Vec3> acc_out,
                  std::span<double> potential_out, std::uint64_t& n_pp, std::uint64_t& n_pc,
                  std::uint64_t& n_tested) const;
  std::size_t bytes() const;
};

void Gravity::Impl::build(std::span<const Vec3> position_m, std::span<const double> mass_kg,
                          std::span<const double> radius_m) {
  const std::size_t n = position_m.size();
  gravity_cell::sort_morton(position_m, mass_kg, radius_m, {keyed, original, x, y, z, m, r});

  nodes.clear();
  nodes.reserve(n / 2 + 16);
  nodes.push_back(Node{});
  const std::uint32_t root = 0;
  nodes[root].begin = 0;
  nodes[root].end = static_cast<std::uint32_t>(n);
  build_node(root, 0);

  walk_nodes.resize(nodes.size());
  const double theta = options.theta;
  for (std::size_t c = 0; c < nodes.size(); ++c) {
    const Node& nd = nodes[c];
    WalkNode& w = walk_nodes[c];
    for (int a = 0; a < 3; ++a) {
      w.com[a] = nd.com[a];
      w.lo[a] = nd.lo[a];
      w.hi[a] = nd.hi[a];
    }
    // theta = 0: nothing is ever accepted (the exact sum).
    w.open_dist2 = theta > 0.0 ? (nd.b_max / theta) * (nd.b_max / theta) : INFINITY;
    w.r_max = nd.r_max;
    w.begin = nd.begin;
    w.end = nd.end;
    w.first_child = nd.first_child;
    w.n_children = nd.n_children;
  }

  groups.clear();
  collect_groups(root);
}

// Fills node `index` (its particle range already set) and its subtree, depth first.
void Gravity::Impl::build_node(std::uint32_t index, int level) {
  const std::uint32_t b = nodes[index].begin, e = nodes[index].end;
  const bool leaf = (e - b) <= static_cast<std::uint32_t>(options.leaf_size) || level >= kMortonBits;
  nodes[index].n_children = 0;
  nodes[index].first_child = 0;
  if (!leaf) {
    // Octant of each key at this level: bits (3*(20-level) .. +2).
    const int shift = 3 * (kMortonBits - 1 - level);
    std::array<std::uint32_t, 9> bound{};
    bound[0] = b;
    std::uint32_t k = b;
    for (std::uint32_t oct = 0; oct < 8; ++oct) {
      while (k < e && ((keyed[k].first >> shift) & 7u) == oct) ++k;
      bound[oct + 1] = k;
    }
    std::uint32_t n_children = 0;
    for (int oct = 0; oct < 8; ++oct)
      if (bound[oct + 1] > bound[oct]) ++n_children;
    const std::uint32_t first = static_cast<std::uint32_t>(nodes.size());
    nodes.resize(nodes.size() + n_children);
    std::uint32_t c = first;
    for (int oct = 0; oct < 8; ++oct) {
      if (bound[oct + 1] == bound[oct]) continue;
      nodes[c].begin = bound[oct];
      nodes[c].end = bound[oct + 1];
      ++c;
    }
    nodes[index].first_child = first;
    nodes[index].n_children = n_children;
    for (std::uint32_t child = first; child < first + n_children; ++child)
      build_node(child, level + 1);
  }
  finish_node(index);
}

// Multipoles, bounding box, b_max and r_max of a node whose children are done.
void Gravity::Impl::finish_node(std::uint32_t index) {
  gravity_cell::finish(nodes[index], nodes, {x, y, z, m, r}, true);
}

// Nodes [first_node, end_node) are consecutive siblings: one group.
void Gravity::Impl::add_group(std::uint32_t first_node, std::uint32_t end_node) {
  Group g{};
  g.begin = nodes[first_node].begin;
  g.end = nodes[end_node - 1].end;
  g.r_max = 0.0;
  for (int a = 0; a < 3; ++a) {
    g.lo[a] = INFINITY;
    g.hi[a] = -INFINITY;
  }
  for (std::uint32_t c = first_node; c < end_node; ++c) {
    for (int a = 0; a < 3; ++a) {
      g.lo[a] = std::min(g.lo[a], nodes[c].lo[a]);
      g.hi[a] = std::max(g.hi[a], nodes[c].hi[a]);
    }
    g.r_max = std::max(g.r_max, nodes[c].r_max);
  }
  groups.push_back(g);
}

// Groups in Morton order: a small enough node is one group; the children of a
// larger one are merged, in order, into runs of at most group_size particles.
void Gravity::Impl::collect_groups(std::uint32_t index) {
  const Node& node = nodes[index];
  const std::uint32_t limit = static_cast<std::uint32_t>(options.group_size);
  if (node.n_children == 0 || node.end - node.begin <= limit) {
    add_group(index, index + 1);
    return;
  }
  const std::uint32_t first = node.first_child, end = node.first_child + node.n_children;
  std::uint32_t run_begin = first, run_count = 0;
  for (std::uint32_t c = first; c < end; ++c) {
    const std::uint32_t count = nodes[c].end - nodes[c].begin;
    if (count > limit && nodes[c].n_children > 0) {
      if (c > run_begin) add_group(run_begin, c);
      collect_groups(c);
      run_begin = c + 1;
      run_count = 0;
      continue;
    }
    if (run_count + count > limit && c > run_begin) {
      add_group(run_begin, c);
      run_begin = c;
      run_count = 0;
    }
    run_count += count;
  }
  if (end > run_begin) add_group(run_begin, end);
}

void Gravity::Impl::walk_group(const Group& group, ThreadLists& tl,
                               std::span<Vec3> acc_out, std::span<double> potential_out,
                               std::uint64_t& n_pp, std::uint64_t& n_pc,
                               std::uint64_t& n_tested) const {
  tl.particles.clear();
  tl.cells.clear();
  // The group's own particles come first (the target itself is skipped by index).
  for (std::uint32_t k = group.begin; k < group.end; ++k)
    tl.particles.push(x[k], y[k], z[k], m[k], r[k], k);

  tl.stack.clear();
  tl.stack.push_back(0);
  while (!tl.stack.empty()) {
    const std::uint32_t index = tl.stack.back();
    tl.stack.pop_back();
    const WalkNode& node = walk_nodes[index];
    if (group.begin <= node.begin && node.end <= group.end) continue;  // inside the group
    const bool ancestor = node.begin <= group.begin && group.end <= node.end;
    if (!ancestor) {
      ++n_tested;
      // (a) multipole acceptance: squared distance from the group box to the cell's com.
      double d_com2 = 0.0, gap2 = 0.0;
      for (int a = 0; a < 3; ++a) {
        const double dc = std::max({0.0, group.lo[a] - node.com[a], node.com[a] - group.hi[a]});
        d_com2 += dc * dc;
        const double dg = std::max({0.0, group.lo[a] - node.hi[a], node.lo[a] - group.hi[a]});
        gap2 += dg * dg;
      }
      const double contact = group.r_max + node.r_max;
      // (b) no particle of the cell can touch (or be) a target of the group.
      if (d_com2 > node.open_dist2 && gap2 > contact * contact) {
        if (node.end - node.begin <= kCellAsParticles) {
          // Cheaper (and exact) as particles.
          for (std::uint32_t k = node.begin; k < node.end; ++k)
            tl.particles.push(x[k], y[k], z[k], m[k], r[k], k);
        } else {
          const Node& mp = nodes[index];
          tl.cells.push(mp.com[0], mp.com[1], mp.com[2], mp.mass, mp.quad);
        }
        continue;
      }
      if (node.n_children == 0) {
        for (std::uint32_t k = node.begin; k < node.end; ++k)
          tl.particles.push(x[k], y[k], z[k], m[k], r[k], k);
        continue;
      }
    }
    // Open: push children in reverse so that they are visited in Morton order.
    for (std::uint32_t c = node.first_child + node.n_children; c-- > node.first_child;) {
      __builtin_prefetch(&walk_nodes[c]);  // tested soon; no effect on results
      tl.stack.push_back(c);
    }
  }

  const bool want_potential = !potential_out.empty();
  const double G = options.G;
  for (std::uint32_t k = group.begin; k < group.end; ++k) {
    const gravity_lists::Target target{x[k], y[k], z[k], r[k], static_cast<std::int64_t>(k)};
    gravity_lists::Sums sp, sc;
    if (avx512) {
      sp = gravity_lists::sum_particles_avx512(tl.particles, target, want_potential);
      sc = gravity_lists::sum_cells_avx512(tl.cells, target, want_potential);
    } else {
      sp = gravity_lists::sum_particles_scalar(tl.particles, target, want_potential);
      sc = gravity_lists::sum_cells_scalar(tl.cells, target, want_potential);
    }
    const std::uint32_t i = original[k];
    acc_out[i] = Vec3(G * (sp.ax + sc.ax), G * (sp.ay + sc.ay), G * (sp.az + sc.az));
    if (want_potential) potential_out[i] = -G * (sp.phi + sc.phi);
  }
  const std::uint64_t n_targets = group.end - group.begin;
  n_pp += n_targets * (tl.particles.size() - 1);
  n_pc += n_targets * tl.cells.size();
}

void Gravity::Impl::walk(std::span<Vec3> acc_out, std::span<double> potential_out) {
  int n_threads = 1;
#ifdef _OPENMP
  n_threads = omp_get_max_threads();
#endif
  if (groups.size() < kMinGroupsForThreads) n_threads = 1;  // thread start-up would dominate
  if (static_cast<int>(lists.size()) < n_threads) lists.resize(n_threads);
  std::uint64_t n_pp = 0, n_pc = 0, n_tested = 0;
  const long long n_groups = static_cast<long long>(groups.size());
#pragma omp parallel num_threads(n_threads) reduction(+ : n_pp, n_pc, n_tested)
  {
    int thread = 0;
#ifdef _OPENMP
    thread = omp_get_thread_num();
#endif
    ThreadLists& tl = lists[thread];
#pragma omp for schedule(dynamic, 2)
    for (long long g = 0; g < n_groups; ++g)
      walk_group(groups[static_cast<std::size_t>(g)], tl, acc_out, potential_out, n_pp, n_pc, n_tested);
  }
  counters.particle_interactions += n_pp;
  counters.cell_interactions += n_pc;
  counters.cells_tested += n_tested;
  counters.groups += groups.size();
}

std::size_t Gravity::Impl::bytes() const {
  std::size_t total = keyed.capacity() * sizeof(keyed[0]) + original.capacity() * sizeof(std::uint32_t) +
                      (x.capacity() + y.capacity() + z.capacity() + m.capacity() + r.capacity()) *
                          sizeof(double) +
                      nodes.capacity() * sizeof(Node) + walk_nodes.capacity() * sizeof(WalkNode) + groups.capacity() * sizeof(Group);
  for (const ThreadLists& tl : lists)
    total += tl.particles.bytes() + tl.cells.bytes() + tl.stack.capacity() * sizeof(std::uint32_t);
  if (fmm) total += fmm->memory_bytes();
  return total;
}

Gravity::Gravity(const GravityOptions& options) : impl_(std::make_unique<Impl>()) {
  validate(options);
  impl_->options = options;
  impl_->avx512 = options.simd && gravity_lists::cpu_has_avx512();
  if (options.fmm && !options.direct) impl_->fmm = std::make_unique<FmmGravity>(options);
}
Gravity::~Gravity() = default;
Gravity::Gravity(Gravity&&) noexcept = default;
Gravity& Gravity::operator=(Gravity&&) noexcept = default;

void Gravity::compute(std::span<const Vec3> position_m, std::span<const double> mass_kg,
                      std::span<const double> radius_m, std::span<Vec3> acc_out,
                      std::span<double> potential_out) {
  Impl& im = *impl_;
  const std::size_t n = position_m.size();
  if (im.options.direct || n < 2) {
    const auto t0 = std::chrono::steady_clock::now();
    gravity_direct(position_m, mass_kg, radius_m, im.options.G, acc_out, potential_out);
    im.counters.walk_s += elapsed_s(t0);
    im.counters.evaluations += 1;
    return;
  }
  if (mass_kg.size() != n || radius_m.size() != n || acc_out.size() != n ||
      (!potential_out.empty() && potential_out.size() != n))
    throw Error("gravity: array lengths differ (position " + std::to_string(n) + ", mass " +
                std::to_string(mass_kg.size()) + ", radius " + std::to_string(radius_m.size()) +
                ", acceleration " + std::to_string(acc_out.size()) + ", potential " +
                std::to_string(potential_out.size()) + ")");
  if (n >= (std::size_t{1} << 31)) throw Error("gravity: too many particles for the tree");
  if (im.fmm) {
    im.fmm->compute(position_m, mass_kg, radius_m, acc_out, potential_out, im.counters);
    im.counters.evaluations += 1;
    return;
  }
  const auto t0 = std::chrono::steady_clock::now();
  im.build(position_m, mass_kg, radius_m);
  im.counters.build_s += elapsed_s(t0);
  im.counters.tree_builds += 1;
  const auto t1 = std::chrono::steady_clock::now();
  im.walk(acc_out, potential_out);
  im.counters.walk_s += elapsed_s(t1);
  im.counters.evaluations += 1;
}

const GravityOptions& Gravity::options() const { return impl_->options; }
const GravityCounters& Gravity::counters() const { return impl_->counters; }
std::size_t Gravity::memory_bytes() const { return impl_->bytes(); }
bool Gravity::uses_avx512() const { return impl_->avx512; }

}  // namespace cairn
