"""Gymnasium environments of the gmrnav simulator (``pip install "./py[gym]"``).

Importing this module registers

- ``gmrnav/Task1-v0`` and ``gmrnav/Task2-v0``: the paper's two maps;
- ``gmrnav/Map-v0``: any map, ``gymnasium.make("gmrnav/Map-v0", map=...)``
  with a built-in name (``"task1"``, ``"task2"``, ``"corridor"``) or the path
  of a map file (JSON).

Each id makes a :class:`NavEnv`; ``gymnasium.make_vec(id, num_envs=N,
vectorization_mode="vector_entry_point")`` makes a :class:`VectorEnv`, N
worlds stepped in Rust in parallel.

Spaces
------
- **action** ``Box(2,)`` float32: ``[v, omega]`` (m/s, rad/s) within the
  robot's limits ``[-max_v, max_v] x [-max_omega, max_omega]`` (0.7 m/s and
  pi rad/s for the TurtleBot 2); the world also rate-limits the command by
  the robot's accelerations.
- **observation** ``Dict`` of float32 arrays, all measured by the robot
  (never the simulator's ground truth):

  - ``scan`` (n_beams,): the depth scan's ranges (m), beam i at
    ``angle_min + i * angle_increment``, 0 = forward, counter-clockwise
    (640 beams over 57 deg for the default Kinect, 360 over 360 deg for
    ``sensor="lidar360"``). A beam without a return within range reads
    ``range_max`` (4.0 m for the Kinect) instead of +inf; a beam blocked closer
    than ``range_min`` reads 0 instead of -inf. Bounds ``[0, range_max]``.
  - ``odom_pose`` (3,): the wheel odometry's (x, y, theta) in the odometry
    frame (the world frame at reset).
  - ``odom_twist`` (2,): the measured (v, omega).
  - ``goal`` (2,): the goal in the body frame of the odometry pose (x ahead,
    y to the left).

Reward and episode end
----------------------
Per step, with d the distance of the robot's centre to the goal:
``reward_progress * (d_before - d_after) - reward_time * dt``, plus
``reward_collision`` on a step with a contact and ``reward_goal`` on the
step that reaches the goal (defaults 1 per m, -10, +10 and 0.1 per s;
dt = 1 / control_hz). The goal is reached when the centre is within
``goal_tolerance`` (0.10 m) and the measured speed is at most ``stop_speed``
(0.02 m/s), as in ``run_episode``. ``terminated`` on reaching the goal, or on
a contact when ``terminate_on_collision`` (default True); ``truncated`` at
``max_time`` (60 s) otherwise. ``info``: ``t``, ground-truth ``pose``,
``collided``, ``contact_count``, ``goal_distance``, ``reached``,
``episode_seed``.

Seeds
-----
``reset(seed=s)`` plays the episode ``World.reset(seed=s)`` does: the start
drawn from the map's start region with ``s`` and the world (sensor and
odometry noise) seeded with ``s``. ``options={"start": (x, y, theta)}``
starts there instead. Later resets without a seed play the next episodes of
that stream; the same seed gives the same episodes.

``render_mode="rgb_array"``: ``render()`` returns an (H, W, 3) uint8 image of
the map (obstacles grey, moving obstacles orange, goal green), the robot
(blue) and its scan (beams light red, returns red), drawn in Rust.

``record_dir=path``: every episode is recorded to
``path/episode_NNNNN.mcap`` (the recorder of ``World.record``; readable with
``gmrnav.sim.read_run``, viewable in Foxglove).
"""

from __future__ import annotations

import os
import secrets
from typing import Any, Dict, Optional, Sequence, Tuple, Union

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from ._gmrnav import EnvState, VecEnvState, World
from .errors import ParameterError

__all__ = ["NavEnv", "VectorEnv", "ControllerAgent", "make_world", "BUILTIN_MAPS"]

#: The maps shipped with gmrnav.
BUILTIN_MAPS = ("task1", "task2", "corridor")

_WORLD_KEYS = ("sensor", "control_hz", "physics_hz", "odom_slip", "scan_noise")
_ENV_KEYS = (
    "reward_progress",
    "reward_collision",
    "reward_goal",
    "reward_time",
    "terminate_on_collision",
    "max_time",
    "goal_tolerance",
    "stop_speed",
)


def make_world(map: Union[str, "os.PathLike[str]"], **world_kwargs: Any) -> World:
    """A :class:`gmrnav.sim.World` on ``map``: a built-in name or a map file."""
    if isinstance(map, str) and map in BUILTIN_MAPS:
        return World.from_map(map, **world_kwargs)
    path = os.fspath(map)
    if not os.path.isfile(path):
        raise ParameterError(
            f"map is {map!r}: give a built-in map name ({', '.join(BUILTIN_MAPS)}) "
            "or the path of an existing map file (JSON)"
        )
    return World.load(path, **world_kwargs)


