// Sphere rendering at 1600x1200 (2x2 samples per pixel): N random spheres in a ball,
// either a sparse cloud (volume filling 1e-3, most spheres a few pixels) or a dense
// clump (filling 0.5, many layers over every pixel: the rasteriser's worst case).
// Usage: bench_render [n_max=100000] [repeats=3]
// Prints the best wall time of the raster (render_spheres), of the full chain for a
// snapshot (aggregates + camera + raster + labels, render_snapshot) and of the PNG
// encoding, on 1 and 2 threads.
#include <algorithm>
#include <chrono>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <random>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "render/image.hpp"
#include "render/view.hpp"

using namespace cairn;
using namespace cairn::render;

namespace {

Snapshot ball(std::size_t n, double filling, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double r = 2150.0;                                   // the paper's particle radius
  const double R = r * std::cbrt(static_cast<double>(n) / filling);   // n r^3 = filling R^3
  Snapshot s;
  for (std::size_t i = 0; i < n; ++i) {
    Vec3 x;
    do x = Vec3(u(rng), u(rng), u(rng));
    while (x.squaredNorm() > 1.0);
    s.particles.push_back(i, 4.19e13, r, R * x, Vec3(u(rng), u(rng), u(rng)), Vec3::Zero());
  }
  return s;
}

struct Time {
  double wall_s = 1e300, cpu_s = 1e300;   // best of the repeats; CPU summed over threads
};

Time best_of(int repeats, const std::function<void()>& f) {
  Time best;
  for (int k = 0; k < repeats; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    const std::clock_t c0 = std::clock();
    f();
    const std::clock_t c1 = std::clock();
    best.wall_s = std::min(best.wall_s, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    best.cpu_s = std::min(best.cpu_s, static_cast<double>(c1 - c0) / CLOCKS_PER_SEC);
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  const std::size_t n_max = argc > 1 ? std::strtoull(argv[1], nullptr, 10) : 100000;
  const int repeats = argc > 2 ? std::atoi(argv[2]) : 3;
  std::printf("| spheres | scene | threads | raster wall s | raster CPU s | full chain wall s | full chain CPU s | PNG wall s |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  for (std::size_t n = 1000; n <= n_max; n *= 10) {
    for (const double filling : {1e-3, 0.5}) {
      const Snapshot s = ball(n, filling, 11);
      ViewOptions o;   // 1600x1200, supersample 2, colour by aggregate
      const Camera cam = fit_camera(s.particles, {}, o);
      double lo = 0, hi = 0;
      const Aggregates agg = find_aggregates(s.particles, o.aggregates);
      const SphereSet spheres = make_spheres(s.particles, {}, o, &agg, nullptr, lo, hi);
      for (const int threads : {1, 2}) {
#ifdef _OPENMP
        omp_set_num_threads(threads);
#endif
        Image im;
        const Time raster = best_of(repeats, [&] { im = render_spheres(spheres, cam, o.raster); });
        const Time full = best_of(repeats, [&] { im = render_snapshot(s, o); });
        const Time png = best_of(repeats, [&] { encode_png(im); });
        std::printf("| %zu | %s | %d | %.3f | %.3f | %.3f | %.3f | %.3f |\n", n,
                    filling < 0.1 ? "cloud 1e-3" : "clump 0.5", threads, raster.wall_s, raster.cpu_s, full.wall_s,
                    full.cpu_s, png.wall_s);
        std::fflush(stdout);
      }
    }
  }
  return 0;
}
