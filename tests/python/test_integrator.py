"""cairn.Scene and cairn.run / resume against `cairn run` on the same scene."""

import numpy as np
import pytest

import cairn
from conftest import SMALL_COLLAPSE, SOURCE_DIR

FIELDS = ["id", "mass_kg", "radius_m", "position_m", "velocity_m_s", "spin_rad_s"]


def tiny_scene():
    s = cairn.Scene(SMALL_COLLAPSE, "tiny.toml")
    s["cloud.n_particles"] = 100
    s.set("run.t_end_s", 2.0e4).set("run.output_every_s", 1.0e4)
    return s


def test_scene_edits_are_validated_and_kept_in_the_text():
    s = tiny_scene()
    assert s["cloud.n_particles"] == 100 and s.get("run.t_end_s") == 2.0e4
    assert s.t_end_s == 2.0e4 and s.seed == 3
    assert "n_particles = 100" in s.text and "t_end_s = 20000.0" in s.text
    assert "cloud.f_rotation" in s.keys()
    with pytest.raises(cairn.SceneError, match="n_particle"):
        s["cloud.n_particle"] = 5  # unknown key (a typo)
    with pytest.raises(cairn.SceneError, match="t_end_s"):
        s["run.t_end_s"] = -1.0
    assert s["cloud.n_particles"] == 100  # a rejected edit leaves the scene as it was
    with pytest.raises(KeyError):
        s["cloud.nothing"]
    with pytest.raises(ValueError, match="scene value must be"):
        s["run.seed"] = {"a": 1}
    copy = s.copy()
    copy["run.seed"] = 7
    assert s.seed == 3 and copy.seed == 7
    assert isinstance(cairn.SceneError("x"), ValueError)


def test_scene_files_and_the_default_scene():
    small = cairn.Scene.from_file(str(SOURCE_DIR / "data" / "scenes" / "small.toml"))
    assert small["cloud.n_particles"] == 2000
    assert small.text == (SOURCE_DIR / "data" / "scenes" / "small.toml").read_text()
    assert cairn.Scene().t_end_s > 0
    with pytest.raises(cairn.SceneError, match="missing.toml"):
        cairn.Scene.from_file("missing.toml")


def test_run_equals_cairn_run_bit_for_bit(tmp_path, cli):
    scene = tiny_scene()
    result = cairn.run(scene, str(tmp_path / "py"))
    assert result["final_step"] == result["end_step"] > 0
    assert result["n_snapshots_written"] >= 2 and not result["interrupted"]
    (tmp_path / "scene.toml").write_text(scene.text)
    cli("run", tmp_path / "scene.toml", "--out", tmp_path / "cli", "--progress", "quiet")
    py_files = cairn.list_snapshots(str(tmp_path / "py"))
    cli_files = cairn.list_snapshots(str(tmp_path / "cli"))
    assert [p.split("/")[-1] for p in py_files] == [p.split("/")[-1] for p in cli_files]
    a, b = cairn.read(py_files[-1]), cairn.read(cli_files[-1])
    for name in FIELDS:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert a.step == b.step and a.time_s == b.time_s
    assert a.scene["toml"] == scene.text
    # The run moved the particles (the comparison is not of two initial states).
    first = cairn.read(py_files[0])
    assert not np.array_equal(first.position_m, a.position_m)


def test_resume_of_a_finished_run_and_refusal_to_overwrite(tmp_path):
    out = tmp_path / "run"  # a pathlib path
    scene = tiny_scene()
    cairn.run(scene, out)
    assert len(cairn.list_snapshots(out)) >= 2
    assert cairn.resume(out)["already_finished"] is True
    with pytest.raises(ValueError, match="already holds"):
        cairn.run(scene, out)
    assert cairn.run(scene, out, force=True)["final_step"] > 0


def test_run_arguments_are_checked(tmp_path):
    with pytest.raises(ValueError, match="progress"):
        cairn.run(tiny_scene(), str(tmp_path / "x"), progress="loud")
    with pytest.raises(ValueError, match="cairn.Scene or a scene file path"):
        cairn.run(42, str(tmp_path / "x"))
