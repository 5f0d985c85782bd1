"""The EKF's models: the state (``Ix``), the kinematic process model and the GPS, compass
and gyro measurement models with their Jacobians — functions of a (7, 1) state column,
equations in the package docstring.

Each returns a new array, or, given ``out``, writes its result into that array and returns
it: the estimator passes the filter's own arrays, so that a tick allocates none (the same
arithmetic either way). A Jacobian's ``out`` must hold the same matrix's structure from
before (identity / zero elsewhere): only the entries that depend on the state are written.
"""

from __future__ import annotations

import math
from enum import IntEnum
from typing import Protocol

import numpy as np
import numpy.typing as npt

from firmware_py.angles import wrap_pi
from firmware_py.ekf.tuning import EkfConfig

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


def process_model(x: FloatArray, dt_s: float, out: FloatArray | None = None) -> FloatArray:
    """f(x, dt): the state after ``dt_s`` [s] (ψ wrapped); ``out`` may be ``x`` itself."""
    psi, u, v, r = float(x[Ix.PSI, 0]), float(x[Ix.U, 0]), float(x[Ix.V, 0]), float(x[Ix.R, 0])
    psi_m = psi + 0.5 * r * dt_s
    c, s = math.cos(psi_m), math.sin(psi_m)
    if out is None:
        out = x.copy()
    elif out is not x:
        np.copyto(out, x)
    out[Ix.X, 0] += dt_s * (u * c - v * s)
    out[Ix.Y, 0] += dt_s * (u * s + v * c)
    out[Ix.PSI, 0] = wrap_pi(psi + dt_s * r)
    return out


def process_jacobian(x: FloatArray, dt_s: float, out: FloatArray | None = None) -> FloatArray:
    """F = ∂f/∂x at (x, dt), (7, 7): the identity but for nine entries."""
    psi, u, v, r = float(x[Ix.PSI, 0]), float(x[Ix.U, 0]), float(x[Ix.V, 0]), float(x[Ix.R, 0])
    psi_m = psi + 0.5 * r * dt_s
    c, s = math.cos(psi_m), math.sin(psi_m)
    v_n = u * c - v * s  # north velocity at the midpoint heading [m/s]
    v_e = u * s + v * c  # east velocity [m/s]
    f = np.eye(N_STATES) if out is None else out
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


def gps_model(x: FloatArray, age_s: float = 0.0, out: FloatArray | None = None) -> FloatArray:
    """h_gps: where the state puts the vehicle ``age_s`` [s] before now, (2, 1) [m]."""
    psi, u, v = float(x[Ix.PSI, 0]), float(x[Ix.U, 0]), float(x[Ix.V, 0])
    c, s = math.cos(psi), math.sin(psi)
    hx = np.empty((2, 1)) if out is None else out
    hx[0, 0] = float(x[Ix.X, 0]) - age_s * (u * c - v * s)
    hx[1, 0] = float(x[Ix.Y, 0]) - age_s * (u * s + v * c)
    return hx


def gps_jacobian(x: FloatArray, age_s: float = 0.0, out: FloatArray | None = None) -> FloatArray:
    """H_gps = ∂h_gps/∂x, (2, 7)."""
    psi, u, v = float(x[Ix.PSI, 0]), float(x[Ix.U, 0]), float(x[Ix.V, 0])
    c, s = math.cos(psi), math.sin(psi)
    h = np.zeros((2, N_STATES)) if out is None else out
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


def heading_model(x: FloatArray, out: FloatArray | None = None) -> FloatArray:
    """h_psi = ψ, (1, 1) [rad]."""
    hx = np.empty((1, 1)) if out is None else out
    hx[0, 0] = x[Ix.PSI, 0]
    return hx


def heading_jacobian(x: FloatArray) -> FloatArray:
    """H_psi, (1, 7)."""
    return _H_HEADING


def gyro_model(x: FloatArray, out: FloatArray | None = None) -> FloatArray:
    """h_gyro = r + b_g, (1, 1) [rad/s]."""
    hx = np.empty((1, 1)) if out is None else out
    hx[0, 0] = float(x[Ix.R, 0]) + float(x[Ix.BG, 0])
    return hx


def gyro_jacobian(x: FloatArray) -> FloatArray:
    """H_gyro, (1, 7)."""
    return _H_GYRO


def heading_residual(z: FloatArray, hx: FloatArray, out: FloatArray | None = None) -> FloatArray:
    """z − h(x) for angles, wrapped to (−π, π] (filterpy's ``residual=`` hook)."""
    y = np.empty((1, 1)) if out is None else out
    y[0, 0] = wrap_pi(float(z[0, 0]) - float(hx[0, 0]))
    return y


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


def _subtract(z: FloatArray, hx: FloatArray, out: FloatArray | None = None) -> FloatArray:
    return np.subtract(z, hx, out=out)


class Residual(Protocol):
    """z − h(x) for one measurement type (filterpy's ``residual=`` hook), into ``out``."""

    def __call__(
        self, z: FloatArray, hx: FloatArray, out: FloatArray | None = None
    ) -> FloatArray: ...
