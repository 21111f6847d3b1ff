"""cairn.read / write / Snapshot against `cairn convert` on the same files, byte-level
fixtures, round trips and input errors."""

import math
import os

import numpy as np
import pytest

import cairn
from formats_fixtures import rebound4_archive, tipsy_dark

FIELDS = ["id", "mass_kg", "radius_m", "position_m", "velocity_m_s", "spin_rad_s"]


def sample_snapshot(n=7, seed=1):
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(n, 3)) * 1e5
    v = rng.normal(size=(n, 3))
    w = rng.normal(size=(n, 3)) * 1e-4
    m = rng.uniform(1e12, 2e12, n)
    r = rng.uniform(500.0, 900.0, n)
    cloud = {"mass_kg": float(m.sum()), "radius_m": 1e6, "a_sun_m": cairn.AU_m, "f_rotation": 0.6,
             "angular_momentum_direction": [0.0, 0.0, 1.0]}
    return cairn.Snapshot(m, r, x, v, w, id=np.arange(10, 10 + n), time_s=12.5, step=3, cloud=cloud)


def assert_same_particles(a, b):
    assert len(a) == len(b)
    for name in FIELDS:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert a.time_s == b.time_s and a.G == b.G


def test_cairn_hdf5_round_trip(tmp_path):
    snap = sample_snapshot()
    path = str(tmp_path / "s.h5")
    cairn.write(path, snap)
    back = cairn.read(path)
    assert back.format == "cairn-hdf5"
    assert_same_particles(snap, back)
    assert back.step == 3
    assert back.cloud["mass_kg"] == snap.cloud["mass_kg"]
    assert np.array_equal(back.cloud["angular_momentum_direction"], [0.0, 0.0, 1.0])
    assert back.code_units is None
    assert cairn.count_snapshots(path) == 1
    assert back.units["position_m"] == "m" and back.units["velocity_m_s"] == "m/s"
    # pathlib paths work wherever a path is taken.
    cairn.write(tmp_path / "p.h5", snap)
    assert_same_particles(snap, cairn.read(tmp_path / "p.h5"))
    assert cairn.count_snapshots(tmp_path / "p.h5") == 1 and len(cairn.read_all(tmp_path / "p.h5")) == 1


def test_ss_written_from_python_is_what_cairn_convert_writes(tmp_path, cli):
    snap = sample_snapshot()
    h5 = tmp_path / "s.h5"
    cairn.write(str(h5), snap)
    cli("convert", h5, tmp_path / "cli.ss")
    cairn.write(str(tmp_path / "py.ss"), snap, format="ss")
    assert (tmp_path / "py.ss").read_bytes() == (tmp_path / "cli.ss").read_bytes()
    # Read back: ss stores code units (AU, M_sun, G = 1), to within a unit in the last place.
    ss = cairn.read(str(tmp_path / "py.ss"))
    assert ss.format == "pkdgrav-ss" and ss.code_units["G_code"] == 1.0
    assert np.allclose(ss.position_m, snap.position_m, rtol=4e-16, atol=0)
    assert np.allclose(ss.mass_kg, snap.mass_kg, rtol=4e-16, atol=0)
    assert np.array_equal(ss.id, np.arange(7))  # ss ids are record indices
    # And cairn convert ss -> HDF5 gives the same arrays as cairn.read of the ss file.
    cli("convert", tmp_path / "py.ss", tmp_path / "back.h5")
    assert_same_particles(ss, cairn.read(str(tmp_path / "back.h5")))
    # Little-endian ss, other units.
    cairn.write(str(tmp_path / "le.ss"), snap, format="ss", byte_order="little", length_unit_m=1e3,
                mass_unit_kg=1e12)
    le = cairn.read(str(tmp_path / "le.ss"), length_unit_m=1e3, mass_unit_kg=1e12)
    assert le.variant == "standard-le"
    assert np.allclose(le.position_m, snap.position_m, rtol=4e-16, atol=0)


def test_tipsy_fixture_in_si_and_as_cairn_convert_reads_it(tmp_path, cli):
    path = str(tmp_path / "t.bin")
    particles = [(1e-9, (0.5, -0.25, 0.125), (0.5, 0.0, -1.0), 1e-6),
                 (2e-9, (-0.5, 0.75, 0.0), (0.0, 0.25, 0.5), 2e-6)]
    tipsy_dark(path, 0.25, particles)
    s = cairn.read(path)
    assert s.format == "tipsy" and not s.has_spin
    # Default tipsy units: 1 AU, 1 M_sun, G = 1, time unit T = sqrt(L^3 / (G_SI M)).
    L, M = cairn.AU_m, cairn.M_sun_kg
    T = math.sqrt(L**3 / (cairn.G_SI * M))
    assert s.code_units["length_m"] == L and s.code_units["mass_kg"] == M
    assert s.code_units["time_s"] == pytest.approx(T, rel=1e-15)
    for k, (mass, pos, vel, eps) in enumerate(particles):
        assert s.mass_kg[k] == pytest.approx(np.float32(mass) * M, rel=1e-15)
        assert np.allclose(s.position_m[k], np.array(pos) * L, rtol=1e-15, atol=0)
        assert np.allclose(s.velocity_m_s[k], np.array(vel) * L / T, rtol=1e-14, atol=0)
        assert s.radius_m[k] == pytest.approx(np.float32(eps) * L, rel=1e-15)
    assert s.time_s == pytest.approx(0.25 * T, rel=1e-15)
    cli("convert", path, tmp_path / "t.h5")
    assert_same_particles(s, cairn.read(str(tmp_path / "t.h5")))


