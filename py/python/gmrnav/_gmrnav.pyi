"""Type stubs of the extension module `gmrnav._gmrnav` (Rust, pyo3).

`mypy.stubtest` (in `.ci/run`) checks them against the built extension. As
there: pyo3 classes cannot be subclassed (`@final`) except `Controller`,
each has its own instance layout (`@disjoint_base`, PEP 800; a final class
needs no mark), and constructors are `__new__` (pyo3's `#[new]`)."""

import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union, final

import numpy as np
import numpy.typing as npt
from typing_extensions import disjoint_base

__all__ = [
    "Mixture",
    "fit",
    "select_n_components",
    "dtw",
    "trim_still_range",
    "moving_average",
    "savitzky_golay",
    "unwrap",
    "resample",
    "World",
    "Observation",
    "Odometry",
    "LaserScan",
    "read_run",
    "Controller",
    "Demonstrator",
    "TrackingPolicy",
    "run_episode",
    "train_policy",
    "SensorView",
    "EnvState",
    "VecEnvState",
    "RunBatch",
    "eval_batch",
    "assemble_report",
    "controller_names",
    "suite_cases",
    "record_demos",
    "selection_task",
    "combine_selection",
    "_panic_for_tests",
]

_Path = Union[str, "os.PathLike[str]"]
_Array = npt.ArrayLike
_F64 = npt.NDArray[np.float64]
_I64 = npt.NDArray[np.int64]

@final
class Mixture:
    """A fitted Gaussian mixture (gmm-core's GaussianMixture)."""

    @staticmethod
    def from_params(
        weights: _Array, means: _Array, covariances: _Array, covariance_type: str = "full"
    ) -> "Mixture": ...
    @property
    def weights(self) -> _F64: ...
    @property
    def means(self) -> _F64: ...
    @property
    def covariances(self) -> _F64: ...
    @property
    def full_covariances(self) -> _F64: ...
    @property
    def covariance_type(self) -> str: ...
    @property
    def n_components(self) -> int: ...
    @property
    def n_features(self) -> int: ...
    @property
    def n_parameters(self) -> int: ...
    def score_samples(self, x: _Array) -> _F64: ...
    def score(self, x: _Array) -> float: ...
    def predict_proba(self, x: _Array) -> _F64: ...
    def predict(self, x: _Array) -> _I64: ...
    def sample(self, n: int, seed: int) -> Tuple[_F64, _I64]: ...
    def bic(self, x: _Array) -> float: ...
    def aic(self, x: _Array) -> float: ...
    def regress(
        self,
        x_in: _Array,
        in_dims: Union[int, Sequence[int]],
        out_dims: Optional[Union[int, Sequence[int]]] = None,
        return_cov: bool = True,
    ) -> Tuple[_F64, Optional[_F64]]: ...
    def condition(self, in_dims: Union[int, Sequence[int]], x: _Array) -> "Mixture": ...
    def save(self, path: _Path, metadata: Optional[str] = None) -> None: ...
    @staticmethod
    def load(path: _Path) -> Tuple["Mixture", str]: ...
    def to_json(self) -> str: ...

def fit(
    x: _Array,
    n_components: int,
    covariance_type: str,
    tol: float,
    reg_covar: float,
    max_iter: int,
    n_init: int,
    init_params: str,
    kbins_column: int,
    weights_init: Optional[_Array],
    means_init: Optional[_Array],
    covariances_init: Optional[_Array],
    seed: int,
) -> Tuple[Mixture, bool, int, _F64, float]: ...
def select_n_components(
    x: _Array,
    groups: List[int],
    ks: List[int],
    n_folds: int,
    covariance_type: str,
    tol: float,
    reg_covar: float,
    max_iter: int,
    n_init: int,
    init_params: str,
    kbins_column: int,
    seed: int,
) -> Tuple[Dict[str, np.ndarray], int]: ...
def dtw(
    a: _Array, b: _Array, band: Optional[int] = None
) -> Tuple[float, _I64, Union[Optional[float], List[Optional[float]]]]:
    """DTW: (distance, path (L, 2), correlation). 1-D series use |a - b| and
    give one correlation (None when undefined); (n, d) series use the
    Euclidean distance and give one correlation per column."""
    ...
def trim_still_range(t: _Array, positions: _Array, speed_threshold: float = 0.01) -> Tuple[int, int]: ...
def moving_average(x: _Array, window: int) -> _F64: ...
def savitzky_golay(x: _Array, window: int, polyorder: int) -> _F64: ...
def unwrap(x: _Array) -> _F64: ...
def resample(t: _Array, values: _Array, n_points: int = 200) -> Tuple[_F64, _F64]: ...

