"""Every bad input raises the documented exception with a message that
names the argument; accepted dtypes convert."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import mixture_data, random_params

import gmrnav
from gmrnav import errors
from gmrnav.control import Demonstrator, run_episode
from gmrnav.sim import World, read_run

X = mixture_data(n_per=40)


def fitted():
    return gmrnav.GaussianMixture(2, random_state=0).fit(X)


def test_exception_tree():
    assert issubclass(errors.InvalidInputError, ValueError)
    assert issubclass(errors.DTypeError, TypeError) and issubclass(errors.DTypeError, ValueError)
    assert issubclass(errors.FileError, OSError)
    for name in errors.__all__:
        assert issubclass(getattr(errors, name), gmrnav.GmrnavError)


@pytest.mark.parametrize(
    "bad, exc, words",
    [
        (X[:, 0], errors.ShapeError, ["X must be a 2-D array", "1-D", "reshape"]),
        (X[None], errors.ShapeError, ["X must be a 2-D array", "3-D"]),
        (np.zeros((0, 3)), errors.ShapeError, ["X has shape (0, 3)"]),
        (np.array([["a", "b"], ["c", "d"]]), errors.DTypeError, ["X has dtype <U1", "real numbers"]),
        (np.ones((4, 2), dtype=complex), errors.DTypeError, ["X has dtype complex128"]),
        ([[1.0, 2.0], [3.0]], errors.ShapeError, ["X is not an array of numbers"]),
        ("text", errors.DTypeError, ["X has dtype"]),
        (np.ones((4, 2), dtype=bool), errors.DTypeError, ["X has dtype bool"]),
        (np.array([[1, None]], dtype=object), errors.DTypeError, ["X has dtype object"]),
    ],
)
def test_fit_refuses_bad_arrays(bad, exc, words):
    with pytest.raises(exc) as e:
        gmrnav.GaussianMixture(1).fit(bad)
    assert isinstance(e.value, ValueError)
    for w in words:
        assert w in str(e.value)


def test_nan_is_located():
    Xn = X.copy()
    Xn[5, 1] = np.nan
    with pytest.raises(errors.NonFiniteError, match=r"X contains NaN at row 5, column 1"):
        gmrnav.GaussianMixture(2).fit(Xn)
    with pytest.raises(errors.NonFiniteError, match=r"X contains inf at row 0, column 0"):
        fitted().score_samples([[np.inf, 0.0, 0.0]])


@pytest.mark.parametrize(
    "kwargs, exc, match",
    [
        ({"n_components": 0}, errors.ParameterError, "n_components is 0"),
        ({"n_components": 2.5}, errors.ParameterError, "n_components must be an integer"),
        ({"tol": -1.0}, errors.ParameterError, "tol"),
        ({"reg_covar": float("nan")}, errors.ParameterError, "reg_covar"),
        ({"max_iter": 0}, errors.ParameterError, "max_iter is 0"),
        ({"n_init": -2}, errors.ParameterError, "n_init is -2"),
        ({"covariance_type": "spherical"}, errors.ParameterError, 'covariance_type is "spherical"'),
        ({"init_params": "magic"}, errors.ParameterError, 'init_params is "magic"'),
        ({"kbins_column": 7, "init_params": "kbins"}, errors.GmrnavError, "column"),
        ({"random_state": np.random.RandomState(0)}, errors.ParameterError, "random_state"),
        ({"random_state": -1}, errors.ParameterError, "random_state is -1"),
        ({"n_components": 10_000}, errors.ShapeError, "fewer than n_components = 10000"),
        ({"means_init": np.zeros((3, 3))}, errors.ShapeError, r"means_init must have shape \(2, 3\)"),
        ({"weights_init": [1.0]}, errors.ShapeError, r"weights_init must have shape \(2,\)"),
    ],
)
def test_bad_parameters(kwargs, exc, match):
    with pytest.raises(exc, match=match) as e:
        gmrnav.GaussianMixture(**{"n_components": 2, **kwargs}).fit(X)
    assert isinstance(e.value, ValueError)


def test_init_shapes_are_checked():
    w, m, c = random_params(np.random.default_rng(0), 2, 3)
    with pytest.raises(errors.ShapeError, match=r"covariances_init must have shape \(2, 3, 3\)"):
        gmrnav.GaussianMixture(2, weights_init=w, means_init=m, covariances_init=c[:, :2]).fit(X)
    with pytest.raises(errors.ShapeError, match=r"weights_init must have shape \(2,\)"):
        gmrnav.GaussianMixture(2, weights_init=w[:1], means_init=m, covariances_init=c).fit(X)
    with pytest.raises(errors.ShapeError, match="n_components is 3"):
        gmrnav.GaussianMixture(3, weights_init=w, means_init=m, covariances_init=c).fit(X)


def test_from_params_validation():
    w, m, c = random_params(np.random.default_rng(1), 2, 2)
    with pytest.raises(errors.ParameterError, match="weights sum to"):
        gmrnav.GaussianMixture.from_params(w * 2, m, c)
    bad = c.copy()
    bad[1] = [[1.0, 2.0], [2.0, 1.0]]
    with pytest.raises(errors.GmrnavError, match="positive definite") as e:
        gmrnav.GaussianMixture.from_params(w, m, bad)
    assert isinstance(e.value, ValueError)
    with pytest.raises(errors.ParameterError, match="covariance_type"):
        gmrnav.GaussianMixture.from_params(w, m, c, covariance_type="tied")


def test_unfitted_and_wrong_width():
    with pytest.raises(errors.NotFittedError, match="not fitted yet"):
        gmrnav.GaussianMixture(2).predict(X)
    gm = fitted()
    with pytest.raises(errors.ShapeError, match="X has 2 features, but GaussianMixture is expecting 3 features as input"):
        gm.predict(X[:, :2])
    with pytest.raises(errors.ParameterError, match="n_samples is 0"):
        gm.sample(0)


def test_accepted_dtypes_and_layouts_give_the_same_result():
    gm = fitted()
    ref = gm.score_samples(X)
    np.testing.assert_array_equal(gm.score_samples(np.asfortranarray(X)), ref)
    np.testing.assert_array_equal(gm.score_samples(X.tolist()), ref)
    Xi = np.round(X).astype(np.int32)
    np.testing.assert_array_equal(gm.score_samples(Xi), gm.score_samples(Xi.astype(float)))
    x32 = X.astype(np.float32)
    np.testing.assert_array_equal(gm.score_samples(x32), gm.score_samples(x32.astype(np.float64)))
    np.testing.assert_array_equal(gm.score_samples(X[::2]), gm.score_samples(X[::2].copy()))


def test_regress_and_condition_errors():
    gm = fitted()
    with pytest.raises(errors.ShapeError, match=r"in_dims contains 3; indices must be in 0..3"):
        gm.regress(X[:, :1], [3])
    with pytest.raises(errors.ShapeError, match="in_dims covers all 3 features"):
        gm.regress(X, [0, 1, 2])
    with pytest.raises(errors.ShapeError, match="feature 1 is in both in_dims and out_dims"):
        gm.regress(X[:, :1], [1], [1, 2])
    with pytest.raises(errors.ShapeError, match=r"X_in must have shape \(n, 1\)"):
        gm.regress(X[:, :2], [0])
    with pytest.raises(errors.DTypeError, match="in_dims must be an integer"):
        gm.regress(X[:, :1], [0.5])
    with pytest.raises(errors.ShapeError, match="in_dims repeats index 0"):
        gm.regress(X[:, :2], [0, 0])
    with pytest.raises(errors.NonFiniteError, match="X_in contains NaN"):
        gm.regress([[np.nan]], [0])
    with pytest.raises(errors.ShapeError, match=r"x must have shape \(1,\)"):
        gm.condition([0], [1.0, 2.0])


def test_selection_and_dtw_errors():
    groups = np.repeat(np.arange(4), len(X) // 4 + 1)[: len(X)]
    with pytest.raises(errors.ShapeError, match="groups"):
        gmrnav.select_n_components(X, [1, 2], groups[:-1], n_folds=2)
    with pytest.raises(errors.ParameterError, match="n_folds is 1"):
        gmrnav.select_n_components(X, [1, 2], groups, n_folds=1)
    with pytest.raises(errors.ParameterError, match="ks"):
        gmrnav.select_n_components(X, [0], groups, n_folds=2)
    with pytest.raises(errors.ShapeError, match="a must be a non-empty"):
        gmrnav.dtw([], [1.0])
    with pytest.raises(errors.ParameterError, match="band is -1"):
        gmrnav.dtw([1.0], [1.0], band=-1)
    with pytest.raises(errors.GmrnavError, match="band"):
        gmrnav.dtw(np.zeros(3), np.zeros(10), band=1)


def test_model_file_errors(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "something-else"}')
    with pytest.raises(errors.ModelFileError, match="bad.json"):
        gmrnav.GaussianMixture.load(bad)
    with pytest.raises(errors.ModelFileError, match="cannot read"):
        gmrnav.GaussianMixture.load(tmp_path / "missing.json")
    with pytest.raises(errors.ParameterError, match="metadata is not JSON-serialisable"):
        fitted().save(tmp_path / "m.json", metadata={"x": object()})


def test_simulator_errors(tmp_path, room_json):
    with pytest.raises(errors.ParameterError, match="no built-in map `task9`"):
        World.from_map("task9")
    with pytest.raises(errors.FileError, match="nowhere.json") as e:
        World.load(tmp_path / "nowhere.json")
    assert isinstance(e.value, OSError)
    broken = tmp_path / "broken.json"
    broken.write_text('{"name": "x", "size": [-1, 2]}')
    with pytest.raises(errors.MapError, match="broken.json") as e:
        World.load(broken)
    assert isinstance(e.value, ValueError)
    with pytest.raises(errors.ParameterError, match='sensor is "sonar"'):
        World.from_json(room_json, sensor="sonar")
    with pytest.raises(errors.ParameterError, match="control_hz"):
        World.from_json(room_json, control_hz=33.0)
    world = World.from_json(room_json)
    with pytest.raises(errors.ShapeError, match=r"pose must have shape \(3,\)"):
        world.reset(pose=[1.0, 2.0])
    with pytest.raises(errors.NonFiniteError, match="pose contains NaN"):
        world.reset(pose=[1.0, np.nan, 0.0])
    world.reset(pose=[1.0, 2.0, 0.0])
    with pytest.raises(errors.GmrnavError, match="v|command") as e:
        world.step(float("nan"), 0.0)
    assert isinstance(e.value, ValueError)
    with pytest.raises(errors.RecordingError, match="not recording"):
        world.finish_recording()
    world.record(tmp_path / "a.mcap")
    with pytest.raises(errors.RecordingError, match="already recording"):
        world.record(tmp_path / "b.mcap")
    world.finish_recording()
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not an mcap file")
    with pytest.raises(errors.RecordingError, match="junk.mcap"):
        read_run(junk)


def test_episode_errors():
    world = World.from_map("task1")
    demo = Demonstrator(world)
    with pytest.raises(errors.ParameterError, match="max_time_s"):
        run_episode(world, demo, -1.0)
    with pytest.raises(errors.PlanningError, match="start"):
        run_episode(world, demo, 5.0, start=[3.3, 3.0, 0.0])
    with pytest.raises(TypeError):
        run_episode(world, "not a controller", 5.0)
