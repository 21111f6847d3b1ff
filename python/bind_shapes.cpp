// shapes/: inertia ellipsoids (no copy of contiguous float64 inputs), Holsapple (2001)
// stresses and the least friction angle over arrays, convex-hull measures, shape classes.
#include <cmath>
#include <limits>
#include <string>

#include <pybind11/stl.h>

#include "core/error.hpp"
#include "python/arrays.hpp"
#include "python/bindings.hpp"
#include "shapes/classify.hpp"
#include "shapes/shapes.hpp"

namespace cairn::python {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct ParticleSpans {
  F64Array x, m, r;  // keep the (possibly converted) arrays alive while the spans are used
};

ParticleSpans particle_spans(py::handle position_m, py::handle mass_kg, py::handle radius_m) {
  ParticleSpans s{float64_vec3s(position_m, "position_m"), F64Array(), F64Array()};
  const long n = static_cast<long>(s.x.shape(0));
  s.m = float64_vector(mass_kg, "mass_kg", n);
  s.r = float64_vector(radius_m, "radius_m", n);
  return s;
}

py::dict ellipsoid_dict(const InertiaEllipsoid& e) {
  py::dict d;
  d["mass_kg"] = e.mass_kg;
  d["com_m"] = copy_vec3(e.com_m);
  d["inertia_world_kg_m2"] = copy_matrix3(e.inertia_world_kg_m2);
  d["principal_moments_kg_m2"] = copy_vec3(e.principal_moments_kg_m2);
  d["axes"] = copy_matrix3(e.axes);
  d["a_m"] = e.a_m;
  d["b_m"] = e.b_m;
  d["c_m"] = e.c_m;
  d["beta"] = e.beta;
  d["gamma"] = e.gamma;
  return d;
}

// Elementwise ellipsoid_stress over three equal-length flat arrays. invalid = "raise":
// ValueError naming the first bad element; "nan": NaN in every output there.
py::dict stresses_flat(py::handle beta, py::handle gamma, py::handle omega, const std::string& invalid) {
  if (invalid != "raise" && invalid != "nan")
    throw py::value_error("invalid = '" + invalid + "': expected 'raise' or 'nan'");
  const F64Array b = float64_vector(beta, "beta");
  const long n = static_cast<long>(b.shape(0));
  const F64Array g = float64_vector(gamma, "gamma", n);
  const F64Array w = float64_vector(omega, "omega", n);
  const char* names[] = {"E_a", "E_b", "E_c", "sigma_a", "sigma_b", "sigma_c", "phi_min_deg"};
  std::vector<py::array_t<double>> out;
  for (int k = 0; k < 7; ++k) out.emplace_back(n);
  double* o[7];
  for (int k = 0; k < 7; ++k) o[k] = out[static_cast<std::size_t>(k)].mutable_data();
  const double *pb = b.data(), *pg = g.data(), *pw = w.data();
  const bool raise = invalid == "raise";
  long bad = -1;
  std::string why;
  {
    py::gil_scoped_release release;
    for (long i = 0; i < n; ++i) {
      try {
        const EllipsoidStress s = ellipsoid_stress(pb[i], pg[i], pw[i]);
        o[0][i] = s.E_a;
        o[1][i] = s.E_b;
        o[2][i] = s.E_c;
        o[3][i] = s.sigma_a;
        o[4][i] = s.sigma_b;
        o[5][i] = s.sigma_c;
        o[6][i] = s.phi_min_deg ? *s.phi_min_deg : kNaN;
      } catch (const Error& e) {
        if (raise) {
          bad = i;
          why = e.what();
          break;
        }
        for (double* col : o) col[i] = kNaN;
      }
    }
  }
  if (bad >= 0)
    throw py::value_error("element " + std::to_string(bad) + " (beta = " + std::to_string(pb[bad]) +
                          ", gamma = " + std::to_string(pg[bad]) + ", omega = " + std::to_string(pw[bad]) +
                          "): " + why + " (pass invalid='nan' to get NaN there instead)");
  py::dict d;
  for (int k = 0; k < 7; ++k) d[names[k]] = out[static_cast<std::size_t>(k)];
  return d;
}

}  // namespace

