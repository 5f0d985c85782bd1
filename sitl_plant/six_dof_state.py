"""The 6-DOF plant's state: a `PlantState` that also carries depth and attitude.

`SixDofState` is what `plant.step` returns for `--model 6dof` (six_dof.py). It *is* a
`PlantState` — its `eta` = (x_n, y_n, ψ) and `nu` = (u, v, r) are the planar projections, so
everything that reads a planar state (the truth message, the sensors, the runner) reads it
unchanged — and adds the floating base's full pose and twist:

* `position_n` (3,): the body origin in NED [m]; `depth_m` is its z (down, 0 = the surface)
* `attitude_q` (4,): the unit quaternion (w, x, y, z) that turns {b} into NED. A quaternion
  rather than Euler angles: the swimmer may pitch through ±90° (a dive), where the Euler
  rates are singular (Fossen 2021 §2.2.2); `roll_pitch_yaw_rad()` gives the zyx Euler angles
* `nu6` (6,): [u, v, w m/s, p, q, r rad/s] in {b}, velocity over ground; `vertical_velocity_mps`
  is the NED ż of the body origin (+ down)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from sitl_plant.rigid_body import SIX_DOF
from sitl_plant.sensors import SURFACE, DepthTruth
from sitl_plant.state import PlantState, wrap_pi

if TYPE_CHECKING:
    from sitl_plant.plant import PlantConfig


def _frozen(values: object, shape: tuple[int, ...]) -> np.ndarray:
    arr = np.array(values, dtype=np.float64)
    if arr.shape != shape:
        raise ValueError(f"expected shape {shape}, got {arr.shape}")
    arr.setflags(write=False)
    return arr


def rotation_n_b(q: np.ndarray) -> np.ndarray:
    """R (3, 3) from {b} to NED of a unit quaternion (w, x, y, z) (Fossen 2021, eq. 2.72)."""
    w, x, y, z = (float(c) for c in q)
    return np.array(
        (
            (1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w)),
            (2.0 * (x * y + z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w)),
            (2.0 * (x * z - y * w), 2.0 * (y * z + x * w), 1.0 - 2.0 * (x * x + y * y)),
        )
    )


def euler_zyx_rad(q: np.ndarray) -> tuple[float, float, float]:
    """(φ roll, θ pitch, ψ yaw) [rad] of a unit quaternion (w, x, y, z), zyx convention."""
    w, x, y, z = (float(c) for c in q)
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - x * z))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


def quaternion_of_euler(roll_rad: float, pitch_rad: float, yaw_rad: float) -> np.ndarray:
    """The unit quaternion (w, x, y, z) of zyx Euler angles (Fossen 2021, eq. 2.77 inverted)."""
    cr, sr = math.cos(0.5 * roll_rad), math.sin(0.5 * roll_rad)
    cp, sp = math.cos(0.5 * pitch_rad), math.sin(0.5 * pitch_rad)
    cy, sy = math.cos(0.5 * yaw_rad), math.sin(0.5 * yaw_rad)
    return np.array(
        (
            cr * cp * cy + sr * sp * sy,
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
        )
    )


_NO_POSITION = np.zeros(0)


@dataclass(frozen=True, eq=False)
class SixDofState(PlantState):
    """The 6-DOF truth: a `PlantState` (its eta, nu the planar projections) with depth,
    attitude and the 6-D twist. Build it with `SixDofState.at` or from a step."""

    position_n: np.ndarray = field(default_factory=lambda: _NO_POSITION)  # (3,) NED [m]
    attitude_q: np.ndarray = field(default_factory=lambda: np.array((1.0, 0.0, 0.0, 0.0)))
    nu6: np.ndarray = field(default_factory=lambda: np.zeros(6))  # (6,) over ground, {b}

    def __post_init__(self) -> None:
        if self.position_n is _NO_POSITION:  # from the planar pose, at the surface
            object.__setattr__(self, "position_n", (*np.asarray(self.eta)[:2], 0.0))
        super().__post_init__()
        object.__setattr__(self, "position_n", _frozen(self.position_n, (3,)))
        q = _frozen(self.attitude_q, (4,))
        if not abs(float(np.dot(q, q)) - 1.0) < 1e-6:
            raise ValueError(f"attitude_q must be a unit quaternion, |q|² = {np.dot(q, q)}")
        object.__setattr__(self, "attitude_q", q)
        object.__setattr__(self, "nu6", _frozen(self.nu6, (6,)))

    @classmethod
    def of_step(
        cls,
        time_usec: int,
        eta: np.ndarray,
        nu: np.ndarray,
        theta_rad: np.ndarray,
        wall_contacts: int,
        in_contact: bool,
        theta_dot_radps: np.ndarray,
        foil_states: np.ndarray,
        position_n: np.ndarray = _NO_POSITION,
        attitude_q: np.ndarray = _NO_POSITION,
        nu6: np.ndarray = _NO_POSITION,
    ) -> SixDofState:
        """The state six_dof.step returns, without `__post_init__`'s checks (as
        `PlantState.of_step`): read-only float64 views of the compiled step's one vector,
        q a unit quaternion (renormalised after every substep)."""
        state = super().of_step(
            time_usec, eta, nu, theta_rad, wall_contacts, in_contact, theta_dot_radps, foil_states
        )
        state.__dict__.update(position_n=position_n, attitude_q=attitude_q, nu6=nu6)
        assert isinstance(state, SixDofState)
        return state

    @classmethod
    def at(
        cls,
        position_n: tuple[float, float, float],
        roll_pitch_yaw_rad: tuple[float, float, float] = (0.0, 0.0, 0.0),
        nu6: tuple[float, ...] = (0.0,) * 6,
        n_joints: int = 9,
        n_foils: int = 3,
        time_usec: int = 0,
    ) -> SixDofState:
        """A state at this NED position and attitude, moving at nu6, joints still."""
        q = quaternion_of_euler(*roll_pitch_yaw_rad)
        nu = np.asarray(nu6, dtype=float)
        base = PlantState.initial(n_joints=n_joints, n_foils=n_foils)
        return cls(
            time_usec=time_usec,
            eta=np.array((position_n[0], position_n[1], wrap_pi(euler_zyx_rad(q)[2]))),
            nu=np.array((nu[0], nu[1], nu[5])),
            theta_rad=base.theta_rad,
            theta_dot_radps=base.theta_dot_radps,
            foil_states=base.foil_states,
            position_n=np.array(position_n, dtype=float),
            attitude_q=q,
            nu6=nu,
        )

    @property
    def depth_m(self) -> float:
        """Depth of the body origin below the surface [m] (NED z, + down)."""
        return float(self.position_n[2])

    def roll_pitch_yaw_rad(self) -> tuple[float, float, float]:
        """(φ, θ, ψ) [rad], zyx Euler angles of the head's frame."""
        return euler_zyx_rad(self.attitude_q)

    def rotation_n_b(self) -> np.ndarray:
        """R (3, 3), {b} → NED."""
        return rotation_n_b(self.attitude_q)

    @property
    def velocity_n_mps(self) -> np.ndarray:
        """The body origin's velocity over ground in NED (3,) [m/s]."""
        v: np.ndarray = self.rotation_n_b() @ self.nu6[:3]
        return v

    @property
    def vertical_velocity_mps(self) -> float:
        """ż of the body origin in NED [m/s], + down (the depth's rate)."""
        return float(self.velocity_n_mps[2])


