"""Extended Kalman filter for the planar motion: GPS-like position, compass and gyro.

Built on ``filterpy.kalman.ExtendedKalmanFilter``. filterpy's ``predict`` is linear
(x ← F x), so the nonlinear process model is supplied by overriding ``predict_x`` and F is
set to its Jacobian before every prediction; the update is filterpy's, which already uses
the Joseph form P = (I − KH) P (I − KH)ᵀ + K R Kᵀ (run by ``PlanarEKF.update_with``: the same
algebra without filterpy's per-call overhead, docs/performance.md). Around it this module
adds what the vehicle needs: chi-square innovation gating per measurement type, heading
residuals wrapped to (−π, π], dead reckoning through GPS dropouts, and a divergence monitor
whose verdict the controller turns into the estimator failsafe.

State (``Ix``), NED world frame and body axes as in docs/interface.md::

    x = [x_n, y_n, ψ, u, v, r, b_g]
        north [m], east [m], heading [rad], surge [m/s], sway [m/s], yaw rate [rad/s],
        gyro bias [rad/s]

Process model (kinematic, constant body velocity and yaw rate driven by white noise),
integrated at the heading of the step's midpoint ψ_m = ψ + r·dt/2 so that a steady turn
is propagated without the first-order lag of forward Euler::

    x_n' = x_n + dt (u cos ψ_m − v sin ψ_m)      u' = u + w_u
    y_n' = y_n + dt (u sin ψ_m + v cos ψ_m)      v' = v + w_v
    ψ'   = ψ + dt r                              r' = r + w_r,   b_g' = b_g + w_b

Measurements::

    GPS fix     z = [x_n, y_n] − τ R(ψ)[u, v]   (τ = age of the fix at the frame's time)
    compass     z = ψ                           (residual wrapped)
    gyro        z = r + b_g

Why these states: sway v is there because the body origin slides sideways in turns (β of
tens of degrees in the plant's turning trials) and because a constant compass error (the
hard-iron residual) is, for dead reckoning, the same thing as a sideslip; without v both
would show as a cross-track drift of u·β·t during a GPS dropout. The gyro bias b_g is
observable (the compass measures ψ, the gyro its rate) and matters when the compass is
invalid. Velocities are body-frame so that dead reckoning turns with the measured heading.
docs/ekf.md derives every default.

The module does no I/O and reads no clock; time comes with the frames.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from enum import IntEnum

import numpy as np
import numpy.typing as npt
from filterpy.kalman import ExtendedKalmanFilter
from scipy.linalg import inv as _scipy_inv  # what filterpy's update inverts S with

from firmware_py.angles import wrap_pi
from firmware_py.messages import NavState, PositionFix, SensorFrame

FloatArray = npt.NDArray[np.float64]


class Ix(IntEnum):
    """Indices of the state vector."""

    X = 0  # north position [m]
    Y = 1  # east position [m]
    PSI = 2  # heading ψ [rad], (−π, π]
    U = 3  # surge velocity over ground [m/s], body x
    V = 4  # sway velocity over ground [m/s], body y (+ starboard)
    R = 5  # yaw rate [rad/s]
    BG = 6  # gyro z bias [rad/s]


N_STATES = len(Ix)
MAX_PREDICT_STEP_S = 0.05  # longer gaps are predicted in substeps (heading change ≤ 0.03 rad)
MAX_FIX_AGE_S = 0.5  # a fix older than this at arrival is not fused (counted as stale)
# While the position σ exceeds this many fix σ (dead reckoning after a dropout), a fix is
# fused only when the next one agrees with it: the gate is then > 1 m wide, and a burst of
# outliers would otherwise be taken as the end of the dropout (docs/ekf.md).
CONFIRM_SIGMA_RATIO = 2.0


# -- configuration -----------------------------------------------------------------------
@dataclass(frozen=True)
class EkfConfig:
    """EKF tuning, SI units (``firmware_py.config.ekf_config`` builds it from parameters).

    Noise values are 1σ per sample; process noise values are square roots of white-noise
    spectral densities, so Q scales with the step and substeps do not change the filter.
    docs/ekf.md derives each default.

    gps_sigma_m : fix noise per axis [m]; plant: 0.1.
    heading_sigma_rad : compass heading error [rad]; plant: 0.010 white + 0.017 hard iron.
    gyro_sigma_radps : gyro noise per 50 Hz sample [rad/s]; plant: 0.002.
    gyro_bias_init_radps : uncertainty of the power-up gyro bias [rad/s]; plant: 0.005.
    q_acc : surge and sway acceleration noise density [m/s²/√Hz]; 0.045.
    q_yaw : yaw acceleration noise density [rad/s²/√Hz]; 4.2 (body bending is fast).
    q_gyro_bias : gyro bias random walk [rad/s/√s]; 1.7e-5.
    gate_sigma : innovation gate, as the number of standard deviations of a scalar
        measurement; the chi-square threshold of an m-dimensional measurement is the one
        with the same tail probability (k² for m = 1, −2 ln p for m = 2).
    reject_timeout_s : a measurement type whose every sample is rejected for this long
        means the filter disagrees with its sensor: divergence.
    pos_sigma_max_m, heading_sigma_max_rad : covariance blow-up limits (1σ, position along
        its major axis) beyond which the estimate is not fit to steer on.
    init_speed_sigma_mps : uncertainty of u and v at initialisation (they start at 0) [m/s].
    """

    gps_sigma_m: float = 0.1
    heading_sigma_rad: float = math.radians(1.1)
    gyro_sigma_radps: float = math.radians(0.115)
    gyro_bias_init_radps: float = math.radians(0.3)
    q_acc: float = 0.045
    q_yaw: float = math.radians(243.0)
    q_gyro_bias: float = math.radians(0.001)
    gate_sigma: float = 4.0
    reject_timeout_s: float = 5.0
    pos_sigma_max_m: float = 2.0
    heading_sigma_max_rad: float = math.radians(30.0)
    init_speed_sigma_mps: float = 0.6

    def __post_init__(self) -> None:
        positive = (
            "gps_sigma_m",
            "heading_sigma_rad",
            "gyro_sigma_radps",
            "gyro_bias_init_radps",
            "q_acc",
            "q_yaw",
            "gate_sigma",
            "reject_timeout_s",
            "pos_sigma_max_m",
            "heading_sigma_max_rad",
            "init_speed_sigma_mps",
        )
        for name in positive:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"EKF {name} must be positive and finite, got {value}")
        if not (math.isfinite(self.q_gyro_bias) and self.q_gyro_bias >= 0.0):
            raise ValueError(f"EKF q_gyro_bias must be ≥ 0 and finite, got {self.q_gyro_bias}")


def gate_threshold(gate_sigma: float, dim: int) -> float:
    """Chi-square threshold on the NIS of a ``dim``-dimensional innovation (1 or 2) with the
    tail probability of a ``gate_sigma``-σ scalar gate, p = erfc(k/√2)."""
    if dim == 1:
        return gate_sigma * gate_sigma
    if dim == 2:
        p = math.erfc(gate_sigma / math.sqrt(2.0))
        return -2.0 * math.log(max(p, 1e-300))  # χ²₂ survival function is exp(−t/2)
    raise ValueError(f"gate_threshold supports 1- and 2-D measurements, got {dim}")


# -- models (pure functions of a (7, 1) state column) --------------------------------------
def process_model(x: FloatArray, dt_s: float) -> FloatArray:
    """f(x, dt): the state after ``dt_s`` [s] (ψ wrapped)."""
    psi, u, v, r = float(x[Ix.PSI, 0]), float(x[Ix.U, 0]), float(x[Ix.V, 0]), float(x[Ix.R, 0])
    psi_m = psi + 0.5 * r * dt_s
    c, s = math.cos(psi_m), math.sin(psi_m)
    out = x.copy()
    out[Ix.X, 0] += dt_s * (u * c - v * s)
    out[Ix.Y, 0] += dt_s * (u * s + v * c)
    out[Ix.PSI, 0] = wrap_pi(psi + dt_s * r)
    return out


def process_jacobian(x: FloatArray, dt_s: float) -> FloatArray:
    """F = ∂f/∂x at (x, dt), (7, 7)."""
    psi, u, v, r = float(x[Ix.PSI, 0]), float(x[Ix.U, 0]), float(x[Ix.V, 0]), float(x[Ix.R, 0])
    psi_m = psi + 0.5 * r * dt_s
    c, s = math.cos(psi_m), math.sin(psi_m)
    v_n = u * c - v * s  # north velocity at the midpoint heading [m/s]
    v_e = u * s + v * c  # east velocity [m/s]
    f = np.eye(N_STATES)
    f[Ix.X, Ix.PSI] = -dt_s * v_e
    f[Ix.X, Ix.U] = dt_s * c
    f[Ix.X, Ix.V] = -dt_s * s
    f[Ix.X, Ix.R] = -0.5 * dt_s * dt_s * v_e
    f[Ix.Y, Ix.PSI] = dt_s * v_n
    f[Ix.Y, Ix.U] = dt_s * s
    f[Ix.Y, Ix.V] = dt_s * c
    f[Ix.Y, Ix.R] = 0.5 * dt_s * dt_s * v_n
    f[Ix.PSI, Ix.R] = dt_s
    return f


def process_noise(dt_s: float, cfg: EkfConfig) -> FloatArray:
    """Q over ``dt_s``: white noise densities on u, v, r, b_g integrated over the step."""
    q = np.zeros((N_STATES, N_STATES))
    q[Ix.U, Ix.U] = q[Ix.V, Ix.V] = cfg.q_acc**2 * dt_s
    q[Ix.R, Ix.R] = cfg.q_yaw**2 * dt_s
    q[Ix.BG, Ix.BG] = cfg.q_gyro_bias**2 * dt_s
    return q


def gps_model(x: FloatArray, age_s: float = 0.0) -> FloatArray:
    """h_gps: where the state puts the vehicle ``age_s`` [s] before now, (2, 1) [m]."""
    psi, u, v = float(x[Ix.PSI, 0]), float(x[Ix.U, 0]), float(x[Ix.V, 0])
    c, s = math.cos(psi), math.sin(psi)
    return np.array(
        [
            [float(x[Ix.X, 0]) - age_s * (u * c - v * s)],
            [float(x[Ix.Y, 0]) - age_s * (u * s + v * c)],
        ]
    )


def gps_jacobian(x: FloatArray, age_s: float = 0.0) -> FloatArray:
    """H_gps = ∂h_gps/∂x, (2, 7)."""
    psi, u, v = float(x[Ix.PSI, 0]), float(x[Ix.U, 0]), float(x[Ix.V, 0])
    c, s = math.cos(psi), math.sin(psi)
    h = np.zeros((2, N_STATES))
    h[0, Ix.X] = h[1, Ix.Y] = 1.0
    h[0, Ix.PSI] = age_s * (u * s + v * c)
    h[0, Ix.U] = -age_s * c
    h[0, Ix.V] = age_s * s
    h[1, Ix.PSI] = -age_s * (u * c - v * s)
    h[1, Ix.U] = -age_s * s
    h[1, Ix.V] = -age_s * c
    return h


_H_HEADING = np.zeros((1, N_STATES))
_H_HEADING[0, Ix.PSI] = 1.0
_H_HEADING.setflags(write=False)
_H_GYRO = np.zeros((1, N_STATES))
_H_GYRO[0, Ix.R] = _H_GYRO[0, Ix.BG] = 1.0
_H_GYRO.setflags(write=False)


def heading_model(x: FloatArray) -> FloatArray:
    """h_psi = ψ, (1, 1) [rad]."""
    return np.array([[float(x[Ix.PSI, 0])]])


def heading_jacobian(x: FloatArray) -> FloatArray:
    """H_psi, (1, 7)."""
    return _H_HEADING


def gyro_model(x: FloatArray) -> FloatArray:
    """h_gyro = r + b_g, (1, 1) [rad/s]."""
    return np.array([[float(x[Ix.R, 0]) + float(x[Ix.BG, 0])]])


def gyro_jacobian(x: FloatArray) -> FloatArray:
    """H_gyro, (1, 7)."""
    return _H_GYRO


def heading_residual(z: FloatArray, hx: FloatArray) -> FloatArray:
    """z − h(x) for angles, wrapped to (−π, π] (filterpy's ``residual=`` hook)."""
    return np.array([[wrap_pi(float(z[0, 0]) - float(hx[0, 0]))]])


def _nis(y: FloatArray, s: FloatArray) -> float:
    """yᵀ S⁻¹ y for a 1- or 2-D innovation, in closed form (NaN if S is singular)."""
    if len(y) == 1:
        s00 = float(s[0, 0])
        return float(y[0, 0]) ** 2 / s00 if s00 > 0.0 else math.nan
    a, b, c, d = float(s[0, 0]), float(s[0, 1]), float(s[1, 0]), float(s[1, 1])
    det = a * d - b * c
    if not det > 0.0:
        return math.nan
    e0, e1 = float(y[0, 0]), float(y[1, 0])
    return (d * e0 * e0 - (b + c) * e0 * e1 + a * e1 * e1) / det


def _subtract(z: FloatArray, hx: FloatArray) -> FloatArray:
    return z - hx


Residual = Callable[[FloatArray, FloatArray], FloatArray]


# -- filterpy with the nonlinear prediction ---------------------------------------------------
class PlanarEKF(ExtendedKalmanFilter):  # type: ignore[misc]  # filterpy ships no type hints
    """filterpy's EKF with ``predict_x`` replaced by the kinematic process model.

    Set ``dt_s`` (and F, Q) before calling ``predict``; ``EkfEstimator._predict`` does.
    """

    # filterpy's attributes that this module uses, typed for mypy
    x: FloatArray  # state column (7, 1)
    P: FloatArray  # covariance (7, 7)
    F: FloatArray  # process Jacobian of the current step (7, 7)
    Q: FloatArray  # process noise of the current step (7, 7)

    def __init__(self) -> None:
        super().__init__(dim_x=N_STATES, dim_z=1)
        self.dt_s = 0.0

    def predict_x(self, u: object = 0) -> None:
        self.x = process_model(self.x, self.dt_s)

    def update_with(
        self, z: FloatArray, h: FloatArray, hx: FloatArray, r: FloatArray, residual: Residual
    ) -> None:
        """``ExtendedKalmanFilter.update(z, lambda x: h, lambda x: hx, R=r, residual=...)``
        line for line — the same numpy operations in the same order, so the same bits —
        without what costs more than the algebra at this size: scipy's general inverse
        of a 1×1 innovation covariance (a reciprocal, which is what LAPACK's getri
        computes for it; tests/firmware/test_ekf.py compares with filterpy's update) and
        the deepcopy of z. A 2×2 S (the GPS fix) still goes through scipy's inverse."""
        p_ht = np.dot(self.P, h.T)
        self.S = np.dot(h, p_ht) + r
        self.SI = 1.0 / self.S if self.S.shape == (1, 1) else _scipy_inv(self.S)
        self.K = p_ht.dot(self.SI)
        self.y = residual(z, hx)
        self.x = self.x + np.dot(self.K, self.y)
        i_kh = self._I - np.dot(self.K, h)
        self.P = np.dot(i_kh, self.P).dot(i_kh.T) + np.dot(self.K, r).dot(self.K.T)
        self._log_likelihood = None
        self._likelihood = None
        self._mahalanobis = None
        self.z = z.copy()
        self.x_post = self.x.copy()
        self.P_post = self.P.copy()


# -- health ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class InnovationStats:
    """What the gate saw of one measurement type."""

    innovation: tuple[float, ...]  # last residual z − h(x) [m] (GPS) / [rad] / [rad/s]
    nis: float  # last normalised innovation squared yᵀ S⁻¹ y [-]; NaN before the first
    test_ratio: float  # nis / gate threshold [-]; > 1 means the sample was rejected
    accepted: int  # samples fused
    rejected: int  # samples refused by the gate
    invalid: int  # samples skipped as NaN / infinite (or, for GPS, stale or repeated)


@dataclass(frozen=True)
class EkfHealth:
    """The estimator's verdict on itself, for the failsafe and ESTIMATOR_STATUS."""

    healthy: bool  # False once the filter has diverged (latched until reset())
    reason: str  # why it is unhealthy; "" when healthy
    initialised: bool  # a first fix and heading have been taken
    gps: InnovationStats
    heading: InnovationStats
    gyro: InnovationStats
    pos_sigma_m: float  # 1σ position uncertainty along its major axis [m]
    psi_sigma_rad: float  # 1σ heading uncertainty [rad]
    since_fix_s: float  # time since the last fused fix (dead reckoning) [s]; NaN if none
    gps_unconfirmed: int  # fixes held for confirmation that the next fix contradicted
    bad_dt: int  # updates whose dt was NaN, infinite or negative (not predicted)
    repeated_frames: int  # frames seen twice (same time_usec): samples not fused again
    divergences: int  # times divergence was detected since construction


@dataclass(frozen=True)
class EkfEstimate:
    """The full state estimate with its 1σ uncertainties."""

    time_usec: int  # [µs]
    x_m: float  # north [m]
    y_m: float  # east [m]
    psi_rad: float  # heading [rad], (−π, π]
    u_mps: float  # surge [m/s]
    v_mps: float  # sway [m/s], + starboard
    r_radps: float  # yaw rate [rad/s]
    gyro_bias_radps: float  # [rad/s]
    vn_mps: float  # north velocity [m/s]
    ve_mps: float  # east velocity [m/s]
    sigma: tuple[float, ...]  # 1σ of each state, in ``Ix`` order [SI units of the state]
    valid: bool  # initialised and healthy


class _Channel:
    """Mutable bookkeeping of one measurement type."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.innovation: tuple[float, ...] = ()
        self.nis = math.nan
        self.test_ratio = math.nan
        self.accepted = 0
        self.rejected = 0
        self.invalid = 0
        self.rejecting_since_usec: int | None = None

    def snapshot(self) -> InnovationStats:
        return InnovationStats(
            self.innovation, self.nis, self.test_ratio, self.accepted, self.rejected, self.invalid
        )


# -- the estimator --------------------------------------------------------------------------
class EkfEstimator:
    """The ``Estimator`` of the control tick: ``update(frame, dt) -> NavState``.

    ``NavState.valid`` is False until a frame brings both a position fix and a compass
    heading (the filter starts there), and again once the filter is found diverged: a
    non-finite state or covariance, a covariance that is not positive definite, position or
    heading uncertainty above its limit, or one measurement type rejected for
    ``reject_timeout_s``. Divergence latches (``health.reason`` says why) until ``reset()``.
    NaN inputs are never fused; they are counted per type. A NaN heading is the compass's
    way of saying "invalid" and is not a fault by itself.
    """

    def __init__(self, config: EkfConfig | None = None) -> None:
        self.kf = PlanarEKF()
        self._divergences = 0
        self.configure(config if config is not None else EkfConfig())
        self.reset()

    def configure(self, config: EkfConfig) -> None:
        """Take new tuning (parameters changed); the estimate is kept."""
        self.config = config
        self._r_gps = np.eye(2) * config.gps_sigma_m**2
        self._r_heading = np.array([[config.heading_sigma_rad**2]])
        self._r_gyro = np.array([[config.gyro_sigma_radps**2]])
        self._gate = {
            1: gate_threshold(config.gate_sigma, 1),
            2: gate_threshold(config.gate_sigma, 2),
        }

    def reset(self) -> None:
        """Forget everything but the tuning: wait for a new fix and heading."""
        self.kf.x = np.zeros((N_STATES, 1))
        self.kf.P = np.eye(N_STATES)
        self.initialised = False
        self._reason = ""
        self._time_usec = 0
        self._last_fix_usec: int | None = None  # the last fix fused
        self._last_seen_fix_usec: int | None = None  # the last fix received (duplicates)
        self._held_fix: PositionFix | None = None  # waiting for a confirming fix
        self._unconfirmed = 0
        self._bad_dt = 0
        self._frames = 0
        self._repeated = 0
        self.gps = _Channel("gps")
        self.heading = _Channel("heading")
        self.gyro = _Channel("gyro")

    # -- public views -----------------------------------------------------------------------
    @property
    def valid(self) -> bool:
        return self.initialised and not self._reason

    @property
    def health(self) -> EkfHealth:
        return EkfHealth(
            healthy=not self._reason,
            reason=self._reason,
            initialised=self.initialised,
            gps=self.gps.snapshot(),
            heading=self.heading.snapshot(),
            gyro=self.gyro.snapshot(),
            pos_sigma_m=self._pos_sigma_m() if self.initialised else math.nan,
            psi_sigma_rad=self._sigma(Ix.PSI) if self.initialised else math.nan,
            since_fix_s=(
                (self._time_usec - self._last_fix_usec) * 1e-6
                if self._last_fix_usec is not None
                else math.nan
            ),
            gps_unconfirmed=self._unconfirmed,
            bad_dt=self._bad_dt,
            repeated_frames=self._repeated,
            divergences=self._divergences,
        )

    @property
    def estimate(self) -> EkfEstimate:
        x = self.kf.x[:, 0]
        psi, u, v = float(x[Ix.PSI]), float(x[Ix.U]), float(x[Ix.V])
        c, s = math.cos(psi), math.sin(psi)
        diag = np.diag(self.kf.P)
        return EkfEstimate(
            time_usec=self._time_usec,
            x_m=float(x[Ix.X]),
            y_m=float(x[Ix.Y]),
            psi_rad=psi,
            u_mps=u,
            v_mps=v,
            r_radps=float(x[Ix.R]),
            gyro_bias_radps=float(x[Ix.BG]),
            vn_mps=u * c - v * s,
            ve_mps=u * s + v * c,
            sigma=tuple(math.sqrt(d) if d >= 0.0 else math.nan for d in diag),
            valid=self.valid,
        )

    # -- the tick ---------------------------------------------------------------------------
    def update(self, frame: SensorFrame, dt_s: float) -> NavState:
        """Predict over ``dt_s`` [s], fuse what ``frame`` brings, return the estimate.

        A frame whose ``time_usec`` equals the previous one's (real-time runs may tick twice
        on the latest sample) is predicted over but its samples are not fused again.
        """
        repeated = frame.time_usec == self._time_usec and self._frames > 0
        self._time_usec = frame.time_usec
        self._frames += 1
        if self._reason:
            return NavState.invalid(frame.time_usec)
        if not self.initialised:
            self._try_initialise(frame)
            return self._nav(frame.time_usec)
        if not (math.isfinite(dt_s) and dt_s >= 0.0):
            self._bad_dt += 1
        elif dt_s > 0.0:
            self._predict(dt_s)
        if repeated:
            self._repeated += 1
        else:
            self._fuse_gyro(frame.gyro_z_radps)
            self._fuse_heading(frame.heading_rad)
        if frame.fix is not None:  # a repeated fix is recognised by its own time stamp
            self._fuse_fix(frame.fix, frame.time_usec)
        # The Cholesky test costs ~5 µs: at the fix rate, where P shrinks most, is enough.
        self._check_divergence(full=frame.fix is not None)
        return self._nav(frame.time_usec)

    def _nav(self, time_usec: int) -> NavState:
        if not self.valid:
            return NavState.invalid(time_usec)
        x = self.kf.x
        psi, u, v = float(x[Ix.PSI, 0]), float(x[Ix.U, 0]), float(x[Ix.V, 0])
        c, s = math.cos(psi), math.sin(psi)
        return NavState(
            time_usec=time_usec,
            x_m=float(x[Ix.X, 0]),
            y_m=float(x[Ix.Y, 0]),
            psi_rad=psi,
            r_radps=float(x[Ix.R, 0]),
            valid=True,
            vn_mps=u * c - v * s,
            ve_mps=u * s + v * c,
        )

    def _try_initialise(self, frame: SensorFrame) -> None:
        fix, psi = frame.fix, frame.heading_rad
        if not (fix is not None and math.isfinite(fix.x_m) and math.isfinite(fix.y_m)):
            return
        if not math.isfinite(psi):
            return
        cfg = self.config
        gyro = frame.gyro_z_radps if math.isfinite(frame.gyro_z_radps) else 0.0
        x = np.zeros((N_STATES, 1))
        x[Ix.X, 0], x[Ix.Y, 0], x[Ix.PSI, 0], x[Ix.R, 0] = fix.x_m, fix.y_m, wrap_pi(psi), gyro
        p = np.zeros((N_STATES, N_STATES))
        p[Ix.X, Ix.X] = p[Ix.Y, Ix.Y] = cfg.gps_sigma_m**2
        p[Ix.PSI, Ix.PSI] = cfg.heading_sigma_rad**2
        p[Ix.U, Ix.U] = p[Ix.V, Ix.V] = cfg.init_speed_sigma_mps**2
        # r starts at the gyro reading, so its error is minus the unknown bias (plus noise)
        sb2 = cfg.gyro_bias_init_radps**2
        p[Ix.R, Ix.R] = sb2 + cfg.gyro_sigma_radps**2
        p[Ix.BG, Ix.BG] = sb2
        p[Ix.R, Ix.BG] = p[Ix.BG, Ix.R] = -sb2
        self.kf.x, self.kf.P = x, p
        self.initialised = True
        self._last_fix_usec = self._last_seen_fix_usec = fix.time_usec
        self.gps.accepted += 1
        self.heading.accepted += 1

    def _predict(self, dt_s: float) -> None:
        n = max(1, math.ceil(dt_s / MAX_PREDICT_STEP_S - 1e-9))
        h = dt_s / n
        kf = self.kf
        kf.dt_s = h
        kf.Q = process_noise(h, self.config)
        for _ in range(n):
            kf.F = process_jacobian(kf.x, h)  # at the prior, before predict_x moves x
            kf.predict()

    def _fuse(
        self,
        channel: _Channel,
        z: FloatArray,
        h: FloatArray,
        hx: FloatArray,
        r: FloatArray,
        residual: Residual,
    ) -> bool:
        """Gate one measurement and, if it passes, let filterpy fuse it (Joseph form)."""
        kf = self.kf
        y = residual(z, hx)
        nis = _nis(y, h @ kf.P @ h.T + r)
        threshold = self._gate[len(z)]
        channel.innovation = tuple(float(e) for e in y[:, 0])
        channel.nis = nis
        channel.test_ratio = nis / threshold
        if not nis <= threshold:  # also refuses a NaN NIS
            channel.rejected += 1
            if channel.rejecting_since_usec is None:
                channel.rejecting_since_usec = self._time_usec
            elif (
                self._time_usec - channel.rejecting_since_usec >= self.config.reject_timeout_s * 1e6
            ):
                self._diverged(
                    f"{channel.name}: every sample rejected for "
                    f"{(self._time_usec - channel.rejecting_since_usec) * 1e-6:.1f} s"
                )
            return False
        kf.update_with(z, h, hx, r, residual)
        kf.x[Ix.PSI, 0] = wrap_pi(float(kf.x[Ix.PSI, 0]))
        kf.P = 0.5 * (kf.P + kf.P.T)
        channel.accepted += 1
        channel.rejecting_since_usec = None
        return True

    def _fuse_gyro(self, gyro_radps: float) -> None:
        if not math.isfinite(gyro_radps):
            self.gyro.invalid += 1
            return
        x = self.kf.x
        self._fuse(
            self.gyro,
            np.array([[gyro_radps]]),
            _H_GYRO,
            gyro_model(x),
            self._r_gyro,
            _subtract,
        )

    def _fuse_heading(self, psi_rad: float) -> None:
        if not math.isfinite(psi_rad):
            self.heading.invalid += 1
            return
        x = self.kf.x
        self._fuse(
            self.heading,
            np.array([[wrap_pi(psi_rad)]]),
            _H_HEADING,
            heading_model(x),
            self._r_heading,
            heading_residual,
        )

    def _fuse_fix(self, fix: PositionFix, now_usec: int) -> None:
        """Gate and fuse one fix; after a long dead reckoning, only a confirmed one."""
        fresh = self._last_seen_fix_usec is None or fix.time_usec > self._last_seen_fix_usec
        finite = math.isfinite(fix.x_m) and math.isfinite(fix.y_m)
        if not (finite and fresh and (now_usec - fix.time_usec) * 1e-6 <= MAX_FIX_AGE_S):
            self.gps.invalid += 1
            return
        self._last_seen_fix_usec = fix.time_usec
        if self._pos_sigma_m() > CONFIRM_SIGMA_RATIO * self.config.gps_sigma_m:
            # The gate is now wide enough to let an outlier in, and one fix would pull the
            # estimate all the way to it: fuse only once a second fix agrees with the first.
            held, self._held_fix = self._held_fix, fix
            if held is not None and (now_usec - held.time_usec) * 1e-6 > MAX_FIX_AGE_S:
                self._unconfirmed += 1
                held = None
            if held is None:
                return
            if not self._fixes_agree(held, fix):
                self._unconfirmed += 1
                return
            self._held_fix = None
            self._fuse_one_fix(held, now_usec)
        elif self._held_fix is not None:
            self._unconfirmed += 1
            self._held_fix = None
        self._fuse_one_fix(fix, now_usec)

    def _fuse_one_fix(self, fix: PositionFix, now_usec: int) -> None:
        age_s = max(0.0, (now_usec - fix.time_usec) * 1e-6)
        x = self.kf.x
        if self._fuse(
            self.gps,
            np.array([[fix.x_m], [fix.y_m]]),
            gps_jacobian(x, age_s),
            gps_model(x, age_s),
            self._r_gps,
            _subtract,
        ):
            self._last_fix_usec = fix.time_usec

    def _fixes_agree(self, first: PositionFix, second: PositionFix) -> bool:
        """Chi-square test of the displacement between two fixes against the estimated
        velocity: d = Δz − Δt·v_n, Cov(d) = 2R + Δt² J P Jᵀ with J = ∂v_n/∂(ψ, u, v)."""
        dt_s = (second.time_usec - first.time_usec) * 1e-6
        x = self.kf.x
        psi, u, v = float(x[Ix.PSI, 0]), float(x[Ix.U, 0]), float(x[Ix.V, 0])
        c, s = math.cos(psi), math.sin(psi)
        v_n, v_e = u * c - v * s, u * s + v * c
        d = np.array([[second.x_m - first.x_m - dt_s * v_n], [second.y_m - first.y_m - dt_s * v_e]])
        j = np.zeros((2, N_STATES))
        j[0, Ix.PSI], j[0, Ix.U], j[0, Ix.V] = -v_e, c, -s
        j[1, Ix.PSI], j[1, Ix.U], j[1, Ix.V] = v_n, s, c
        cov = 2.0 * self._r_gps + dt_s * dt_s * (j @ self.kf.P @ j.T)
        return _nis(d, cov) <= self._gate[2]

    # -- divergence -------------------------------------------------------------------------
    def _sigma(self, i: Ix) -> float:
        d = float(self.kf.P[i, i])
        return math.sqrt(d) if d >= 0.0 else math.nan

    def _pos_sigma_m(self) -> float:
        p = self.kf.P
        a, b, d = float(p[Ix.X, Ix.X]), float(p[Ix.X, Ix.Y]), float(p[Ix.Y, Ix.Y])
        major = 0.5 * (a + d) + math.sqrt(0.25 * (a - d) ** 2 + b * b)
        return math.sqrt(major) if major >= 0.0 else math.nan

    def _diverged(self, reason: str) -> None:
        if not self._reason:
            self._reason = reason
            self._divergences += 1

    def _check_divergence(self, full: bool = True) -> None:
        """Latch a divergence reason; ``full`` adds the positive-definiteness test."""
        if self._reason:
            return
        x, p = self.kf.x, self.kf.P
        if not (np.isfinite(x).all() and np.isfinite(p).all()):
            self._diverged("non-finite state or covariance")
            return
        if not bool((np.diag(p) > 0.0).all()):
            self._diverged("covariance not positive definite")
            return
        if full:
            try:
                np.linalg.cholesky(p)
            except np.linalg.LinAlgError:
                self._diverged("covariance not positive definite")
                return
        cfg = self.config
        pos_sigma = self._pos_sigma_m()
        if pos_sigma > cfg.pos_sigma_max_m:
            since = self.health.since_fix_s
            self._diverged(
                f"position uncertainty {pos_sigma:.2f} m above {cfg.pos_sigma_max_m:.2f} m "
                f"({since:.1f} s since the last fix)"
            )
            return
        psi_sigma = self._sigma(Ix.PSI)
        if psi_sigma > cfg.heading_sigma_max_rad:
            self._diverged(
                f"heading uncertainty {math.degrees(psi_sigma):.1f}° > "
                f"{math.degrees(cfg.heading_sigma_max_rad):.1f}°"
            )
