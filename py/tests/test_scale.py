"""gmrnav.scale: the suite, the demonstrations and the model selection, on
this machine (rayon) and on a Ray cluster started here, give the same
results for the same seed, and the same as the Rust suite (`track`)."""

from __future__ import annotations

import json
import os
import pathlib
import pickle
import subprocess
import sys

import numpy as np
import pytest

from gmrnav import errors, scale
from gmrnav.control import train_policy

from conftest import mixture_data

ROOT = pathlib.Path(__file__).resolve().parents[2]
# Small on purpose: Ray's start-up (a few seconds) is the main cost.
RUNS = 4
CASES = ["in_region", "goal_moved_0.5"]


@pytest.fixture(scope="module")
def model(tmp_path_factory):
    """A task1 model from 4 demonstrations recorded by scale.record_demos."""
    root = tmp_path_factory.mktemp("runs")
    index = scale.record_demos("task1", 4, seed=0, out=root, vary_goal=0.0, vary_obstacle=0.0)
    assert len(index["demos"]) == 4
    path = root / "model.json"
    train_policy(root, path, k=4, seed=0)
    return root, path


@pytest.fixture(scope="module")
def ray_cluster():
    """A local Ray cluster of 2 CPUs for the module, shut down after."""
    ray = pytest.importorskip(
        "ray", reason='Ray is not installed: pip install "./py[ray]" to run the Ray tests'
    )
    if not hasattr(ray, "init"):
        pytest.skip(f"Ray is not installed (import ray found only the directory {list(ray.__path__)})")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    # The workers cannot import this test module: its controller classes
    # travel by value (what a user's driver script gets from __main__).
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
    yield ray
    ray.cloudpickle.unregister_pickle_by_value(sys.modules[__name__])
    ray.shutdown()


def rows(report):
    """(case, controller) -> the run list, and the statistics."""
    return {
        (c["case"], k["controller"]): k for c in report["cases"] for k in c["controllers"]
    }


def test_the_report_has_report_json_structure(model):
    _, path = model
    rep = scale.evaluate(path, "task1", cases=CASES, runs=RUNS, controllers=["paper", "demonstrator"])
    assert rep["format"] == "gmrnav-track-report" and rep["version"] == 1
    assert rep["map"] == "task1" and rep["eval"] is False and rep["tracking"] == []
    assert rep["suite"]["runs"] == RUNS and rep["suite"]["seed"] == 0
    assert rep["suite"]["sensor_noise"]["model"] == "kinect_quadratic"
    assert [c["case"] for c in rep["cases"]] == CASES
    for c in rep["cases"]:
        assert [k["controller"] for k in c["controllers"]] == ["paper", "demonstrator"]
        for k in c["controllers"]:
            assert [r["run"] for r in k["run_list"]] == list(range(RUNS))
            assert k["runs"] == RUNS and len(k["success_ci95"]) == 2
    # Any split into batches gives the same rows (the seeds are per run).
    model_json = path.read_text()
    from gmrnav.sim import World

    map_json = World.from_map("task1").map_json
    common = dict(runs=RUNS, seed=0)
    batches = [
        scale.eval_batch(model_json, map_json, case, ctl, i0, i1, num_threads=1, **common)
        for case in CASES
        for ctl in ["paper", "demonstrator"]
        for i0, i1 in [(0, 1), (1, 3), (3, RUNS)]
    ]
    # A batch survives pickling (Ray ships it back to the driver).
    batches = [pickle.loads(pickle.dumps(b)) for b in batches]
    again = scale.assemble_report(
        map_json, batches[::-1], cases=CASES, controllers=["paper", "demonstrator"], model=str(path), **common
    )
    assert again == rep
    with pytest.raises(errors.ParameterError, match=r"runs \[3, 4\) are missing"):
        scale.assemble_report(
            map_json, batches[:2], cases=CASES[:1], controllers=["paper"], model=str(path), **common
        )


