"""State and ground-truth messages of the plant (one frozen dataclass per message)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from sitl_plant.compiled import jit
from sitl_plant.foils import N_FOIL_STATES

#: The paper's dolphin: 9 joints (J1–J9) and 3 foils (fluke, left and right flipper), the
#: counts a state has when none are given (another vehicle's come from its config:
#: `PlantConfig.initial_state`)
DOLPHIN_JOINTS = 9
DOLPHIN_FOILS = 3
FOIL_AT_REST = (0.0, 0.0, 0.0, 1.0)  # no circulation, attached flow (foils.py)
_FLOAT64 = np.dtype(np.float64)
_STILL = np.zeros(0)  # "joint rates not given": still joints, as many as the angles


@jit
def wrap_pi(angle_rad: float) -> float:
    """Wrap an angle to (−π, π] [rad] (docs/interface.md: heading convention)."""
    return math.pi - (math.pi - angle_rad) % (2.0 * math.pi)


def _frozen_array(values: object, shape: tuple[int, ...]) -> np.ndarray:
    arr = np.array(values, dtype=np.float64)
    if arr.shape != shape:
        raise ValueError(f"expected shape {shape}, got {arr.shape}")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class PlantState:
    """The plant's full truth state. Arrays are read-only; `step` returns a new state."""

    time_usec: int  # simulation clock [µs] since the plant started
    eta: np.ndarray  # (3,) [x_n m north, y_n m east, ψ rad] NED, ψ wrapped to (−π, π]
    nu: np.ndarray  # (3,) [u m/s, v m/s, r rad/s] body frame, velocity over ground
    theta_rad: np.ndarray  # (n,) joint angles in the vehicle's joint order [rad]
    wall_contacts: int = 0  # wall contact events so far (rising edges) [-]
    in_contact: bool = False  # touching a wall at the end of the last step
    # (n,) joint rates [rad/s] (the servos' second state); default: still
    theta_dot_radps: np.ndarray = field(default_factory=lambda: _STILL)
    # (4F,) unsteady-foil states (foils.py), 4 per foil; default: the dolphin's 3 at rest
    foil_states: np.ndarray = field(default_factory=lambda: np.array(FOIL_AT_REST * DOLPHIN_FOILS))

    def __post_init__(self) -> None:
        n = np.shape(self.theta_rad)[0] if np.ndim(self.theta_rad) == 1 else -1
        if self.theta_dot_radps is _STILL:
            object.__setattr__(self, "theta_dot_radps", np.zeros(max(n, 0)))
        n_foil = np.shape(self.foil_states)[0] if np.ndim(self.foil_states) == 1 else -1
        if n_foil % N_FOIL_STATES:
            raise ValueError(f"foil_states needs {N_FOIL_STATES} values per foil, got {n_foil}")
        for name, shape in (
            ("eta", (3,)),
            ("nu", (3,)),
            ("theta_rad", (n,)),
            ("theta_dot_radps", (n,)),
            ("foil_states", (n_foil,)),
        ):
            value = getattr(self, name)
            # read-only, and contiguous float64: the compiled step takes it as it is (another
            # layout or type would be compiled anew, sitl_plant/compiled.py)
            if not (
                isinstance(value, np.ndarray)
                and value.shape == shape
                and value.dtype == _FLOAT64
                and value.flags.c_contiguous
                and not value.flags.writeable
            ):
                object.__setattr__(self, name, _frozen_array(value, shape))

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
    ) -> PlantState:
        """The state `plant.step` returns, without `__post_init__`'s checks: its arrays are
        read-only, contiguous float64 views of the compiled step's one vector, of the sizes
        its config gives — what the checks would find (a quarter of the Python around the
        compiled step went to them)."""
        state = object.__new__(cls)
        state.__dict__.update(
            time_usec=time_usec,
            eta=eta,
            nu=nu,
            theta_rad=theta_rad,
            wall_contacts=wall_contacts,
            in_contact=in_contact,
            theta_dot_radps=theta_dot_radps,
            foil_states=foil_states,
        )
        return state

    @classmethod
    def initial(
        cls,
        x_m: float = 1.0,
        y_m: float = 1.0,
        psi_rad: float = 0.0,
        u_mps: float = 0.0,
        theta_rad: tuple[float, ...] | None = None,
        n_joints: int = DOLPHIN_JOINTS,
        n_foils: int = DOLPHIN_FOILS,
    ) -> PlantState:
        """A robot at rest (or gliding at u_mps) at (x_m, y_m) heading psi_rad, t = 0.

        The default pose is 1 m into the pool from its south-west corner, heading north
        along its length. The joints are still and the foils carry no circulation. The
        counts are the dolphin's unless given (`PlantConfig.initial_state` gives its own).
        """
        theta = np.zeros(n_joints) if theta_rad is None else np.asarray(theta_rad, float)
        return cls(
            time_usec=0,
            eta=np.array((x_m, y_m, wrap_pi(psi_rad))),
            nu=np.array((u_mps, 0.0, 0.0)),
            theta_rad=theta,
            theta_dot_radps=np.zeros(theta.shape[0]),
            foil_states=np.array(FOIL_AT_REST * n_foils),
        )

    @property
    def t_s(self) -> float:
        """Simulation time [s]."""
        return self.time_usec * 1e-6


@dataclass(frozen=True)
class TruthState:
    """Ground truth at one instant (what HIL_STATE_QUATERNION publishes; firmware never reads)."""

    time_usec: int  # simulation clock [µs]
    t_s: float  # simulation time [s]
    x_m: float  # north position of the GPS antenna on the head [m] NED (geometry.py)
    y_m: float  # east position [m] NED
    psi_rad: float  # heading of the head link [rad], (−π, π], clockwise from north
    u_mps: float  # surge velocity of the antenna [m/s], head frame
    v_mps: float  # sway velocity of the antenna [m/s], head frame, + starboard
    r_radps: float  # yaw rate [rad/s], + nose to starboard
    joint_rad: tuple[float, ...]  # joint angles in the vehicle's joint order [rad]
    wall_contacts: int  # wall contact events so far [-]

    @classmethod
    def from_state(cls, state: PlantState, antenna_x_b_m: float = 0.0) -> TruthState:
        """Project a `PlantState` onto the truth message: the pose and velocity of the point
        ``antenna_x_b_m`` [m] ahead of the body origin on its x axis (the GPS antenna)."""
        x, y, psi = state.eta.tolist()  # Python floats, the same values
        u, v, r = state.nu.tolist()
        c, s = math.cos(psi), math.sin(psi)
        return cls(
            time_usec=state.time_usec,
            t_s=state.t_s,
            x_m=x + c * antenna_x_b_m,
            y_m=y + s * antenna_x_b_m,
            psi_rad=psi,
            u_mps=u,
            v_mps=v + r * antenna_x_b_m,
            r_radps=r,
            joint_rad=tuple(state.theta_rad.tolist()),
            wall_contacts=state.wall_contacts,
        )
