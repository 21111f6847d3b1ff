"""cairn.shapes against `cairn shape --json`, closed forms, broadcasting, input checks
and the no-copy promise for contiguous float64 arrays."""

import json
import math

import numpy as np
import pytest

import cairn
from cairn import _cairn

POINTS = [  # (beta, gamma, Omega): spheres, oblate, prolate-ish, fast spin (unsupported), edge cases
    (0.0, 0.0, 0.0), (0.0, 0.0, 0.3), (0.2, 0.4, 0.5), (0.1, 0.3, 0.2), (0.35, 0.6, 0.4),
    (0.5, 0.5, 0.6), (0.0, 0.7, 0.1), (0.3, 0.3, 0.9), (0.2, 0.4, 1.2), (0.6, 0.8, 0.3),
]
KEYS = ["E_a", "E_b", "E_c", "sigma_a", "sigma_b", "sigma_c", "phi_min_deg"]


def cli_shape(cli, beta, gamma, omega):
    out = cli("shape", "--beta", repr(beta), "--gamma", repr(gamma), "--omega", repr(omega), "--json").stdout
    return json.loads(out)


def test_stresses_and_phi_min_equal_the_cli(cli):
    b, g, w = (np.array(c) for c in zip(*POINTS))
    s = cairn.shapes.stresses(b, g, w)
    phi = cairn.shapes.phi_min(b, g, w)
    n_unsupported = 0
    for k, (beta, gamma, omega) in enumerate(POINTS):
        expected = cli_shape(cli, beta, gamma, omega)
        for key in KEYS[:-1]:
            assert s[key][k] == expected[key], (key, beta, gamma, omega)
        if expected["phi_min_deg"] is None:
            n_unsupported += 1
            assert math.isnan(phi[k]) and math.isnan(s["phi_min_deg"][k])
        else:
            assert phi[k] == expected["phi_min_deg"]
    assert 0 < n_unsupported < len(POINTS)


def test_sphere_closed_form():
    # A non-spinning sphere: E_a = E_b = E_c = 1, isotropic compression, phi_min = 0.
    s = cairn.shapes.stresses(0.0, 0.0, 0.0)
    assert isinstance(s["phi_min_deg"], float)
    for key in ["E_a", "E_b", "E_c"]:
        assert s[key] == pytest.approx(1.0, abs=1e-14)
    assert s["sigma_a"] == pytest.approx(s["sigma_c"], abs=1e-14)
    assert s["phi_min_deg"] == pytest.approx(0.0, abs=1e-6)


def test_broadcasting_matches_elementwise_calls():
    beta = np.linspace(0.0, 0.3, 4)[:, None]
    gamma = np.linspace(0.3, 0.6, 5)[None, :]
    phi = cairn.shapes.phi_min(beta, gamma, 0.4)
    assert phi.shape == (4, 5)
    for i in range(4):
        for j in range(5):
            one = cairn.shapes.phi_min(float(beta[i, 0]), float(gamma[0, j]), 0.4)
            assert (math.isnan(one) and math.isnan(phi[i, j])) or one == phi[i, j]
    # Lists of numbers are converted; a (beta, gamma) grid with beta > gamma cells.
    full = cairn.shapes.phi_min(*np.meshgrid(np.linspace(0, 0.9, 7), np.linspace(0, 0.9, 7), indexing="ij"),
                                [0.5], invalid="nan")
    b, g = np.meshgrid(np.linspace(0, 0.9, 7), np.linspace(0, 0.9, 7), indexing="ij")
    assert np.all(np.isnan(full[b > g]))
    valid = cairn.shapes.phi_min(b[b <= g], g[b <= g], 0.5)
    assert np.array_equal(full[b <= g], valid, equal_nan=True)


def test_invalid_elements_raise_naming_the_element():
    with pytest.raises(ValueError, match=r"element 1 \(beta = 0.5.*gamma = 0.4.*invalid='nan'"):
        cairn.shapes.phi_min(np.array([0.1, 0.5]), np.array([0.2, 0.4]), 0.3)
    with pytest.raises(ValueError, match="Omega"):
        cairn.shapes.stresses(0.1, 0.2, -1.0)
    with pytest.raises(ValueError, match="invalid"):
        cairn.shapes.phi_min(0.1, 0.2, 0.3, invalid="ignore")


def test_wrong_dtype_and_shape_raise_value_error():
    with pytest.raises(ValueError, match="beta: dtype int64, expected float64"):
        cairn.shapes.phi_min(np.array([0, 0]), np.array([0.1, 0.2]), 0.3)
    with pytest.raises(ValueError, match="gamma: dtype float32"):
        cairn.shapes.phi_min(0.1, np.array([0.2], dtype=np.float32), 0.3)
    with pytest.raises(ValueError, match="broadcast"):
        cairn.shapes.phi_min(np.zeros(3), np.zeros(4), 0.3)
    with pytest.raises(ValueError, match="omega: expected numbers"):
        cairn.shapes.phi_min(0.1, 0.2, "fast")
    x = np.zeros((4, 3))
    with pytest.raises(ValueError, match=r"position_m: shape \(4, 2\), expected \(N, 3\)"):
        cairn.shapes.ellipsoid(x[:, :2], np.ones(4), np.ones(4))
    with pytest.raises(ValueError, match="mass_kg: 3 values, expected 4"):
        cairn.shapes.ellipsoid(x, np.ones(3), np.ones(4))
    with pytest.raises(ValueError, match="radius_m: dtype int64"):
        cairn.shapes.ellipsoid(x, np.ones(4), np.ones(4, dtype=np.int64))


