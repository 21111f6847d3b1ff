// analysis/: contacts -> aggregates, bound hierarchies, and the whole catalogue of one
// snapshot (analyze_snapshot, the function behind `cairn analyze`). The catalogue's
// tables are the library's own CSV text (analysis/catalogue_io.hpp), which the package
// turns into column arrays, so Python and the CLI cannot disagree on a column.
#include <optional>
#include <string>

#include <filesystem>

#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "analysis/aggregates.hpp"
#include "analysis/catalogue.hpp"
#include "analysis/catalogue_io.hpp"
#include "analysis/hierarchy.hpp"
#include "analysis/spin.hpp"
#include "core/error.hpp"
#include "core/units.hpp"
#include "python/arrays.hpp"
#include "python/bindings.hpp"
#include "python/snapshot.hpp"

namespace cairn::python {

namespace {

// Particles from arrays (copied: the libraries take the SoA container).
Particles particles_from_arrays(py::handle position, py::handle radius, py::handle mass, py::handle id,
                                py::handle velocity) {
  const F64Array x = float64_vec3s(position, "position_m");
  const long n = static_cast<long>(x.shape(0));
  const F64Array r = float64_vector(radius, "radius_m", n);
  Particles p;
  p.resize(static_cast<std::size_t>(n));
  p.position_m = to_vec3s(x);
  p.radius_m = to_vector(r);
  if (mass.is_none()) {
    std::fill(p.mass_kg.begin(), p.mass_kg.end(), 1.0);
  } else {
    p.mass_kg = to_vector(float64_vector(mass, "mass_kg", n));
  }
  if (!velocity.is_none()) p.velocity_m_s = to_vec3s(float64_vec3s(velocity, "velocity_m_s", n));
  if (id.is_none()) {
    for (std::size_t i = 0; i < p.size(); ++i) p.id[i] = i;
  } else {
    p.id = id_vector(id, "id", n);
  }
  return p;
}

std::vector<IndexPair> pairs_from_array(py::handle obj, std::size_t n_particles) {
  py::array a = py::array::ensure(obj);
  if (!a || (a.dtype().kind() != 'i' && a.dtype().kind() != 'u'))
    throw py::value_error("pairs: expected an (M, 2) integer array of particle indices");
  if (a.ndim() != 2 || a.shape(1) != 2) throw py::value_error("pairs: expected shape (M, 2)");
  const auto s = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(a);
  std::vector<IndexPair> out(static_cast<std::size_t>(s.shape(0)));
  for (py::ssize_t k = 0; k < s.shape(0); ++k) {
    const std::int64_t i = s.at(k, 0), j = s.at(k, 1);
    if (i < 0 || j < 0 || static_cast<std::size_t>(i) >= n_particles || static_cast<std::size_t>(j) >= n_particles)
      throw py::value_error("pairs[" + std::to_string(k) + "] = (" + std::to_string(i) + ", " + std::to_string(j) +
                            "): index outside [0, " + std::to_string(n_particles) + ")");
    out[static_cast<std::size_t>(k)] = {static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j)};
  }
  return out;
}

py::array_t<std::int64_t> pairs_to_array(const std::vector<IndexPair>& pairs) {
  py::array_t<std::int64_t> a({static_cast<py::ssize_t>(pairs.size()), py::ssize_t(2)});
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    a.mutable_at(k, 0) = pairs[k].first;
    a.mutable_at(k, 1) = pairs[k].second;
  }
  return a;
}

py::dict aggregates_dict(const Aggregates& a, std::size_t min_particles) {
  py::dict d;
  d["aggregate_of"] = copy_array(a.aggregate_of);
  std::vector<std::uint32_t> n(a.size());
  py::list members;
  for (std::size_t k = 0; k < a.size(); ++k) {
    n[k] = static_cast<std::uint32_t>(a.members[k].size());
    members.append(copy_array(a.members[k]));
  }
  d["n_particles"] = copy_array(n);
  d["mass_kg"] = copy_array(a.mass_kg);
  d["members"] = members;
  d["n_planetesimals"] = count_planetesimals(a, min_particles);
  return d;
}

