// Tree and fmm gravity: time per force evaluation and force error against the
// direct sum, for uniform spheres of N = 1e3, 1e4, 1e5 and theta = 0.3 ... 1.0,
// and the total momentum |sum m a| / sum m |a| of each evaluation.
// Usage: bench_gravity [--n N]... [--theta T]... [--repeats R] [--leaf L]
//                      [--group G] [--scalar] [--samples S]
//                      [--method tree|fmm]... [--fmm-theta T]... [--fmm-leaf L] [--clumpy]
// Results are recorded in bench/results/gravity.md.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <random>
#include <string>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "bench/timing.hpp"
#include "integrator/gravity.hpp"

namespace {

using cairn::Vec3;

struct Cloud {
  std::vector<Vec3> position_m;
  std::vector<double> mass_kg, radius_m;
};

// The paper's cloud scale: M = 4.19e18 kg inside R = 8e6 m (about 0.6 R_Hill at
// 1 AU), equal spheres of density 1000 kg/m^3, positions uniform in the ball.
Cloud uniform_sphere(std::size_t n, std::uint64_t seed) {
  const double cloud_mass_kg = 4.19e18, cloud_radius_m = 8.0e6, density_kg_m3 = 1000.0;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Cloud c;
  const double m = cloud_mass_kg / static_cast<double>(n);
  const double r = std::cbrt(3.0 * m / (4.0 * M_PI * density_kg_m3));
  while (c.position_m.size() < n) {
    const Vec3 p(u(rng), u(rng), u(rng));
    if (p.squaredNorm() > 1.0) continue;
    c.position_m.push_back(cloud_radius_m * p);
  }
  c.mass_kg.assign(n, m);
  c.radius_m.assign(n, r);
  return c;
}

// The same mass in `clumps` dense balls (radius 0.05 R_cloud, random centres in the
// cloud) holding 90 % of the particles, the rest uniform: a collapsed-like state.
Cloud clumpy_sphere(std::size_t n, std::uint64_t seed, int clumps) {
  Cloud c = uniform_sphere(n, seed);
  std::mt19937_64 rng(seed + 1);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Vec3> centre;
  while (static_cast<int>(centre.size()) < clumps) {
    const Vec3 p(u(rng), u(rng), u(rng));
    if (p.squaredNorm() <= 0.5) centre.push_back(8.0e6 * p);
  }
  for (std::size_t i = 0; i < n * 9 / 10; ++i) {
    Vec3 p;
    do p = Vec3(u(rng), u(rng), u(rng));
    while (p.squaredNorm() > 1.0);
    c.position_m[i] = centre[i % centre.size()] + 0.05 * 8.0e6 * p;
  }
  return c;
}

using cairn::bench::cpu_s;
using cairn::bench::now_s;
using cairn::bench::quantile;

struct Options {
  std::vector<std::size_t> sizes;
  std::vector<double> thetas;
  int repeats = 5, leaf = -1, group = -1;
  std::size_t samples = 1000;
  bool scalar = false, clumpy = false;
  std::vector<std::string> methods;
  std::vector<double> fmm_thetas;
  int fmm_leaf = -1;
};

// The options of the usage line above, with their defaults; exits 2 on a bad argument.
Options parse_options(int argc, char** argv) {
  Options o;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    auto next = [&] { return cairn::bench::option_value(argc, argv, a, "bench_gravity"); };
    if (arg == "--n") o.sizes.push_back(static_cast<std::size_t>(std::atof(next())));
    else if (arg == "--theta") o.thetas.push_back(std::atof(next()));
    else if (arg == "--repeats") o.repeats = std::atoi(next());
    else if (arg == "--leaf") o.leaf = std::atoi(next());
    else if (arg == "--group") o.group = std::atoi(next());
    else if (arg == "--samples") o.samples = static_cast<std::size_t>(std::atof(next()));
    else if (arg == "--scalar") o.scalar = true;
    else if (arg == "--clumpy") o.clumpy = true;
    else if (arg == "--method") o.methods.push_back(next());
    else if (arg == "--fmm-theta") o.fmm_thetas.push_back(std::atof(next()));
    else if (arg == "--fmm-leaf") o.fmm_leaf = std::atoi(next());
    else {
      std::fprintf(stderr, "bench_gravity: unknown argument %s\n", arg.c_str());
      std::exit(2);
    }
  }
  if (o.sizes.empty()) o.sizes = {1000, 10000, 100000};
  if (o.thetas.empty()) o.thetas = {0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0};
  if (o.methods.empty()) o.methods = {"tree", "fmm"};
  if (o.fmm_thetas.empty()) o.fmm_thetas = o.thetas;
  for (const std::string& m : o.methods)
    if (m != "tree" && m != "fmm") {
      std::fprintf(stderr, "bench_gravity: unknown method %s (tree or fmm)\n", m.c_str());
      std::exit(2);
    }
  return o;
}

// The direct-sum reference of one cloud: all targets for N <= 1e4, else a sample.
struct Reference {
  std::vector<std::size_t> targets;
  std::vector<Vec3> acc;
  double t_direct = 0.0;  // s per full direct evaluation (extrapolated when sampled)
};

Reference direct_reference(const Cloud& c, std::size_t samples, double G) {
  const std::size_t n = c.position_m.size();
  Reference ref;
  if (n <= 10000 || samples >= n) {
    for (std::size_t i = 0; i < n; ++i) ref.targets.push_back(i);
  } else {
    std::mt19937_64 rng(777);
    std::uniform_int_distribution<std::size_t> pick(0, n - 1);
    for (std::size_t s = 0; s < samples; ++s) ref.targets.push_back(pick(rng));
  }
  ref.acc.resize(ref.targets.size());
  const double t_ref0 = now_s();
  cairn::gravity_direct_targets(c.position_m, c.mass_kg, c.radius_m, G, ref.targets, ref.acc);
  const double t_ref = now_s() - t_ref0;
  ref.t_direct = t_ref * static_cast<double>(n) / static_cast<double>(ref.targets.size());
  return ref;
}

