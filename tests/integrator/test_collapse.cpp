// Gravity-only clouds through the stepper: the homologous collapse of a cold uniform
// sphere, and conservation laws with the exact (direct) sum.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "core/particles.hpp"
#include "core/units.hpp"
#include "integrator/diagnostics.hpp"
#include "integrator/initial_conditions.hpp"
#include "integrator/leapfrog.hpp"
#include "stepper_testing.hpp"

namespace cairn {
namespace {

constexpr double G = units::G_SI;

using test::direct_gravity_stepper;

// Median distance from the origin: robust to the few particles that close encounters
// fling out (the rms radius is not).
double median_radius(const Particles& p) {
  std::vector<double> r;
  for (const Vec3& x : p.position_m) r.push_back(x.norm());
  std::nth_element(r.begin(), r.begin() + static_cast<std::ptrdiff_t>(r.size() / 2), r.end());
  return r[r.size() / 2];
}

// Pressure-free collapse of a uniform sphere: every shell follows r = r0 cos^2(eta),
// t = t_ff (2/pi)(eta + sin(eta) cos(eta)), t_ff = sqrt(3 pi / (32 G rho)) (Binney &
// Tremaine 2008, eq. 2.38-2.39 for the radial Kepler orbit). The scale factor is the
// same for every shell, so the median radius shrinks by it too.
double homologous_time_over_tff(double scale) {
  const double eta = std::acos(std::sqrt(scale));
  return (2.0 / units::pi) * (eta + std::sin(eta) * std::cos(eta));
}

TEST(Collapse, ColdUniformSphereFollowsTheFreeFallSolution) {
#ifdef _OPENMP
  omp_set_num_threads(1);  // 300 short force calls: serial is steadier on a busy machine
#endif
  CloudParams c;
  c.n_particles = 1000;
  c.f_rotation = 0.0;  // cold: at rest
  // Fluffy spheres: gravity is softened inside r_i + r_j, so with 40 km spheres the
  // closest encounters have omega^2 <= (16 pi / 9) G rho_p and stay resolved by the step
  // (h omega ~ 0.3). With 1000 kg/m^3 they are not, and spurious slingshots spoil the
  // test; the mean-field collapse does not depend on the particle size.
  c.particle_density_kg_m3 = 10.0;
  const CloudSetup cloud = make_cloud(c, 5, G);
  Particles p = cloud.particles;
  const double r_cloud = cloud.info.radius_m;
  const double rho = c.mass_kg / (4.0 / 3.0 * units::pi * std::pow(r_cloud, 3));
  const double t_ff = std::sqrt(3.0 * units::pi / (32.0 * G * rho));
  const double h = t_ff / 300.0;
  Stepper s = direct_gravity_stepper(h);
  s.compute_initial_accelerations(p, 0, false);
  const double r0 = median_radius(p);

  const std::vector<double> targets = {0.9, 0.7, 0.5};
  std::vector<double> crossing(targets.size(), -1.0);
  double prev_scale = 1.0;
  for (std::uint64_t k = 0; k < 300 && crossing.back() < 0.0; ++k) {
    s.advance(p, k, false);
    const double scale = median_radius(p) / r0;
    for (std::size_t j = 0; j < targets.size(); ++j)
      if (crossing[j] < 0.0 && scale <= targets[j]) {
        const double frac = (prev_scale - targets[j]) / (prev_scale - scale);
        crossing[j] = (static_cast<double>(k) + frac) * h;
      }
    prev_scale = scale;
  }
  // The median sphere holds N/2 particles, but for a finite sample its volume scatters by
  // 1/(2 sqrt(N)) = 1.6% (order statistics), i.e. 0.8% in the collapse time; 2% is 2.5
  // sigma. The step (t_ff/300) adds ~1e-5, the softening (spheres of 0.5% of R) little.
  constexpr double kDiscretenessRel = 0.02;
  for (std::size_t j = 0; j < targets.size(); ++j) {
    ASSERT_GT(crossing[j], 0.0) << "median radius never reached " << targets[j];
    const double expected = homologous_time_over_tff(targets[j]) * t_ff;
    std::printf("collapse to %.1f of the median radius: t = %.5g s, homologous %.5g s (%.3f t_ff)\n", targets[j],
                crossing[j], expected, expected / t_ff);
    EXPECT_NEAR(crossing[j] / expected, 1.0, kDiscretenessRel) << targets[j];
  }
  // The solution itself: reaching half the radius takes (1/2 + 1/pi) t_ff.
  EXPECT_NEAR(homologous_time_over_tff(0.5), 0.5 + 1.0 / units::pi, 1e-15);
}

// Energies and momenta written out here, independently of compute_diagnostics.
struct Totals {
  double energy = 0.0;
  Vec3 momentum = Vec3::Zero(), angular_momentum = Vec3::Zero();
  double momentum_scale = 0.0, angular_scale = 0.0;
  double min_gap_ratio = 1e300;  // min |x_i - x_j| / (r_i + r_j)
};

Totals totals(const Particles& p) {
  Totals t;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double m = p.mass_kg[i], inertia = 0.4 * m * p.radius_m[i] * p.radius_m[i];
    t.energy += 0.5 * m * p.velocity_m_s[i].squaredNorm() + 0.5 * inertia * p.spin_rad_s[i].squaredNorm();
    t.momentum += m * p.velocity_m_s[i];
    t.angular_momentum += m * p.position_m[i].cross(p.velocity_m_s[i]) + inertia * p.spin_rad_s[i];
    t.momentum_scale += m * p.velocity_m_s[i].norm();
    t.angular_scale += m * p.position_m[i].cross(p.velocity_m_s[i]).norm() + inertia * p.spin_rad_s[i].norm();
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      const double d = (p.position_m[i] - p.position_m[j]).norm();
      t.energy -= G * m * p.mass_kg[j] / d;  // Newtonian: valid while nothing overlaps
      t.min_gap_ratio = std::min(t.min_gap_ratio, d / (p.radius_m[i] + p.radius_m[j]));
    }
  }
  return t;
}