AU_HASH, MSUN_HASH = 0x7FE5E95A, 0x6F2674A6  # REBOUND's hashes of "au" and "msun" (core/FORMATS.md)
REB_PARTICLES = [(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.005),
                 (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1e-3, 1e-4),
                 (0.0, -2.5, 0.1, 0.7, 0.0, 0.01, 3e-6, 2e-5)]


def test_rebound_fixture_as_cairn_convert_reads_it(tmp_path, cli):
    path = str(tmp_path / "r.bin")
    rebound4_archive(path, 2.0, 1.0, REB_PARTICLES, (AU_HASH, MSUN_HASH))
    s = cairn.read(path)
    assert s.format == "rebound" and s.n_snapshots_in_file == 1
    assert s.code_units["length_m"] == cairn.AU_m and s.code_units["mass_kg"] == cairn.M_sun_kg
    assert s.G == cairn.G_SI
    assert s.mass_kg[1] == 1e-3 * cairn.M_sun_kg
    assert s.position_m[1, 0] == cairn.AU_m
    cli("convert", path, tmp_path / "r.h5")
    assert_same_particles(s, cairn.read(str(tmp_path / "r.h5")))
    assert len(cairn.read_all(path)) == 1


def test_rebound_sample_written_by_rebound(tmp_path, cli):
    # A real REBOUND 4.0.0 file shipped in tests/data/samples (label interop).
    sample = os.path.join(os.environ.get("CAIRN_TEST_DATA_DIR", ""), "samples", "rebound-4.0.0-solar-system.bin")
    assert os.path.exists(sample), f"{sample} missing from the checkout"
    s = cairn.read(sample)
    assert len(s) == 9 and s.n_point_masses == 9
    assert s.mass_kg[0] == pytest.approx(cairn.M_sun_kg, rel=1e-6)
    cli("convert", sample, tmp_path / "r.h5", "--point-mass-radius-m", 1000)
    back = cairn.read(str(tmp_path / "r.h5"))
    assert np.array_equal(back.position_m, s.position_m) and np.array_equal(back.mass_kg, s.mass_kg)


def test_read_errors(tmp_path):
    with pytest.raises(cairn.FileError) as e:
        cairn.read(str(tmp_path / "missing.h5"))
    assert isinstance(e.value, OSError) and isinstance(e.value, ValueError)
    assert "missing.h5" in str(e.value)
    junk = tmp_path / "junk.bin"
    junk.write_bytes(b"not a snapshot at all" * 3)
    with pytest.raises(cairn.FileError, match="junk.bin"):
        cairn.read(str(junk))
    with pytest.raises(ValueError, match="length_unit_m"):
        tipsy_dark(str(tmp_path / "t.bin"), 0.0, [(1e-9, (0, 0, 0), (0, 0, 0), 1e-6)])
        cairn.read(str(tmp_path / "t.bin"), length_unit_m=-1.0)


def test_write_errors(tmp_path):
    snap = sample_snapshot()
    with pytest.raises(ValueError, match="format = 'fits'"):
        cairn.write(str(tmp_path / "x"), snap, format="fits")
    with pytest.raises(ValueError, match="byte_order"):
        cairn.write(str(tmp_path / "x"), snap, format="ss", byte_order="middle")
    with pytest.raises(ValueError, match="format='ss' only"):
        cairn.write(str(tmp_path / "x"), snap, length_unit_m=1.0)


def test_snapshot_construction_checks_its_inputs():
    x = np.zeros((2, 3))
    x[1, 0] = 10.0
    with pytest.raises(ValueError, match="mass_kg: dtype int64"):
        cairn.Snapshot(np.array([1, 2]), np.ones(2), x)
    with pytest.raises(ValueError, match=r"position_m: shape \(2,\), expected \(N, 3\)"):
        cairn.Snapshot(np.ones(2), np.ones(2), np.ones(2))
    with pytest.raises(ValueError, match="velocity_m_s: 1 rows, expected 2"):
        cairn.Snapshot(np.ones(2), np.ones(2), x, np.ones((1, 3)))
    with pytest.raises(ValueError, match="id"):
        cairn.Snapshot(np.ones(2), np.ones(2), x, id=[3, 3])  # duplicate ids
    with pytest.raises(ValueError, match="mass"):
        cairn.Snapshot(np.array([1.0, -1.0]), np.ones(2), x)
    with pytest.raises(ValueError, match="cloud: unknown key 'mass'"):
        cairn.Snapshot(np.ones(2), np.ones(2), x, cloud={"mass": 1.0})
    s = cairn.Snapshot([1.0, 2.0], [1.0, 1.0], x.tolist())  # lists are converted
    assert s.id.tolist() == [0, 1] and s.mass_kg.dtype == np.float64
    with pytest.raises(ValueError, match="mass_kg: 3 values, expected 2"):
        s.mass_kg = np.ones(3)
    s.mass_kg = np.array([3.0, 4.0])
    assert s.mass_kg.tolist() == [3.0, 4.0]
