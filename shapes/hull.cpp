// Convex-hull volume of an aggregate of spheres (CGAL) and the packing measures from it.
// Representation of the spheres: DERIVATION.md sec. 5.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_2_algorithms.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/convex_hull_2.h>
#include <CGAL/convex_hull_3.h>
#include <Eigen/Eigenvalues>

#include "core/error.hpp"
#include "core/units.hpp"
#include "shapes/shapes.hpp"

namespace cairn {

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point3 = Kernel::Point_3;
using Point2 = Kernel::Point_2;
using Mesh = CGAL::Surface_mesh<Point3>;
namespace PMP = CGAL::Polygon_mesh_processing;

// Relative spread below which a direction counts as degenerate (points on a plane,
// a line or one point): far below any physical thickness, far above round-off.
constexpr double degenerate_rel_tol = 1e-10;

// Volume, area and integrated mean curvature M = (1/2) sum_edges length * exterior
// dihedral angle of a closed convex triangulated mesh (Steiner coefficients).
struct ConvexBody {
  double volume = 0.0, area = 0.0, mean_curvature = 0.0;
  std::vector<Vec3> facet_point, facet_normal;  // one plane per merged facet, outward normal
};

// Facets: triangles of the hull merged into planar facets by region growing from the
// largest triangle, absorbing neighbours whose vertices lie within tol of its plane.
// Needed because near-coplanar input (a rotated lattice) yields sliver triangles whose
// own normals are meaningless; a facet takes its seed's well-conditioned normal.
ConvexBody measure_hull_3(const std::vector<Point3>& points) {
  Mesh mesh;
  CGAL::convex_hull_3(points.begin(), points.end(), mesh);
  if (mesh.number_of_faces() == 0) throw Error("hull_measures: CGAL returned an empty convex hull");
  ConvexBody b;
  b.volume = PMP::volume(mesh);
  b.area = PMP::area(mesh);

  const auto to_vec = [&](Mesh::Vertex_index v) {
    const Point3& p = mesh.point(v);
    return Vec3(p.x(), p.y(), p.z());
  };
  double extent = 0.0;
  const Vec3 origin = to_vec(*mesh.vertices().begin());
  for (const auto v : mesh.vertices()) extent = std::max(extent, (to_vec(v) - origin).norm());
  const double tol = degenerate_rel_tol * extent;

  const std::size_t nf = mesh.number_of_faces();
  std::vector<Mesh::Face_index> faces(mesh.faces().begin(), mesh.faces().end());
  std::vector<std::array<Vec3, 3>> corner(nf);
  std::vector<Vec3> normal(nf);
  std::vector<double> area(nf);
  std::vector<std::size_t> slot(mesh.num_faces() + 1, 0);
  for (std::size_t i = 0; i < nf; ++i) {
    slot[static_cast<std::size_t>(faces[i].idx())] = i;
    int k = 0;
    for (const auto v : CGAL::vertices_around_face(mesh.halfedge(faces[i]), mesh)) corner[i][k++] = to_vec(v);
    const Vec3 cr = (corner[i][1] - corner[i][0]).cross(corner[i][2] - corner[i][0]);
    area[i] = 0.5 * cr.norm();
    normal[i] = cr.norm() > 0.0 ? Vec3(cr.normalized()) : Vec3::Zero();
  }
  std::vector<std::size_t> order(nf);
  for (std::size_t i = 0; i < nf; ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) { return area[x] > area[y]; });
  std::vector<long> facet(nf, -1);
  std::vector<Vec3>& facet_normal = b.facet_normal;
  for (const std::size_t seed : order) {
    if (facet[seed] >= 0) continue;
    const long id = static_cast<long>(facet_normal.size());
    const Vec3 n = normal[seed];
    facet_normal.push_back(n);
    b.facet_point.push_back(corner[seed][0]);
    facet[seed] = id;
    std::vector<std::size_t> stack = {seed};
    while (!stack.empty()) {
      const std::size_t f = stack.back();
      stack.pop_back();
      for (const auto h : CGAL::halfedges_around_face(mesh.halfedge(faces[f]), mesh)) {
        const auto g_face = mesh.face(mesh.opposite(h));
        if (g_face == Mesh::null_face()) continue;
        const std::size_t g = slot[static_cast<std::size_t>(g_face.idx())];
        if (facet[g] >= 0) continue;
        bool coplanar = true;
        for (const Vec3& x : corner[g]) coplanar = coplanar && std::abs((x - corner[seed][0]).dot(n)) <= tol;
        if (coplanar) {
          facet[g] = id;
          stack.push_back(g);
        }
      }
    }
  }
  double m = 0.0;
  for (const auto e : mesh.edges()) {
    const auto h = mesh.halfedge(e);
    const long f1 = facet[slot[static_cast<std::size_t>(mesh.face(h).idx())]];
    const long f2 = facet[slot[static_cast<std::size_t>(mesh.face(mesh.opposite(h)).idx())]];
    if (f1 == f2) continue;
    const Vec3& n1 = facet_normal[static_cast<std::size_t>(f1)];
    const Vec3& n2 = facet_normal[static_cast<std::size_t>(f2)];
    const double len = (to_vec(mesh.source(h)) - to_vec(mesh.target(h))).norm();
    m += len * std::atan2(n1.cross(n2).norm(), n1.dot(n2));  // exterior dihedral angle
  }
  b.mean_curvature = 0.5 * m;
  return b;
}