struct ConservationRun {
  Totals start, end;
  double max_energy_error = 0.0;
  double diag_potential_J = 0.0, independent_potential_J = 0.0;  // at the start
  double energy_start = 0.0, energy_end = 0.0;
};

ConservationRun run_rotating_cloud(int steps_per_tff, double until_tff) {
#ifdef _OPENMP
  omp_set_num_threads(1);  // 300 particles: fork/join per force call would dominate
#endif
  CloudParams c;
  c.n_particles = 300;
  c.f_rotation = 0.6;
  c.particle_density_kg_m3 = 1.0;  // softened encounters stay resolved (see Collapse)
  const CloudSetup cloud = make_cloud(c, 9, G);
  Particles p = cloud.particles;
  // Give the spheres random spins: gravity exerts no torque, so they must stay put.
  std::mt19937_64 rng(99);
  for (Vec3& w : p.spin_rad_s)
    w = 1e-4 * Vec3(uniform_01(rng) - 0.5, uniform_01(rng) - 0.5, uniform_01(rng) - 0.5);
  const double rho = c.mass_kg / (4.0 / 3.0 * units::pi * std::pow(cloud.info.radius_m, 3));
  const double t_ff = std::sqrt(3.0 * units::pi / (32.0 * G * rho));
  Stepper s = direct_gravity_stepper(t_ff / steps_per_tff);
  ConservationRun run;
  run.start = totals(p);
  s.compute_initial_accelerations(p, 0, true);
  // Energy with the potential of the softened force (spheres may pass through each other):
  // compute_diagnostics over the gravity potential. At the start nothing overlaps, so it
  // must equal the Newtonian sum written out in totals().
  const Diagnostics d0 = compute_diagnostics(p, s.potential_J_kg(), std::nullopt);
  run.diag_potential_J = d0.potential_J;
  run.independent_potential_J = run.start.energy - d0.kinetic_J - d0.spin_J;
  run.energy_start = d0.total_J;
  const int n_steps = static_cast<int>(until_tff * steps_per_tff);
  for (int k = 0; k < n_steps; ++k) {
    const bool sample = k % 10 == 9 || k + 1 == n_steps;
    s.advance(p, static_cast<std::uint64_t>(k), sample);
    if (sample) {
      run.energy_end = compute_diagnostics(p, s.potential_J_kg(), std::nullopt).total_J;
      run.max_energy_error = std::max(run.max_energy_error, std::abs(run.energy_end - run.energy_start) /
                                                                std::abs(run.energy_start));
    }
  }
  run.end = totals(p);
  return run;
}

