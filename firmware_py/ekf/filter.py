"""filterpy's ExtendedKalmanFilter with the nonlinear prediction of ``model``."""

from __future__ import annotations

import numpy as np
from filterpy.kalman import ExtendedKalmanFilter
from scipy.linalg import inv as _scipy_inv  # what filterpy's update inverts S with

from firmware_py.ekf.model import N_STATES, FloatArray, Residual, process_model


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
