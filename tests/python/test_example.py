"""examples/beta_gamma.py runs and prints the catalogue's shapes."""

import os
import re
import subprocess
import sys

import numpy as np

import cairn
from conftest import SOURCE_DIR


def lattice(nx, ny, nz, r, origin):
    g = [np.arange(n) * 2.0 * r for n in (nx, ny, nz)]
    x = np.array(np.meshgrid(*g, indexing="ij")).reshape(3, -1).T
    return x + np.asarray(origin)


def test_example_script(tmp_path):
    # Three touching blocks of spheres (a cube, a slab, a rod) and a few loose ones.
    r = 1000.0
    x = np.vstack([lattice(3, 3, 3, r, (0, 0, 0)), lattice(5, 4, 2, r, (1e6, 0, 0)),
                   lattice(8, 2, 2, r, (0, 1e6, 0)), [[5e6, 0, 0], [0, 5e6, 0]]])
    m = np.full(len(x), 4.0 / 3.0 * np.pi * r**3 * 1000.0)
    cloud = {"mass_kg": float(m.sum()), "a_sun_m": cairn.AU_m, "radius_m": 1e7}
    snap_path = tmp_path / "blocks.h5"
    cairn.write(str(snap_path), cairn.Snapshot(m, np.full(len(x), r), x, cloud=cloud))
    out = tmp_path / "bg.png"
    env = dict(os.environ, MPLBACKEND="Agg")
    p = subprocess.run([sys.executable, str(SOURCE_DIR / "examples" / "beta_gamma.py"), str(snap_path), str(out)],
                       capture_output=True, text=True, env=env)
    assert p.returncode == 0, p.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    printed = re.findall(r"aggregate (\d+): (\d+) particles, beta = (\S+), gamma = (\S+)", p.stdout)
    cat = cairn.analyze(str(snap_path))
    a = cat.aggregates
    assert len(printed) == len(a["aggregate_id"]) == 3
    for (k, n, beta, gamma), kid, kn, kb, kg in zip(printed, a["aggregate_id"], a["n_particles"], a["beta"],
                                                     a["gamma"]):
        assert (int(k), int(n)) == (kid, kn)
        assert float(beta) == kb and float(gamma) == kg
    assert sorted(int(n) for _, n, _, _ in printed) == [27, 32, 40]