TEST(Conservation, DirectSumCloudConservesMomentaToRoundOffAndEnergyToTheLeapfrogBound) {
  const ConservationRun run = run_rotating_cloud(300, 0.5);
  ASSERT_GT(run.start.min_gap_ratio, 1.0) << "an overlap would make the Newtonian check invalid";
  // Exact pair sums and the leapfrog conserve P and L exactly in real arithmetic (central,
  // antisymmetric pair forces; drift along v keeps r x v). In doubles each of the 150
  // steps adds ~N eps of the scale; 1e-12 leaves room and a 1e-6-accurate force would fail.
  constexpr double kRoundOffRel = 1e-12;
  EXPECT_LT((run.end.momentum - run.start.momentum).norm() / run.start.momentum_scale, kRoundOffRel);
  EXPECT_LT((run.end.angular_momentum - run.start.angular_momentum).norm() / run.start.angular_scale,
            kRoundOffRel);
  // Energy: second-order error ~ (h omega)^2 / 24 with omega^2 = G M / R^3 growing as the
  // cloud contracts (to 0.7 R by t_ff/2): bound (h omega_end)^2 with omega_end taken at R/2.
  const double omega_end = std::sqrt(G * 4.19e18 / std::pow(0.5 * 0.6 * hill_radius_m(4.19e18, units::AU_m), 3));
  const double rho = 4.19e18 / (4.0 / 3.0 * units::pi * std::pow(0.6 * hill_radius_m(4.19e18, units::AU_m), 3));
  const double h = std::sqrt(3.0 * units::pi / (32.0 * G * rho)) / 300;
  const double kEnergyBound = std::pow(h * omega_end, 2);
  std::printf("direct-sum cloud: max |dE/E| = %.3g (bound %.3g); |dP|/sum m|v| = %.3g; |dL|/sum|l| = %.3g\n",
              run.max_energy_error, kEnergyBound,
              (run.end.momentum - run.start.momentum).norm() / run.start.momentum_scale,
              (run.end.angular_momentum - run.start.angular_momentum).norm() / run.start.angular_scale);
  EXPECT_LT(run.max_energy_error, kEnergyBound);
  // compute_diagnostics' potential (from the gravity potential) equals the Newtonian sum.
  EXPECT_NEAR(run.diag_potential_J / run.independent_potential_J, 1.0, 1e-12);
}

TEST(Conservation, DirectSumCloudEnergyErrorIsSecondOrder) {
  const ConservationRun coarse = run_rotating_cloud(100, 0.4);
  const ConservationRun fine = run_rotating_cloud(200, 0.4);
  const double ratio = std::abs(coarse.energy_end - coarse.energy_start) / std::abs(fine.energy_end - fine.energy_start);
  std::printf("direct-sum cloud energy error, h vs h/2: ratio %.3f\n", ratio);
  EXPECT_GT(ratio, 3.0);  // second order: 4 (first order: 2)
  EXPECT_LT(ratio, 5.0);
}

}  // namespace
}  // namespace cairn
