"""``EkfEstimator``: the control tick's estimator, frame by frame (the package docstring)."""

from __future__ import annotations

import math

import numpy as np

from firmware_py.angles import wrap_pi
from firmware_py.ekf.filter import PlanarEKF
from firmware_py.ekf.health import EkfEstimate, EkfHealth, _Channel
from firmware_py.ekf.model import (
    _H_GYRO,
    _H_HEADING,
    N_STATES,
    FloatArray,
    Ix,
    Residual,
    _nis,
    _subtract,
    gps_jacobian,
    gps_model,
    gyro_model,
    heading_model,
    heading_residual,
    process_jacobian,
    process_noise,
)
from firmware_py.ekf.tuning import EkfConfig, gate_threshold
from firmware_py.messages import NavState, PositionFix, SensorFrame

MAX_PREDICT_STEP_S = 0.05  # longer gaps are predicted in substeps (heading change ≤ 0.03 rad)
MAX_FIX_AGE_S = 0.5  # a fix older than this at arrival is not fused (counted as stale)
# While the position σ exceeds this many fix σ (dead reckoning after a dropout), a fix is
# fused only when the next one agrees with it: the gate is then > 1 m wide, and a burst of
# outliers would otherwise be taken as the end of the dropout (docs/ekf.md).
CONFIRM_SIGMA_RATIO = 2.0
# A compass rejected this long whose rejected innovations agree with one another (spread ≤
# READMIT_SPREAD × its σ) is taken to be right and the estimate wrong: a fast turn (the head
# yaws at up to 250 °/s circling at full offset) leaves the heading a few degrees behind,
# the filter is then too sure of it for the gate to let the compass in, and every sample
# would be refused until EKF_REJ_TIME called it divergence (docs/ekf.md, "Re-admitting the
# compass"). The heading variance is then widened by the offset, so the next sample is fused.
# Scattered rejections (outliers, a compass gone bad) stay rejected and still end in the
# divergence failsafe.
READMIT_AFTER_S = 1.0
READMIT_SPREAD = 3.0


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
        # each measurement's z, h(x) and GPS Jacobian, filled in place every tick
        self._z1, self._hx1 = np.zeros((1, 1)), np.zeros((1, 1))
        self._z2, self._hx2 = np.zeros((2, 1)), np.zeros((2, 1))
        self._h_gps = np.zeros((2, N_STATES))
        self._finite_x = np.zeros((N_STATES, 1), dtype=bool)
        self._finite_p = np.zeros((N_STATES, N_STATES), dtype=bool)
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
        self._q_dt_s = math.nan  # the step the filter's Q is for (process_noise)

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
        self._rejected_heading = [0, 0.0, 0.0]  # n, Σ innovation, Σ innovation² since accepted
        self._heading_readmits = 0

    # -- public views -----------------------------------------------------------------------
    @property
    def valid(self) -> bool:
        return self.initialised and not self._reason

    @property
    def divergence(self) -> str:
        """Why the filter was found diverged, "" while healthy: ``health.reason`` without
        building the rest of the report (the tick asks every time)."""
        return self._reason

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
            heading_readmits=self._heading_readmits,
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

        The stages, in order, each a method below: predict (the process model over dt) →
        fuse the attitude samples (gyro, then compass) → fuse the position fix (gated, and
        confirmed by the next one after a long dead reckoning) → check for divergence.
        Until the first fix and heading the frame only initialises the filter; once the
        filter has diverged, frames are not used until ``reset()``.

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
        self._predict(dt_s)
        self._fuse_attitude(frame, repeated)
        if frame.fix is not None:  # a repeated fix is recognised by its own time stamp
            self._fuse_fix(frame.fix, frame.time_usec)
        # The Cholesky test costs ~5 µs: at the fix rate, where P shrinks most, is enough.
        self._check_divergence(full=frame.fix is not None)
        return self._nav(frame.time_usec)

    def _nav(self, time_usec: int) -> NavState:
        if not self.valid:
            return NavState.invalid(time_usec)
        x = self.kf.x.ravel().tolist()  # the state as floats, in one call
        psi, u, v = x[Ix.PSI], x[Ix.U], x[Ix.V]
        c, s = math.cos(psi), math.sin(psi)
        known = max(self._sigma(Ix.U), self._sigma(Ix.V)) <= self.config.velocity_sigma_max_mps
        return NavState(
            time_usec=time_usec,
            x_m=x[Ix.X],
            y_m=x[Ix.Y],
            psi_rad=psi,
            r_radps=x[Ix.R],
            valid=True,
            vn_mps=u * c - v * s if known else math.nan,
            ve_mps=u * s + v * c if known else math.nan,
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

    # -- stage 1: prediction ------------------------------------------------------------------
    def _predict(self, dt_s: float) -> None:
        """The process model over ``dt_s`` [s] in equal substeps of at most
        ``MAX_PREDICT_STEP_S``; a NaN, infinite or negative step is counted, not predicted."""
        if not (math.isfinite(dt_s) and dt_s >= 0.0):
            self._bad_dt += 1
            return
        if not dt_s > 0.0:
            return
        n = max(1, math.ceil(dt_s / MAX_PREDICT_STEP_S - 1e-9))
        h = dt_s / n
        kf = self.kf
        kf.dt_s = h
        if h != self._q_dt_s:  # (in lockstep: once; Q depends on the step alone)
            kf.Q = process_noise(h, self.config)
            self._q_dt_s = h
        for _ in range(n):
            process_jacobian(kf.x, h, out=kf.F)  # at the prior, before predict_x moves x
            kf.predict()

    # -- stages 2 and 3: fusion ----------------------------------------------------------------
    def _fuse_attitude(self, frame: SensorFrame, repeated: bool) -> None:
        """The frame's gyro and compass samples, once: a repeated frame's are counted."""
        if repeated:
            self._repeated += 1
            return
        self._fuse_gyro(frame.gyro_z_radps)
        self._fuse_heading(frame.heading_rad)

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
        y, s = kf.innovate(z, h, hx, r, residual)
        nis = _nis(y, s)
        threshold = self._gate[len(z)]
        channel.innovation = tuple(y.ravel().tolist())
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
        kf.update_with(h, r)
        kf.x[Ix.PSI, 0] = wrap_pi(float(kf.x[Ix.PSI, 0]))
        kf.symmetrise()
        channel.accepted += 1
        channel.rejecting_since_usec = None
        return True

    def _fuse_gyro(self, gyro_radps: float) -> None:
        if not math.isfinite(gyro_radps):
            self.gyro.invalid += 1
            return
        self._z1[0, 0] = gyro_radps
        hx = gyro_model(self.kf.x, out=self._hx1)
        self._fuse(self.gyro, self._z1, _H_GYRO, hx, self._r_gyro, _subtract)

    def _fuse_heading(self, psi_rad: float) -> None:
        if not math.isfinite(psi_rad):
            self.heading.invalid += 1
            return
        self._z1[0, 0] = wrap_pi(psi_rad)
        hx = heading_model(self.kf.x, out=self._hx1)
        if self._fuse(self.heading, self._z1, _H_HEADING, hx, self._r_heading, heading_residual):
            self._rejected_heading = [0, 0.0, 0.0]
            return
        stats = self._rejected_heading
        y = self.heading.innovation[0]
        stats[0] += 1
        stats[1] += y
        stats[2] += y * y
        since = self.heading.rejecting_since_usec
        if self._reason or since is None or self._time_usec - since < READMIT_AFTER_S * 1e6:
            return
        n, total, squares = stats
        mean = total / n
        spread = math.sqrt(max(squares / n - mean * mean, 0.0))
        if spread <= READMIT_SPREAD * self.config.heading_sigma_rad:
            self.kf.P[Ix.PSI, Ix.PSI] += mean * mean  # as unsure of ψ as the compass says
            self._heading_readmits += 1
            self._rejected_heading = [0, 0.0, 0.0]
            self._fuse(self.heading, self._z1, _H_HEADING, hx, self._r_heading, heading_residual)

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
        x, z = self.kf.x, self._z2
        z[0, 0], z[1, 0] = fix.x_m, fix.y_m
        h = gps_jacobian(x, age_s, out=self._h_gps)
        hx = gps_model(x, age_s, out=self._hx2)
        if self._fuse(self.gps, z, h, hx, self._r_gps, _subtract):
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

    # -- stage 4: divergence ------------------------------------------------------------------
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
        finite_x = np.isfinite(x, out=self._finite_x).all()
        if not (finite_x and np.isfinite(p, out=self._finite_p).all()):
            self._diverged("non-finite state or covariance")
            return
        if not p.diagonal().min() > 0.0:  # (finite, so a NaN cannot pass here)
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