def test_the_same_as_track_for_the_same_seed(model, tmp_path):
    """The rows of `track --eval --no-record` with the same seed."""
    root, path = model
    exe = next(
        (
            p
            for p in [os.environ.get("GMRNAV_TRACK", ""), ROOT / "target" / "release" / "track", ROOT / "target" / "debug" / "track"]
            if p and pathlib.Path(p).is_file()
        ),
        None,
    )
    if exe is None:
        pytest.skip("no track binary (cargo build --bin track, or set GMRNAV_TRACK)")
    out = tmp_path / "track"
    subprocess.run(
        [str(exe), "--model", str(path), "--map", "task1", "--eval", "--n", "1", "--seed", "5",
         "--policy", "paper", "--safety", "off", "--slam", "off", "--no-record", "--no-figures", "--out", str(out)],
        check=True,
        capture_output=True,
    )
    want = json.loads((out / "report.json").read_text())
    got = scale.evaluate(path, "task1", runs=1, seed=5, controllers=["paper", "demonstrator"])
    assert got["eval"] is True
    assert got["cases"] == want["cases"]
    assert got["suite"] == want["suite"]
    assert {k: got[k] for k in ("format", "version", "map")} == {k: want[k] for k in ("format", "version", "map")}


class Steer:
    """A small Python controller: turn to the goal, then drive."""

    name = "steer"

    def reset(self, view, obs):
        self.max_omega = view.max_omega

    def command(self, obs):
        gx, gy = obs["goal"]
        bearing = float(np.arctan2(gy, gx))
        v = 0.0 if abs(bearing) > 0.5 else min(0.3, 0.6 * float(np.hypot(gx, gy)))
        return v, float(np.clip(2.0 * bearing, -self.max_omega, self.max_omega))


class Broken(Steer):
    """Raises on its third command."""

    name = "broken"

    def reset(self, view, obs):
        super().reset(view, obs)
        self.n = 0

    def command(self, obs):
        self.n += 1
        if self.n == 3:
            raise ValueError("sensor fault in my controller")
        return super().command(obs)


def test_a_python_controller_beside_the_builtin_ones(model):
    _, path = model
    rep = scale.evaluate(path, "task1", cases=CASES, runs=2, controllers=["demonstrator", Steer()])
    for case in CASES:
        steer = rows(rep)[(case, "steer")]
        assert steer["runs"] == 2
        assert all(r["outcome"] in ("reached", "collided", "timed_out") for r in steer["run_list"])
        # It ran the same setups as the demonstrator (same seeds, same starts).
        demo = rows(rep)[(case, "demonstrator")]
        assert [r["start"] for r in steer["run_list"]] == [r["start"] for r in demo["run_list"]]
        assert [r["goal"] for r in steer["run_list"]] == [r["goal"] for r in demo["run_list"]]
    # Two moved goals: the controller saw different runs on the two cases.
    assert rows(rep)[("in_region", "steer")]["run_list"] != rows(rep)[("goal_moved_0.5", "steer")]["run_list"]


def test_scan_matched_controllers_run_by_name(model):
    _, path = model
    names = ["paper+slam", "paper+slam+safety", "apf+slam"]
    rep = scale.evaluate(path, "task1", cases=["in_region"], runs=2, controllers=names)
    for c in rep["cases"]:
        assert [k["controller"] for k in c["controllers"]] == names
        for k in c["controllers"]:
            assert k["runs"] == 2 and all(r["error"] is None for r in k["run_list"])


def test_a_python_exception_names_the_controller(model):
    _, path = model
    with pytest.raises(errors.ControllerError, match=r"controller `broken` on case in_region.*command\(\).*ValueError: sensor fault") as info:
        scale.evaluate(path, "task1", cases=["in_region"], runs=2, controllers=["paper", Broken()])
    assert isinstance(info.value.__cause__, ValueError)