def two_spheres(r=1.0, m=2.0):
    return np.array([[-r, 0.0, 0.0], [r, 0.0, 0.0]]), np.full(2, m), np.full(2, r)


def test_ellipsoid_of_two_touching_spheres():
    # I_x = 2 (2/5 m r^2); I_y = I_z = 2 (2/5 m r^2 + m r^2). The uniform ellipsoid of mass
    # 2m with these moments (I_x = M/5 (b^2 + c^2), ...): b = c = r, a = sqrt(6) r.
    r, m = 1.5, 2.0
    e = cairn.shapes.ellipsoid(*two_spheres(r, m), bulk_density_kg_m3=0.1)
    assert e["mass_kg"] == 2 * m
    assert np.allclose(e["principal_moments_kg_m2"], [0.8 * m * r * r, 2.8 * m * r * r, 2.8 * m * r * r],
                       rtol=1e-14)
    assert e["a_m"] == pytest.approx(math.sqrt(6) * r, rel=1e-14)
    assert e["b_m"] == pytest.approx(r, rel=1e-14) and e["c_m"] == pytest.approx(r, rel=1e-14)
    assert e["beta"] == pytest.approx(1 - 1 / math.sqrt(6), rel=1e-13)
    assert abs(e["axes"][0, 0]) == pytest.approx(1.0, abs=1e-14)  # long axis along x
    # Rescaled to the bulk density: same shape, volume M / rho.
    vol = 4.0 / 3.0 * math.pi * e["bulk_a_m"] * e["bulk_b_m"] * e["bulk_c_m"]
    assert vol == pytest.approx(2 * m / 0.1, rel=1e-13)
    assert e["bulk_b_m"] / e["bulk_a_m"] == pytest.approx(e["b_m"] / e["a_m"], rel=1e-13)


def test_contiguous_float64_inputs_are_not_copied():
    x, m, r = two_spheres()
    for a in (x, m, r):
        assert _cairn._data_address(a) == a.ctypes.data
    # A strided view is copied once (different address) and gives the same answer.
    wide = np.zeros((2, 6))
    wide[:, ::2] = x
    strided = wide[:, ::2]
    assert not strided.flags.c_contiguous
    assert _cairn._data_address(strided) != strided.ctypes.data
    assert cairn.shapes.ellipsoid(strided, m, r)["a_m"] == cairn.shapes.ellipsoid(x, m, r)["a_m"]


def test_snapshot_arrays_are_views_of_the_snapshot(tmp_path):
    x, m, r = two_spheres()
    snap = cairn.Snapshot(m, r, x)
    view = snap.position_m
    assert _cairn._data_address(view) == view.ctypes.data == snap.position_m.ctypes.data
    view[0, 1] = 0.25  # writes through to the snapshot ...
    assert snap.position_m[0, 1] == 0.25
    cairn.write(str(tmp_path / "s.h5"), snap)  # ... and into the file written from it
    assert cairn.read(str(tmp_path / "s.h5")).position_m[0, 1] == 0.25
    # The constructor copied its inputs.
    assert x[0, 1] == 0.0


def test_hull_and_classify():
    # One sphere: the hull is the sphere (exact, Steiner), packing fraction 1 at its density.
    r, rho = 2.0, 1000.0
    m = 4.0 / 3.0 * math.pi * r**3 * rho
    h = cairn.shapes.hull(np.zeros((1, 3)), np.array([m]), np.array([r]), rho)
    assert h["exact"] is True
    assert h["volume_m3"] == pytest.approx(4.0 / 3.0 * math.pi * r**3, rel=1e-12)
    assert h["packing_fraction"] == pytest.approx(1.0, rel=1e-12)
    # A cubic block of 5x5x5 spheres is spherical by the paper's classes.
    g = np.arange(5, dtype=float) * 2.0
    x = np.array(np.meshgrid(g, g, g, indexing="ij")).reshape(3, -1).T
    c = cairn.shapes.classify(x, np.ones(len(x)), np.ones(len(x)))
    assert c["shape_class"] == "spherical"
    e = cairn.shapes.ellipsoid(x, np.ones(len(x)), np.ones(len(x)))
    assert c["gamma"] == e["gamma"] and e["gamma"] < 1e-12


def test_disruption_spin_closed_form():
    rho = 660.0
    w = math.sqrt(4.0 * math.pi * cairn.G_SI * rho / 3.0)
    assert cairn.shapes.disruption_spin_rad_s(rho) == pytest.approx(w, rel=1e-15)
    assert cairn.shapes.scaled_spin(0.5 * w, rho) == pytest.approx(0.5, rel=1e-15)
    with pytest.raises(ValueError):
        cairn.shapes.disruption_spin_rad_s(-1.0)
