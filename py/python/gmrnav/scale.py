"""Evaluation at scale: the generalisation suite, demonstrations and model
selection on this machine's cores (``backend="local"``, rayon) or on a Ray
cluster (``backend="ray"``, ``pip install "./py[ray]"``).

Same seed, same result, on either backend and whatever the batch size: a
run's setup and seed depend only on the suite's seed, its case and its index
(as in ``track --eval``), each batch runs through the same Rust code, and the
report is assembled in run order by the Rust report code.

Ray is used as it is: one Ray task per batch of runs (``batch_size`` runs;
Ray's guidance is that tasks much shorter than ~100 ms lose to their own
overhead, and one run of the suite takes ~0.1-1 s), each task asking for one
CPU and running its batch on one thread; Ray schedules them. Connect to a
cluster with ``ray.init(address=...)`` before calling; without it, Ray starts
a local one on the first call. The model and the map travel to the workers
as their text (``ray.put`` once), so workers need no shared file system; a
Python controller travels as Ray pickles it (cloudpickle): define its class
in a module the workers can import, or at the top of the driver script.
"""

from __future__ import annotations

import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _gmrnav
from ._gmrnav import RunBatch, assemble_report, controller_names, eval_batch, suite_cases
from .errors import GmrnavError, ParameterError

__all__ = [
    "evaluate",
    "record_demos",
    "select_n_components",
    "RunBatch",
    "eval_batch",
    "assemble_report",
    "DEFAULT_CONTROLLERS",
    "DEFAULT_BATCH_SIZE",
]

#: What ``track --eval`` runs by default (``--policy paper``, ``--safety both``).
DEFAULT_CONTROLLERS = ("paper", "paper+safety", "demonstrator", "demonstrator+safety")

#: Runs per Ray task by default: a task of 25 runs lasts seconds, far above
#: Ray's per-task overhead (~1 ms), and 1 000 runs still make 40 tasks.
DEFAULT_BATCH_SIZE = 25

_BACKENDS = ("local", "ray")

_PathLike = Union[str, "os.PathLike[str]"]


def _backend(backend: str) -> str:
    if backend not in _BACKENDS:
        raise ParameterError(f"backend is {backend!r}; it must be 'local' or 'ray'")
    return backend


def _ray() -> Any:
    try:
        import ray
    except ImportError as e:  # pragma: no cover - depends on the install
        raise ParameterError(
            'backend="ray" needs Ray: pip install "gmrnav[ray]" (or pip install ray)'
        ) from e
    if not hasattr(ray, "remote"):
        # Without Ray installed, a directory named `ray` on sys.path (Ray's
        # own /tmp/ray session directory, when Python runs from /tmp)
        # imports as an empty namespace package.
        where = ", ".join(getattr(ray, "__path__", [])) or "?"
        raise ParameterError(
            f'backend="ray" needs Ray, but "import ray" found only the directory {where}: '
            'pip install "gmrnav[ray]" (or pip install ray), or run from another directory'
        )
    return ray


def _map_json(map: _PathLike) -> str:
    """The JSON text of ``map``: a map file, else a built-in map's name."""
    from .sim import World

    path = os.fspath(map)
    if os.path.isfile(path):
        return World.load(path).map_json
    return World.from_map(path).map_json


def _read(path: _PathLike, what: str) -> str:
    try:
        with open(os.fspath(path), encoding="utf-8") as f:
            return f.read()
    except OSError as e:
        raise _gmrnav_file_error(f"{what} {os.fspath(path)!r} cannot be read ({e})") from e


def _gmrnav_file_error(msg: str) -> GmrnavError:
    from .errors import FileError

    return FileError(msg)


def _batches(runs: int, batch_size: int) -> List[Tuple[int, int]]:
    return [(i, min(i + batch_size, runs)) for i in range(0, runs, batch_size)]


def _unwrap_ray_error(e: BaseException) -> BaseException:
    """The gmrnav error a Ray task raised, when it was one (Ray wraps it)."""
    cause = getattr(e, "cause", None)
    if isinstance(cause, GmrnavError):
        return cause
    return e