void bind_shapes(py::module_& m) {
  m.def(
      "ellipsoid",
      [](py::handle position_m, py::handle mass_kg, py::handle radius_m, std::optional<double> bulk_density_kg_m3) {
        const ParticleSpans s = particle_spans(position_m, mass_kg, radius_m);
        InertiaEllipsoid e;
        {
          py::gil_scoped_release release;
          e = inertia_ellipsoid(as_vec3_span(s.x), as_span(s.m), as_span(s.r));
        }
        py::dict d = ellipsoid_dict(e);
        if (bulk_density_kg_m3) {
          const Semiaxes r = rescale_to_density(e, *bulk_density_kg_m3);
          d["bulk_a_m"] = r.a_m;
          d["bulk_b_m"] = r.b_m;
          d["bulk_c_m"] = r.c_m;
        }
        return d;
      },
      py::arg("position_m"), py::arg("mass_kg"), py::arg("radius_m"), py::arg("bulk_density_kg_m3") = py::none(),
      R"doc(
Inertia ellipsoid of an aggregate of uniform spheres (each adds 2/5 m r^2) about its
centre of mass, and the uniform ellipsoid with the same mass and principal moments.
position_m (N, 3), mass_kg (N,), radius_m (N,): contiguous float64 arrays are read in
place (no copy). Returns mass_kg, com_m, inertia_world_kg_m2, principal_moments_kg_m2
(ascending), axes (columns a, b, c), semi-axes a_m >= b_m >= c_m, beta = 1 - b/a,
gamma = 1 - c/a; with bulk_density_kg_m3 also bulk_a_m, bulk_b_m, bulk_c_m (the same
shape with volume M / rho, as the catalogue's a_km, b_km, c_km).
)doc");

  m.def("_stresses_flat", &stresses_flat, py::arg("beta"), py::arg("gamma"), py::arg("omega"),
        py::arg("invalid") = "raise");

  m.def(
      "hull",
      [](py::handle position_m, py::handle mass_kg, py::handle radius_m, double particle_density_kg_m3,
         int n_samples_per_sphere) {
        const ParticleSpans s = particle_spans(position_m, mass_kg, radius_m);
        HullMeasures h;
        {
          py::gil_scoped_release release;
          h = hull_measures(as_vec3_span(s.x), as_span(s.m), as_span(s.r), particle_density_kg_m3,
                            n_samples_per_sphere);
        }
        py::dict d;
        d["volume_m3"] = h.volume_m3;
        d["bulk_density_kg_m3"] = h.bulk_density_kg_m3;
        d["packing_fraction"] = h.packing_fraction;
        d["exact"] = h.exact;
        return d;
      },
      py::arg("position_m"), py::arg("mass_kg"), py::arg("radius_m"), py::arg("particle_density_kg_m3"),
      py::arg("n_samples_per_sphere") = default_hull_samples_per_sphere,
      "Convex hull of the spheres: volume_m3, bulk_density_kg_m3 (M / V), packing_fraction, exact (equal radii).");

  m.def(
      "classify",
      [](py::handle position_m, py::handle mass_kg, py::handle radius_m) {
        const ParticleSpans s = particle_spans(position_m, mass_kg, radius_m);
        const InertiaEllipsoid e = inertia_ellipsoid(as_vec3_span(s.x), as_span(s.m), as_span(s.r));
        const ShapeFeatures f = shape_features(e, as_vec3_span(s.x), as_span(s.r));
        py::dict d;
        d["shape_class"] = shape_class_name(classify_shape(e, as_vec3_span(s.x), as_span(s.r)));
        d["beta"] = f.beta;
        d["gamma"] = f.gamma;
        d["ridge"] = f.ridge;
        d["end_skewness"] = f.end_skewness;
        return d;
      },
      py::arg("position_m"), py::arg("mass_kg"), py::arg("radius_m"),
      "The paper's shape class (spherical, oblate, top-shaped, flattened, egg-shaped, prolate) and its features.");

  m.def("disruption_spin_rad_s", &disruption_spin_rad_s, py::arg("bulk_density_kg_m3"),
        "omega_d = sqrt(4 pi G rho / 3) in rad/s.");
  m.def("scaled_spin", &scaled_spin, py::arg("spin_rad_s"), py::arg("bulk_density_kg_m3"),
        "Omega = omega / omega_d.");
}

}  // namespace cairn::python
