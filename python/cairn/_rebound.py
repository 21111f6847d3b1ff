"""A live rebound.Simulation into Cairn's analysis (REBOUND itself is optional).

REBOUND's particles carry no units: the simulation's numbers are in a G = sim.G system
whose length and mass units the caller names (or that the simulation's own `units`
names, when it was given some). The time unit is derived from G as the REBOUND file
reader does (core/formats.hpp), unless time_unit_s is given.
"""

import numpy as np

from . import _cairn


def _particle_arrays(sim):
    n = int(sim.N)
    n_real = n - int(getattr(sim, "N_var", 0) or 0)  # the last N_var are variational particles
    m = np.zeros(n)
    r = np.zeros(n)
    x = np.zeros((n, 3))
    v = np.zeros((n, 3))
    serialize = getattr(sim, "serialize_particle_data", None)
    if serialize is not None:  # REBOUND >= 3.12: one copy, no Python loop
        serialize(m=m, r=r, xyz=x, vxvyvz=v)
    else:
        for k, p in enumerate(sim.particles):
            if k == n_real:
                break
            m[k], r[k] = p.m, p.r
            x[k] = (p.x, p.y, p.z)
            v[k] = (p.vx, p.vy, p.vz)
    return m[:n_real], r[:n_real], x[:n_real], v[:n_real]


def _sim_unit(sim, dimension):
    units = getattr(sim, "units", None)
    if isinstance(units, dict):
        return units.get(dimension)
    return None


def _unit(value, dimension, name, sim):
    """(SI value, source text) of one unit argument: a number in SI, a REBOUND unit name,
    or None for the simulation's own unit."""
    letter = {"length": "L", "mass": "M", "time": "T"}[dimension]
    if value is None:
        named = _sim_unit(sim, dimension)
        if named is None:
            return None, None
        return _cairn._rebound_unit_si(str(named), letter), f"the simulation's unit '{named}'"
    if isinstance(value, str):
        return _cairn._rebound_unit_si(value, letter), f"unit '{value}'"
    try:
        si = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected a number in SI or a REBOUND unit name, got {value!r}") from None
    if not np.isfinite(si) or si <= 0.0:
        raise ValueError(f"{name} = {value!r}: must be a positive finite number")
    return si, "given"


def from_rebound(sim, length_unit=None, mass_unit=None, time_unit=None):
    """A cairn.Snapshot (SI) of a live rebound.Simulation's particles: masses, radii,
    positions and velocities, in the simulation's G and units.

    length_unit, mass_unit: the simulation's units, each as an SI number (metres,
    kilograms) or a REBOUND unit name ('au', 'km', 'msun', 'kg', ...); by default the
    simulation's own sim.units when it has them, else ValueError (REBOUND's numbers carry
    no units). time_unit (seconds or a name): by default derived from sim.G,
    T = sqrt(G_code L^3 / (G_SI M)), as cairn.read does for REBOUND files.
    Massless (test) particles are dropped (ids keep the simulation's indices); radius 0
    means a point mass. Works with any object with the attributes N, G, t and particles
    (each with m, r, x, y, z, vx, vy, vz).
    """
    L, l_src = _unit(length_unit, "length", "length_unit", sim)
    M, m_src = _unit(mass_unit, "mass", "mass_unit", sim)
    if L is None or M is None:
        missing = [n for n, u in (("length_unit", L), ("mass_unit", M)) if u is None]
        raise ValueError("cairn.from_rebound: the simulation names no units; pass "
                         + " and ".join(missing) + " (SI numbers or REBOUND unit names such as "
                         "'au' and 'msun')")
    T = None
    if time_unit is not None:
        T, _ = _unit(time_unit, "time", "time_unit", sim)
    m, r, x, v = _particle_arrays(sim)
    keep = m > 0.0
    snap = _cairn._snapshot_from_code_units(
        m[keep], r[keep], np.ascontiguousarray(x[keep]), np.ascontiguousarray(v[keep]),
        float(sim.G), float(sim.t), L, M, T, l_src, m_src, "rebound.Simulation")
    if not keep.all():
        snap.id = np.flatnonzero(keep).astype(np.uint64)
    return snap