// Mean, covariance (divided by n) and largest distance from the mean of the centres:
// the dimension test of the hull routines below.
struct CentreSpread {
  Vec3 mean;
  Eigen::Matrix3d covariance;
  double extent = 0.0;
};
CentreSpread centre_spread(std::span<const Vec3> centre_m) {
  const std::size_t n = centre_m.size();
  CentreSpread s;
  s.mean = Vec3::Zero();
  for (const Vec3& x : centre_m) s.mean += x;
  s.mean /= static_cast<double>(n);
  s.covariance = Eigen::Matrix3d::Zero();
  for (const Vec3& x : centre_m) {
    const Vec3 d = x - s.mean;
    s.covariance += d * d.transpose();
    s.extent = std::max(s.extent, d.norm());
  }
  s.covariance /= static_cast<double>(n);
  return s;
}

// The centres' hull inflated by r: Steiner's formula V + S r + M r^2 + (4/3) pi r^3
// (derivation: DERIVATION.md sec. 5), with the lower-dimensional
// hulls (point, segment, polygon) handled by their own coefficients.
double inflated_hull_volume(std::span<const Vec3> centre_m, double r) {
  const std::size_t n = centre_m.size();
  const CentreSpread spread = centre_spread(centre_m);
  const Vec3& mean = spread.mean;
  const Eigen::Matrix3d& cov = spread.covariance;
  const double extent = spread.extent;
  const double ball = 4.0 / 3.0 * units::pi * r * r * r;
  if (extent == 0.0) return ball;  // one point (or all centres coincide)

  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(cov);
  if (solver.info() != Eigen::Success) throw Error("hull_measures: eigen-solve of the centres' spread failed");
  int dim = 0;
  for (int i = 0; i < 3; ++i)
    if (std::sqrt(std::max(solver.eigenvalues()[i], 0.0)) > degenerate_rel_tol * extent) ++dim;

  if (dim <= 1) {  // segment of length L: cylinder pi r^2 L plus the ball
    const Vec3 u = solver.eigenvectors().col(2);
    double lo = 0.0, hi = 0.0;
    for (const Vec3& x : centre_m) {
      const double t = (x - mean).dot(u);
      lo = std::min(lo, t);
      hi = std::max(hi, t);
    }
    return units::pi * r * r * (hi - lo) + ball;
  }
  if (dim == 2) {  // polygon of area A, perimeter P: slab 2 A r, half-cylinders (pi/2) P r^2, ball
    const Vec3 u = solver.eigenvectors().col(2), v = solver.eigenvectors().col(1);
    std::vector<Point2> in, hull;
    in.reserve(n);
    for (const Vec3& x : centre_m) in.emplace_back((x - mean).dot(u), (x - mean).dot(v));
    CGAL::convex_hull_2(in.begin(), in.end(), std::back_inserter(hull));
    const double area = CGAL::polygon_area_2(hull.begin(), hull.end(), Kernel());
    double perimeter = 0.0;
    for (std::size_t i = 0; i < hull.size(); ++i) {
      perimeter += std::sqrt(CGAL::squared_distance(hull[i], hull[(i + 1) % hull.size()]));
    }
    return 2.0 * std::abs(area) * r + 0.5 * units::pi * perimeter * r * r + ball;
  }
  std::vector<Point3> pts;
  pts.reserve(n);
  for (const Vec3& x : centre_m) pts.emplace_back(x.x(), x.y(), x.z());
  const ConvexBody b = measure_hull_3(pts);
  return b.volume + b.area * r + b.mean_curvature * r * r + ball;
}

// Spheres that cannot reach the hull of all spheres: centre strictly inside the centres'
// hull H at depth delta >= r - r_min (then the ball lies in H + B(r_min), which the other
// spheres already span, and dropping its centre leaves H unchanged). Empty if degenerate.
std::vector<bool> buried_spheres(std::span<const Vec3> centre_m, std::span<const double> radius_m) {
  const std::size_t n = centre_m.size();
  std::vector<bool> buried(n, false);
  if (n < 5) return buried;
  const CentreSpread spread = centre_spread(centre_m);
  const double extent = spread.extent;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(spread.covariance);
  if (solver.info() != Eigen::Success ||
      std::sqrt(std::max(solver.eigenvalues()[0], 0.0)) <= degenerate_rel_tol * extent) {
    return buried;  // flat or linear centres: keep every sphere
  }
  std::vector<Point3> pts;
  pts.reserve(n);
  for (const Vec3& x : centre_m) pts.emplace_back(x.x(), x.y(), x.z());
  const ConvexBody h = measure_hull_3(pts);
  const double r_min = *std::min_element(radius_m.begin(), radius_m.end());
  const double margin = 1e-9 * extent;  // far above the facet planes' round-off
  for (std::size_t i = 0; i < n; ++i) {
    double depth = std::numeric_limits<double>::infinity();
    for (std::size_t f = 0; f < h.facet_normal.size(); ++f) {
      depth = std::min(depth, h.facet_normal[f].dot(h.facet_point[f] - centre_m[i]));
    }
    buried[i] = depth > margin && depth >= radius_m[i] - r_min + margin;
  }
  return buried;
}