@final
class Odometry:
    @property
    def pose(self) -> _F64: ...
    @property
    def twist(self) -> _F64: ...

@final
class LaserScan:
    @property
    def stamp(self) -> float: ...
    @property
    def angle_min(self) -> float: ...
    @property
    def angle_max(self) -> float: ...
    @property
    def angle_increment(self) -> float: ...
    @property
    def range_min(self) -> float: ...
    @property
    def range_max(self) -> float: ...
    @property
    def ranges(self) -> _F64: ...
    @property
    def angles(self) -> _F64: ...
    def __len__(self) -> int: ...

@final
class Observation:
    @property
    def t(self) -> float: ...
    @property
    def pose(self) -> _F64: ...
    @property
    def odom(self) -> Odometry: ...
    @property
    def scan(self) -> LaserScan: ...
    @property
    def closest_point(self) -> Optional[_F64]: ...
    @property
    def collided(self) -> bool: ...
    @property
    def contact_count(self) -> int: ...

@final
class World:
    """A simulated world with one TurtleBot (sim2d)."""

    @staticmethod
    def from_map(
        name: str,
        *,
        sensor: str = "kinect",
        control_hz: float = 20.0,
        physics_hz: float = 100.0,
        odom_slip: float = 0.0,
        scan_noise: bool = False,
    ) -> "World": ...
    @staticmethod
    def load(
        path: _Path,
        *,
        sensor: str = "kinect",
        control_hz: float = 20.0,
        physics_hz: float = 100.0,
        odom_slip: float = 0.0,
        scan_noise: bool = False,
    ) -> "World": ...
    @staticmethod
    def from_json(
        text: str,
        *,
        sensor: str = "kinect",
        control_hz: float = 20.0,
        physics_hz: float = 100.0,
        odom_slip: float = 0.0,
        scan_noise: bool = False,
    ) -> "World": ...
    def reset(self, pose: Optional[_Array] = None, seed: int = 0) -> Observation: ...
    def step(self, v: float, omega: float) -> Observation: ...
    def record(self, path: _Path) -> None: ...
    def finish_recording(self) -> "os.PathLike[str]": ...
    @property
    def recording(self) -> bool: ...
    @property
    def time(self) -> float: ...
    @property
    def pose(self) -> _F64: ...
    @property
    def observation(self) -> Observation: ...
    @property
    def contact_count(self) -> int: ...
    @property
    def map_name(self) -> str: ...
    @property
    def goal(self) -> _F64: ...
    @property
    def size(self) -> _F64: ...
    @property
    def map_json(self) -> str: ...
    @property
    def robot_radius(self) -> float: ...
    def distance_to_obstacles(self, point: _Array) -> float: ...

def read_run(path: _Path) -> Dict[str, Any]: ...

@disjoint_base
class Controller:
    @property
    def name(self) -> str: ...

@final
class Demonstrator(Controller):
    def __new__(cls, world_map: Optional[World] = None) -> "Demonstrator": ...

def run_episode(
    world: World,
    controller: Any,
    max_time: float = 60.0,
    *,
    start: Optional[_Array] = None,
    seed: int = 0,
    goal_tolerance: float = 0.10,
    stop_speed: float = 0.02,
) -> Dict[str, Any]: ...

@final
class TrackingPolicy(Controller):
    def __new__(
        cls, model: _Path, goal: Optional[_Array] = None, world: Optional[World] = None
    ) -> "TrackingPolicy": ...
    @property
    def map_name(self) -> str: ...
    @property
    def goal(self) -> _F64: ...
    @property
    def mean_duration(self) -> float: ...

def train_policy(
    runs_dir: _Path,
    path: _Path,
    *,
    k: Optional[int] = None,
    ks: Optional[Sequence[int]] = None,
    n_folds: int = 5,
    seed: int = 0,
) -> Dict[str, Dict[str, Any]]: ...

@final
class SensorView:
    """What a Python controller is given at reset: clock, odometry, scan, goal, robot spec."""

    @property
    def t(self) -> float: ...
    @property
    def odom(self) -> Odometry: ...
    @property
    def scan(self) -> LaserScan: ...
    @property
    def goal(self) -> _F64: ...
    @property
    def control_dt(self) -> float: ...
    @property
    def radius(self) -> float: ...
    @property
    def max_v(self) -> float: ...
    @property
    def max_omega(self) -> float: ...
    @property
    def max_accel(self) -> float: ...
    @property
    def max_alpha(self) -> float: ...
    @property
    def mount_offset(self) -> float: ...

_Obs = Dict[str, npt.NDArray[np.float32]]

