"""Property-based fuzzing of the public Python API (hypothesis).

Random shapes, dtypes, memory layouts (C, Fortran, strided), NaN, ±inf,
empty arrays and huge values go into every public function. The contract:
the only exceptions are `gmrnav.GmrnavError` subclasses with a message,
never `InternalError` (a Rust panic), never a crash, and never a NaN in a
result.

CI runs it deterministically (`derandomize=True`) with few examples per
function, so it takes seconds; set `GMRNAV_FUZZ_EXAMPLES` for a longer run.
"""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import gmrnav
from gmrnav import preprocess
from gmrnav.errors import GmrnavError, InternalError
from gmrnav.sim import World, read_run

FUZZ = settings(
    max_examples=int(os.environ.get("GMRNAV_FUZZ_EXAMPLES", "40")),
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    database=None,
)

# Values: ordinary, tiny, huge, signed zero, and the non-finite ones.
FLOATS = st.one_of(
    st.floats(-10.0, 10.0),
    st.sampled_from([0.0, -0.0, 1e-300, -1e-300, 1e300, -1e300, 1e154, np.finfo(float).max]),
    st.sampled_from([math.nan, math.inf, -math.inf]),
)
# Integer arguments: small ones, and sizes no memory holds or no C long fits.
HUGE_INTS = st.sampled_from([2**40, 2**63, 2**64, 2**200, -(2**63) - 1])


def ints(lo: int, hi: int):
    return st.one_of(st.integers(lo, hi), HUGE_INTS)


DTYPES = st.sampled_from(
    ["float64", "float32", "float16", "int64", "int32", "uint8", "bool", "complex128", "U2", "O"]
)


@st.composite
def arrays(draw, min_dims: int = 0, max_dims: int = 3, max_side: int = 6):
    """An array of a random dtype, shape and memory layout."""
    dtype = draw(DTYPES)
    shape = draw(hnp.array_shapes(min_dims=min_dims, max_dims=max_dims, min_side=0, max_side=max_side))
    base = draw(hnp.arrays(np.float64, shape, elements=FLOATS))
    if dtype in ("U2", "O"):
        a = base.astype(str).astype("U2") if dtype == "U2" else base.astype(object)
    else:
        with np.errstate(all="ignore"):
            a = base.astype(dtype)
    layout = draw(st.sampled_from(["C", "F", "strided", "transposed"]))
    if layout == "F":
        a = np.asfortranarray(a)
    elif layout == "strided" and a.ndim >= 1:
        # The same values every other element of a bigger buffer.
        big = np.repeat(a, 2, axis=0)
        a = big[::2]
    elif layout == "transposed":
        a = a.T
    return a