def test_bad_arguments_are_named(model):
    _, path = model
    with pytest.raises(errors.ParameterError, match="backend"):
        scale.evaluate(path, "task1", backend="spark")
    with pytest.raises(errors.ParameterError, match="not a case of the suite"):
        scale.evaluate(path, "task1", cases=["nowhere"], runs=1, controllers=["paper"])
    with pytest.raises(errors.ParameterError, match="not a built-in controller"):
        scale.evaluate(path, "task1", cases=["in_region"], runs=1, controllers=["papr"])
    with pytest.raises(errors.ParameterError, match="not a built-in controller"):
        # tpgmm-map reads the map: it is not offered on scan-matched odometry.
        scale.evaluate(path, "task1", cases=["in_region"], runs=1, controllers=["tpgmm-map+slam"])
    with pytest.raises(errors.ParameterError, match="appears twice"):
        scale.evaluate(path, "task1", cases=["in_region"], runs=1, controllers=["paper", "paper"])
    with pytest.raises(TypeError, match="reset\\(view, obs\\)"):
        scale.evaluate(path, "task1", cases=["in_region"], runs=1, controllers=[object()])
    with pytest.raises(errors.GmrnavError, match="task1|map"):
        scale.evaluate(path, "task2", cases=["in_region"], runs=1, controllers=["paper"])


def test_a_directory_named_ray_is_not_taken_for_ray(model, tmp_path, monkeypatch):
    # What `import ray` gives without Ray installed when Python runs from a
    # directory holding Ray's session directory (/tmp/ray): an empty
    # namespace package. The error must say so, not fail on ray.remote.
    import types

    fake = types.ModuleType("ray")
    fake.__path__ = [str(tmp_path / "ray")]
    monkeypatch.setitem(sys.modules, "ray", fake)
    _, path = model
    with pytest.raises(errors.ParameterError, match="found only the directory .*ray"):
        scale.evaluate(path, "task1", cases=["in_region"], runs=1, backend="ray")


def test_ray_gives_the_local_outcomes(model, ray_cluster):
    _, path = model
    ctls = ["paper", "demonstrator", Steer()]
    local = scale.evaluate(path, "task1", cases=CASES, runs=RUNS, seed=3, controllers=ctls)
    on_ray = scale.evaluate(
        path, "task1", cases=CASES, runs=RUNS, seed=3, controllers=ctls, backend="ray", batch_size=3
    )
    assert on_ray == local
    # A Python controller's exception on a worker is still gmrnav's error.
    with pytest.raises(errors.ControllerError, match="controller `broken`"):
        scale.evaluate(path, "task1", cases=["in_region"], runs=2, controllers=[Broken()], backend="ray")


def test_ray_records_the_same_demos(ray_cluster, tmp_path):
    kw = dict(seed=7, vary_goal=0.0, vary_obstacle=0.0)
    local = scale.record_demos("task1", 2, out=tmp_path / "a", **kw)
    on_ray = scale.record_demos("task1", 2, out=tmp_path / "b", backend="ray", **kw)
    assert on_ray == local
    for d in local["demos"]:
        f = d["file"]
        assert (tmp_path / "a" / "demos" / f).read_bytes() == (tmp_path / "b" / "demos" / f).read_bytes()


def test_ray_selects_as_the_local_sweep(ray_cluster):
    x = mixture_data(60)
    groups = np.repeat(np.arange(6), -(-x.shape[0] // 6))[: x.shape[0]]
    local = scale.select_n_components(x, [1, 2, 3], groups, n_folds=3, random_state=2)
    on_ray = scale.select_n_components(x, [1, 2, 3], groups, n_folds=3, random_state=2, backend="ray")
    assert on_ray[1] == local[1] == 3
    for key in ("k", "bic", "cv_loglik"):
        np.testing.assert_array_equal(on_ray[0][key], local[0][key])
    from gmrnav import select_n_components

    plain = select_n_components(x, [1, 2, 3], groups, n_folds=3, random_state=2)
    np.testing.assert_array_equal(plain[0]["cv_loglik"], local[0]["cv_loglik"])
