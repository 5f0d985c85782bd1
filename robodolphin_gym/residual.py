"""Environments fit for learning (issue 27): actions in [−1, 1], a residual on the controller
that flies, the firmware's own observation, a dense reward of order 1 per step.

``LookaheadEnv`` is ``robodolphin/PathFollow-v1``: every decision period the agent's action
a ∈ [−1, 1] sets the look-ahead Δ, and it sees ``LOOKAHEAD_VIEW`` — the observation the
firmware's learned mode builds (``firmware_py.learned.observation``), so that a policy
trained here flies the same in the firmware (``LOS_DELTA_MODE`` = 2, ``robodolphin_gym.export``).

* ``residual=True`` (default): Δ = Δ_law · ratio^a (``residual_ratio``, 3 by default: a = ±1
  is Δ×3, Δ/3), where Δ_law is what the firmware's own law gives (``LOS_DELTA_MODE`` 0:
  ``LOS_DELTA_L``; 1: Lekkas & Fossen's adaptive Δ(y_e)). a = 0 is the controller as
  configured, frame for frame (tests/gym/test_learning_envs.py), so that exploration starts
  from a controller that flies.
* ``residual=False``: Δ/L = exp(ln lo + (a+1)/2·(ln hi − ln lo)) over ``lookahead_range_L``.

Reward (``DenseReward``), per step: minus the mean over its control ticks of

    (e/e₀)² capped at ``error_cap`` + time_cost·τ_tick/τ_step·…

precisely r = −(1/τ) Σ_ticks dt·[min((e/e₀)², cap) + c_t + w_u·u] (τ: the decision period),
so that a step of typical tracking (e ≈ e₀ = 0.05 m) costs about 1 whatever the decision
period; the squared error makes the return the tracking RMSE's own objective (the mean
square over the mission). A failsafe (the fence's HOLD, a diverged estimator) ends the
episode (``terminated``) and costs ``failsafe_cost`` per step left to the time limit, at most
``failsafe_cost_max``: no stop pays, and no reward is unbounded. ``truncated`` at the time
limit, as v0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from firmware_py.guidance.lookahead import absolute_lookahead_L, residual_scale
from firmware_py.learned.observation import LOOKAHEAD_VIEW, Field, lookahead_observation
from firmware_py.mapping import MappingResidual
from firmware_py.tick_types import LookaheadCommand
from robodolphin_gym.envs import DolphinEnv, FloatArray, ObsArray
from robodolphin_gym.episode import Episode

UNIT_ACTION = "–"  # an action entry in [−1, 1]


@dataclass(frozen=True)
class DenseReward:
    """The terms of the v1 reward (module docstring)."""

    error_scale_m: float = 0.05  # e₀ [m]: a step at this error costs 1
    error_cap: float = 25.0  # (e/e₀)² counts at most this much per tick (e ≥ 5 e₀ = 0.25 m)
    time_cost: float = 0.0  # c_t per tick-second, relative to a step at e₀ [-]
    effort_weight: float = 0.0  # w_u: the normalised joint-rate effort u [-]
    failsafe_cost: float = 2.0  # per step left to the time limit at a failsafe [-]
    failsafe_cost_max: float = 200.0  # its bound [-]


class LearningEnv(DolphinEnv):
    """What the v1 environments share: the firmware's look-ahead observation and the dense
    reward."""

    def __init__(self, *, reward: DenseReward | None = None, **kwargs: Any) -> None:
        self.dense = reward if reward is not None else DenseReward()
        super().__init__(**kwargs)

    def observation_fields(self) -> tuple[Field, ...]:
        return LOOKAHEAD_VIEW

    def observe(self, episode: Episode) -> ObsArray:
        mission = episode.controller.mission
        assert mission is not None, "the episode's mission is uploaded"
        report = episode.report
        length = episode.controller.config.body_length_m
        return lookahead_observation(
            report.nav, report.heading_error_rad, episode.guidance, mission, length
        )

    def tick_cost(self, error_m: float, effort: float, dt_s: float) -> float:
        w = self.dense
        error = min((error_m / w.error_scale_m) ** 2, w.error_cap)
        return dt_s / self.decision_period_s * (error + w.time_cost + w.effort_weight * effort)

    def failsafe_cost(self, mission_s: float) -> float:
        w = self.dense
        steps_left = max(self.time_limit_s - mission_s, 0.0) / self.decision_period_s
        return min(w.failsafe_cost * steps_left, w.failsafe_cost_max)


class LookaheadEnv(LearningEnv):
    """``robodolphin/PathFollow-v1``: the agent sets the look-ahead (module docstring)."""

    DECISION_PERIOD_S = 0.5

    def __init__(
        self,
        *,
        residual: bool = True,
        residual_ratio: float = 3.0,
        lookahead_range_L: tuple[float, float] = (0.5, 4.0),
        **kwargs: Any,
    ) -> None:
        if not (math.isfinite(residual_ratio) and residual_ratio > 1.0):
            raise ValueError(f"residual ratio must be > 1, got {residual_ratio}")
        low, high = lookahead_range_L
        if not 0.25 <= low < high <= 10.0:
            raise ValueError(f"look-ahead range must lie in 0.25–10 L, got {lookahead_range_L}")
        self.residual = residual
        self.residual_ratio = float(residual_ratio)
        self.lookahead_range_L = (float(low), float(high))
        super().__init__(**kwargs)

    def action_fields(self) -> tuple[Field, ...]:
        if self.residual:
            r = self.residual_ratio
            meaning = (
                f"look-ahead residual: Δ = Δ_law · {r:g}^a (a = 0: the firmware's own law; "
                f"±1: ×{r:g}, ÷{r:g})"
            )
        else:
            low, high = self.lookahead_range_L
            meaning = f"look-ahead: Δ/L log-even from {low:g} (a = −1) to {high:g} (a = 1)"
        return (Field("lookahead", -1.0, 1.0, UNIT_ACTION, meaning),)

    def lookahead_command(self, action: float, body_length_m: float) -> LookaheadCommand:
        """The firmware's look-ahead command for an action (the policy file's mapping)."""
        if self.residual:
            return LookaheadCommand(scale=residual_scale(action, self.residual_ratio))
        delta_L = absolute_lookahead_L(action, *self.lookahead_range_L)
        return LookaheadCommand(lookahead_m=delta_L * body_length_m)

    def apply(self, action: FloatArray, episode: Episode) -> None:
        controller = episode.controller
        command = self.lookahead_command(float(action[0]), controller.config.body_length_m)
        controller.command_lookahead(command)


class MappingEnv(LearningEnv):
    """``robodolphin/Mapping-v0``: a learned mapping function on top of guidance — the agent
    adds residuals to what eq. 14–15 compute, every decision period (0.2 s, a ninth of a
    tail beat), from the same observation (heading error, the path's curvature ahead, …):

    * a₀ ∈ [−1, 1]: the yaw offsets X̄1, X̄3, X̄4 shifted by a₀ · ``offset_scale`` · X_i
      (within ±X_i), + turning to starboard;
    * a₁ ∈ [−1, 1]: the fluke amplitudes' factor (eq. 15's Gaussian, or 1 at maximum
      amplitude) shifted by a₁ · ``gain_scale`` (within [0, 1]).

    a = 0 is the configured mapping (``MAP_AMP_CTRL``, ``MAP_AMP_MODE``) frame for frame. The
    look-ahead is the firmware's (``LOS_DELTA_L``). Swimming slower on the path costs time
    (``DenseReward.time_cost``, 0.5 per second here), so that crawling is not a policy."""

    DECISION_PERIOD_S = 0.2

    def __init__(
        self,
        *,
        offset_scale: float = 0.5,
        gain_scale: float = 0.5,
        reward: DenseReward | None = None,
        **kwargs: Any,
    ) -> None:
        if not (0.0 < offset_scale <= 2.0 and 0.0 < gain_scale <= 1.0):
            raise ValueError(f"scales must be in (0, 2] and (0, 1], got {offset_scale, gain_scale}")
        self.offset_scale, self.gain_scale = float(offset_scale), float(gain_scale)
        super().__init__(reward=reward if reward is not None else DenseReward(time_cost=0.5),
                         **kwargs)  # fmt: skip

    def action_fields(self) -> tuple[Field, ...]:
        return (
            Field("yaw_offset", -1.0, 1.0, UNIT_ACTION,
                  f"yaw offsets X̄1,3,4 of eq. 14 + a·{self.offset_scale:g}·X_i, within ±X_i"),
            Field("fluke_gain", -1.0, 1.0, UNIT_ACTION,
                  f"fluke amplitudes' factor of eq. 15 + a·{self.gain_scale:g}, within [0, 1]"),
        )  # fmt: skip

    def apply(self, action: FloatArray, episode: Episode) -> None:
        episode.controller.command_mapping(
            MappingResidual(
                offset=float(action[0]) * self.offset_scale,
                gain=float(action[1]) * self.gain_scale,
            )
        )
