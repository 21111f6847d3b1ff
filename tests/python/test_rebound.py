"""cairn.from_rebound on a stand-in object with rebound.Simulation's attributes (and on a
real REBOUND simulation when rebound is installed), against the REBOUND file reader."""

import math

import numpy as np
import pytest

import cairn
from formats_fixtures import rebound4_archive
from test_core import AU_HASH, MSUN_HASH, REB_PARTICLES


class StandInParticle:
    def __init__(self, x, y, z, vx, vy, vz, m, r):
        self.x, self.y, self.z, self.vx, self.vy, self.vz, self.m, self.r = x, y, z, vx, vy, vz, m, r


class StandInSimulation:
    """What from_rebound reads of a rebound.Simulation: N, G, t, particles, units."""

    def __init__(self, particles, G=1.0, t=0.0, units=None):
        self.particles = [StandInParticle(*p) for p in particles]
        self.N = len(self.particles)
        self.G, self.t = G, t
        self.units = units if units is not None else {"length": None, "mass": None, "time": None}


FIELDS = ["id", "mass_kg", "radius_m", "position_m", "velocity_m_s", "spin_rad_s"]


def test_live_simulation_equals_the_file_reader(tmp_path):
    path = str(tmp_path / "r.bin")
    rebound4_archive(path, 2.0, 1.0, REB_PARTICLES, (AU_HASH, MSUN_HASH))
    from_file = cairn.read(path)
    sim = StandInSimulation(REB_PARTICLES, G=1.0, t=2.0, units={"length": "au", "mass": "msun", "time": "yr2pi"})
    live = cairn.from_rebound(sim)
    assert live.format == "rebound-live" and not live.has_spin
    for name in FIELDS:
        assert np.array_equal(getattr(live, name), getattr(from_file, name)), name
    assert live.time_s == from_file.time_s and live.G == from_file.G
    assert live.code_units == from_file.code_units
    # Units given as SI numbers are the same units.
    plain = StandInSimulation(REB_PARTICLES, G=1.0, t=2.0)
    by_number = cairn.from_rebound(plain, length_unit=cairn.AU_m, mass_unit=cairn.M_sun_kg)
    assert np.array_equal(by_number.velocity_m_s, live.velocity_m_s)


def test_units_must_be_named_and_valid():
    sim = StandInSimulation(REB_PARTICLES)
    with pytest.raises(ValueError, match="names no units; pass length_unit and mass_unit"):
        cairn.from_rebound(sim)
    with pytest.raises(ValueError, match="pass mass_unit"):
        cairn.from_rebound(sim, length_unit="au")
    with pytest.raises(ValueError, match="unknown REBOUND unit 'furlong'"):
        cairn.from_rebound(sim, length_unit="furlong", mass_unit="msun")
    with pytest.raises(ValueError, match="'msun' is a mass unit, expected a length unit"):
        cairn.from_rebound(sim, length_unit="msun", mass_unit="msun")
    with pytest.raises(ValueError, match="length_unit = -1.0: must be a positive finite number"):
        cairn.from_rebound(sim, length_unit=-1.0, mass_unit="msun")
    with pytest.raises(ValueError, match="expected a number in SI or a REBOUND unit name"):
        cairn.from_rebound(sim, length_unit=[1.0], mass_unit="msun")


def test_explicit_time_unit_sets_G_in_si():
    # G_SI = G_code L^3 / (M T^2) when the time unit is given instead of derived.
    sim = StandInSimulation(REB_PARTICLES, G=39.47841760435743, t=1.0)  # G in AU^3 / (M_sun yr^2)
    year = 365.25 * 86400.0
    s = cairn.from_rebound(sim, "au", "msun", "yr")
    expected = 39.47841760435743 * cairn.AU_m**3 / (cairn.M_sun_kg * year**2)
    assert s.G == pytest.approx(expected, rel=1e-15)
    assert s.time_s == year
    assert s.velocity_m_s[1, 1] == pytest.approx(cairn.AU_m / year, rel=1e-15)
    assert abs(s.G / cairn.G_SI - 1) < 1e-3  # Kepler's G in those units is G_SI to its digits


def test_massless_particles_are_dropped_keeping_indices():
    particles = list(REB_PARTICLES)
    particles.insert(1, (5.0, 0.0, 0.0, 0.0, 0.4, 0.0, 0.0, 0.0))  # a test particle
    s = cairn.from_rebound(StandInSimulation(particles), "au", "msun")
    assert len(s) == 3
    assert s.id.tolist() == [0, 2, 3]
    assert s.mass_kg[1] == 1e-3 * cairn.M_sun_kg


def clump_binary_particles():
    """Two touching 3-sphere clumps on a mutual circular orbit, in SI."""
    r, rho, d = 1000.0, 1000.0, 30e3
    m = 4.0 / 3.0 * math.pi * r**3 * rho
    v = math.sqrt(cairn.G_SI * 6 * m / d) / 2
    out = []
    for side in (-1, 1):
        for k in (-1, 0, 1):
            out.append((side * d / 2 + 2 * r * k, 0.0, 0.0, 0.0, side * v, 0.0, m, r))
    return out, d


def test_live_simulation_into_the_analysis():
    particles, d = clump_binary_particles()
    sim = StandInSimulation(particles, G=cairn.G_SI, t=100.0, units={"length": "m", "mass": "kg", "time": "s"})
    snap = cairn.from_rebound(sim)
    assert snap.G == cairn.G_SI and snap.time_s == 100.0
    kw = dict(cloud_mass_kg=float(snap.mass_kg.sum()) * 10, a_sun_m=cairn.AU_m, min_particles=3)
    cat = cairn.analyze(snap, **kw)
    assert len(cat.aggregates["aggregate_id"]) == 2
    assert len(cat.binaries["system_id"]) == 1
    assert cat.binaries["a_km"][0] == pytest.approx(d / 1e3, rel=1e-9)
    assert cat.binaries["e"][0] < 1e-6
    # The same arrays as a plain Snapshot give the same catalogue.
    p = np.array(particles)
    same = cairn.Snapshot(p[:, 6].copy(), p[:, 7].copy(), p[:, 0:3].copy(), p[:, 3:6].copy(), time_s=100.0)
    assert cairn.analyze(same, **kw).csv("binaries") == cat.csv("binaries")


def test_real_rebound_simulation(tmp_path):
    rebound = pytest.importorskip("rebound")
    sim = rebound.Simulation()
    sim.units = ("yr2pi", "au", "msun")
    for x, y, z, vx, vy, vz, m, r in REB_PARTICLES:
        sim.add(m=m, r=r, x=x, y=y, z=z, vx=vx, vy=vy, vz=vz)
    live = cairn.from_rebound(sim)
    path = str(tmp_path / "sim.bin")
    sim.save_to_file(path) if hasattr(sim, "save_to_file") else sim.save(path)
    from_file = cairn.read(path)
    for name in ["mass_kg", "radius_m", "position_m", "velocity_m_s"]:
        assert np.array_equal(getattr(live, name), getattr(from_file, name)), name
