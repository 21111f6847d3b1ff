// Persistence across snapshots: a pair counts as bound only when it was bound in each of
// the last K analysed snapshots. Hand-made snapshot sequences (flyby vs binary) through
// the whole pipeline, the record logic on its own, and the measured flyby experiment
// behind the default K (ANALYSIS.md H6).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>
#include <map>
#include <vector>

#include <gtest/gtest.h>

#include "analysis/catalogue.hpp"
#include "analysis/persistence.hpp"
#include "analysis/run_folder.hpp"
#include "analysis/testing_clumps.hpp"
#include "core/error.hpp"
#include "core/units.hpp"

namespace cairn {
namespace {

using testing::add_clump;
using testing::clump_mass;
constexpr double kG = units::G_SI;

// Two 13-sphere clumps (radii 1 km, 0.8 km) with relative state `rel` about the origin.
Snapshot pair_snapshot(double time_s, const RelativeState& rel) {
  const double m1 = clump_mass(1000.0), m2 = clump_mass(800.0), M = m1 + m2;
  Snapshot s;
  s.time_s = time_s;
  std::uint64_t id = 0;
  add_clump(s.particles, -(m2 / M) * rel.r_m, -(m2 / M) * rel.v_m_s, 1000.0, id);
  add_clump(s.particles, (m1 / M) * rel.r_m, (m1 / M) * rel.v_m_s, 800.0, id);
  return s;
}
RelativeState elements(double q, double e, double f) {
  const double M = clump_mass(1000.0) + clump_mass(800.0);
  return state_from_elements(kG * M, q, e, 0.2, 0.0, 0.0, f, Vec3::UnitZ());
}
CloudReference cloud() {
  return CloudReference{clump_mass(1000.0) + clump_mass(800.0), units::AU_m, Vec3::UnitZ()};
}

// Analyses the sequence in order, each snapshot against the records of the ones before.
std::vector<Catalogue> analyse_sequence(const std::vector<Snapshot>& snaps, const AnalysisParams& params) {
  std::vector<BindingRecord> history;
  std::vector<Catalogue> out;
  for (const Snapshot& s : snaps) {
    out.push_back(analyze_snapshot(s, cloud(), params, std::nullopt, history));
    history.push_back(binding_record(out.back()));
  }
  return out;
}

int n_multiple(const Catalogue& c) {
  return static_cast<int>(std::count_if(c.systems.begin(), c.systems.end(),
                                        [](const SystemRecord& s) { return s.multiplicity > 1; }));
}

TEST(Persistence, FlybyBoundAtOneSnapshotOnlyIsNotABinaryWithKThree) {
  // Snapshots 0 and 1: hyperbolic (e = 1.4, q = 20 km, approaching); snapshot 2: the
  // same two bodies bound (e = 0.5) - what a third body's kick can do for one snapshot.
  const std::vector<Snapshot> flyby = {pair_snapshot(0.0, elements(20e3, 1.4, -1.5)),
                                       pair_snapshot(1e4, elements(20e3, 1.4, -0.8)),
                                       pair_snapshot(2e4, elements(20e3, 0.5, 0.3))};
  AnalysisParams k3;
  ASSERT_EQ(k3.persistence.required_snapshots, 3);
  const std::vector<Catalogue> c = analyse_sequence(flyby, k3);
  EXPECT_EQ(n_multiple(c[0]), 0);
  EXPECT_EQ(n_multiple(c[1]), 0);
  EXPECT_EQ(c[0].persistence, "single-snapshot");
  EXPECT_EQ(c[1].persistence, "2 of 3 snapshots");
  EXPECT_EQ(c[2].persistence, "3 snapshots");
  EXPECT_EQ(n_multiple(c[2]), 0);
  EXPECT_TRUE(c[2].binaries.empty());
  ASSERT_EQ(c[2].hierarchy.rejected.size(), 1u);
  EXPECT_EQ(c[2].hierarchy.rejected[0].verdict, PairVerdict::transient);
  EXPECT_EQ(c[2].hierarchy.rejected[0].detail, "not bound at t = 10000 s (1 of 2 earlier snapshots checked)");
  ASSERT_EQ(c[2].systems[0].rejections.size(), 1u);
  EXPECT_EQ(c[2].systems[0].rejections[0].rfind("0/1 transient persistence: not bound at t = 10000 s", 0), 0u);
  // The single-snapshot record still says bound (later snapshots check against it).
  EXPECT_EQ(c[2].single_snapshot_system_of_aggregate, (std::vector<int>{0, 0}));
  // The same last snapshot alone (one-snapshot analysis) is a binary, and says so.
  const Catalogue alone = analyze_snapshot(flyby[2], cloud(), k3);
  EXPECT_EQ(n_multiple(alone), 1);
  EXPECT_EQ(alone.persistence, "single-snapshot");
  // K = 1 switches the check off.
  AnalysisParams k1;
  k1.persistence.required_snapshots = 1;
  EXPECT_EQ(n_multiple(analyse_sequence(flyby, k1)[2]), 1);
}

TEST(Persistence, RunFolderChecksEachSnapshotAgainstTheOnesBefore) {
  // The flyby sequence as a run folder: the final catalogue (also with --final-only) has
  // no binary, and summary.csv names the persistence basis.
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("cairn_persistence_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::vector<Snapshot> flyby = {pair_snapshot(0.0, elements(20e3, 1.4, -1.5)),
                                       pair_snapshot(1e4, elements(20e3, 1.4, -0.8)),
                                       pair_snapshot(2e4, elements(20e3, 0.5, 0.3))};
  for (std::size_t k = 0; k < flyby.size(); ++k) {
    Snapshot s = flyby[k];
    s.step = k * 100;
    char name[32];
    std::snprintf(name, sizeof name, "snap_%06zu.h5", k * 100);
    write_snapshot((dir / name).string(), s);
  }
  SnapshotAnalysisOptions o;
  o.cloud_mass_kg = cloud().mass_kg;
  o.a_sun_m = cloud().a_sun_m;
  auto final_summary = [&](const fs::path& out) {
    std::ifstream in(out / "summary.csv");
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  auto n_binary_rows = [&](const fs::path& out) {
    std::ifstream in(out / "binaries.csv");
    std::string line;
    int n = -1;  // header
    while (std::getline(in, line)) ++n;
    return n;
  };
  for (bool final_only : {false, true}) {
    SCOPED_TRACE(final_only ? "final only" : "every snapshot");
    const fs::path out = dir / (final_only ? "final" : "all");
    analyze_run_folder(dir.string(), out.string(), o, final_only, {}, {});
    EXPECT_NE(final_summary(out).find(",3 snapshots\n"), std::string::npos) << final_summary(out);
    EXPECT_EQ(n_binary_rows(out), 0);
  }
  // The first snapshot alone says it was analysed alone.
  EXPECT_NE(final_summary(dir / "all" / "snap_000000").find(",single-snapshot\n"), std::string::npos);
  fs::remove_all(dir);
}

TEST(Persistence, BinaryBoundInEverySnapshotIsKept) {
  const std::vector<Snapshot> binary = {pair_snapshot(0.0, elements(20e3, 0.5, 0.0)),
                                        pair_snapshot(1e4, elements(20e3, 0.5, 1.0)),
                                        pair_snapshot(2e4, elements(20e3, 0.5, 2.0)),
                                        pair_snapshot(3e4, elements(20e3, 0.5, 3.0))};
  const std::vector<Catalogue> c = analyse_sequence(binary, AnalysisParams{});
  for (const Catalogue& k : c) {
    EXPECT_EQ(n_multiple(k), 1);
    EXPECT_TRUE(k.hierarchy.rejected.empty());
  }
  EXPECT_EQ(c[3].persistence, "3 snapshots");  // only the last K - 1 = 2 earlier ones are used
}

TEST(Persistence, ProgenitorFollowsTheMajorityOfParticles) {
  // Particles 1..6: aggregate 0 = {1, 2, 3}, aggregate 1 = {4, 5}, particle 6 alone (2);
  // aggregates 0 and 1 in system 0, aggregate 2 below the threshold.
  const std::vector<std::uint64_t> ids = {1, 2, 3, 4, 5, 6};
  const std::vector<std::uint32_t> agg = {0, 0, 0, 1, 1, 2};
  const BindingRecord r = make_binding_record(5.0, ids, agg, {0, 0, -1});
  const std::vector<std::uint64_t> grown = {1, 2, 4, 9};  // two from 0, one from 1, one new
  EXPECT_EQ(progenitor(r, grown), 0u);
  const std::vector<std::uint64_t> tie = {3, 4};  // one each: the lower id
  EXPECT_EQ(progenitor(r, tie), 0u);
  EXPECT_FALSE(progenitor(r, std::vector<std::uint64_t>{99}).has_value());
  const std::vector<std::uint64_t> x = {1, 2}, y = {4, 5}, z = {6}, w = {3};
  EXPECT_TRUE(bound_in(r, x, y, false));   // two aggregates of one system
  EXPECT_FALSE(bound_in(r, x, z, false));  // z's progenitor is below the threshold
  EXPECT_FALSE(bound_in(r, x, w, false));  // one aggregate then: not yet a pair ...
  EXPECT_TRUE(bound_in(r, x, w, true));    // ... unless bouncing (touching then)
  EXPECT_THROW(make_binding_record(0.0, ids, agg, {0, 0}), Error);  // aggregate 2 unknown
  PersistenceParams bad;
  bad.required_snapshots = 0;
  EXPECT_THROW(validate(bad), Error);
  EXPECT_EQ(persistence_basis(0, PersistenceParams{}), "single-snapshot");
  EXPECT_EQ(persistence_basis(5, PersistenceParams{}), "3 snapshots");
}

// ---- The measured flyby experiment behind the default K. A small body (12 paper
// particles) meets a circular binary of two 125-particle bodies (a = 400 km); point
// masses, kick-drift-kick leapfrog with dt = P/4000, snapshots every P/2 (the paper's
// 1e6 s output against its ~2e6 s binary periods). Each snapshot gets a single-snapshot
// hierarchy (shortest-period order, Mardling-Aarseth on, no Hill cut as without tides);
// for every encounter after which the small body escapes, the longest run of
// consecutive snapshots in which it shared a system with a binary member is recorded.
struct Encounter {
  int longest_bound_run = 0;
  bool escaped = false;
  bool binary_always_bound = true;
};

Encounter run_encounter(double v_inf_over_v_bin, double b_over_a, double binary_phase, int snaps_per_period) {
  const double m0 = testing::sphere_mass(2150.0);
  const double mX = 125 * m0, mY = 12 * m0, a = 400e3;
  const double mu = kG * 2 * mX;
  const double v_bin = std::sqrt(mu / a), P = 2 * units::pi * std::sqrt(a * a * a / mu);
  std::array<double, 3> m = {mX, mX, mY};
  std::array<Vec3, 3> x, v;
  const Vec3 r_rel(a * std::cos(binary_phase), a * std::sin(binary_phase), 0.0);
  const Vec3 v_rel = v_bin * Vec3(-std::sin(binary_phase), std::cos(binary_phase), 0.0);
  x[0] = -0.5 * r_rel;
  x[1] = 0.5 * r_rel;
  v[0] = -0.5 * v_rel;
  v[1] = 0.5 * v_rel;
  // Incoming from -x at 15 a with impact parameter b, in the binary's plane.
  const double d0 = 15 * a, v_inf = v_inf_over_v_bin * v_bin;
  const double v0 = std::sqrt(v_inf * v_inf + 2 * kG * (2 * mX + mY) / d0);  // energy at d0
  x[2] = Vec3(-d0, b_over_a * a, 0.0);
  v[2] = Vec3(v0, 0.0, 0.0);
  // Move to the centre-of-mass frame.
  Vec3 X = Vec3::Zero(), V = Vec3::Zero();
  for (int k = 0; k < 3; ++k) {
    X += m[k] * x[k];
    V += m[k] * v[k];
  }
  X /= (2 * mX + mY);
  V /= (2 * mX + mY);
  for (int k = 0; k < 3; ++k) {
    x[k] -= X;
    v[k] -= V;
  }
  auto accel = [&](std::array<Vec3, 3>& acc) {
    for (auto& q : acc) q = Vec3::Zero();
    for (int i = 0; i < 3; ++i)
      for (int j = i + 1; j < 3; ++j) {
        const Vec3 d = x[j] - x[i];
        const double r = d.norm();
        const Vec3 f = kG * d / (r * r * r);  // Newton, point masses
        acc[i] += m[j] * f;
        acc[j] -= m[i] * f;
      }
  };
  const int steps_per_period = 4000, every = steps_per_period / snaps_per_period;
  const double dt = P / steps_per_period;
  std::array<Vec3, 3> acc;
  accel(acc);
  HierarchyParams hp;
  hp.apply_hill_cut = false;
  Encounter out;
  int run = 0;
  const double radius[3] = {17e3, 17e3, 7.4e3};  // bounding radii of the lattice bodies
  for (int step = 0; step < 60 * steps_per_period; ++step) {
    for (int k = 0; k < 3; ++k) v[k] += 0.5 * dt * acc[k];
    for (int k = 0; k < 3; ++k) x[k] += dt * v[k];
    accel(acc);
    for (int k = 0; k < 3; ++k) v[k] += 0.5 * dt * acc[k];
    if ((step + 1) % every) continue;
    std::vector<Body> bodies;
    for (int k = 0; k < 3; ++k) bodies.push_back({static_cast<std::uint32_t>(k), m[k], x[k], v[k], radius[k]});
    const Hierarchy h = build_hierarchy(bodies, hp);
    std::array<int, 3> root{};
    for (int k = 0; k < 3; ++k) {
      int n = k;
      while (h.nodes[n].parent >= 0) n = h.nodes[n].parent;
      root[k] = n;
    }
    if (root[0] != root[1]) out.binary_always_bound = false;
    const bool y_bound = root[2] == root[0] || root[2] == root[1];
    run = y_bound ? run + 1 : 0;
    out.longest_bound_run = std::max(out.longest_bound_run, run);
    // Escaped: far out, receding, and unbound from the binary's centre of mass.
    const Vec3 Xb = 0.5 * (x[0] + x[1]), Vb = 0.5 * (v[0] + v[1]);
    const Vec3 dr = x[2] - Xb, dv = v[2] - Vb;
    const double e_spec = 0.5 * dv.squaredNorm() - kG * (2 * mX + mY) / dr.norm();
    if (dr.norm() > 20 * a && dr.dot(dv) > 0 && e_spec > 0) {
      out.escaped = true;
      break;
    }
  }
  return out;
}

TEST(Persistence, MeasuredFlybysAreBoundForFewerSnapshotsThanTheDefaultK) {
  for (int cadence : {2, 4}) {
    std::map<int, int> histogram;  // longest bound run -> escaping encounters
    int n_escaped = 0, n_binary_broken = 0;
    for (double vr : {0.1, 0.3, 0.6})
      for (int ib = 0; ib <= 8; ++ib)
        for (int ip = 0; ip < 4; ++ip) {
          const Encounter e = run_encounter(vr, 0.25 * ib, ip * units::pi / 4, cadence);
          if (!e.binary_always_bound) ++n_binary_broken;
          if (!e.escaped) continue;
          ++n_escaped;
          ++histogram[e.longest_bound_run];
        }
    std::printf("  snapshots every P/%d: %d escaping flybys of 108, binary broken in %d; longest bound run:",
                cadence, n_escaped, n_binary_broken);
    for (const auto& [run, n] : histogram) std::printf(" %d:%d", run, n);
    std::printf("\n");
    ASSERT_GT(n_escaped, 50);
    if (cadence == 2) {
      // At the paper's cadence no escaping flyby stays bound for 3 snapshots: K = 3
      // rejects them all, while a binary is bound at every snapshot.
      EXPECT_LT(histogram.rbegin()->first, PersistenceParams{}.required_snapshots);
      EXPECT_GT(histogram.rbegin()->first, 0);  // and some are bound at a snapshot: K = 1 would count them
    }
  }
}

}  // namespace
}  // namespace cairn