// Hull of n_samples points on each sphere (a Fibonacci lattice of directions), pushed
// out by the factor that gives one sphere's sampled polytope the sphere's exact volume,
// so the systematic inscribed-polytope deficit (~6/K) cancels to leading order.
// Buried spheres (above) are skipped: they cannot change the hull.
double sampled_hull_volume(std::span<const Vec3> centre_m, std::span<const double> radius_m, int n_samples) {
  std::vector<Vec3> dirs;
  dirs.reserve(static_cast<std::size_t>(n_samples));
  const double golden_angle = units::pi * (3.0 - std::sqrt(5.0));
  std::vector<Point3> unit;
  for (int k = 0; k < n_samples; ++k) {
    const double z = 1.0 - (2.0 * k + 1.0) / n_samples;
    const double rho = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double ph = golden_angle * k;
    dirs.emplace_back(rho * std::cos(ph), rho * std::sin(ph), z);
    unit.emplace_back(dirs.back().x(), dirs.back().y(), dirs.back().z());
  }
  const double calibrate = std::cbrt(4.0 / 3.0 * units::pi / measure_hull_3(unit).volume);
  for (Vec3& d : dirs) d *= calibrate;
  std::vector<Point3> pts;
  pts.reserve(centre_m.size() * dirs.size());
  const std::vector<bool> buried = buried_spheres(centre_m, radius_m);
  for (std::size_t i = 0; i < centre_m.size(); ++i) {
    if (buried[i]) continue;
    if (radius_m[i] == 0.0) {
      pts.emplace_back(centre_m[i].x(), centre_m[i].y(), centre_m[i].z());
      continue;
    }
    for (const Vec3& d : dirs) {
      const Vec3 x = centre_m[i] + radius_m[i] * d;
      pts.emplace_back(x.x(), x.y(), x.z());
    }
  }
  return measure_hull_3(pts).volume;
}

}  // namespace

HullMeasures hull_measures(std::span<const Vec3> position_m, std::span<const double> mass_kg,
                           std::span<const double> radius_m, double particle_density_kg_m3) {
  return hull_measures(position_m, mass_kg, radius_m, particle_density_kg_m3,
                       default_hull_samples_per_sphere);
}

HullMeasures hull_measures(std::span<const Vec3> position_m, std::span<const double> mass_kg,
                           std::span<const double> radius_m, double particle_density_kg_m3,
                           int n_samples_per_sphere) {
  if (position_m.empty()) throw Error("hull_measures: no particles");
  if (mass_kg.size() != position_m.size() || radius_m.size() != position_m.size()) {
    throw Error("hull_measures: position, mass and radius arrays differ in length");
  }
  if (!(particle_density_kg_m3 > 0.0) || !std::isfinite(particle_density_kg_m3)) {
    throw Error("hull_measures: particle density must be > 0 and finite (got " +
                std::to_string(particle_density_kg_m3) + ")");
  }
  if (n_samples_per_sphere < 4) throw Error("hull_measures: need at least 4 surface samples per sphere");
  double m_total = 0.0;
  double r_min = radius_m[0], r_max = radius_m[0];
  for (std::size_t i = 0; i < position_m.size(); ++i) {
    if (!position_m[i].allFinite() || !std::isfinite(mass_kg[i]) || !std::isfinite(radius_m[i])) {
      throw Error("hull_measures: particle " + std::to_string(i) + " has a non-finite position, mass or radius");
    }
    if (!(mass_kg[i] > 0.0)) throw Error("hull_measures: particle " + std::to_string(i) + " has mass <= 0");
    if (radius_m[i] < 0.0) throw Error("hull_measures: particle " + std::to_string(i) + " has a negative radius");
    m_total += mass_kg[i];
    r_min = std::min(r_min, radius_m[i]);
    r_max = std::max(r_max, radius_m[i]);
  }
  HullMeasures h;
  // Radii equal to 1e-12 relative count as equal (they come from one scene value).
  h.exact = (r_max - r_min) <= 1e-12 * r_max;
  h.volume_m3 = h.exact ? inflated_hull_volume(position_m, r_max)
                        : sampled_hull_volume(position_m, radius_m, n_samples_per_sphere);
  if (!(h.volume_m3 > 0.0)) {
    throw Error("hull_measures: the convex hull has zero volume (point particles on a line or a plane)");
  }
  h.bulk_density_kg_m3 = m_total / h.volume_m3;
  h.packing_fraction = h.bulk_density_kg_m3 / particle_density_kg_m3;
  return h;
}

}  // namespace cairn
