"""The Gymnasium environments: learning on the controller that flies the robot.

Both fly one mission per episode on the in-process SITL (``robodolphin_gym.episode``: the
firmware's tick and the plant of every other run). An agent's step holds its action for
``decision_period_s`` of simulated time — ``round(decision_period_s / 20 ms)`` control
ticks; 0.02 s acts at the guidance rate itself — and then sees ``FIRMWARE_VIEW``
(``robodolphin_gym.observe``): what the firmware knows, never the plant's truth.

* ``PathFollowEnv`` (``robodolphin/PathFollow-v0``) — the paper's question: the agent sets
  the look-ahead Δ/L (``LOS_DELTA_L``) and, as options, the mapping gain k (``MAP_K``) and
  a scale of the fluke amplitudes R5–R7 (``CPG_AMP5..7``); the rest of the controller flies
  as configured. The parameter store checks every value against the table's range.
* ``GaitEnv`` (``robodolphin/Gait-v0``) — steering from below: the agent sets the CPG's
  amplitude and offset targets of joints 1–7 (``Controller.command_gait``); guidance still
  runs (for the observation, the mission's progress and the fence) and the CPG, the servo
  mapping and the failsafes still act.

Reward, per control tick of the step, summed (``RewardWeights``)::

    r = −dt · (time_cost + e/e₀ + w_u · u)

e: the tracking error of DESIGN.md (true position to the mission's polyline) [m];
u: the commanded joint-rate effort Σ_j θ̇_j² over joints 1–7 [rad²/s²] over
``EFFORT_REF`` (the paper's full-amplitude gait gives u ≈ 1). The time cost makes lying
still on the path a bad policy. An episode is ``terminated`` when the last waypoint is
reached or the vehicle stops following (a failsafe, the fence's HOLD); a failsafe is
charged ``failsafe_cost_per_s`` for every second left to the time limit, so that no stop
pays. It is ``truncated`` after ``time_limit_s`` of mission time.

Episodes: ``path`` "sine" (the paper's eq. 16 path) or "random" (``missions``: a smooth
path inside the pool drawn from the environment's seed); ``plant_model`` "full" | "paper";
a uniform current ``current_n_mps`` (north, east) [m/s]; ``sensor_seed`` fixes the sensor
noise (None: drawn from the seed for each episode). ``reset(seed=s)`` is deterministic.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
import numpy.typing as npt

import vehicles
from firmware_py import cpg
from firmware_py.config import new_param_store
from firmware_py.frame import DOLPHIN, Frame
from groundstation.body import BodyGeometry, body_points, hull_outline, to_ned
from robodolphin_gym.episode import Episode
from robodolphin_gym.missions import PATHS
from robodolphin_gym.observe import FIRMWARE_VIEW, Field, box, clip, firmware_view
from robodolphin_gym.render import TopView
from sitl_runner.run import RunSpec

FloatArray = npt.NDArray[np.float64]
ObsArray = npt.NDArray[np.float32]
SEED_SPAN = 2**31  # sensor and path seeds are drawn below this

_DEFAULTS = new_param_store().values()
N_BODY_JOINTS = DOLPHIN.n_gait  # the dolphin's CPG joints (J1–J7), its gait agent's actions


def effort_reference(frame: Frame) -> float:
    """Σ_j θ̇_j² of the vehicle's gait at full amplitude, averaged over a beat:
    Σ_j (2πf R_j)²/2 [rad²/s²] (the paper's dolphin's, EFFORT_REF)."""
    defaults = new_param_store(frame).values()
    f = float(defaults["CPG_FREQ"])
    return sum(
        0.5 * (2.0 * math.pi * f * math.radians(float(defaults[f"CPG_AMP{j}"]))) ** 2
        for j in frame.gait_numbers
    )


EFFORT_REF = effort_reference(DOLPHIN)  # [rad²/s²]


@dataclass(frozen=True)
class RewardWeights:
    """The terms of the reward (module docstring)."""

    error_scale_m: float = 0.1  # e₀: this tracking error costs as much as the time [m]
    effort_weight: float = 0.1  # w_u: the weight of the normalised effort u [-]
    time_cost: float = 1.0  # per second of mission [1/s]
    failsafe_cost_per_s: float = 10.0  # per second left to the time limit at a failsafe [1/s]


class DolphinEnv(gym.Env[npt.NDArray[Any], npt.NDArray[Any]]):
    """What both environments share: the episode, the observation, the reward, the frame.
    Subclasses declare ``ACTIONS`` (one ``Field`` per action entry) and ``apply`` them."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}  # noqa: RUF012 (gym's)
    DECISION_PERIOD_S: ClassVar[float] = 0.5

    def __init__(
        self,
        *,
        path: str = "random",
        plant_model: str = "full",
        current_n_mps: tuple[float, float] = (0.0, 0.0),
        sensor_seed: int | None = None,
        guidance: str = "alos",
        feedback: str = "ekf",
        decision_period_s: float | None = None,
        time_limit_s: float = 150.0,
        reward: RewardWeights | None = None,
        params: Sequence[tuple[str, float]] = (),
        render_mode: str | None = None,
        vehicle: str = vehicles.DEFAULT,
    ) -> None:
        self.frame = Frame.from_vehicle(vehicles.load(vehicle))  # a bad file: VehicleFileError
        self.effort_ref = effort_reference(self.frame)
        if path not in PATHS:
            raise ValueError(f"path must be one of {PATHS}, got {path!r}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        period = self.DECISION_PERIOD_S if decision_period_s is None else decision_period_s
        if not (math.isfinite(period) and period > 0.0):
            raise ValueError(f"decision period must be positive, got {period}")
        self.path = path
        self.sensor_seed = sensor_seed
        self.spec_template = RunSpec(
            guidance=guidance,
            feedback=feedback,
            plant_model=plant_model,
            current_n_mps=(float(current_n_mps[0]), float(current_n_mps[1])),
            params=tuple((str(n), float(v)) for n, v in params),
            timeout_s=time_limit_s,
            vehicle=vehicle,
        )
        self.decision_period_s = period
        self.time_limit_s = time_limit_s
        self.weights = reward if reward is not None else RewardWeights()
        self.render_mode = render_mode
        self.observation_space: gym.spaces.Box = box(self.observation_fields())
        self.action_space: gym.spaces.Box = box(self.action_fields())
        self._episode: Episode | None = None
        self._ticks_per_step = 1
        self._previous_angles = np.zeros(self.frame.n_gait)
        self._over = False
        self._view: TopView | None = None

    # -- what subclasses declare ------------------------------------------------------------
    def action_fields(self) -> tuple[Field, ...]:
        raise NotImplementedError

    def observation_fields(self) -> tuple[Field, ...]:
        return FIRMWARE_VIEW

    def observe(self, episode: Episode) -> ObsArray:
        """The observation after a step (``observation_fields``), float32 in its bounds."""
        mission = episode.controller.mission
        assert mission is not None, "the episode's mission is uploaded"
        return clip(firmware_view(episode.report, episode.guidance, mission), FIRMWARE_VIEW)

    def tick_cost(self, error_m: float, effort: float, dt_s: float) -> float:
        """What one control tick costs (the reward is minus the step's sum): v0's
        dt·(time_cost + e/e₀ + w_u·u)."""
        w = self.weights
        return dt_s * (w.time_cost + error_m / w.error_scale_m + w.effort_weight * effort)

    def failsafe_cost(self, mission_s: float) -> float:
        """What stopping at a failsafe ``mission_s`` into the mission costs: v0 charges every
        second left to the time limit."""
        return self.weights.failsafe_cost_per_s * max(self.time_limit_s - mission_s, 0.0)

    def apply(self, action: FloatArray, episode: Episode) -> None:
        """Hand ``action`` (inside ``action_space``) to the firmware."""
        raise NotImplementedError

    def _gait_angles(self, episode: Episode) -> FloatArray:
        """The commanded angles of the gait joints [rad] (the dolphin's J1–J7)."""
        angles = episode.report.joint_angles_rad
        return np.array([angles[j] for j in self.frame.gait_joints])

    # -- the Gymnasium API ----------------------------------------------------------------
    @property
    def episode(self) -> Episode:
        if self._episode is None:
            raise RuntimeError("call reset() first")
        return self._episode

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[ObsArray, dict[str, Any]]:
        super().reset(seed=seed)
        rng = self.np_random
        sensor_seed = self.sensor_seed
        if sensor_seed is None:
            sensor_seed = int(rng.integers(SEED_SPAN))
        path_rng = np.random.default_rng(int(rng.integers(SEED_SPAN)))
        self._episode = Episode(replace(self.spec_template, seed=sensor_seed), self.path, path_rng)
        self._ticks_per_step = max(1, round(self.decision_period_s / self._episode.period_s))
        self._previous_angles = self._gait_angles(self._episode)
        self._over = False
        return self._observe(), self._info(math.nan)

    def step(self, action: ObsArray) -> tuple[ObsArray, float, bool, bool, dict[str, Any]]:
        episode = self.episode
        if self._over:
            raise RuntimeError("the episode is over: call reset()")
        a = np.clip(
            np.asarray(action, dtype=np.float64), self.action_space.low, self.action_space.high
        )
        self.apply(a, episode)
        reward = 0.0
        errors = []
        for _ in range(self._ticks_per_step):
            error = episode.tick()
            angles = self._gait_angles(episode)
            rates = (angles - self._previous_angles) / episode.period_s
            self._previous_angles = angles
            effort = float(np.sum(rates**2)) / self.effort_ref
            reward -= self.tick_cost(error, effort, episode.period_s)
            errors.append(error)
            if episode.outcome().over or episode.mission_s >= self.time_limit_s:
                break
        outcome = episode.outcome()
        terminated = outcome.over
        truncated = not terminated and episode.mission_s >= self.time_limit_s
        if outcome.failsafe:
            reward -= self.failsafe_cost(episode.mission_s)
        self._over = terminated or truncated
        return (
            self._observe(),
            reward,
            terminated,
            truncated,
            self._info(float(np.mean(errors))),
        )

    def render(self) -> npt.NDArray[np.uint8] | None:  # type: ignore[override]
        if self.render_mode != "rgb_array":
            return None
        episode = self.episode
        if self._view is None:
            self._view = TopView(episode.sim.plant.config.world)
        truth = np.asarray(episode.sim.truth)
        _, x, y, psi = truth[-1]
        geom = BodyGeometry.from_params(episode.controller.params.values())
        points = body_points(list(episode.report.joint_angles_rad), geom)
        spine = to_ned(points.spine, x, y, psi)
        outline = hull_outline(spine, points.spine_stations_m, geom)
        return self._view.frame(episode.path_xy, truth[:, 1:3], outline)

    # -- helpers --------------------------------------------------------------------------
    def _observe(self) -> ObsArray:
        return self.observe(self.episode)

    def _info(self, step_error_m: float) -> dict[str, Any]:
        episode = self.episode
        outcome = episode.outcome()
        return {
            "tracking_error_m": step_error_m,  # mean over the step's ticks (truth; not observed)
            "rmse_m": episode.rmse_m,  # over the episode so far
            "mission_s": episode.mission_s,
            "completed": outcome.completed,
            "failsafe": outcome.failsafe,
            "sensor_seed": episode.sim.scenario.seed,
        }


LOOKAHEAD = Field("lookahead_L", 0.5, 4.0, "L", "look-ahead Δ in body lengths → LOS_DELTA_L")
MAP_K = Field("map_k", 1.0, 15.0, "1/rad", "gradient k of the yaw-offset tanh (eq. 14) → MAP_K")
AMP_SCALE = Field(
    "amp_scale",
    0.3,
    1.3,
    "",
    "fluke amplitudes R5–R7 as a multiple of their defaults → CPG_AMP5..7",
)
PATH_FOLLOW_ACTIONS = {f.name: f for f in (LOOKAHEAD, MAP_K, AMP_SCALE)}


class PathFollowEnv(DolphinEnv):
    """The agent sets the look-ahead Δ/L — and, listed in ``actions``, the mapping gain k
    and the fluke-amplitude scale — at every step. ``lookahead_range_L`` narrows or widens
    Δ's bounds inside the table's range (0.25–10 L)."""

    DECISION_PERIOD_S = 0.5

    def __init__(
        self,
        *,
        actions: Sequence[str] = ("lookahead_L",),
        lookahead_range_L: tuple[float, float] = (LOOKAHEAD.low, LOOKAHEAD.high),
        **kwargs: Any,
    ) -> None:
        unknown = [a for a in actions if a not in PATH_FOLLOW_ACTIONS]
        if unknown or not actions or actions[0] != "lookahead_L":
            raise ValueError(
                f"actions start with lookahead_L, then any of {list(PATH_FOLLOW_ACTIONS)[1:]};"
                f" got {list(actions)}"
            )
        low, high = lookahead_range_L
        if not 0.25 <= low < high <= 10.0:
            raise ValueError(f"look-ahead range must lie in 0.25–10 L, got {lookahead_range_L}")
        lookahead = Field(LOOKAHEAD.name, low, high, LOOKAHEAD.unit, LOOKAHEAD.meaning)
        self._fields = (lookahead, *(PATH_FOLLOW_ACTIONS[a] for a in actions[1:]))
        super().__init__(**kwargs)
        self._defaults = new_param_store(self.frame).values()  # amp_scale scales these

    def action_fields(self) -> tuple[Field, ...]:
        return self._fields

    def apply(self, action: FloatArray, episode: Episode) -> None:
        params = episode.controller.params
        defaults = self._defaults
        for field, value in zip(self._fields, action, strict=True):
            if field.name == "amp_scale":
                settings = [
                    (f"CPG_AMP{j}", float(value) * float(defaults[f"CPG_AMP{j}"]))
                    for j in (self.frame.joint_number(k) for k in self.frame.propulsion)
                ]
            else:
                settings = [(_PARAM_OF[field.name], float(value))]
            for name, setting in settings:
                result = params.set(name, setting)
                if not result.ok:
                    raise ValueError(result.reason)


_PARAM_OF = {"lookahead_L": "LOS_DELTA_L", "map_k": "MAP_K"}
AMP_MAX_RAD = math.radians(80.0)  # CPG_AMPn's upper bound
OFFSET_MAX_RAD = math.radians(60.0)  # MAP_Xn's upper bound


def gait_actions(frame: Frame) -> tuple[Field, ...]:
    """One amplitude and one offset target per gait joint (the dolphin's J1–J7)."""
    joints = frame.gait_numbers
    return (
        *(
            Field(f"amp_J{j}", 0.0, AMP_MAX_RAD, "rad", f"CPG amplitude target R̄{j} of joint J{j}")
            for j in joints
        ),
        *(
            Field(
                f"offset_J{j}",
                -OFFSET_MAX_RAD,
                OFFSET_MAX_RAD,
                "rad",
                f"CPG offset target X̄{j} of joint J{j}, + bends the aft body to starboard (yaw)"
                " or down (pitch)",
            )
            for j in joints
        ),
    )


GAIT_ACTIONS = gait_actions(DOLPHIN)


class GaitEnv(DolphinEnv):
    """The agent sets the CPG's amplitude and offset targets of the gait joints (the
    dolphin's 1–7) every step."""

    DECISION_PERIOD_S = 0.2

    def action_fields(self) -> tuple[Field, ...]:
        return gait_actions(self.frame)

    def apply(self, action: FloatArray, episode: Episode) -> None:
        n = self.frame.n_gait
        episode.controller.command_gait(cpg.CpgCommand(action[:n].tolist(), action[n:].tolist()))
