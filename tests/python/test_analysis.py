"""cairn.aggregates / hierarchy / analyze against `cairn analyze` on the same snapshot,
and against independent numpy computations."""

import math

import numpy as np
import pytest

import cairn
from cairn import _catalogue

TABLES = ["aggregates", "systems", "binaries", "orbits", "summary"]


def last_snapshot(run_dir):
    return cairn.list_snapshots(str(run_dir))[-1]


# The convex-hull columns are computed by CGAL, whose hull of a sampled aggregate differs in the
# last bits from one process to the next (a known reproducibility bug, stated in
# analysis/ANALYSIS.md); they are compared to 1e-9 and every other column bit for bit.
HULL_COLUMNS = ("hull_volume_m3", "packing_fraction")


def split_hull(text):
    """(CSV text without the hull columns, the hull columns as float arrays)."""
    rows = [line.split(",") for line in text.splitlines()]
    keep = [i for i, name in enumerate(rows[0]) if name not in HULL_COLUMNS]
    hull = [i for i, name in enumerate(rows[0]) if name in HULL_COLUMNS]
    rest = "\n".join(",".join(r[i] for i in keep) for r in rows)
    values = np.array([[float(r[i]) if r[i] else np.nan for i in hull] for r in rows[1:]])
    return rest, values


def assert_same_csv(a, b, what):
    ra, ha = split_hull(a)
    rb, hb = split_hull(b)
    assert ra == rb, what
    np.testing.assert_allclose(ha, hb, rtol=1e-9, equal_nan=True, err_msg=what)


def assert_columns_identical(a, b):
    """Same columns, same dtypes, every value bit for bit (NaN where NaN)."""
    assert list(a) == list(b)
    for name in a:
        x, y = a[name], b[name]
        assert x.dtype == y.dtype, name
        if name in HULL_COLUMNS:
            np.testing.assert_allclose(x, y, rtol=1e-9, equal_nan=True, err_msg=name)
        elif x.dtype == np.float64:
            assert np.array_equal(x.view(np.uint64), y.view(np.uint64)), name
        else:
            assert list(x) == list(y), name


def read_text(path):
    with open(path) as f:
        return f.read()


def test_analyze_equals_the_cli_catalogue_exactly(small_run, cli, tmp_path):
    snap_path = last_snapshot(small_run)
    out = tmp_path / "cli_catalogue"
    cli("analyze", snap_path, "--out", out)
    cat = cairn.analyze(cairn.read(snap_path))
    # Not vacuous: the run made planetesimals and at least one bound pair.
    assert len(cat.aggregates["aggregate_id"]) >= 2
    assert len(cat.binaries["system_id"]) >= 1
    assert len(cat.orbits["system_id"]) >= 1
    for table in TABLES:
        cli_text = read_text(out / f"{table}.csv")
        assert_same_csv(cat.csv(table), cli_text, table)
        # The column arrays are the CLI file's numbers, bit for bit.
        assert_columns_identical(cat.table(table), _catalogue.parse_table(table, cli_text))
    # A path is read with cairn.read first.
    assert_same_csv(cairn.analyze(snap_path).csv("aggregates"), cat.csv("aggregates"), "aggregates")


def test_catalogue_write_gives_the_cli_files(small_run, cli, tmp_path):
    snap_path = last_snapshot(small_run)
    cli("analyze", snap_path, "--out", tmp_path / "cli")
    cairn.analyze(snap_path).write(tmp_path / "py")
    for table in TABLES:
        assert_same_csv(read_text(tmp_path / "py" / f"{table}.csv"), read_text(tmp_path / "cli" / f"{table}.csv"), table)
    h5py = pytest.importorskip("h5py")
    with h5py.File(tmp_path / "py" / "catalogue.h5") as a, h5py.File(tmp_path / "cli" / "catalogue.h5") as b:
        for name in ["particles/id", "particles/aggregate_id", "aggregates/mass", "aggregates/system_id"]:
            assert np.array_equal(a[name][()], b[name][()]), name


def test_per_particle_arrays_match_the_catalogue_file(small_run, tmp_path):
    h5py = pytest.importorskip("h5py")
    cat = cairn.analyze(last_snapshot(small_run))
    cat.write(tmp_path)
    with h5py.File(tmp_path / "catalogue.h5") as f:
        assert np.array_equal(cat.particle_id, f["particles/id"][()])
        assert np.array_equal(cat.particle_aggregate, f["particles/aggregate_id"][()])
        assert np.array_equal(cat.aggregate_mass_kg, f["aggregates/mass"][()])


def brute_force_pairs(x, r, tol):
    d = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=2)
    touch = d <= (r[:, None] + r[None, :]) * (1.0 + tol)
    i, j = np.nonzero(np.triu(touch, k=1))
    return set(zip(i.tolist(), j.tolist()))


