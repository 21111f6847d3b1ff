// Bound hierarchies from real sphere aggregates (13-sphere clumps) on known orbits,
// through the whole pipeline: contacts -> aggregates -> properties -> hierarchy.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "analysis/catalogue.hpp"
#include "analysis/catalogue_io.hpp"
#include "analysis/testing_clumps.hpp"
#include "core/error.hpp"
#include "core/units.hpp"

namespace cairn {
namespace {

using testing::add_clump;
using testing::clump_mass;

// The catalogue holds exactly one system, with this multiplicity, architecture and structure.
void expect_one_system(const Catalogue& c, int multiplicity, const std::string& architecture,
                       const std::string& structure) {
  ASSERT_EQ(c.systems.size(), 1u);
  EXPECT_EQ(c.systems[0].multiplicity, multiplicity);
  EXPECT_EQ(c.systems[0].architecture, architecture);
  EXPECT_EQ(c.systems[0].structure, structure);
}

constexpr double kG = units::G_SI;
constexpr double kDeg = units::pi / 180.0;
// Elements recovered from clump centres of mass: each COM carries ~1e-16 relative
// round-off of the clump's offsets, far below this.
constexpr double kOrbit = 1e-9;

struct Split {
  Vec3 x1, v1, x2, v2;
};
// Places bodies 1 and 2 about their common centre of mass X, V with relative state rel.
Split split(double m1, double m2, const Vec3& X, const Vec3& V, const RelativeState& rel) {
  const double M = m1 + m2;
  return {X - (m2 / M) * rel.r_m, V - (m2 / M) * rel.v_m_s, X + (m1 / M) * rel.r_m,
          V + (m1 / M) * rel.v_m_s};
}
RelativeState rel_state(double M, double a, double e, double i, double Omega = 0.4,
                        double omega = 1.1, double f = 2.0) {
  return state_from_elements(kG * M, a * (1.0 - e), e, i, Omega, omega, f, Vec3::UnitZ());
}

Catalogue analyze(const Particles& p, const AnalysisParams& params = {},
                  std::optional<FrameInfo> frame = std::nullopt, double a_sun = units::AU_m) {
  Snapshot s;
  s.particles = p;
  s.frame = frame;
  return analyze_snapshot(s, CloudReference{total_mass_kg(p), a_sun, Vec3::UnitZ()}, params);
}

double hill(double M, double a_sun = units::AU_m) {
  return a_sun * std::cbrt(M / (3.0 * units::M_sun_kg));  // paper Sec. 2.2
}

int n_multiple(const Catalogue& c) {
  return static_cast<int>(std::count_if(c.systems.begin(), c.systems.end(),
                                        [](const SystemRecord& s) { return s.multiplicity > 1; }));
}

bool has_verdict(const Catalogue& c, PairVerdict v) {
  return std::any_of(c.hierarchy.rejected.begin(), c.hierarchy.rejected.end(),
                     [&](const RejectedPair& r) { return r.verdict == v; });
}

// A binary of a 13-clump of radius r1 and one of radius r2 with the given elements.
Particles binary(double r1, double r2, double a, double e, double i, double f = 2.0,
                 const Vec3& X = Vec3::Zero(), const Vec3& V = Vec3::Zero()) {
  const double m1 = clump_mass(r1), m2 = clump_mass(r2);
  const Split s = split(m1, m2, X, V, rel_state(m1 + m2, a, e, i, 0.4, 1.1, f));
  Particles p = testing::clumps({{s.x1, s.v1, r1}, {s.x2, s.v2, r2}});
  return p;
}

TEST(Hierarchy, IsolatedBinaryHasExactElements) {
  const double a = 30e3, e = 0.3, i = 35.0 * kDeg;
  const Catalogue c = analyze(binary(1000.0, 700.0, a, e, i));
  ASSERT_EQ(c.planetesimals.size(), 2u);
  ASSERT_EQ(c.systems.size(), 1u);
  EXPECT_EQ(c.systems[0].multiplicity, 2);
  EXPECT_EQ(c.systems[0].architecture, "1+1");
  ASSERT_EQ(c.binaries.size(), 1u);
  const OrbitRecord& b = c.binaries[0];
  EXPECT_FALSE(b.bouncing);
  EXPECT_EQ(b.primary_id, 0u);
  EXPECT_EQ(b.secondary_id, 1u);
  EXPECT_NEAR(b.orbit.a_m / a, 1.0, kOrbit);
  EXPECT_NEAR(b.orbit.e, e, kOrbit);
  EXPECT_NEAR(b.orbit.i_rad, i, kOrbit);
  EXPECT_NEAR(b.orbit.Omega_rad, 0.4, kOrbit);
  EXPECT_NEAR(b.orbit.omega_rad, 1.1, kOrbit);
  const double M = clump_mass(1000.0) + clump_mass(700.0);
  EXPECT_NEAR(b.orbit.a_m / b.r_hill_m / (a / hill(M)), 1.0, kOrbit);
  EXPECT_NEAR(b.orbit.periapsis_m / (a * (1 - e)), 1.0, kOrbit);
  EXPECT_EQ(b.category, "observable");  // (m1+m2)/M_cloud = 1, m2/m1 = 0.343
  EXPECT_NEAR(b.energy_J / (-kG * clump_mass(1000.0) * clump_mass(700.0) / (2 * a)), 1.0, kOrbit);
}

TEST(Hierarchy, HyperbolicFlybyIsTwoSingles) {
  // e = 1.5, approaching (f < 0): unbound whatever the separation.
  const double m = clump_mass(1000.0);
  const RelativeState rel = state_from_elements(kG * 2 * m, 20e3, 1.5, 0.2, 0, 0, -1.0, Vec3::UnitZ());
  const Split s = split(m, m, Vec3::Zero(), Vec3::Zero(), rel);
  Particles p = testing::clumps({{s.x1, s.v1, 1000.0}, {s.x2, s.v2, 1000.0}});
  const Catalogue c = analyze(p);
  EXPECT_EQ(c.systems.size(), 2u);
  EXPECT_EQ(n_multiple(c), 0);
  EXPECT_TRUE(c.binaries.empty());
  EXPECT_TRUE(c.hierarchy.rejected.empty());  // never a bound candidate
}

TEST(Hierarchy, ExactlyParabolicPairIsUnbound) {
  // G = 1 units chosen so that E = mu (v^2/2 - G M / r) is exactly 0 in floating point:
  // M = 4, mu = 1, r = 8, v = 1 -> 1/2 - 1/2.
  HierarchyParams params;
  params.G = 1.0;
  params.a_sun_m = 1e30;  // Hill radius irrelevant here
  std::vector<Body> bodies = {{0, 2.0, Vec3(0, 0, 0), Vec3(0, 0, 0), 0.1},
                              {1, 2.0, Vec3(8, 0, 0), Vec3(0, 1, 0), 0.1}};
  Hierarchy h = build_hierarchy(bodies, params);
  EXPECT_EQ(h.roots.size(), 2u);
  EXPECT_TRUE(h.rejected.empty());
  // One ulp slower: bound, and merged.
  bodies[1].velocity_m_s.y() = std::nextafter(1.0, 0.0);
  h = build_hierarchy(bodies, params);
  ASSERT_EQ(h.roots.size(), 1u);
  EXPECT_EQ(h.nodes[h.roots[0]].multiplicity, 2);
}

TEST(Hierarchy, BouncingPairIsOneSingle) {
  // a = 30 km, e = 0.9: q = 3 km < R1 + R2 = 5.1 km. Placed at apoapsis (not touching).
  // Paper Sec. 3.3: bouncing systems are not binaries and will accrete into one body.
  const Catalogue c = analyze(binary(1000.0, 700.0, 30e3, 0.9, 0.1, units::pi));
  ASSERT_EQ(c.planetesimals.size(), 2u);
  ASSERT_NO_FATAL_FAILURE(expect_one_system(c, 1, "", "[0 1]"));
  ASSERT_EQ(c.systems[0].bouncing_groups.size(), 1u);
  EXPECT_EQ(c.systems[0].bouncing_groups[0], (std::vector<std::uint32_t>{0, 1}));
  EXPECT_NEAR(c.systems[0].primary_mass_fraction, 1.0, 1e-12);  // the group's whole mass
  EXPECT_EQ(n_multiple(c), 0);
  EXPECT_TRUE(c.orbits.empty());
  ASSERT_EQ(c.binaries.size(), 1u);
  EXPECT_TRUE(c.binaries[0].bouncing);
  EXPECT_NEAR(c.binaries[0].orbit.periapsis_m / 3e3, 1.0, kOrbit);
  EXPECT_FALSE(has_verdict(c, PairVerdict::bouncing));  // merged as one member, not rejected
  EXPECT_NE(systems_csv(c).find(",[0 1],0 1,0,"), std::string::npos) << systems_csv(c);
  // The same orbit with q = 6 km > 5.1 km is a binary.
  const Catalogue d = analyze(binary(1000.0, 700.0, 30e3, 0.8, 0.1, units::pi));
  EXPECT_EQ(n_multiple(d), 1);
  ASSERT_EQ(d.binaries.size(), 1u);
  EXPECT_FALSE(d.binaries[0].bouncing);
}

TEST(Hierarchy, JustInsideAndJustOutsideTheHillRadius) {
  const double M = 2 * clump_mass(1000.0), RH = hill(M);
  AnalysisParams cut;
  cut.hill_cut = HillCut::always;
  const Catalogue in = analyze(binary(1000.0, 1000.0, 0.999 * RH, 0.0, 0.0), cut);
  EXPECT_EQ(n_multiple(in), 1);
  ASSERT_EQ(in.binaries.size(), 1u);
  EXPECT_NEAR(in.binaries[0].orbit.a_m / in.binaries[0].r_hill_m, 0.999, 1e-9);
  const Catalogue out = analyze(binary(1000.0, 1000.0, 1.001 * RH, 0.0, 0.0), cut);
  EXPECT_EQ(n_multiple(out), 0);
  EXPECT_TRUE(has_verdict(out, PairVerdict::outside_hill));
  // The rejection is in systems.csv with its criterion and numbers.
  const std::string csv = systems_csv(out);
  EXPECT_NE(csv.find("outside-hill hill: a/R_Hill = 1.001 >= 1"), std::string::npos) << csv;
  // hill_factor scales the cut.
  AnalysisParams half = cut;
  half.hill_factor = 0.5;
  EXPECT_EQ(n_multiple(analyze(binary(1000.0, 1000.0, 0.6 * RH, 0.0, 0.0), half)), 0);
  EXPECT_EQ(n_multiple(analyze(binary(1000.0, 1000.0, 0.4 * RH, 0.0, 0.0), half)), 1);
}

// Inner binary A-B (r = 1 km clumps) with a_in, circular, equatorial; C (r = 0.8 km) on
// an outer orbit about the A-B centre of mass with a_out, e_out, 10 deg inclination.
Particles triple(double a_in, double a_out, double e_out) {
  const double mA = clump_mass(1000.0), mC = clump_mass(800.0);
  const Split outer = split(2 * mA, mC, Vec3::Zero(), Vec3::Zero(),
                            rel_state(2 * mA + mC, a_out, e_out, 10.0 * kDeg, 0.3, 0.2, 1.0));
  const Split inner = split(mA, mA, outer.x1, outer.v1, rel_state(2 * mA, a_in, 0.0, 0.0));
  Particles p = testing::clumps({{inner.x1, inner.v1, 1000.0},
                                 {inner.x2, inner.v2, 1000.0},
                                 {outer.x2, outer.v2, 800.0}});
  return p;
}

TEST(Hierarchy, HierarchicalTriple) {
  const Catalogue c = analyze(triple(12e3, 240e3, 0.1));
  ASSERT_EQ(c.systems.size(), 1u);
  const SystemRecord& s = c.systems[0];
  EXPECT_EQ(s.multiplicity, 3);
  EXPECT_EQ(s.architecture, "2+1");
  EXPECT_EQ(s.structure, "((0 1) 2)");
  ASSERT_EQ(c.orbits.size(), 2u);
  EXPECT_EQ(c.orbits[0].level, 0);  // outer: C about the A-B centre of mass
  EXPECT_NEAR(c.orbits[0].orbit.a_m / 240e3, 1.0, kOrbit);
  EXPECT_NEAR(c.orbits[0].orbit.e, 0.1, kOrbit);
  EXPECT_NEAR(c.orbits[0].orbit.i_rad, 10.0 * kDeg, kOrbit);
  EXPECT_FALSE(c.orbits[0].mutual_inclination_deg.has_value());
  EXPECT_EQ(c.orbits[1].level, 1);
  EXPECT_NEAR(c.orbits[1].orbit.a_m / 12e3, 1.0, kOrbit);
  ASSERT_TRUE(c.orbits[1].mutual_inclination_deg.has_value());
  EXPECT_NEAR(*c.orbits[1].mutual_inclination_deg, 10.0, 1e-7);
  // The system's binary is its two largest members, A and B: the inner orbit.
  ASSERT_EQ(c.binaries.size(), 1u);
  EXPECT_NEAR(c.binaries[0].orbit.a_m / 12e3, 1.0, kOrbit);
}

TEST(Hierarchy, TripleSqueezedBelowTheStabilityLimitIsNotMerged) {
  // a_out / a_in = 2.5 < 2.8 [(1 + q)(1 + e)/sqrt(1 - e)]^(2/5) (1 - 0.3 i/pi) ~ 3.1.
  const double mA = clump_mass(1000.0), q = clump_mass(800.0) / (2 * mA);
  ASSERT_FALSE(mardling_aarseth_stable(12e3, 30e3, 0.0, q, 10.0 * kDeg));
  ASSERT_TRUE(mardling_aarseth_stable(12e3, 240e3, 0.1, q, 10.0 * kDeg));
  const Catalogue c = analyze(triple(12e3, 30e3, 0.0));
  ASSERT_EQ(c.systems.size(), 2u);
  EXPECT_EQ(c.systems[0].multiplicity, 2);
  EXPECT_EQ(c.systems[1].multiplicity, 1);
  EXPECT_TRUE(has_verdict(c, PairVerdict::unstable));
  // Recorded under both systems, with the measured ratio against its limit.
  for (const SystemRecord& s : c.systems) {
    ASSERT_EQ(s.rejections.size(), 1u);
    EXPECT_EQ(s.rejections[0].rfind("(0 1)/2 unstable mardling-aarseth-2001: a_out(1-e_out)/a_in = 2.5 <= ", 0), 0u)
        << s.rejections[0];
  }
  // Without the check the same configuration is a triple.
  AnalysisParams off;
  off.check_stability = false;
  EXPECT_EQ(analyze(triple(12e3, 30e3, 0.0), off).systems[0].multiplicity, 3);
}

TEST(Hierarchy, MultiplicityCapSkipsTheMergeAndGoesOn) {
  AnalysisParams cap;
  cap.max_multiplicity = 2;
  const Catalogue c = analyze(triple(12e3, 240e3, 0.1), cap);
  ASSERT_EQ(c.systems.size(), 2u);
  EXPECT_EQ(c.systems[0].multiplicity, 2);
  EXPECT_TRUE(has_verdict(c, PairVerdict::over_cap));
}

TEST(Hierarchy, MardlingAarsethFormula) {
  // Circular outer orbit, equal masses (q = 1), coplanar: critical ratio 2.8 * 2^(2/5).
  const double crit = 2.8 * std::pow(2.0, 0.4);
  EXPECT_TRUE(mardling_aarseth_stable(1.0, crit * (1 + 1e-9), 0.0, 1.0, 0.0));
  EXPECT_FALSE(mardling_aarseth_stable(1.0, crit * (1 - 1e-9), 0.0, 1.0, 0.0));
  // Retrograde (i = pi) lowers the limit by the factor 0.7.
  EXPECT_TRUE(mardling_aarseth_stable(1.0, 0.71 * crit, 0.0, 1.0, units::pi));
  EXPECT_FALSE(mardling_aarseth_stable(1.0, 10.0, 1.0, 1.0, 0.0));  // unbound outer orbit
}

// Two binaries (A-B of 1 km clumps, C-D of 0.9 km clumps), each a_in = 12 km, on an
// outer circular orbit of 300 km.
Particles quadruple_2_2(const Vec3& shift_x = Vec3::Zero(), const Vec3& shift_v = Vec3::Zero()) {
  const double mA = clump_mass(1000.0), mC = clump_mass(900.0);
  const Split outer = split(2 * mA, 2 * mC, shift_x, shift_v,
                            rel_state(2 * (mA + mC), 300e3, 0.0, 0.2, 0.0, 0.0, 0.5));
  const Split ab =
      split(mA, mA, outer.x1, outer.v1, rel_state(2 * mA, 12e3, 0.0, 0.1));
  const Split cd = split(mC, mC, outer.x2, outer.v2, rel_state(2 * mC, 12e3, 0.05, 0.3));
  Particles p = testing::clumps({{ab.x1, ab.v1, 1000.0},
                                 {ab.x2, ab.v2, 1000.0},
                                 {cd.x1, cd.v1, 900.0},
                                 {cd.x2, cd.v2, 900.0}});
  return p;
}

TEST(Hierarchy, TwoPlusTwoQuadruple) {
  const Catalogue c = analyze(quadruple_2_2());
  ASSERT_NO_FATAL_FAILURE(expect_one_system(c, 4, "2+2", "((0 1) (2 3))"));
  ASSERT_EQ(c.orbits.size(), 3u);
  EXPECT_NEAR(c.orbits[0].orbit.a_m / 300e3, 1.0, kOrbit);
  EXPECT_NEAR(c.orbits[0].m1_kg / (2 * clump_mass(1000.0)), 1.0, 1e-12);
}

TEST(Hierarchy, ThreePlusOneQuadruple) {
  // ((A, B) a = 12 km, C at 72 km) and D (0.8 km clump) at 400 km.
  const double mA = clump_mass(1000.0), mC = clump_mass(900.0), mD = clump_mass(800.0);
  const double M3 = 2 * mA + mC;
  ASSERT_LT(400e3, hill(M3 + mD));
  const Split outer = split(M3, mD, Vec3::Zero(), Vec3::Zero(),
                            rel_state(M3 + mD, 400e3, 0.0, 0.1));
  const Split mid = split(2 * mA, mC, outer.x1, outer.v1, rel_state(M3, 72e3, 0.0, 0.2));
  const Split in = split(mA, mA, mid.x1, mid.v1, rel_state(2 * mA, 12e3, 0.0, 0.0));
  Particles p = testing::clumps({{in.x1, in.v1, 1000.0},
                                 {in.x2, in.v2, 1000.0},
                                 {mid.x2, mid.v2, 900.0},
                                 {outer.x2, outer.v2, 800.0}});
  const Catalogue c = analyze(p);
  ASSERT_NO_FATAL_FAILURE(expect_one_system(c, 4, "3+1", "(((0 1) 2) 3)"));
  EXPECT_NEAR(c.orbits[0].orbit.a_m / 400e3, 1.0, kOrbit);
}

TEST(Hierarchy, ShortestPeriodNotMostBoundIsMergedFirst) {
  // A and B (1 km clumps) 60 km apart; c (0.3 km clump) 6 km from A. The A-B
  // pair is the more bound (|E| ~ m_A m_B / a), the A-c pair has the shorter
  // period: c is A's moon, so A-c merges first and the system is the triple ((A
  // c) B).
  const double mA = clump_mass(1000.0), mc = clump_mass(300.0);
  const Split ab = split(mA, mA, Vec3::Zero(), Vec3::Zero(), rel_state(2 * mA, 60e3, 0.0, 0.0));
  const Split ac = split(mA, mc, ab.x1, ab.v1, rel_state(mA + mc, 6e3, 0.0, 0.5));
  Particles p = testing::clumps({{ac.x1, ac.v1, 1000.0}, {ab.x2, ab.v2, 1000.0}, {ac.x2, ac.v2, 300.0}});
  const Catalogue c = analyze(p);
  ASSERT_EQ(c.planetesimals.size(), 3u);
  // The scenario discriminates: both pairs bound, A-c has the shorter period.
  const auto pair = [&](int i, int j) {
    const RigidSpin& x = c.planetesimals[i].spin;
    const RigidSpin& y = c.planetesimals[j].spin;
    return orbital_elements(kG * (x.mass_kg + y.mass_kg), y.com_m - x.com_m,
                            y.velocity_m_s - x.velocity_m_s, Vec3::UnitZ());
  };
  const OrbitalElements AB = pair(0, 1), Ac = pair(0, 2);
  ASSERT_GT(AB.a_m, 0.0);
  ASSERT_GT(Ac.a_m, 0.0);
  ASSERT_LT(Ac.period_s, AB.period_s);
  ASSERT_GT(mA * mA / AB.a_m, mA * mc / Ac.a_m);  // A-B more bound
  // The first merge (node n_bodies) is A-c, and the triple keeps the moon.
  const HierarchyNode& first = c.hierarchy.nodes.at(3);
  EXPECT_EQ(c.hierarchy.nodes[first.primary].key, 0u);
  EXPECT_EQ(c.hierarchy.nodes[first.secondary].key, 2u);
  ASSERT_EQ(c.systems.size(), 1u);
  EXPECT_EQ(c.systems[0].structure, "((0 2) 1)");
  // The optional most-bound order merges A-B first and loses the moon.
  AnalysisParams bound;
  bound.pair_order = PairOrder::most_bound;
  const Catalogue d = analyze(p, bound);
  const HierarchyNode& first_d = d.hierarchy.nodes.at(3);
  EXPECT_EQ(d.hierarchy.nodes[first_d.primary].key, 0u);
  EXPECT_EQ(d.hierarchy.nodes[first_d.secondary].key, 1u);
  EXPECT_EQ(d.systems.size(), 2u);
}


// ---- The geometry: paper-sized particles (r = 2.15 km, 1000 kg m^-3) packed on
// a cubic lattice of touching spheres; bodies move rigidly.
constexpr double kPaperR = 2150.0;
double lattice_mass(int nx, int ny, int nz) { return nx * ny * nz * testing::sphere_mass(kPaperR); }
void add_lattice(Particles& p, int nx, int ny, int nz, const Vec3& centre, const Vec3& v, std::uint64_t& id) {
  const double s = 2.0 * kPaperR;
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j)
      for (int k = 0; k < nz; ++k) {
        const Vec3 d(s * (i - 0.5 * (nx - 1)), s * (j - 0.5 * (ny - 1)), s * (k - 0.5 * (nz - 1)));
        p.push_back(id++, testing::sphere_mass(kPaperR), kPaperR, centre + d, v, Vec3::Zero());
      }
}

// Hosts A, B of 125 particles on a circular 400 km orbit (about the centre of mass of
// A and its moon); a 12-particle moon on a circular 70 km orbit about A at orbital phase
// `phase` (true anomaly), 10 deg inclined. With `moon_b`, B gets the same kind of moon at
// phase + 100 deg: a 2+2 quadruple.
Particles host_binary_with_moons(double phase, bool moon_b) {
  const double mH = lattice_mass(5, 5, 5), mm = lattice_mass(3, 2, 2);
  const double mA = mH + mm, mB = moon_b ? mH + mm : mH;
  const Split outer = split(mA, mB, Vec3::Zero(), Vec3::Zero(), rel_state(mA + mB, 400e3, 0.0, 0.0, 0.0, 0.0, 0.3));
  const Split a = split(mH, mm, outer.x1, outer.v1, rel_state(mH + mm, 70e3, 0.0, 10.0 * kDeg, 0.2, 0.0, phase));
  Particles p;
  std::uint64_t id = 0;
  add_lattice(p, 5, 5, 5, a.x1, a.v1, id);       // A: aggregate 0
  add_lattice(p, 3, 2, 2, a.x2, a.v2, id);       // A's moon: aggregate 2
  if (moon_b) {
    const Split b = split(mH, mm, outer.x2, outer.v2, rel_state(mH + mm, 70e3, 0.0, 10.0 * kDeg, 1.0, 0.0, phase + 100.0 * kDeg));
    add_lattice(p, 5, 5, 5, b.x1, b.v1, id);     // B: aggregate 1
    add_lattice(p, 3, 2, 2, b.x2, b.v2, id);     // B's moon: aggregate 3
  } else {
    add_lattice(p, 5, 5, 5, outer.x2, outer.v2, id);
  }
  return p;
}

TEST(Hierarchy, MoonOfABinaryMemberIsKeptAtEveryPhase) {
  // The stable zone: a_out/a_in = 400/70 = 5.7 > 2.8 (1 + 125/137)^(2/5) = 3.6 (Mardling & Aarseth).
  ASSERT_TRUE(mardling_aarseth_stable(70e3, 400e3, 0.0, 125.0 / 137.0, 10.0 * kDeg));
  int most_bound_failures = 0;
  for (int k = 0; k < 8; ++k) {
    SCOPED_TRACE("phase " + std::to_string(45 * k) + " deg");
    const Particles p = host_binary_with_moons(k * 45.0 * kDeg, false);
    const Catalogue c = analyze(p);
    ASSERT_EQ(c.planetesimals.size(), 3u);
    ASSERT_EQ(c.planetesimals[2].spin.n_particles, 12u);
    ASSERT_NO_FATAL_FAILURE(expect_one_system(c, 3, "2+1", "((0 2) 1)"));
    // The host binary: B about the centre of mass of A and its moon.
    ASSERT_EQ(c.binaries.size(), 1u);
    EXPECT_NEAR(c.binaries[0].orbit.a_m, 400e3, 2e3);
    EXPECT_LT(c.binaries[0].orbit.e, 0.01);
    EXPECT_EQ(c.binaries[0].secondary_id, 1u);
    // The moon's orbit about its host.
    ASSERT_EQ(c.orbits.size(), 2u);
    EXPECT_EQ(c.orbits[1].primary_id, 0u);
    EXPECT_EQ(c.orbits[1].secondary_id, 2u);
    EXPECT_NEAR(c.orbits[1].orbit.a_m, 70e3, 1e-6 * 70e3);
    EXPECT_LT(c.orbits[1].orbit.e, 1e-6);
    EXPECT_NEAR(*c.orbits[1].mutual_inclination_deg, 10.0, 1e-6);
    // The most-bound order (the old rule) gets the wrong answer at some phases.
    AnalysisParams old;
    old.pair_order = PairOrder::most_bound;
    const Catalogue d = analyze(p, old);
    std::printf("  phase %3d deg: shortest-period a = %.1f km e = %.4f; most-bound: %zu systems, a = %.1f km e = %.3f\n",
                45 * k, c.binaries[0].orbit.a_m / 1e3, c.binaries[0].orbit.e, d.systems.size(),
                d.binaries.at(0).orbit.a_m / 1e3, d.binaries.at(0).orbit.e);
    if (d.systems.size() != 1 || std::abs(d.binaries.at(0).orbit.a_m - 400e3) > 2e3) ++most_bound_failures;
  }
  EXPECT_GT(most_bound_failures, 0);
}

TEST(Hierarchy, TwoPlusTwoQuadrupleWithOneMoonEach) {
  for (int k = 0; k < 8; ++k) {
    SCOPED_TRACE("phase " + std::to_string(45 * k) + " deg");
    const Catalogue c = analyze(host_binary_with_moons(k * 45.0 * kDeg, true));
    ASSERT_EQ(c.planetesimals.size(), 4u);
    ASSERT_NO_FATAL_FAILURE(expect_one_system(c, 4, "2+2", "((0 2) (1 3))"));
    ASSERT_EQ(c.binaries.size(), 1u);
    EXPECT_NEAR(c.binaries[0].orbit.a_m, 400e3, 2e3);
    EXPECT_LT(c.binaries[0].orbit.e, 0.01);
    ASSERT_EQ(c.orbits.size(), 3u);
    EXPECT_NEAR(c.orbits[1].orbit.a_m, 70e3, 70.0);
    EXPECT_NEAR(c.orbits[2].orbit.a_m, 70e3, 70.0);
  }
}

TEST(Hierarchy, BouncingPairAboutAPrimaryIsOneMemberOfABinary) {
  // A bouncing pair (0.7 km and 0.6 km clumps, q = 1 km < 3.9 km) on a 60 km
  // orbit about a 1.5 km clump: a binary whose secondary is one (bouncing)
  // member.
  const double mP = clump_mass(1500.0), m1 = clump_mass(700.0), m2 = clump_mass(600.0);
  const Split outer = split(mP, m1 + m2, Vec3::Zero(), Vec3::Zero(), rel_state(mP + m1 + m2, 60e3, 0.0, 0.1));
  const Split pair = split(m1, m2, outer.x2, outer.v2, rel_state(m1 + m2, 6e3, 0.8, 0.2, 0.0, 0.0, units::pi));
  Particles p = testing::clumps({{outer.x1, outer.v1, 1500.0}, {pair.x1, pair.v1, 700.0}, {pair.x2, pair.v2, 600.0}});
  const Catalogue c = analyze(p);
  ASSERT_NO_FATAL_FAILURE(expect_one_system(c, 2, "1+1", "(0 [1 2])"));
  ASSERT_EQ(c.binaries.size(), 2u);  // the binary, then the bouncing pair
  EXPECT_FALSE(c.binaries[0].bouncing);
  EXPECT_NEAR(c.binaries[0].orbit.a_m / 60e3, 1.0, kOrbit);
  EXPECT_NEAR(c.binaries[0].m2_kg / (m1 + m2), 1.0, 1e-12);
  EXPECT_TRUE(c.binaries[1].bouncing);
  ASSERT_EQ(c.orbits.size(), 1u);  // a bouncing group has no mutual orbit of members
}

TEST(Hierarchy, HillCutOnlyWhereTheTideWasOn) {
  // A binary beyond its Hill radius: a binary without tides (the default reads the
  // snapshot), cut when the snapshot is in the Hill frame (tides on) or when asked.
  const double M = 2 * clump_mass(1000.0), RH = hill(M);
  const Particles inertial = binary(1000.0, 1000.0, 1.2 * RH, 0.0, 0.0);
  const Catalogue no_tide = analyze(inertial);
  EXPECT_FALSE(no_tide.hill_cut_applied);
  EXPECT_EQ(n_multiple(no_tide), 1);
  EXPECT_NE(summary_csv(no_tide).find(",if-tides,0,"), std::string::npos);
  const double w = std::sqrt(kG * units::M_sun_kg / std::pow(units::AU_m, 3));
  Particles rotating = inertial;
  for (std::size_t k = 0; k < rotating.size(); ++k) {
    rotating.velocity_m_s[k] -= Vec3(0.0, 0.0, w).cross(rotating.position_m[k]);
    rotating.spin_rad_s[k] -= Vec3(0.0, 0.0, w);
  }
  const Catalogue tide = analyze(rotating, {}, FrameInfo{w});
  EXPECT_TRUE(tide.hill_cut_applied);
  EXPECT_EQ(n_multiple(tide), 0);
  EXPECT_TRUE(has_verdict(tide, PairVerdict::outside_hill));
  AnalysisParams never;
  never.hill_cut = HillCut::never;
  EXPECT_EQ(n_multiple(analyze(rotating, never, FrameInfo{w})), 1);
}

TEST(Hierarchy, PlanetesimalThresholdInMass) {
  // Two 13-sphere clumps of 1 km and 0.4 km spheres: by count both are planetesimals
  // only with min_particles <= 13; by mass only the heavier passes a cut between them.
  const Particles p = binary(1000.0, 400.0, 30e3, 0.0, 0.0);
  AnalysisParams by_mass;
  by_mass.planetesimal_criterion = PlanetesimalCriterion::mass;
  by_mass.planetesimal_min_mass_kg = 0.5 * (clump_mass(1000.0) + clump_mass(400.0));
  const Catalogue c = analyze(p, by_mass);
  ASSERT_EQ(c.planetesimals.size(), 1u);
  EXPECT_EQ(c.planetesimals[0].spin.n_particles, 13u);
  EXPECT_NEAR(c.planetesimals[0].spin.mass_kg / clump_mass(1000.0), 1.0, 1e-12);
  EXPECT_NE(summary_csv(c).find(",mass,"), std::string::npos);
  EXPECT_EQ(analyze(p).planetesimals.size(), 2u);  // default: by count (10 particles)
  AnalysisParams both = by_mass;
  both.planetesimal_criterion = PlanetesimalCriterion::both;
  both.aggregates.min_particles = 14;
  EXPECT_EQ(analyze(p, both).planetesimals.size(), 0u);
  // The paper's default: 10 particles of 4.19e13 kg.
  EXPECT_DOUBLE_EQ(AnalysisParams{}.planetesimal_min_mass_kg, 4.19e14);
}

TEST(Hierarchy, InvariantToInputOrderAndGalileanShift) {
  const Catalogue ref = analyze(quadruple_2_2());
  Particles p = quadruple_2_2(Vec3(3.0e5, -2.0e5, 1.0e5), Vec3(12.0, -5.0, 3.0));
  // Shuffle the particle arrays (ids travel with their particles).
  std::vector<std::size_t> perm(p.size());
  std::iota(perm.begin(), perm.end(), std::size_t{0});
  std::shuffle(perm.begin(), perm.end(), std::mt19937(3));
  Particles q;
  for (std::size_t k : perm)
    q.push_back(p.id[k], p.mass_kg[k], p.radius_m[k], p.position_m[k], p.velocity_m_s[k], p.spin_rad_s[k]);
  const Catalogue c = analyze(q);
  ASSERT_EQ(c.systems.size(), ref.systems.size());
  EXPECT_EQ(c.systems[0].structure, ref.systems[0].structure);
  ASSERT_EQ(c.orbits.size(), ref.orbits.size());
  for (std::size_t k = 0; k < c.orbits.size(); ++k) {
    EXPECT_EQ(c.orbits[k].primary_id, ref.orbits[k].primary_id);
    EXPECT_EQ(c.orbits[k].secondary_id, ref.orbits[k].secondary_id);
    EXPECT_NEAR(c.orbits[k].orbit.a_m / ref.orbits[k].orbit.a_m, 1.0, kOrbit);
    EXPECT_NEAR(c.orbits[k].orbit.e, ref.orbits[k].orbit.e, kOrbit);
  }
  // Input order alone changes nothing at all.
  Particles r;
  const Particles base = quadruple_2_2();
  for (std::size_t k : perm)
    r.push_back(base.id[k], base.mass_kg[k], base.radius_m[k], base.position_m[k],
                base.velocity_m_s[k], base.spin_rad_s[k]);
  const Catalogue d = analyze(r);
  for (std::size_t k = 0; k < d.orbits.size(); ++k)
    EXPECT_EQ(d.orbits[k].orbit.a_m, ref.orbits[k].orbit.a_m);
}

TEST(Hierarchy, HillFrameInputGivesTheInertialBinary) {
  const double a = 30e3, e = 0.2;
  Particles inertial = binary(1000.0, 800.0, a, e, 0.3, 2.0, Vec3(2.0e5, 1.0e5, 0.0));
  // The primary (particles 0..12, centre particle 0) also spins rigidly with a 9 h period.
  const Vec3 w_spin = (2.0 * units::pi / (9.0 * 3600.0)) * Vec3(0.1, 0.2, 1.0).normalized();
  for (std::size_t k = 0; k < 13; ++k) {
    inertial.velocity_m_s[k] += w_spin.cross(inertial.position_m[k] - inertial.position_m[0]);
    inertial.spin_rad_s[k] = w_spin;
  }
  const double w = std::sqrt(kG * units::M_sun_kg / std::pow(units::AU_m, 3));  // 1 AU mean motion
  Particles rotating = inertial;
  const Vec3 Omega(0.0, 0.0, w);
  for (std::size_t k = 0; k < rotating.size(); ++k) {
    rotating.velocity_m_s[k] -= Omega.cross(rotating.position_m[k]);
    rotating.spin_rad_s[k] -= Omega;
  }
  const Catalogue ci = analyze(inertial);
  const Catalogue ch = analyze(rotating, {}, FrameInfo{w});
  ASSERT_EQ(ci.binaries.size(), 1u);
  ASSERT_EQ(ch.binaries.size(), 1u);
  EXPECT_EQ(ch.frame, "hill");
  EXPECT_NEAR(ch.binaries[0].orbit.a_m / a, 1.0, kOrbit);
  EXPECT_NEAR(ch.binaries[0].orbit.e, e, kOrbit);
  EXPECT_NEAR(ch.planetesimals[0].spin.period_s / ci.planetesimals[0].spin.period_s, 1.0, kOrbit);
  // Reading the rotating velocities as inertial would be wrong by far more than that.
  const Catalogue wrong = analyze(rotating);
  ASSERT_EQ(wrong.binaries.size(), 1u);
  EXPECT_GT(std::abs(wrong.binaries[0].orbit.a_m / a - 1.0), 1e-3);
}

TEST(Hierarchy, ThousandKmBinaryOneAuFromTheSun) {
  // 2.15 km particles (the paper's), a = 500 km, centre of mass at 1 AU moving at 29.8 km/s.
  const double r = 2150.0, a = 500e3, e = 0.2;
  const Particles p = binary(r, r, a, e, 0.4, 2.0, Vec3(units::AU_m, 0.0, 0.0), Vec3(0.0, 2.978e4, 0.0));
  const Catalogue c = analyze(p);
  ASSERT_EQ(c.binaries.size(), 1u);
  EXPECT_NEAR(c.binaries[0].orbit.a_m / a, 1.0, kOrbit);
  EXPECT_NEAR(c.binaries[0].orbit.e, e, kOrbit);
  EXPECT_NEAR(c.binaries[0].orbit.i_rad, 0.4, kOrbit);
}

}  // namespace
}  // namespace cairn