def as_floating(state: PlantState, config: PlantConfig) -> PlantState:
    """A planar start state for the 6-DOF plant lifted as its step would lift it (floating,
    level, six_dof.lift_planar), so that the first frame's sensors read the body where it is
    rather than at the surface; any other state as it is."""
    if config.rigid_body.model != SIX_DOF or type(state) is not PlantState:
        return state
    from sitl_plant import six_dof  # here: six_dof builds on the plant

    return six_dof.lift_planar(state, config)


def depth_truth(state: PlantState, port_x_b_m: float) -> DepthTruth:
    """What the pressure sensor and the IMU read of ``state``: a `SixDofState`'s depth and
    vertical speed at the pressure port, r_b = (port_x_b_m, 0, 0) on the head's axis (beside
    the GPS antenna and compass: the head's electronics), and its attitude and body rates; a
    planar state swims at the surface, level (`SURFACE`)."""
    if not isinstance(state, SixDofState):
        return SURFACE
    rot = state.rotation_n_b()
    r_b = np.array((port_x_b_m, 0.0, 0.0))
    nu6 = state.nu6
    v_port_n = rot @ (nu6[:3] + np.cross(nu6[3:], r_b))  # v + ω × r, to NED
    roll, pitch, _ = state.roll_pitch_yaw_rad()
    return DepthTruth(
        depth_m=float(state.position_n[2] + (rot @ r_b)[2]),
        roll_rad=roll,
        pitch_rad=pitch,
        w_mps=float(v_port_n[2]),
        p_radps=float(nu6[3]),
        q_radps=float(nu6[4]),
    )


__all__ = [
    "SixDofState",
    "as_floating",
    "depth_truth",
    "euler_zyx_rad",
    "quaternion_of_euler",
    "rotation_n_b",
]