def components(n, pairs):
    parent = list(range(n))

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for i, j in pairs:
        parent[find(i)] = find(j)
    groups = {}
    for k in range(n):
        groups.setdefault(find(k), []).append(k)
    return sorted(sorted(g) for g in groups.values())


def test_aggregates_agree_with_brute_force_and_with_the_catalogue(small_run):
    snap = cairn.read(last_snapshot(small_run))
    tol = 1.0e-2
    pairs = cairn.contact_pairs(snap.position_m, snap.radius_m, contact_tolerance=tol)
    expected = brute_force_pairs(snap.position_m, snap.radius_m, tol)
    assert len(expected) > 0
    assert set(map(tuple, pairs.tolist())) == expected

    agg = cairn.aggregates(snap, contact_tolerance=tol)
    members = sorted(sorted(m.tolist()) for m in agg["members"])
    assert members == components(len(snap), expected)
    # Numbered by decreasing mass; per-aggregate sums are the particles' masses.
    assert np.all(np.diff(agg["mass_kg"]) <= 0)
    for k, m in enumerate(agg["members"]):
        assert np.all(agg["aggregate_of"][m] == k)
        assert math.isclose(agg["mass_kg"][k], snap.mass_kg[m].sum(), rel_tol=1e-14)

    cat = cairn.analyze(snap)
    assert np.array_equal(agg["aggregate_of"], cat.particle_aggregate)
    assert np.array_equal(agg["n_particles"], cat.aggregate_n_particles)
    assert np.array_equal(agg["mass_kg"], cat.aggregate_mass_kg)
    assert agg["n_planetesimals"] == len(cat.aggregates["aggregate_id"])

    # Arrays instead of a snapshot give the same aggregates; given pairs are used as they are.
    same = cairn.aggregates(snap.position_m, snap.radius_m, snap.mass_kg, snap.id)
    assert np.array_equal(same["aggregate_of"], agg["aggregate_of"])
    none = cairn.aggregates(snap.position_m, snap.radius_m, snap.mass_kg, pairs=np.zeros((0, 2), dtype=np.int64))
    assert len(none["n_particles"]) == len(snap)


def test_aggregates_without_masses_order_by_count():
    # Three touching spheres in a row, two touching far away, one alone.
    x = np.array([[0, 0, 0], [2, 0, 0], [4, 0, 0], [100, 0, 0], [102, 0, 0], [200, 0, 0]], dtype=float)
    r = np.ones(6)
    agg = cairn.aggregates(x, r, min_particles=2)
    assert agg["mass_kg"] is None
    assert agg["n_particles"].tolist() == [3, 2, 1]
    assert agg["aggregate_of"].tolist() == [0, 0, 0, 1, 1, 2]
    assert agg["n_planetesimals"] == 2


def test_hierarchy_of_the_catalogue_bodies_is_the_catalogue_hierarchy(small_run):
    snap = cairn.read(last_snapshot(small_run))
    cat = cairn.analyze(snap)
    # The catalogue applies the Hill cut to runs with tides only (this one has none).
    hill_cut = bool(cat.table("summary")["hill_cut_applied"][0])
    h = cairn.hierarchy(**cat.bodies, G=snap.G, a_sun_m=cat.cloud["a_sun_m"],
                        reference_axis=cat.cloud["reference_axis"], apply_hill_cut=hill_cut)
    expected = cat.hierarchy
    assert np.array_equal(h["roots"], expected["roots"])
    for name, column in expected["nodes"].items():
        if name == "bodies":
            assert [b.tolist() for b in h["nodes"][name]] == [b.tolist() for b in column]
        else:
            assert np.array_equal(h["nodes"][name], column, equal_nan=True), name
    assert h["rejected"]["verdict"] == expected["rejected"]["verdict"]


def test_hierarchy_of_a_circular_binary():
    # Two equal masses on a circular orbit of separation d: a = d, e = 0, E = -G m^2 / (2 d).
    G, m, d = cairn.G_SI, 1.0e15, 3.0e4
    v = math.sqrt(G * 2 * m / d) / 2
    h = cairn.hierarchy([m, m], [[-d / 2, 0, 0], [d / 2, 0, 0]], [[0, -v, 0], [0, v, 0]], radius_m=[1e3, 1e3])
    nodes = h["nodes"]
    assert len(nodes["mass_kg"]) == 3 and h["roots"].tolist() == [2]
    assert nodes["multiplicity"][2] == 2 and nodes["mass_kg"][2] == 2 * m
    assert math.isclose(nodes["a_m"][2], d, rel_tol=1e-12)
    assert nodes["e"][2] < 1e-9
    assert math.isclose(nodes["energy_J"][2], -G * m * m / (2 * d), rel_tol=1e-12)
    assert math.isnan(nodes["a_m"][0])
    # Unbound (twice the escape speed): no merge.
    h = cairn.hierarchy([m, m], [[-d / 2, 0, 0], [d / 2, 0, 0]], [[0, -4 * v, 0], [0, 4 * v, 0]])
    assert sorted(h["roots"].tolist()) == [0, 1]
    # Bound but wider than the Hill radius (R_H = a_sun (2 m / (3 M_sun))^(1/3) = 9.6 km at
    # 0.01 AU): rejected with the Hill cut, merged without it (cairn.analyze's choice for a
    # run without tides).
    a_sun = 0.01 * cairn.AU_m
    r_hill = a_sun * (2 * m / (3 * cairn.M_sun_kg)) ** (1 / 3)
    assert r_hill < d
    cut = cairn.hierarchy([m, m], [[-d / 2, 0, 0], [d / 2, 0, 0]], [[0, -v, 0], [0, v, 0]], a_sun_m=a_sun)
    assert sorted(cut["roots"].tolist()) == [0, 1] and cut["rejected"]["verdict"] == ["outside-hill"]
    free = cairn.hierarchy([m, m], [[-d / 2, 0, 0], [d / 2, 0, 0]], [[0, -v, 0], [0, v, 0]], a_sun_m=a_sun,
                           apply_hill_cut=False)
    assert free["roots"].tolist() == [2]