@final
class EnvState:
    """The Rust side of one gmrnav.gym environment."""

    def __new__(
        cls,
        world: World,
        *,
        reward_progress: float = 1.0,
        reward_collision: float = ...,  # -10.0 (pyo3 shows no negative default)
        reward_goal: float = 10.0,
        reward_time: float = 0.1,
        terminate_on_collision: bool = True,
        max_time: float = 60.0,
        goal_tolerance: float = 0.10,
        stop_speed: float = 0.02,
        record_dir: Optional[_Path] = None,
    ) -> "EnvState": ...
    def reset(self, seed: Optional[int] = None, start: Optional[_Array] = None) -> _Obs: ...
    def step(self, v: float, omega: float) -> Tuple[_Obs, float, bool, bool]: ...
    def info(self) -> Dict[str, Any]: ...
    def render(self, scale: float = 64.0) -> npt.NDArray[np.uint8]: ...
    def controller_reset(self, controller: Any) -> None: ...
    def controller_command(self, controller: Any) -> Tuple[float, float]: ...
    def close(self) -> None: ...
    @property
    def n_beams(self) -> int: ...
    @property
    def limits(self) -> Tuple[float, float]: ...
    @property
    def range_max(self) -> float: ...
    @property
    def control_hz(self) -> float: ...

_Flags = npt.NDArray[np.bool_]

@final
class VecEnvState:
    """N gmrnav.gym environments stepped in parallel in Rust."""

    def __new__(
        cls,
        world: World,
        num_envs: int,
        *,
        num_threads: Optional[int] = None,
        reward_progress: float = 1.0,
        reward_collision: float = ...,  # -10.0 (pyo3 shows no negative default)
        reward_goal: float = 10.0,
        reward_time: float = 0.1,
        terminate_on_collision: bool = True,
        max_time: float = 60.0,
        goal_tolerance: float = 0.10,
        stop_speed: float = 0.02,
    ) -> "VecEnvState": ...
    def reset(self, seeds: Optional[Sequence[Optional[int]]] = None) -> _Obs: ...
    def step(
        self, actions: _Array
    ) -> Tuple[_Obs, _F64, _Flags, _Flags, _Flags, _Flags]: ...
    def __len__(self) -> int: ...
    @property
    def num_threads(self) -> int: ...
@final
class RunBatch:
    """Report entries of runs [start, end) of one case by one controller (gmrnav.scale)."""

    @property
    def case(self) -> str: ...
    @property
    def controller(self) -> str: ...
    @property
    def start(self) -> int: ...
    @property
    def end(self) -> int: ...
    @property
    def runs(self) -> List[Dict[str, Any]]: ...
    def __len__(self) -> int: ...
    def __reduce__(self) -> Tuple[Any, Tuple[str]]: ...
    @classmethod
    def _from_json(cls, text: str) -> "RunBatch": ...

def eval_batch(
    model_json: str,
    map_json: str,
    case: str,
    controller: Any,
    start: int,
    end: int,
    *,
    runs: int,
    seed: int = 0,
    noise: bool = True,
    max_time: float = 60.0,
    num_threads: Optional[int] = None,
) -> RunBatch: ...
def assemble_report(
    map_json: str,
    batches: Sequence[RunBatch],
    *,
    cases: Sequence[str],
    controllers: Sequence[str],
    runs: int,
    seed: int = 0,
    noise: bool = True,
    max_time: float = 60.0,
    model: str = "",
) -> Dict[str, Any]: ...
def controller_names(controllers: Sequence[Any]) -> List[str]: ...
def suite_cases() -> List[str]: ...
def record_demos(
    map: str,
    out: _Path,
    n: int,
    *,
    seed: int = 0,
    max_time: float = 60.0,
    max_failures: int = 20,
    sensor_noise: bool = False,
    odom_slip: float = 0.0,
    vary_goal: Optional[float] = None,
    vary_obstacle: Optional[float] = None,
) -> Dict[str, Any]: ...
def selection_task(
    x: _Array,
    groups: List[int],
    ks: List[int],
    n_folds: int,
    covariance_type: str,
    tol: float,
    reg_covar: float,
    max_iter: int,
    n_init: int,
    init_params: str,
    kbins_column: int,
    seed: int,
    k: int,
    fold: Optional[int] = None,
) -> float: ...
def combine_selection(
    ks: List[int], n_folds: int, n_rows: int, values: Sequence[float]
) -> Tuple[Dict[str, np.ndarray], int]: ...
def _panic_for_tests(message: str) -> None:
    """Test-only, not part of the API: panics inside Rust with `message`; the
    panic is caught at the boundary and raised as `gmrnav.errors.InternalError`
    (the test suite checks that a real panic reaches Python that way)."""
    ...
