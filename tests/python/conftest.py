"""Shared fixtures of the pytest suite (run by ctest, label `python`): the cairn binary
built beside the module, and a small collapse run made once per test file."""

import os
import pathlib
import subprocess

import pytest

import cairn

SOURCE_DIR = pathlib.Path(os.environ.get("CAIRN_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))

# A 300-particle cloud (the demo suite's physics at 0.2 AU) run past its collapse:
# a few planetesimals and one bound pair after ~1e4 steps (seconds on one core).
SMALL_COLLAPSE = """
[run]
t_end_s = 4.0e5
dt_s = "auto"
output_every_s = 2.0e5
seed = 3

[cloud]
n_particles = 300
mass_kg = 4.19e18
particle_density_kg_m3 = 1000.0
a_sun_au = 0.2
radius_over_rhill = 0.6
f_rotation = 0.8

[gravity]
theta = 0.5

[contacts]
k_n = 4.64e11
eps_n = 0.5
eps_t = 1.0
steps_per_collision = 10
"""


@pytest.fixture(scope="session")
def cairn_binary():
    path = os.environ.get("CAIRN_BINARY")
    if not path or not os.access(path, os.X_OK):
        pytest.fail("CAIRN_BINARY must name the built cairn executable (ctest sets it)")
    return path


@pytest.fixture(scope="session")
def cli(cairn_binary):
    """Runs `cairn ARGS...`; returns the CompletedProcess (text), failing on a non-zero exit
    unless check=False."""
    def run(*args, check=True):
        p = subprocess.run([cairn_binary, *map(str, args)], capture_output=True, text=True)
        if check and p.returncode != 0:
            pytest.fail(f"cairn {' '.join(map(str, args))} exited {p.returncode}: {p.stderr}")
        return p
    return run


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    """A finished small collapse run (made with cairn.run); returns its folder."""
    # The first seed whose last snapshot holds a bound pair with an orbit (a non-bouncing
    # one), so test_analysis compares non-empty binaries and orbits tables. Which seed that
    # is depends on the contact scheme's details (seed 3 leaves only bouncing pairs; seed 1
    # had an orbit before the entry corrections of integrator/SSDEM.md sec. 5.4).
    for seed in range(1, 9):
        out = tmp_path_factory.mktemp(f"small_run_seed{seed}") / "run"
        scene = SMALL_COLLAPSE.replace("seed = 3", f"seed = {seed}")
        result = cairn.run(cairn.Scene(scene, "small_collapse.toml"), str(out))
        assert result["final_snapshot"]
        cat = cairn.analyze(cairn.read(cairn.list_snapshots(str(out))[-1]))
        if len(cat.orbits["system_id"]) >= 1:
            return out
    pytest.fail("none of seeds 1-8 of the small collapse made a bound pair with an orbit")