def evaluate(
    model: _PathLike,
    map: _PathLike,
    *,
    cases: Optional[Sequence[str]] = None,
    runs: int = 200,
    seed: int = 0,
    controllers: Optional[Sequence[Any]] = None,
    noise: bool = True,
    max_time: float = 60.0,
    backend: str = "local",
    batch_size: int = DEFAULT_BATCH_SIZE,
) -> Dict[str, Any]:
    """Runs the generalisation suite and returns its report: the dictionary
    ``track --eval --no-record`` writes to ``report.json`` for the same
    ``model``, ``map``, ``runs`` (``--n``), ``seed``, ``noise`` and
    ``max_time``, with the same rows, bit for bit; its ``tracking`` list is
    empty (the tracking experiment is one run of ``track``, not a sweep).

    ``cases``: case names (default: every case, ``eval`` is then True).
    ``controllers``: built-in names as ``track`` reports them (``"paper"``,
    ``"state"``, ``"tpgmm"``, ``"tpgmm-map"``, ``"dwa"``, ``"apf"``,
    ``"demonstrator"``, each also with ``"+safety"``; ``"paper"``,
    ``"state"``, ``"tpgmm"``, ``"dwa"`` and ``"apf"`` also on scan-matched odometry, ``"+slam"``
    before any ``"+safety"``, e.g. ``"state+slam+safety"``; default
    :data:`DEFAULT_CONTROLLERS`) and Python controllers (objects with
    ``reset(view, obs)`` and ``command(obs) -> (v, omega)``, copied per run;
    reported under their ``name`` attribute, else their class name),
    reported in this order. An exception in a Python controller is raised
    as :class:`gmrnav.errors.ControllerError` naming the controller, the
    case and the batch's runs.

    ``backend="local"``: one batch per case and controller, all runs on
    rayon with the GIL released. ``backend="ray"``: one Ray task per
    ``batch_size`` runs (module docstring).
    """
    backend = _backend(backend)
    if isinstance(runs, bool) or not isinstance(runs, (int, np.integer)) or runs < 1:
        raise ParameterError(f"runs is {runs!r}; it must be an integer >= 1")
    if isinstance(batch_size, bool) or not isinstance(batch_size, (int, np.integer)) or batch_size < 1:
        raise ParameterError(f"batch_size is {batch_size!r}; it must be an integer >= 1")
    runs, batch_size = int(runs), int(batch_size)
    case_list = list(suite_cases() if cases is None else cases)
    if not case_list:
        raise ParameterError("cases is empty; give at least one case name, or None for all")
    ctls = list(DEFAULT_CONTROLLERS if controllers is None else controllers)
    if not ctls:
        raise ParameterError("controllers is empty; give at least one controller, or None for the defaults")
    names = controller_names(ctls)
    model_json = _read(model, "model")
    map_json = _map_json(map)
    common = dict(runs=runs, seed=seed, noise=noise, max_time=max_time)
    if backend == "local":
        batches = [
            eval_batch(model_json, map_json, case, ctl, 0, runs, **common)
            for case in case_list
            for ctl in ctls
        ]
    else:
        ray = _ray()
        task = ray.remote(num_cpus=1)(_ray_eval_batch)
        model_ref, map_ref = ray.put(model_json), ray.put(map_json)
        refs = [
            task.remote(model_ref, map_ref, case, ctl, i0, i1, common)
            for case in case_list
            for ctl in ctls
            for (i0, i1) in _batches(runs, batch_size)
        ]
        try:
            batches = ray.get(refs)
        except ray.exceptions.RayTaskError as e:
            for r in refs:
                ray.cancel(r)
            raise _unwrap_ray_error(e) from None
    return assemble_report(
        map_json,
        batches,
        cases=case_list,
        controllers=names,
        model=os.fspath(model),
        **common,
    )


def _ray_eval_batch(
    model_json: str, map_json: str, case: str, ctl: Any, i0: int, i1: int, common: Dict[str, Any]
) -> RunBatch:
    """One Ray task: one batch on the one CPU Ray gave it."""
    return eval_batch(model_json, map_json, case, ctl, i0, i1, num_threads=1, **common)


