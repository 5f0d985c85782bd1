"""Extended Kalman filter for the planar motion: GPS-like position, compass and gyro.

Built on ``filterpy.kalman.ExtendedKalmanFilter``. filterpy's ``predict`` is linear
(x ← F x), so the nonlinear process model is supplied by overriding ``predict_x`` and F is
set to its Jacobian before every prediction; the update is filterpy's, which already uses
the Joseph form P = (I − KH) P (I − KH)ᵀ + K R Kᵀ (run by ``PlanarEKF.innovate`` and
``update_with``: the same algebra without filterpy's per-call overhead, into the filter's own
arrays, docs/performance.md). filterpy's EKF module is loaded alone, without the rest of
filterpy and scipy.stats (``filterpy_ekf``). Around it this module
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

The package does no I/O and reads no clock; time comes with the frames.

The package, by stage: ``tuning`` (``EkfConfig``, the gate), ``model`` (the process and
measurement models and their Jacobians, pure functions of the state column), ``filter``
(filterpy's EKF with the nonlinear prediction), ``health`` (what the filter reports of
itself) and ``estimator`` (``EkfEstimator``: predict, fuse, check, per frame).
"""

from firmware_py.ekf.estimator import (
    CONFIRM_SIGMA_RATIO,
    MAX_FIX_AGE_S,
    MAX_PREDICT_STEP_S,
    EkfEstimator,
)
from firmware_py.ekf.filter import PlanarEKF
from firmware_py.ekf.health import EkfEstimate, EkfHealth, InnovationStats
from firmware_py.ekf.model import (
    N_STATES,
    FloatArray,
    Ix,
    Residual,
    gps_jacobian,
    gps_model,
    gyro_jacobian,
    gyro_model,
    heading_jacobian,
    heading_model,
    heading_residual,
    process_jacobian,
    process_model,
    process_noise,
)
from firmware_py.ekf.tuning import EkfConfig, gate_threshold

__all__ = [
    "CONFIRM_SIGMA_RATIO",
    "MAX_FIX_AGE_S",
    "MAX_PREDICT_STEP_S",
    "N_STATES",
    "EkfConfig",
    "EkfEstimate",
    "EkfEstimator",
    "EkfHealth",
    "FloatArray",
    "InnovationStats",
    "Ix",
    "PlanarEKF",
    "Residual",
    "gate_threshold",
    "gps_jacobian",
    "gps_model",
    "gyro_jacobian",
    "gyro_model",
    "heading_jacobian",
    "heading_model",
    "heading_residual",
    "process_jacobian",
    "process_model",
    "process_noise",
]