def _spaces(state: EnvState) -> Tuple[spaces.Box, spaces.Dict]:
    max_v, max_omega = state.limits
    high = np.array([max_v, max_omega], dtype=np.float32)
    action = spaces.Box(-high, high, dtype=np.float32)
    inf = np.float32(np.inf)
    obs = spaces.Dict(
        {
            "scan": spaces.Box(0.0, np.float32(state.range_max), (state.n_beams,), np.float32),
            "odom_pose": spaces.Box(-inf, inf, (3,), np.float32),
            "odom_twist": spaces.Box(-inf, inf, (2,), np.float32),
            "goal": spaces.Box(-inf, inf, (2,), np.float32),
        }
    )
    return action, obs


def _split(kwargs: Dict[str, Any], allowed: Sequence[str]) -> Dict[str, Any]:
    return {k: kwargs.pop(k) for k in list(kwargs) if k in allowed}


def _random_seed() -> int:
    return secrets.randbits(63)


class NavEnv(gymnasium.Env):
    """Drive the TurtleBot to the map's goal (module docstring: spaces,
    reward, episode end, seeds, rendering, recording).

    Keywords: the world's (``sensor``, ``control_hz``, ``physics_hz``,
    ``odom_slip``, ``scan_noise``, as ``World.from_map``), the reward's and
    the episode's (``reward_progress``, ``reward_collision``,
    ``reward_goal``, ``reward_time``, ``terminate_on_collision``,
    ``max_time``, ``goal_tolerance``, ``stop_speed``), ``render_mode``
    (None or ``"rgb_array"``), ``render_scale`` (pixels per metre) and
    ``record_dir``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}

    def __init__(
        self,
        map: Union[str, "os.PathLike[str]"],
        *,
        render_mode: Optional[str] = None,
        render_scale: float = 64.0,
        record_dir: Optional[Union[str, "os.PathLike[str]"]] = None,
        **kwargs: Any,
    ) -> None:
        world_kw = _split(kwargs, _WORLD_KEYS)
        env_kw = _split(kwargs, _ENV_KEYS)
        if kwargs:
            raise ParameterError(
                f"unknown keyword(s) {sorted(kwargs)}; NavEnv takes {sorted(_WORLD_KEYS + _ENV_KEYS)}, "
                "render_mode, render_scale and record_dir"
            )
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ParameterError(f"render_mode is {render_mode!r}; it must be None or 'rgb_array'")
        world = make_world(map, **world_kw)
        self._state = EnvState(
            world,
            record_dir=None if record_dir is None else os.fspath(record_dir),
            **env_kw,
        )
        self.map_name = world.map_name
        self.render_mode = render_mode
        self.render_scale = float(render_scale)
        self.metadata = dict(self.metadata, render_fps=self._state.control_hz)
        self.action_space, self.observation_space = _spaces(self._state)
        self._seeded = False

    def reset(
        self, *, seed: Optional[int] = None, options: Optional[Dict[str, Any]] = None
    ) -> Tuple[Dict[str, np.ndarray], Dict[str, Any]]:
        super().reset(seed=seed)
        options = dict(options or {})
        start = options.pop("start", None)
        if options:
            raise ParameterError(f"unknown reset option(s) {sorted(options)}; the only one is 'start'")
        if seed is None and not self._seeded:
            # An unseeded first reset: a fresh random stream, as Gymnasium's.
            seed = _random_seed()
        self._seeded = True
        obs = self._state.reset(seed=seed, start=start)
        return obs, self._state.info()

    def step(self, action: Any) -> Tuple[Dict[str, np.ndarray], float, bool, bool, Dict[str, Any]]:
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        if a.shape != (2,):
            raise ParameterError(f"action has {a.size} values; it must be [v, omega]")
        obs, reward, terminated, truncated = self._state.step(float(a[0]), float(a[1]))
        return obs, reward, terminated, truncated, self._state.info()

    def render(self) -> Optional[np.ndarray]:  # type: ignore[override]
        if self.render_mode != "rgb_array":
            return None
        return self._state.render(self.render_scale)

    def close(self) -> None:
        self._state.close()


class ControllerAgent:
    """Lets a controller act in a :class:`NavEnv`: the demonstrator, a
    learned policy (``TrackingPolicy``) or a Python controller (an object
    with ``reset(view, obs)`` and ``command(obs)``).

    The controller sees what ``run_episode`` shows it, taken from the env's
    current state (a sensor view; the map and a ground-truth localisation
    for the map-aware demonstrator), so ``agent.act(obs)`` returns exactly the
    command it would give in ``run_episode``::

        obs, info = env.reset(seed=0)
        agent = ControllerAgent(Demonstrator(), env)   # resets the controller
        while True:
            obs, r, terminated, truncated, info = env.step(agent.act(obs))
            if terminated or truncated:
                break

    Call :meth:`reset` after every ``env.reset``.
    """

    def __init__(self, controller: Any, env: gymnasium.Env) -> None:
        inner = env.unwrapped
        if not isinstance(inner, NavEnv):
            raise ParameterError(f"env is a {type(inner).__name__}; ControllerAgent drives a gmrnav NavEnv")
        self.controller = controller
        self._state = inner._state
        self.reset()

    def reset(self) -> None:
        """Resets the controller on the env's current (first) observation."""
        self._state.controller_reset(self.controller)

    def act(self, obs: Any = None) -> np.ndarray:
        """The controller's command [v, omega] (float32) for the env's
        current observation (``obs`` is accepted for the agent interface)."""
        v, omega = self._state.controller_command(self.controller)
        return np.array([v, omega], dtype=np.float32)