// Column arrays of the hierarchy's nodes and rejected pairs.
py::dict hierarchy_dict(const Hierarchy& h) {
  const std::size_t n = h.nodes.size();
  std::vector<std::int64_t> primary(n), secondary(n), parent(n), key(n), multiplicity(n);
  std::vector<double> mass(n), a(n), e(n), inc(n), period(n), energy(n), r_hill(n);
  std::vector<Vec3> pos(n), vel(n);
  py::list bodies;
  for (std::size_t k = 0; k < n; ++k) {
    const HierarchyNode& N = h.nodes[k];
    primary[k] = N.primary;
    secondary[k] = N.secondary;
    parent[k] = N.parent;
    key[k] = N.key;
    multiplicity[k] = N.multiplicity;
    mass[k] = N.mass_kg;
    pos[k] = N.position_m;
    vel[k] = N.velocity_m_s;
    const bool leaf = N.is_leaf();
    const double nan = std::nan("");
    a[k] = leaf ? nan : N.orbit.a_m;
    e[k] = leaf ? nan : N.orbit.e;
    inc[k] = leaf ? nan : N.orbit.i_rad;
    period[k] = leaf ? nan : N.orbit.period_s;
    energy[k] = leaf ? nan : N.energy_J;
    r_hill[k] = leaf ? nan : N.r_hill_m;
    bodies.append(copy_array(N.bodies));
  }
  py::dict nodes;
  nodes["primary"] = copy_array(primary);
  nodes["secondary"] = copy_array(secondary);
  nodes["parent"] = copy_array(parent);
  nodes["key"] = copy_array(key);
  nodes["multiplicity"] = copy_array(multiplicity);
  nodes["mass_kg"] = copy_array(mass);
  nodes["position_m"] = copy_vec3s(pos);
  nodes["velocity_m_s"] = copy_vec3s(vel);
  nodes["a_m"] = copy_array(a);
  nodes["e"] = copy_array(e);
  nodes["i_rad"] = copy_array(inc);
  nodes["period_s"] = copy_array(period);
  nodes["energy_J"] = copy_array(energy);
  nodes["r_hill_m"] = copy_array(r_hill);
  nodes["bodies"] = bodies;

  const std::size_t m = h.rejected.size();
  std::vector<std::int64_t> rp(m), rs(m);
  std::vector<double> re(m), rr(m), ra(m), ree(m);
  py::list verdict;
  for (std::size_t k = 0; k < m; ++k) {
    const RejectedPair& R = h.rejected[k];
    rp[k] = R.primary;
    rs[k] = R.secondary;
    re[k] = R.energy_J;
    rr[k] = R.r_hill_m;
    ra[k] = R.orbit.a_m;
    ree[k] = R.orbit.e;
    verdict.append(pair_verdict_name(R.verdict));
  }
  py::dict rejected;
  rejected["primary"] = copy_array(rp);
  rejected["secondary"] = copy_array(rs);
  rejected["verdict"] = verdict;
  rejected["energy_J"] = copy_array(re);
  rejected["r_hill_m"] = copy_array(rr);
  rejected["a_m"] = copy_array(ra);
  rejected["e"] = copy_array(ree);

  py::dict d;
  d["nodes"] = nodes;
  d["roots"] = copy_array(std::vector<std::int64_t>(h.roots.begin(), h.roots.end()));
  d["rejected"] = rejected;
  return d;
}

const char* kTables[] = {"aggregates", "systems", "binaries", "orbits", "summary"};

std::string table_csv(const Catalogue& c, const std::string& table) {
  if (table == "aggregates") return aggregates_csv(c);
  if (table == "systems") return systems_csv(c);
  if (table == "binaries") return binaries_csv(c);
  if (table == "orbits") return orbits_csv(c);
  if (table == "summary") return summary_csv(c);
  throw py::value_error("catalogue table '" + table +
                        "': expected one of aggregates, systems, binaries, orbits, summary");
}

// The cloud reference of one snapshot: its /cloud group, overridden by the arguments
// (the rule of `cairn analyze`, cli/cmd_analyze.cpp cloud_reference; see the report).
CloudReference cloud_reference(const Snapshot& s, std::optional<double> cloud_mass_kg,
                               std::optional<double> a_sun_m, py::handle reference_axis) {
  CloudReference c;
  if (s.cloud) {
    c.mass_kg = s.cloud->mass_kg;
    c.a_sun_m = s.cloud->a_sun_m;
    c.reference_axis = s.cloud->angular_momentum_direction;
  }
  if (cloud_mass_kg) c.mass_kg = *cloud_mass_kg;
  if (a_sun_m) c.a_sun_m = *a_sun_m;
  if (!reference_axis.is_none()) {
    c.reference_axis = vec3(reference_axis, "reference_axis");
    if (!c.reference_axis.allFinite() || !(c.reference_axis.norm() > 0.0))
      throw py::value_error("reference_axis: must be a finite nonzero vector");
  }
  std::string missing;
  if (!(c.mass_kg > 0.0)) missing += " cloud_mass_kg=";
  if (!(c.a_sun_m > 0.0)) missing += " a_sun_m=";
  if (!missing.empty())
    throw py::value_error("cairn.analyze: the snapshot has no /cloud group giving the cloud mass and heliocentric "
                          "distance; pass" + missing);
  return c;
}