def test_analyze_without_cloud_needs_the_cloud_arguments(tmp_path, cli):
    # Two touching 2-sphere clumps in orbit plus a loose sphere; no /cloud group.
    r = 1000.0
    x = np.array([[-15e3 - r, 0, 0], [-15e3 + r, 0, 0], [15e3 - r, 0, 0], [15e3 + r, 0, 0], [1e7, 0, 0]])
    m = np.full(5, 4.0 / 3.0 * math.pi * r**3 * 1000.0)
    v = math.sqrt(cairn.G_SI * 4 * m[0] / 30e3) / 2
    vel = np.array([[0, -v, 0], [0, -v, 0], [0, v, 0], [0, v, 0], [0, 0, 0]])
    snap = cairn.Snapshot(m, np.full(5, r), x, vel, time_s=10.0, step=1)
    with pytest.raises(ValueError, match="cloud_mass_kg=.*a_sun_m="):
        cairn.analyze(snap, min_particles=2)
    with pytest.raises(ValueError, match="a_sun_m="):
        cairn.analyze(snap, min_particles=2, cloud_mass_kg=1e18)
    path = tmp_path / "s.h5"
    cairn.write(str(path), snap)
    cli("analyze", path, "--out", tmp_path / "cli", "--min-particles", 2, "--cloud-mass-kg", "1e18",
        "--a-sun-au", "1")
    cat = cairn.analyze(snap, min_particles=2, cloud_mass_kg=1e18, a_sun_m=1.0 * cairn.AU_m)
    assert len(cat.aggregates["aggregate_id"]) == 2 and len(cat.binaries["system_id"]) == 1
    for table in TABLES:
        assert cat.csv(table) == read_text(tmp_path / "cli" / f"{table}.csv"), table


def test_bad_analysis_arguments_raise_value_error(small_run):
    snap = cairn.read(last_snapshot(small_run))
    with pytest.raises(ValueError, match="reference_axis"):
        cairn.analyze(snap, reference_axis=[0.0, 0.0])
    with pytest.raises(ValueError, match="min_particles"):
        cairn.aggregates(snap, min_particles=0)
    with pytest.raises(ValueError, match=r"pairs\[0\].*outside"):
        cairn.aggregates(snap, pairs=np.array([[0, len(snap)]]))
    with pytest.raises(ValueError, match="position_m: dtype float32"):
        cairn.aggregates(snap.position_m.astype(np.float32), snap.radius_m)
    with pytest.raises(ValueError, match=r"radius_m: 3 values, expected 300"):
        cairn.aggregates(snap.position_m, snap.radius_m[:3])
    with pytest.raises(ValueError, match="unknown|expected one of"):
        cairn.analyze(snap).csv("nonsense")


def test_tables_as_dataframes(small_run):
    cat = cairn.analyze(last_snapshot(small_run))
    try:
        import pandas  # noqa: F401  (optional)
    except ImportError:
        with pytest.raises(ImportError, match="python3-pandas"):
            cat.dataframe("aggregates")
        return
    frames = cat.dataframes()
    assert set(frames) == set(TABLES)
    for table in TABLES:
        assert list(frames[table].columns) == list(cat.table(table))
        assert len(frames[table]) == len(next(iter(cat.table(table).values())))


def test_column_types_name_existing_columns(small_run):
    # The integer and text column names of the parser are columns of the CLI's tables,
    # and every column holding text is declared as text.
    cat = cairn.analyze(last_snapshot(small_run))
    for table in TABLES:
        header = cat.csv(table).splitlines()[0].split(",")
        assert _catalogue._INTEGER[table] <= set(header), table
        assert _catalogue._TEXT[table] <= set(header), table
        for name, column in cat.table(table).items():
            if column.dtype == object:
                assert name in _catalogue._TEXT[table]