// One table row: `method` at `theta`, timed over the repeats and checked against ref.
void bench_one(const Cloud& c, const Reference& ref, const std::string& method, double theta,
               const cairn::GravityOptions& base, int repeats) {
  const std::size_t n = c.position_m.size();
  cairn::GravityOptions opt = base;
  opt.theta = theta;
  opt.fmm = method == "fmm";
  cairn::Gravity grav(opt);
  std::vector<Vec3> acc(n);
  grav.compute(c.position_m, c.mass_kg, c.radius_m, acc);  // warm-up, sizes the buffers
  std::vector<double> times, cpus, builds, walks;
  for (int rep = 0; rep < repeats; ++rep) {
    const cairn::GravityCounters before = grav.counters();
    const double t0 = now_s(), c0 = cpu_s();
    grav.compute(c.position_m, c.mass_kg, c.radius_m, acc);
    times.push_back(now_s() - t0);
    cpus.push_back(cpu_s() - c0);
    builds.push_back(grav.counters().build_s - before.build_s);
    walks.push_back(grav.counters().walk_s - before.walk_s);
  }
  const cairn::GravityCounters& cnt = grav.counters();
  const double evals = static_cast<double>(cnt.evaluations) * static_cast<double>(n);
  std::vector<double> err(ref.targets.size());
  for (std::size_t s = 0; s < ref.targets.size(); ++s)
    err[s] = (acc[ref.targets[s]] - ref.acc[s]).norm() / ref.acc[s].norm();
  // Simulation state (id, mass, radius, position, velocity, spin, acceleration) + tree.
  const double state_bytes = 8 + 8 + 8 + 3 * 24 + 24;
  const double bytes = state_bytes + static_cast<double>(grav.memory_bytes()) / static_cast<double>(n);
  const double t_med = quantile(times, 0.5);
  Vec3 momentum = Vec3::Zero();
  double momentum_scale = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    momentum += c.mass_kg[i] * acc[i];
    momentum_scale += c.mass_kg[i] * acc[i].norm();
  }
  std::printf("%6s %8zu %6.2f %10.4g %10.4g %9.3g %9.3g %8.0f %8.0f %8.0f %7.1f %10.3e %10.3e %9.1f %8.0f %9.2e\n",
              method.c_str(), n, theta, t_med, quantile(times, 0.0), quantile(builds, 0.5), quantile(walks, 0.5),
              static_cast<double>(cnt.particle_interactions) / evals,
              static_cast<double>(cnt.cell_interactions) / evals,
              static_cast<double>(cnt.cells_tested) / static_cast<double>(cnt.groups),
              static_cast<double>(cnt.evaluations) * static_cast<double>(n) / static_cast<double>(cnt.groups),
              quantile(err, 0.5), quantile(err, 0.99), ref.t_direct / t_med, bytes,
              momentum.norm() / momentum_scale);
  std::printf("%6s %8s %6s cpu_s per evaluation (all threads, median): %.4g\n", "", "", "", quantile(cpus, 0.5));
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse_options(argc, argv);
  int n_threads = 1;
#ifdef _OPENMP
  n_threads = omp_get_max_threads();
#endif
  cairn::GravityOptions base;
  if (o.leaf > 0) base.leaf_size = o.leaf;
  if (o.group > 0) base.group_size = o.group;
  if (o.fmm_leaf > 0) base.fmm_leaf_size = o.fmm_leaf;
  base.simd = !o.scalar;
  {
    cairn::Gravity probe(base);
    std::printf("# bench_gravity: threads=%d leaf_size=%d group_size=%d fmm_leaf_size=%d kernels=%s "
                "repeats=%d cloud=%s\n",
                n_threads, base.leaf_size, base.group_size, base.fmm_leaf_size,
                probe.uses_avx512() ? "avx512" : "scalar", o.repeats, o.clumpy ? "clumpy" : "uniform");
  }
  std::printf("# times: median of the repeats, one force evaluation (build + walk), no potential\n");
  std::printf("# err = |a_tree - a_direct| / |a_direct| over the reference targets\n");
  std::printf("# fmm: pc/part counts mutual cell-cell interactions per particle, tests/g and targ/g are per leaf\n");
  std::printf("# mom = |sum m a| / sum m |a| of the evaluation\n");
  std::printf("%6s %8s %6s %10s %10s %9s %9s %8s %8s %8s %7s %10s %10s %9s %8s %9s\n", "method", "N", "theta", "t_s",
              "t_min_s", "build_s", "walk_s", "pp/part", "pc/part", "tests/g", "targ/g", "err_med", "err_p99",
              "direct/t", "B/part", "mom");

  for (std::size_t n : o.sizes) {
    const Cloud c = o.clumpy ? clumpy_sphere(n, 12345 + n, 8) : uniform_sphere(n, 12345 + n);
    const Reference ref = direct_reference(c, o.samples, base.G);
    std::printf("# N=%zu direct sum: %.4g s per evaluation%s\n", n, ref.t_direct,
                ref.targets.size() < n ? " (extrapolated from the sampled targets)" : "");
    for (const std::string& method : o.methods)
      for (double theta : method == "fmm" ? o.fmm_thetas : o.thetas) bench_one(c, ref, method, theta, base, o.repeats);
  }
  return 0;
}