// Point-mass bodies from the hierarchy() arguments (ids default to 0..N-1, radii to 0).
std::vector<Body> bodies_from_arrays(py::handle mass_kg, py::handle position_m, py::handle velocity_m_s,
                                     py::handle radius_m, py::handle id) {
  const F64Array mm = float64_vector(mass_kg, "mass_kg");
  const long n = static_cast<long>(mm.shape(0));
  const F64Array x = float64_vec3s(position_m, "position_m", n);
  const F64Array v = float64_vec3s(velocity_m_s, "velocity_m_s", n);
  std::vector<Body> bodies(static_cast<std::size_t>(n));
  std::vector<std::uint64_t> ids;
  if (!id.is_none()) ids = id_vector(id, "id", n);
  std::vector<double> r(static_cast<std::size_t>(n), 0.0);
  if (!radius_m.is_none()) r = to_vector(float64_vector(radius_m, "radius_m", n));
  for (std::size_t k = 0; k < bodies.size(); ++k) {
    const std::uint64_t body_id = ids.empty() ? k : ids[k];
    if (body_id > 0xffffffffULL)
      throw py::value_error("id[" + std::to_string(k) + "] = " + std::to_string(body_id) +
                            ": body ids must fit in 32 bits");
    bodies[k] = Body{static_cast<std::uint32_t>(body_id), mm.data()[k], as_vec3_span(x)[k],
                     as_vec3_span(v)[k], r[k]};
  }
  return bodies;
}

// cairn.hierarchy(...): the bodies, the parameters checked, the merge tree as a dict.
py::dict hierarchy_of(py::handle mass_kg, py::handle position_m, py::handle velocity_m_s, py::handle radius_m,
                      py::handle id, double G, double a_sun_m, double M_sun_kg, double hill_factor,
                      std::optional<int> max_multiplicity, bool check_stability, py::handle reference_axis,
                      bool apply_hill_cut) {
  const std::vector<Body> bodies = bodies_from_arrays(mass_kg, position_m, velocity_m_s, radius_m, id);
  HierarchyParams hp;
  hp.G = G;
  hp.a_sun_m = a_sun_m;
  hp.M_sun_kg = M_sun_kg;
  hp.hill_factor = hill_factor;
  hp.max_multiplicity = max_multiplicity;
  hp.check_stability = check_stability;
  hp.apply_hill_cut = apply_hill_cut;
  if (!reference_axis.is_none()) hp.reference_axis = vec3(reference_axis, "reference_axis");
  validate(hp);
  Hierarchy h;
  {
    py::gil_scoped_release release;
    h = build_hierarchy(bodies, hp);
  }
  return hierarchy_dict(h);
}

// contact_pairs and _aggregates (analysis/aggregates.hpp).
void bind_aggregates(py::module_& m) {
  m.def(
      "contact_pairs",
      [](py::handle position_m, py::handle radius_m, double contact_tolerance) {
        Particles p = particles_from_arrays(position_m, radius_m, py::none(), py::none(), py::none());
        std::vector<IndexPair> pairs;
        {
          py::gil_scoped_release release;
          pairs = contact_pairs(p, contact_tolerance);
        }
        return pairs_to_array(pairs);
      },
      py::arg("position_m"), py::arg("radius_m"), py::arg("contact_tolerance") = AggregateParams{}.contact_tolerance,
      "Touching pairs (M, 2) of particle indices: |x_i - x_j| <= (r_i + r_j)(1 + contact_tolerance).");

  m.def(
      "_aggregates",
      [](py::handle position_m, py::handle radius_m, py::handle mass_kg, py::handle id, double contact_tolerance,
         std::size_t min_particles, py::handle pairs) {
        Particles p = particles_from_arrays(position_m, radius_m, mass_kg, id, py::none());
        AggregateParams params;
        params.contact_tolerance = contact_tolerance;
        params.min_particles = min_particles;
        validate(params);
        Aggregates a;
        if (pairs.is_none()) {
          py::gil_scoped_release release;
          a = find_aggregates(p, params);
        } else {
          const std::vector<IndexPair> given = pairs_from_array(pairs, p.size());
          py::gil_scoped_release release;
          a = group_aggregates(p, given);
        }
        py::dict d = aggregates_dict(a, min_particles);
        if (mass_kg.is_none()) d["mass_kg"] = py::none();
        return d;
      },
      py::arg("position_m"), py::arg("radius_m"), py::arg("mass_kg") = py::none(), py::arg("id") = py::none(),
      py::arg("contact_tolerance") = AggregateParams{}.contact_tolerance,
      py::arg("min_particles") = AggregateParams{}.min_particles, py::arg("pairs") = py::none());
}

