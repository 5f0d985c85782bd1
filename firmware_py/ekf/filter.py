"""filterpy's ExtendedKalmanFilter with the nonlinear prediction of ``model``, its algebra
written into the filter's own arrays."""

from __future__ import annotations

import numpy as np
from scipy.linalg import inv as _scipy_inv  # what filterpy's update inverts S with

from firmware_py.ekf.filterpy_ekf import ExtendedKalmanFilter  # without the rest of filterpy
from firmware_py.ekf.model import N_STATES, FloatArray, Residual, process_model


class _Measurement:
    """The arrays of one measurement size m (1: gyro, compass; 2: GPS), kept from one update
    to the next: filterpy's z, S, SI, y and K and the update's intermediate products."""

    def __init__(self, m: int) -> None:
        n = N_STATES
        self.z = np.zeros((m, 1))
        self.y = np.zeros((m, 1))  # residual
        self.S = np.zeros((m, m))  # innovation covariance H P Hᵀ + R
        self.SI = np.zeros((m, m))  # its inverse
        self.p_ht = np.zeros((n, m))  # P Hᵀ
        self.K = np.zeros((n, m))  # gain
        self.kr = np.zeros((n, m))  # K R
        self.ky = np.zeros((n, 1))  # K y


class PlanarEKF(ExtendedKalmanFilter):  # type: ignore[misc]  # filterpy ships no type hints
    """filterpy's EKF with ``predict_x`` replaced by the kinematic process model, and its
    ``predict`` and ``update`` run line for line — the same numpy operations in the same
    order, so the same bits — into arrays the filter keeps (``out=``), so that a tick
    allocates no array: filterpy's x, P, F, x_prior, P_prior, x_post and P_post are updated
    in place, and z, y, S, SI and K are one set of arrays per measurement size.

    Set ``dt_s`` (and F, Q) before calling ``predict``; ``EkfEstimator._predict`` does.
    An update is ``innovate`` (filterpy's first lines: P Hᵀ, S and y, which the estimator's
    gate tests) and then, if the gate passes, ``update_with``.
    """

    # filterpy's attributes that this module uses, typed for mypy
    x: FloatArray  # state column (7, 1)
    P: FloatArray  # covariance (7, 7)
    F: FloatArray  # process Jacobian of the current step (7, 7)
    Q: FloatArray  # process noise of the current step (7, 7)

    def __init__(self) -> None:
        super().__init__(dim_x=N_STATES, dim_z=1)
        self.dt_s = 0.0
        n = N_STATES
        self._work = (np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n)))
        self._by_size = {1: _Measurement(1), 2: _Measurement(2)}

    def predict_x(self, u: object = 0) -> None:
        process_model(self.x, self.dt_s, out=self.x)

    def predict(self, u: object = 0) -> None:
        """filterpy's ``predict``: x ← f(x), P ← F P Fᵀ + Q, the prior saved."""
        self.predict_x(u)
        fp, fpf, _ = self._work
        np.dot(self.F, self.P, out=fp)
        np.dot(fp, self.F.T, out=fpf)
        np.add(fpf, self.Q, out=self.P)
        np.copyto(self.x_prior, self.x)
        np.copyto(self.P_prior, self.P)

    def innovate(
        self, z: FloatArray, h: FloatArray, hx: FloatArray, r: FloatArray, residual: Residual
    ) -> tuple[FloatArray, FloatArray]:
        """The first lines of filterpy's ``update(z, HJacobian, Hx, R, residual)`` for
        ``h`` = H and ``hx`` = h(x): P Hᵀ, S = H P Hᵀ + R and y = residual(z, h(x)).
        Returns (y, S), which stay valid until the next measurement of the same size."""
        m = self._by_size[len(z)]
        np.dot(self.P, h.T, out=m.p_ht)
        np.dot(h, m.p_ht, out=m.S)
        np.add(m.S, r, out=m.S)
        residual(z, hx, out=m.y)
        np.copyto(m.z, z)
        return m.y, m.S

    def update_with(self, h: FloatArray, r: FloatArray) -> None:
        """The rest of filterpy's update after ``innovate`` of the same measurement: the
        gain and the Joseph form P = (I − KH) P (I − KH)ᵀ + K R Kᵀ. What it leaves out is
        what costs more than the algebra at this size: scipy's general inverse of a 1×1
        innovation covariance (a reciprocal, which is what LAPACK's getri computes for it;
        tests/firmware/test_ekf.py compares with filterpy's update) and the deepcopy of z.
        A 2×2 S (the GPS fix) still goes through scipy's inverse."""
        m = self._by_size[len(r)]
        if len(r) == 1:
            np.divide(1.0, m.S, out=m.SI)
        else:
            m.SI[...] = _scipy_inv(m.S)
        np.dot(m.p_ht, m.SI, out=m.K)
        np.dot(m.K, m.y, out=m.ky)
        np.add(self.x, m.ky, out=self.x)
        i_kh, a, b = self._work
        np.dot(m.K, h, out=i_kh)
        np.subtract(self._I, i_kh, out=i_kh)
        np.dot(i_kh, self.P, out=a)
        np.dot(a, i_kh.T, out=b)
        np.dot(m.K, r, out=m.kr)
        np.dot(m.kr, m.K.T, out=a)
        np.add(b, a, out=self.P)
        self.z, self.y, self.S, self.SI, self.K = m.z, m.y, m.S, m.SI, m.K
        self._log_likelihood = None
        self._likelihood = None
        self._mahalanobis = None
        np.copyto(self.x_post, self.x)
        np.copyto(self.P_post, self.P)

    def symmetrise(self) -> None:
        """P ← ½ (P + Pᵀ), against the rounding that makes P drift from symmetric."""
        work = self._work[0]
        np.add(self.P, self.P.T, out=work)
        np.multiply(0.5, work, out=self.P)
