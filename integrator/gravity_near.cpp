#include "integrator/gravity_near.hpp"

#include <string>

#include "core/error.hpp"
#include "integrator/gravity_kernel.hpp"

namespace cairn {

namespace {
// Below this many particles the sum runs serially; either way each particle's sum is the same.
constexpr std::ptrdiff_t kMinParallelParticles = 4096;
// The list's skin as a fraction of the largest reach radius x_out r_max: the list is
// rebuilt once two particles have moved this far between them.
constexpr double kSkinOverReach = 0.25;
}  // namespace

NearGravity::NearGravity(double G, double reach, double taper)
    : G_(G), x_in_(reach - taper), x_out_(reach) {
  if (!(taper > 0.0) || !(x_in_ > 0.0))
    throw Error("gravity: the near field needs 0 < taper < reach (reach " + std::to_string(reach) + ", taper " +
                std::to_string(taper) + ")");
  buffers_.skin_over_radius = kSkinOverReach;
}

double NearGravity::weight(double x) const {
  if (x <= x_in_) return 1.0;
  if (x >= x_out_) return 0.0;
  const double t = (x_out_ - x) / (x_out_ - x_in_);
  return t * t * (3.0 - 2.0 * t);
}

// Each particle's partners (both directions) in ascending index order, from the candidate
// pairs (i < j, sorted): pairs (l, i), l < i, all come before (i, j) in the sorted list, so
// filling in list order gives sorted partner lists.
void NearGravity::index_partners(std::size_t n) {
  const std::vector<IndexPair>& pairs = buffers_.candidates;
  start_.assign(n + 1, 0);
  for (const auto& [i, j] : pairs) {
    ++start_[i + 1];
    ++start_[j + 1];
  }
  for (std::size_t i = 0; i < n; ++i) start_[i + 1] += start_[i];
  partner_.resize(2 * pairs.size());
  std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
  for (const auto& [i, j] : pairs) {
    partner_[fill[i]++] = j;
    partner_[fill[j]++] = i;
  }
  indexed_rebuild_ = buffers_.rebuilds;
}

void NearGravity::add(const Particles& p, double sign, std::span<Vec3> acc) {
  const std::size_t n = p.size();
  CAIRN_ASSERT(acc.size() == n);
  reach_radius_m_.resize(n);
  for (std::size_t i = 0; i < n; ++i) reach_radius_m_[i] = x_out_ * p.radius_m[i];
  const bool rebuilt = update_pair_candidates(p.position_m, reach_radius_m_, buffers_);
  if (rebuilt || indexed_rebuild_ != buffers_.rebuilds || start_.size() != n + 1) index_partners(n);
  const double scale = sign * G_;
  const std::ptrdiff_t n_i = static_cast<std::ptrdiff_t>(n);
#pragma omp parallel for schedule(dynamic, 256) if (n_i > kMinParallelParticles)
  for (std::ptrdiff_t ii = 0; ii < n_i; ++ii) {
    const std::size_t i = static_cast<std::size_t>(ii);
    if (start_[i] == start_[i + 1]) continue;
    const Vec3 xi = p.position_m[i];
    const double ri = p.radius_m[i];
    Vec3 sum = Vec3::Zero();
    for (std::uint32_t s = start_[i]; s < start_[i + 1]; ++s) {
      const std::uint32_t j = partner_[s];
      const Vec3 d = p.position_m[j] - xi;
      const double r2 = d.squaredNorm(), h = ri + p.radius_m[j];
      if (!(r2 < x_out_ * x_out_ * h * h)) continue;
      // near_ij = S(d / h) G m_j g(d) (x_j - x_i) (header); g = 1/d^3 outside contact, the
      // spline inside (gravity_kernel.hpp), with one square root for both g and S.
      const double dist = std::sqrt(r2);
      const double g = r2 >= h * h ? 1.0 / (r2 * dist) : gravity_kernel::spline_terms(dist, h).g_per_m3;
      sum += (weight(dist / h) * p.mass_kg[j] * g) * d;
    }
    acc[i] += scale * sum;
  }
}

}  // namespace cairn