def finite_data(rows: int = 60, cols: int = 2, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.vstack([rng.normal(size=(rows // 2, cols)), rng.normal(3.0, 1.0, size=(rows - rows // 2, cols))])


def assert_no_nan(value, what: str) -> None:
    """No NaN anywhere in a result (arrays, numbers, tuples, dicts)."""
    if isinstance(value, (tuple, list)):
        for i, v in enumerate(value):
            assert_no_nan(v, f"{what}[{i}]")
    elif isinstance(value, dict):
        for k, v in value.items():
            assert_no_nan(v, f"{what}[{k!r}]")
    elif isinstance(value, np.ndarray) and value.dtype.kind == "f":
        assert not np.isnan(value).any(), f"{what} has a NaN: {value}"
    elif isinstance(value, float):
        assert not math.isnan(value), f"{what} is NaN"


def call(what: str, f, *args, **kwargs):
    """Calls f: returns its result, or None when it raised a GmrnavError
    with a message. Any other exception propagates and fails the test."""
    try:
        out = f(*args, **kwargs)
    except InternalError as e:  # a Rust panic: always a bug
        pytest.fail(f"{what}: InternalError (a panic): {e}")
    except GmrnavError as e:
        assert str(e).strip(), f"{what}: {type(e).__name__} without a message"
        return None
    return out


@pytest.fixture(scope="module")
def fitted():
    return gmrnav.GaussianMixture(2, random_state=0).fit(finite_data())


# --- fit -------------------------------------------------------------------


@FUZZ
@given(
    x=arrays(),
    k=ints(-1, 4),
    max_iter=ints(0, 20),
    cov=st.sampled_from(["full", "diag", "spherical"]),
    init=st.sampled_from(["kmeans++", "kbins", "random"]),
    reg=st.sampled_from([1e-6, 0.0, -1.0, math.nan, 1e300]),
)
def test_fit_random_arrays(x, k, max_iter, cov, init, reg):
    gm = gmrnav.GaussianMixture(
        k, covariance_type=cov, init_params=init, reg_covar=reg, max_iter=max_iter, random_state=0
    )
    out = call("fit", gm.fit, x)
    if out is not None:
        for attr in ("weights_", "means_", "covariances_", "lower_bound_"):
            assert_no_nan(getattr(gm, attr), attr)


@FUZZ
@given(
    w=arrays(max_dims=1),
    m=arrays(min_dims=2, max_dims=2, max_side=3),
    c=arrays(min_dims=2, max_dims=3, max_side=3),
    cov=st.sampled_from(["full", "diag"]),
)
def test_from_params_random_arrays(w, m, c, cov):
    gm = call("from_params", gmrnav.GaussianMixture.from_params, w, m, c, covariance_type=cov)
    if gm is not None:
        assert_no_nan(gm.means_, "means_")
        call("score_samples", gm.score_samples, m)


# --- the queries, regress, condition --------------------------------------


@FUZZ
@given(x=arrays())
def test_queries_random_arrays(fitted, x):
    for name in ("score_samples", "score", "predict_proba", "predict", "bic", "aic"):
        out = call(name, getattr(fitted, name), x)
        if out is not None:
            assert_no_nan(out, name)


@FUZZ
@given(
    x=arrays(),
    in_dims=st.one_of(st.integers(-3, 3), st.lists(st.integers(-3, 3), max_size=3)),
    return_cov=st.booleans(),
)
def test_regress_random_arrays(fitted, x, in_dims, return_cov):
    out = call("regress", fitted.regress, x, in_dims, return_cov=return_cov)
    if out is not None:
        assert_no_nan(out, "regress")


@FUZZ
@given(x=arrays(max_dims=2, max_side=3), in_dims=st.one_of(st.integers(-3, 3), st.lists(st.integers(-3, 3), max_size=3)))
def test_condition_random_arrays(fitted, x, in_dims):
    gm = call("condition", fitted.condition, in_dims, x)
    if gm is not None:
        assert_no_nan((gm.weights_, gm.means_, gm.covariances_), "condition")


@FUZZ
@given(n=ints(-2, 5), seed=st.one_of(st.none(), st.integers(-1, 2**64)))
def test_sample_random_counts(fitted, n, seed):
    out = call("sample", fitted.sample, n, seed)
    if out is not None:
        assert_no_nan(out, "sample")


# --- dtw and preprocessing -------------------------------------------------


@FUZZ
@given(a=arrays(max_dims=2), b=arrays(max_dims=2), band=st.one_of(st.none(), ints(-2, 4)))
def test_dtw_random_arrays(a, b, band):
    out = call("dtw", gmrnav.dtw, a, b, band)
    if out is not None:
        assert_no_nan(out, "dtw")


@FUZZ
@given(
    t=arrays(max_dims=2),
    x=arrays(max_dims=2),
    window=ints(-2, 7),
    order=ints(-1, 5),
    n=ints(-1, 8),
    thr=st.sampled_from([0.01, 0.0, -1.0, math.nan, math.inf]),
)
def test_preprocess_random_arrays(t, x, window, order, n, thr):
    for name, f, args in [
        ("trim_still", preprocess.trim_still, (t, x, thr)),
        ("moving_average", preprocess.moving_average, (x, window)),
        ("savitzky_golay", preprocess.savitzky_golay, (x, window, order)),
        ("unwrap", preprocess.unwrap, (x,)),
        ("resample", preprocess.resample, (t, x, n)),
    ]:
        out = call(name, f, *args)
        if out is not None and name != "trim_still":
            assert_no_nan(out, name)


@FUZZ
@given(
    t=st.lists(st.floats(0.0, 5.0), min_size=0, max_size=8).map(sorted),
    x=arrays(min_dims=1, max_dims=2),
    n=ints(0, 6),
)
def test_resample_sorted_times(t, x, n):
    # Mostly valid times: exercises the paths past the argument checks.
    out = call("resample", preprocess.resample, np.asarray(t), x, n)
    if out is not None:
        assert_no_nan(out, "resample")


# --- the world ------------------------------------------------------------


@pytest.fixture(scope="module")
def world(room_json_module):
    return World.from_json(room_json_module)


@pytest.fixture(scope="module")
def room_json_module():
    from conftest import ROOM

    return json.dumps(ROOM)


@FUZZ
@given(
    pose=st.one_of(st.none(), arrays(max_dims=2, max_side=4)),
    seed=st.integers(-1, 2**64),
    steps=st.lists(st.tuples(FLOATS, FLOATS), max_size=4),
)
def test_world_reset_and_step_random_inputs(world, pose, seed, steps):
    obs = call("reset", world.reset, pose, seed)
    if obs is None:
        # A refused pose leaves the world usable.
        obs = world.reset(None, 0)
    for v, w in steps:
        obs2 = call("step", world.step, v, w)
        if obs2 is not None:
            obs = obs2
        assert_no_nan((obs.t, obs.pose, obs.odom.pose, obs.odom.twist), "observation")
        assert not np.isnan(obs.scan.ranges).any(), "scan ranges have a NaN"


# --- read_run -------------------------------------------------------------


@pytest.fixture(scope="module")
def recording(tmp_path_factory, room_json_module):
    path = tmp_path_factory.mktemp("rec") / "run.mcap"
    w = World.from_json(room_json_module)
    w.reset(None, 0)
    w.record(os.fspath(path))
    for _ in range(5):
        w.step(0.2, 0.1)
    w.finish_recording()
    return path.read_bytes()


@FUZZ
@given(data=st.data(), mode=st.sampled_from(["random", "cut", "flip"]))
def test_read_run_random_bytes(tmp_path_factory, recording, data, mode):
    if mode == "random":
        blob = data.draw(st.binary(max_size=256))
    elif mode == "cut":
        blob = recording[: data.draw(st.integers(0, len(recording)))]
    else:
        i = data.draw(st.integers(0, len(recording) - 1))
        blob = recording[:i] + bytes([recording[i] ^ data.draw(st.integers(1, 255))]) + recording[i + 1 :]
    path = tmp_path_factory.mktemp("fuzz") / "x.mcap"
    path.write_bytes(blob)
    run = call("read_run", read_run, path)
    if run is not None:
        assert_no_nan((run.t, run.pose, run.cmd, run.odom_pose), "read_run")


# --- what the fuzzing found, and the panic boundary ----------------------


@pytest.mark.parametrize("seed", [-1, 2**64, 1.5, "0"])
def test_a_seed_out_of_range_is_a_parameter_error_not_overflow_error(room_json_module, seed, tmp_path):
    # Found by test_world_reset_and_step_random_inputs: World.reset(seed=-1)
    # raised pyo3's OverflowError; run_episode and train_policy took the same.
    world = World.from_json(room_json_module)
    with pytest.raises(gmrnav.errors.ParameterError, match=r"seed is .*\[0, 2\*\*64\)"):
        world.reset(None, seed)
    with pytest.raises(gmrnav.errors.ParameterError, match="seed is"):
        gmrnav.control.run_episode(world, gmrnav.control.Demonstrator(), 1.0, seed=seed)
    with pytest.raises(gmrnav.errors.ParameterError, match="seed is"):
        gmrnav.control.train_policy(tmp_path, tmp_path / "m.json", seed=seed)
    gm = gmrnav.GaussianMixture(1).fit(finite_data())
    with pytest.raises(gmrnav.errors.ParameterError, match="seed is"):
        gm.model_.sample(2, seed)
    # The valid extremes still work.
    world.reset(None, 0)
    world.reset(None, 2**64 - 1)


def test_a_panic_in_rust_reaches_python_as_internal_error():
    from gmrnav import _gmrnav

    with pytest.raises(InternalError, match="a bug in gmrnav.*deliberate test panic") as info:
        _gmrnav._panic_for_tests("deliberate test panic")
    # Catchable as every gmrnav error (pyo3's PanicException is not an Exception).
    assert isinstance(info.value, GmrnavError) and isinstance(info.value, RuntimeError)


@pytest.mark.parametrize(
    "call_with",
    [
        lambda n: preprocess.resample(np.linspace(0, 1, 5), np.arange(5.0), n),
        lambda n: gmrnav.GaussianMixture(1).fit(finite_data()).sample(n),
    ],
    ids=["resample", "sample"],
)
def test_an_output_no_memory_holds_is_a_parameter_error_not_an_abort(call_with):
    # Found by test_preprocess_random_arrays / test_sample_random_counts:
    # resample(n_points=2**40) and sample(2**40) aborted the interpreter
    # ("memory allocation of 8796093022208 bytes failed").
    with pytest.raises(gmrnav.errors.ParameterError, match="at most 100000000 rows"):
        call_with(2**40)


@pytest.mark.parametrize("n", [2**63, 2**64, 2**200, -(2**63) - 1])
def test_an_integer_beyond_a_c_long_is_a_parameter_error_not_overflow_error(n):
    # Found by the same tests: pyo3's i64 conversion raised OverflowError
    # for every integer argument (window, n_points, band, max_iter, ...).
    x = np.arange(9.0)
    for what, f in [
        ("moving_average", lambda: preprocess.moving_average(x, n)),
        ("savitzky_golay", lambda: preprocess.savitzky_golay(x, 5, n)),
        ("resample", lambda: preprocess.resample(x, x, n)),
    ]:
        with pytest.raises(gmrnav.errors.ParameterError, match="is "):
            f()
    # These may also succeed (a band or max_iter beyond the data is no limit).
    call("dtw", gmrnav.dtw, x, x, n)
    call("fit", gmrnav.GaussianMixture(1, max_iter=n, tol=1.0).fit, finite_data())
    call("fit", gmrnav.GaussianMixture(n).fit, finite_data())
    with pytest.raises(gmrnav.errors.ParameterError, match="must be an integer"):
        preprocess.moving_average(x, 2.5)
