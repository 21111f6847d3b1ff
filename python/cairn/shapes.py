"""Shapes of aggregates (shapes/shapes.hpp): inertia ellipsoids, Holsapple (2001) stresses
in a spinning cohesionless ellipsoid and the least Mohr-Coulomb friction angle, convex
hulls and the paper's shape classes. Derivations: shapes/DERIVATION.md.

stresses() and phi_min() take beta, gamma and omega as numbers or numpy arrays, broadcast
against each other (numpy rules), and return arrays of the broadcast shape (a float for
scalar input). beta = 1 - b/a, gamma = 1 - c/a (0 <= beta <= gamma < 1) and
omega = Omega = spin / sqrt(4 pi G rho / 3) >= 0.
"""

import numpy as np

from ._cairn import shapes as _s

ellipsoid = _s.ellipsoid
hull = _s.hull
classify = _s.classify
disruption_spin_rad_s = _s.disruption_spin_rad_s
scaled_spin = _s.scaled_spin

_STRESS_KEYS = ("E_a", "E_b", "E_c", "sigma_a", "sigma_b", "sigma_c", "phi_min_deg")

__all__ = ["ellipsoid", "stresses", "phi_min", "hull", "classify", "disruption_spin_rad_s",
           "scaled_spin"]


def _float64(x, name):
    # A numpy array must already be float64 (no silent cast); numbers and lists are converted.
    if isinstance(x, np.ndarray):
        if x.dtype != np.float64:
            raise ValueError(f"{name}: dtype {x.dtype}, expected float64 "
                             "(convert with .astype(numpy.float64))")
        return x
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected numbers, got {type(x).__name__}") from None
    return a


def stresses(beta, gamma, omega, invalid="raise"):
    """Stress state of a uniform ellipsoid spinning about its short axis, elementwise.

    Returns a dict of arrays: E_a, E_b, E_c (the paper's potential coefficients),
    sigma_a, sigma_b, sigma_c (principal stresses in units of sigma_0; compression
    negative) and phi_min_deg (NaN where some stress is tensile: no cohesionless state
    holds). invalid='raise' (default): ValueError naming the first element outside
    0 <= beta <= gamma < 1, omega >= 0; invalid='nan': NaN there (e.g. a full
    (beta, gamma) grid, half of which has beta > gamma).
    """
    b, g, w = np.broadcast_arrays(_float64(beta, "beta"), _float64(gamma, "gamma"),
                                  _float64(omega, "omega"))
    shape = b.shape
    flat = _s._stresses_flat(np.ravel(b), np.ravel(g), np.ravel(w), invalid)
    if shape == ():
        return {k: float(flat[k][0]) for k in _STRESS_KEYS}
    return {k: flat[k].reshape(shape) for k in _STRESS_KEYS}


def phi_min(beta, gamma, omega, invalid="raise"):
    """Least friction angle (degrees) that holds a cohesionless ellipsoid (Holsapple 2001),
    elementwise over broadcast arrays; NaN where no cohesionless state holds. The same
    numbers as `cairn shape --json`'s phi_min_deg. invalid: as for stresses()."""
    return stresses(beta, gamma, omega, invalid)["phi_min_deg"]