class VectorEnv(gymnasium.vector.VectorEnv):
    """``num_envs`` :class:`NavEnv` worlds stepped together in Rust, in
    parallel over ``num_threads`` threads (rayon; None = one per core) with
    the GIL released: numpy arrays in and out, EnvPool style.

    Each env is what :class:`NavEnv` is with the same keywords: env i of
    ``reset(seed=s)`` plays exactly the episodes of a ``NavEnv`` reset with
    ``seed=s + i`` (a list gives one seed per env). Results are bit-identical
    whatever the thread count.

    **Autoreset** is Gymnasium's next-step mode
    (``metadata["autoreset_mode"] = AutoresetMode.NEXT_STEP``, as
    ``SyncVectorEnv``'s default): the step after the one that ended an env
    resets it, ignores its action and returns its first observation with
    reward 0, ``terminated`` and ``truncated`` False. ``infos`` holds
    ``reached`` and ``collided`` (bool arrays, with their ``_reached`` /
    ``_collided`` masks).

    No rendering or recording: use :class:`NavEnv` for those.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        num_envs: int,
        map: Union[str, "os.PathLike[str]"],
        *,
        num_threads: Optional[int] = None,
        **kwargs: Any,
    ) -> None:
        world_kw = _split(kwargs, _WORLD_KEYS)
        env_kw = _split(kwargs, _ENV_KEYS)
        # `make_vec` passes the spec's render_mode; it is None or refused.
        render_mode = kwargs.pop("render_mode", None)
        if kwargs or render_mode is not None:
            raise ParameterError(
                f"unknown keyword(s) {sorted(kwargs) or ['render_mode']}; VectorEnv takes num_envs, "
                f"map, num_threads and {sorted(_WORLD_KEYS + _ENV_KEYS)} (no rendering)"
            )
        world = make_world(map, **world_kw)
        self._state = VecEnvState(world, num_envs, num_threads=num_threads, **env_kw)
        probe = EnvState(world, **env_kw)
        self.num_envs = int(num_envs)
        self.single_action_space, self.single_observation_space = _spaces(probe)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.map_name = world.map_name
        self.render_mode = None
        self._seeded = False

    @property
    def num_threads(self) -> int:
        """The number of threads stepping the worlds."""
        return self._state.num_threads

    def reset(
        self,
        *,
        seed: Optional[Union[int, Sequence[Optional[int]]]] = None,
        options: Optional[Dict[str, Any]] = None,
    ) -> Tuple[Dict[str, np.ndarray], Dict[str, Any]]:
        super().reset(seed=seed if isinstance(seed, int) else None)
        if options:
            raise ParameterError(
                f"unknown reset option(s) {sorted(options)}: VectorEnv takes none (starts are drawn per env)"
            )
        if seed is None and not self._seeded:
            seed = _random_seed()
        self._seeded = True
        if seed is None:
            seeds = None
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = [None if s is None else int(s) for s in seed]
        return self._state.reset(seeds), {}

    def step(
        self, actions: Any
    ) -> Tuple[Dict[str, np.ndarray], np.ndarray, np.ndarray, np.ndarray, Dict[str, Any]]:
        obs, rewards, terminated, truncated, reached, collided = self._state.step(actions)
        mask = np.ones(self.num_envs, dtype=bool)
        infos = {"reached": reached, "_reached": mask, "collided": collided, "_collided": mask}
        return obs, rewards, terminated, truncated, infos


def _register() -> None:
    for env_id, kwargs in [
        ("gmrnav/Task1-v0", {"map": "task1"}),
        ("gmrnav/Task2-v0", {"map": "task2"}),
        ("gmrnav/Map-v0", {}),
    ]:
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(
            id=env_id,
            entry_point="gmrnav.gym:NavEnv",
            vector_entry_point="gmrnav.gym:VectorEnv",
            kwargs=kwargs,
        )


_register()