// hierarchy (analysis/hierarchy.hpp).
void bind_hierarchy(py::module_& m) {
  m.def(
      "hierarchy",
      &hierarchy_of,
      py::arg("mass_kg"), py::arg("position_m"), py::arg("velocity_m_s"), py::arg("radius_m") = py::none(),
      py::arg("id") = py::none(), py::arg("G") = units::G_SI, py::arg("a_sun_m") = units::AU_m,
      py::arg("M_sun_kg") = units::M_sun_kg, py::arg("hill_factor") = 1.0, py::arg("max_multiplicity") = py::none(),
      py::arg("check_stability") = true, py::arg("reference_axis") = py::none(), py::arg("apply_hill_cut") = true,
      R"doc(
Bound hierarchy of point-mass bodies (analysis/hierarchy.hpp): repeatedly merges the most
bound eligible pair (a < hill_factor R_Hill when apply_hill_cut, not bouncing,
Mardling-Aarseth stable when a system grows) into a centre-of-mass node. cairn.analyze
applies the Hill cut only to a run with tides (its summary's hill_cut_applied).

mass_kg (N,), position_m (N, 3), velocity_m_s (N, 3); radius_m (N,) for the bouncing test
(default 0); id (N,) unique body ids (default 0..N-1; ties go to the lower id).
Returns {'nodes': columns (bodies first, node k = body k, then merges in order:
primary, secondary, parent, key, multiplicity, mass_kg, position_m, velocity_m_s, and for
merges a_m, e, i_rad, period_s, energy_J, r_hill_m; NaN for leaves), 'roots': live
nodes by decreasing mass, 'rejected': bound pairs met and not merged, with 'verdict'}.
)doc");
}

// The catalogue type, its tables and _analyze (analysis/catalogue.hpp).
void bind_catalogue(py::module_& m) {
  py::class_<Catalogue>(m, "_Catalogue")
      .def_readonly("time_s", &Catalogue::time_s)
      .def_readonly("step", &Catalogue::step)
      .def_readonly("frame", &Catalogue::frame)
      .def_readonly("contacts_source", &Catalogue::contacts_source)
      .def_readonly("n_particles", &Catalogue::n_particles)
      .def_property_readonly("cloud",
                             [](const Catalogue& c) {
                               py::dict d;
                               d["mass_kg"] = c.cloud.mass_kg;
                               d["a_sun_m"] = c.cloud.a_sun_m;
                               d["reference_axis"] = copy_vec3(c.cloud.reference_axis);
                               return d;
                             })
      .def_property_readonly("particle_id", [](const Catalogue& c) { return copy_array(c.particle_id); })
      .def_property_readonly("particle_aggregate", [](const Catalogue& c) { return copy_array(c.particle_aggregate); })
      .def_property_readonly("aggregate_n_particles",
                             [](const Catalogue& c) { return copy_array(c.aggregate_n_particles); })
      .def_property_readonly("aggregate_mass_kg", [](const Catalogue& c) { return copy_array(c.aggregate_mass_kg); })
      .def_property_readonly("largest_mass_kg", &Catalogue::largest_mass_kg)
      .def_property_readonly("hierarchy", [](const Catalogue& c) { return hierarchy_dict(c.hierarchy); })
      .def_property_readonly(
          "bodies",
          [](const Catalogue& c) {
            // The hierarchy's leaves as analyze_snapshot builds them from the planetesimals.
            const std::size_t n = c.planetesimals.size();
            std::vector<std::uint32_t> id(n);
            std::vector<double> mass(n), radius(n);
            std::vector<Vec3> pos(n), vel(n);
            py::list members;
            for (std::size_t k = 0; k < n; ++k) {
              const AggregateRecord& a = c.planetesimals[k];
              id[k] = a.aggregate_id;
              mass[k] = a.spin.mass_kg;
              radius[k] = a.spin.bounding_radius_m;
              pos[k] = a.spin.com_m;
              vel[k] = a.spin.velocity_m_s;
            }
            py::dict d;
            d["id"] = copy_array(id);
            d["mass_kg"] = copy_array(mass);
            d["position_m"] = copy_vec3s(pos);
            d["velocity_m_s"] = copy_vec3s(vel);
            d["radius_m"] = copy_array(radius);
            return d;
          })
      .def_property_readonly(
          "params",
          [](const Catalogue& c) {
            py::dict d;
            d["min_particles"] = c.params.aggregates.min_particles;
            d["contact_tolerance"] = c.params.aggregates.contact_tolerance;
            d["hill_factor"] = c.params.hill_factor;
            d["bulk_density_kg_m3"] = c.params.bulk_density_kg_m3;
            d["max_multiplicity"] = c.params.max_multiplicity ? py::cast(*c.params.max_multiplicity) : py::none();
            d["check_stability"] = c.params.check_stability;
            return d;
          })
      .def("csv", &table_csv, py::arg("table"),
           "The table as `cairn analyze` writes it (aggregates, systems, binaries, orbits, summary).")
      .def(
          "write",
          [](const Catalogue& c, const std::filesystem::path& dir) {
            py::gil_scoped_release release;
            write_catalogue(dir.string(), c);
          },
          py::arg("dir"), "Writes the five CSV tables and catalogue.h5 into dir, as `cairn analyze --out dir`.");
  py::list tables;
  for (const char* t : kTables) tables.append(t);
  m.attr("CATALOGUE_TABLES") = tables;

  m.def(
      "_analyze",
      [](const PySnapshot& snap, std::optional<double> cloud_mass_kg, std::optional<double> a_sun_m,
         py::handle reference_axis, std::size_t min_particles, double contact_tolerance, double hill_factor,
         double bulk_density_kg_m3, std::optional<int> max_multiplicity, bool check_stability, py::handle contacts) {
        const CloudReference cloud = cloud_reference(snap.loaded.snapshot, cloud_mass_kg, a_sun_m, reference_axis);
        AnalysisParams p;
        p.aggregates.min_particles = min_particles;
        p.aggregates.contact_tolerance = contact_tolerance;
        p.hill_factor = hill_factor;
        p.bulk_density_kg_m3 = bulk_density_kg_m3;
        p.max_multiplicity = max_multiplicity;
        p.check_stability = check_stability;
        // Contacts: the argument, else the file's sidecar (as `cairn analyze`), else geometric.
        std::optional<std::vector<IndexPair>> pairs;
        if (!contacts.is_none()) {
          pairs = pairs_from_array(contacts, snap.loaded.snapshot.particles.size());
        } else if (snap.loaded.contact_pairs) {
          pairs = *snap.loaded.contact_pairs;
        }
        std::optional<std::span<const IndexPair>> span;
        if (pairs) span = std::span<const IndexPair>(*pairs);
        py::gil_scoped_release release;
        return analyze_snapshot(snap.loaded.snapshot, cloud, p, span);
      },
      py::arg("snapshot"), py::arg("cloud_mass_kg") = py::none(), py::arg("a_sun_m") = py::none(),
      py::arg("reference_axis") = py::none(), py::arg("min_particles") = AggregateParams{}.min_particles,
      py::arg("contact_tolerance") = AggregateParams{}.contact_tolerance,
      py::arg("hill_factor") = AnalysisParams{}.hill_factor,
      py::arg("bulk_density_kg_m3") = AnalysisParams{}.bulk_density_kg_m3,
      py::arg("max_multiplicity") = py::none(), py::arg("check_stability") = AnalysisParams{}.check_stability,
      py::arg("contacts") = py::none());
}

}  // namespace

void bind_analysis(py::module_& m) {
  bind_aggregates(m);
  bind_hierarchy(m);
  bind_catalogue(m);
}

}  // namespace cairn::python