def record_demos(
    map: _PathLike,
    n: int,
    *,
    seed: int = 0,
    out: _PathLike,
    backend: str = "local",
    **options: Any,
) -> Dict[str, Any]:
    """Records ``n`` demonstrations of the demonstrator on ``map`` into
    ``out/demos`` exactly as ``demo --map MAP --n N --seed SEED --out OUT``
    does (the same seeds give the same files and index), and returns
    ``demos/index.json`` as a dictionary. ``options``: ``max_time``,
    ``max_failures``, ``sensor_noise``, ``odom_slip``, ``vary_goal``,
    ``vary_obstacle`` (``demo``'s defaults).

    ``backend="ray"`` runs the job as one Ray task, on a node that can
    write ``out``: the demo job is a sequential loop (a failed attempt
    moves every later demonstration to the next seed), and ``n`` is small.
    """
    backend = _backend(backend)
    kwargs = dict(seed=seed, **options)
    if backend == "local":
        return _gmrnav.record_demos(os.fspath(map), os.fspath(out), n, **kwargs)
    ray = _ray()
    task = ray.remote(num_cpus=1)(_ray_record_demos)
    try:
        return ray.get(task.remote(os.fspath(map), os.path.abspath(os.fspath(out)), n, kwargs))
    except ray.exceptions.RayTaskError as e:
        raise _unwrap_ray_error(e) from None


def _ray_record_demos(map: str, out: str, n: int, kwargs: Dict[str, Any]) -> Dict[str, Any]:
    """The demo job as one Ray task."""
    return _gmrnav.record_demos(map, out, n, **kwargs)


def select_n_components(
    X: Any,
    ks: Any,
    groups: Any,
    n_folds: int = 5,
    random_state: Optional[int] = 0,
    *,
    covariance_type: str = "full",
    tol: float = 1e-3,
    reg_covar: float = 1e-6,
    max_iter: int = 100,
    n_init: int = 1,
    init_params: str = "kmeans++",
    kbins_column: int = 0,
    backend: str = "local",
) -> Tuple[Dict[str, np.ndarray], int]:
    """:func:`gmrnav.select_n_components` (the same arguments and result,
    bit for bit). ``backend="ray"`` runs each candidate k's fit on all of X
    (its BIC) and each of its ``n_folds`` cross-validation fits (the fold's
    held-out log-likelihood) as its own Ray task, ``len(ks) * (n_folds + 1)``
    tasks, and adds the folds up in order in Rust, as the local sweep does.
    """
    from .mixture import _selection_args

    backend = _backend(backend)
    args = _selection_args(
        X,
        ks,
        groups,
        n_folds,
        random_state,
        covariance_type,
        tol,
        reg_covar,
        max_iter,
        n_init,
        init_params,
        kbins_column,
    )
    if backend == "local":
        return _gmrnav.select_n_components(*args)
    ray = _ray()
    x = np.ascontiguousarray(np.asarray(args[0], dtype=np.float64))
    if x.ndim != 2:
        # The local sweep's own message, before any task is sent.
        return _gmrnav.select_n_components(*args)
    ks_list, folds = args[2], args[3]
    task = ray.remote(num_cpus=1)(_ray_selection_task)
    # One copy of X in the object store; a top-level ObjectRef argument
    # reaches the task as its value.
    packed = ray.put((x, *args[1:]))
    refs = [task.remote(packed, k, f) for k in ks_list for f in [None, *range(folds)]]
    try:
        values = ray.get(refs)
    except ray.exceptions.RayTaskError as e:
        raise _unwrap_ray_error(e) from None
    return _gmrnav.combine_selection(ks_list, folds, x.shape[0], values)


def _ray_selection_task(packed: Tuple[Any, ...], k: int, fold: Optional[int]) -> float:
    """One Ray task of the sweep: k's fit on all data (fold None) or one fold."""
    return _gmrnav.selection_task(*packed, k, fold)
