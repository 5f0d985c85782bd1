"""Stage 6 — sensors: GPS-like position fixes, gyro, magnetometer, accelerometer and the
external pressure (depth) sensor, from ground truth.

All randomness of the plant comes from ONE `numpy.random.Generator` seeded with an int,
owned by the `SensorModel`. The truth never draws random numbers, so a different seed
changes the sensor noise and nothing else. Every sample draws the same number of variates
in the same order whether or not dropouts/outliers are enabled, so switching them on
changes only the affected fixes.

Models (per control tick, i.e. each `sample` call):

    gyro   ω_z = r + b_g + n_g,          b_g ~ N(0, σ_bg²) at power-up, + optional random walk
           ω_x, ω_y = p + n, q + n (6-DOF only, no bias; a planar body reads 0, 0)
    mag    m_b = R(φ, θ, ψ)ᵀ m_n + b_m + n_m,  m_n = [H, 0, Z] (no declination, see below);
           level (φ = θ = 0, the planar models) R = R_z(ψ): the same numbers as before
    GPS    at t = k / f_gps: [x, y] + n_p (σ_p), or an outlier burst (σ_out), or a dropout;
           with ``gps_velocity`` also the antenna's velocity over ground, exact

Earth field: m_n = [0.30, 0.00, 0.36] gauss (north, east, down), total 0.47 G at 50°
inclination — the order of the field over central Japan, where the paper's robot was built.
Declination is set to zero so that magnetic north is grid north and the firmware's
heading ψ = atan2(−m_y, m_x) is the true heading plus sensor error only.

GPS fixes are NED positions (the pool frame) of the vehicle's antenna on the head
(``TruthState``'s position, geometry.py). During a dropout the fix
is reported with valid = False and x_m = y_m = NaN (use `valid`). During an outlier burst
the receiver still says valid = True but the error is σ_out: the case an innovation gate
must catch.

Depth and attitude (issue 25): the pressure sensor is the one ArduSub's users carry, Blue
Robotics' Bar30 (TE MS5837-30BA), and the accelerometer gives roll and pitch. Both read a
``DepthTruth`` (depth, roll, pitch, vertical speed) that the caller passes to `sample`; its
default is the surface (all zero), which is where today's planar models swim. They draw
their noise from a generator of their own (``SeedSequence(seed, spawn_key=(1,))``), so the
GPS, gyro and compass draws — and so every planar run — are exactly what they were::

    pressure  p = p_atm + ρ g d + n_p (σ 0.2 mbar), rounded to 0.1 mbar, at 25 Hz
    accel     f_b = [g sin θ, −g cos θ sin φ, −g cos θ cos φ] + n_a   (at rest: no swimming
              acceleration is modelled — the 6-DOF plant will have to add it)

MS5837-30BA datasheet (TE Connectivity, REV C2 12/2019): resolution 0.2 mbar RMS at
OSR 8192, "a water depth resolution of 2 mm"; a conversion takes up to 18.08 ms at OSR 8192,
one pressure and one temperature conversion per reading, so ≤ 27 readings/s: 25 Hz here.
The compensated pressure comes in 0.1 mbar units (the 30BA's P = D1·SENS − OFF, /10 mbar).
Its absolute accuracy (±50 mbar) is an offset a vehicle removes by reading the surface
pressure before it dives; it is not modelled (the firmware's DPT_P_SURF is the plant's
atmosphere). The pool is fresh water at 20 °C: ρ = 998.2 kg/m³ (IAPWS-95 at 0.1 MPa),
g = 9.80665 m/s² (standard gravity), p_atm = 1013.25 hPa (standard atmosphere).

Velocity: a receiver measures its antenna's velocity (Doppler), and HIL_GPS has the fields.
Only the ideal receiver of truth-feedback runs reports one (``gps_velocity``, exact: the
truth's velocity over ground at the antenna), so that ideal sensors give the controller
everything its EKF gives it; a noisy receiver's velocity is not modelled — the EKF does not
fuse one — and the default receiver reports none, which keeps every noisy run as it was.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sitl_plant.state import TruthState

STANDARD_GRAVITY_MPS2 = 9.80665
FRESH_WATER_RHO_KGPM3 = 998.2  # at 20 °C, 0.1 MPa (IAPWS-95)
STANDARD_ATMOSPHERE_HPA = 1013.25
PRESSURE_STREAM = 1  # spawn key of the pressure sensor's and accelerometer's generator
GYRO_XY_STREAM = 2  # spawn key of the gyro's x and y axes (a tilting body's; issue 25)


@dataclass(frozen=True)
class DepthTruth:
    """The truth the depth sensor and the accelerometer read (the plant's 6-DOF state fills
    it; the planar models are at the surface, level: the default)."""

    depth_m: float = 0.0  # depth of the pressure port below the free surface [m], + down
    roll_rad: float = 0.0  # φ [rad], + starboard side down
    pitch_rad: float = 0.0  # θ [rad], + nose up
    w_mps: float = 0.0  # vertical speed over ground [m/s], + down (NED)
    p_radps: float = 0.0  # body roll rate about x [rad/s] (the 6-DOF plant's ν₄)
    q_radps: float = 0.0  # body pitch rate about y [rad/s] (ν₅)


SURFACE = DepthTruth()


@dataclass(frozen=True)
class SensorConfig:
    """Noise, bias and timing of the sensors. All rates on the simulation clock."""

    gps_rate_hz: float = 5.0  # position fix rate [Hz]; DESIGN.md default
    gps_sigma_m: float = 0.1  # white position noise per axis [m]; DESIGN.md default
    # Dropouts: Poisson starts at this rate [1/s] (0 = none), each lasting the duration [s],
    # plus fixed windows ((start_s, end_s), ...) for scripted tests.
    gps_dropout_rate_hz: float = 0.0
    gps_dropout_duration_s: float = 2.0
    gps_dropout_windows_s: tuple[tuple[float, float], ...] = ()
    # Outlier bursts: same scheme; fixes inside a burst have error σ_out per axis [m].
    gps_outlier_rate_hz: float = 0.0
    gps_outlier_duration_s: float = 1.0
    gps_outlier_windows_s: tuple[tuple[float, float], ...] = ()
    gps_outlier_sigma_m: float = 3.0
    # Gyro z; chosen: consumer MEMS class (white noise 0.1 °/s per 50 Hz sample,
    # power-up bias 0.3 °/s 1σ). Bias random walk [rad/s/√s] off by default.
    gyro_sigma_radps: float = 0.002
    gyro_bias_sigma_radps: float = 0.005
    gyro_bias_walk_radps_sqrt_s: float = 0.0
    # Magnetometer; earth field in NED [gauss], see module docstring.
    earth_field_n_gauss: tuple[float, float, float] = (0.30, 0.0, 0.36)
    # chosen: 3 mG noise ≈ 0.6° heading noise; 5 mG hard-iron residual ≈ 1° heading error.
    mag_sigma_gauss: float = 0.003
    mag_bias_sigma_gauss: float = 0.005
    # The fix carries the antenna's velocity over ground, exact (ideal sensors only; see the
    # module docstring). Draws no random number, so it changes no other sample.
    gps_velocity: bool = False
    # Pressure sensor (MS5837-30BA, module docstring) and the water it is in.
    pressure_rate_hz: float = 25.0
    pressure_sigma_hpa: float = 0.2  # 0.2 mbar RMS at OSR 8192 (1 mbar = 1 hPa)
    pressure_step_hpa: float = 0.1  # output resolution of the compensated pressure
    water_rho_kgpm3: float = FRESH_WATER_RHO_KGPM3
    atmosphere_hpa: float = STANDARD_ATMOSPHERE_HPA
    water_temperature_c: float = 20.0
    # Accelerometer; chosen: consumer MEMS class, 0.01 m/s² per 50 Hz sample.
    accel_sigma_mps2: float = 0.01

    def __post_init__(self) -> None:
        if self.gps_rate_hz <= 0.0 or self.pressure_rate_hz <= 0.0:
            raise ValueError("gps_rate_hz and pressure_rate_hz must be > 0")
        if self.pressure_step_hpa < 0.0 or self.water_rho_kgpm3 <= 0.0:
            raise ValueError("pressure_step_hpa must be ≥ 0 and water_rho_kgpm3 > 0")
        for name in ("gps_sigma_m", "gyro_sigma_radps", "mag_sigma_gauss", "pressure_sigma_hpa"):
            if getattr(self, name) < 0.0:
                raise ValueError(f"{name} must be ≥ 0")


@dataclass(frozen=True)
class GpsFix:
    """One GPS-like position fix (HIL_GPS)."""

    time_usec: int  # simulation clock of the fix [µs]
    x_m: float  # north [m] NED (pool frame); NaN when not valid
    y_m: float  # east [m] NED; NaN when not valid
    valid: bool  # receiver has a fix (False during a dropout)
    eph_m: float  # the receiver's claimed horizontal accuracy, 1σ [m]
    vn_mps: float = math.nan  # north velocity of the antenna over ground [m/s]; NaN: none
    ve_mps: float = math.nan  # east velocity [m/s]; NaN when the receiver reports none


@dataclass(frozen=True)
class PressureReading:
    """One reading of the external pressure sensor (HIL_SENSOR's pressure fields)."""

    abs_pressure_hpa: float  # absolute pressure at the port [hPa]
    depth_m: float  # the depth the reading means in this water, (p − p_atm)/(ρ g) [m]
    temperature_c: float  # the sensor's temperature [°C]


@dataclass(frozen=True)
class SensorSample:
    """One sensor frame (HIL_SENSOR, plus HIL_GPS when `gps` is not None)."""

    time_usec: int  # simulation clock [µs]; the firmware's clock in lockstep
    gyro_radps: tuple[float, float, float]  # body rates x, y, z [rad/s]; x = y = 0 in 3-DOF
    mag_gauss: tuple[float, float, float]  # body-frame magnetic field x, y, z [gauss]
    gps: GpsFix | None  # a fix at the GPS rate, else None
    # specific force, body x, y, z [m/s²]; level and at rest: (0, 0, −g)
    accel_mps2: tuple[float, float, float] = (0.0, 0.0, -STANDARD_GRAVITY_MPS2)
    pressure: PressureReading | None = None  # a reading at the pressure rate, else None


class SensorModel:
    """Sensor simulator with its own seeded generator. Call `sample` once per frame.

    Its state (biases, next GPS epoch, dropout/outlier windows, the generator) is explicit
    in the attributes below; time comes in with every call, never from a clock.
    """

    def __init__(self, seed: int, config: SensorConfig | None = None) -> None:
        self.config = config if config is not None else SensorConfig()
        self.rng = np.random.default_rng(seed)
        cfg = self.config
        self.gyro_bias_radps = float(self.rng.normal(0.0, cfg.gyro_bias_sigma_radps))
        self.mag_bias_gauss = self.rng.normal(0.0, cfg.mag_bias_sigma_gauss, size=3)
        self.gps_period_usec = round(1e6 / cfg.gps_rate_hz)
        self.next_gps_usec = 0
        self.last_usec: int | None = None
        self.dropout_until_usec = -1
        self.outlier_until_usec = -1
        # the depth sensor and accelerometer: their own stream (module docstring)
        self.depth_rng = np.random.default_rng(
            np.random.SeedSequence(seed, spawn_key=(PRESSURE_STREAM,))
        )
        self.pressure_period_usec = round(1e6 / cfg.pressure_rate_hz)
        self.next_pressure_usec = 0
        # the gyro's x, y axes: a third stream, drawn only off the level surface
        self.gyro_xy_rng = np.random.default_rng(
            np.random.SeedSequence(seed, spawn_key=(GYRO_XY_STREAM,))
        )

    def sample(
        self, truth: TruthState, time_usec: int | None = None, depth: DepthTruth = SURFACE
    ) -> SensorSample:
        """Sensor frame for `truth` at `time_usec` (default: the truth's own time); the
        pressure sensor and the accelerometer read ``depth`` (default: at the surface)."""
        t = truth.time_usec if time_usec is None else int(time_usec)
        if self.last_usec is not None and t <= self.last_usec:
            raise ValueError(f"sensor time must increase: {t} µs after {self.last_usec} µs")
        cfg = self.config
        rng = self.rng
        if self.last_usec is not None and cfg.gyro_bias_walk_radps_sqrt_s > 0.0:
            dt = (t - self.last_usec) * 1e-6
            self.gyro_bias_radps += (
                cfg.gyro_bias_walk_radps_sqrt_s * math.sqrt(dt) * float(rng.standard_normal())
            )
        self.last_usec = t

        noise = rng.standard_normal(4)
        gyro_z = truth.r_radps + self.gyro_bias_radps + cfg.gyro_sigma_radps * float(noise[0])
        h_n, h_e, h_d = cfg.earth_field_n_gauss
        c = math.cos(truth.psi_rad)
        s = math.sin(truth.psi_rad)
        b = self.mag_bias_gauss
        sig = cfg.mag_sigma_gauss
        level = (c * h_n + s * h_e, -s * h_n + c * h_e, h_d)  # R_z(ψ)ᵀ m_n
        gyro_x = gyro_y = 0.0  # a planar body has no roll or pitch axis
        if depth != SURFACE:  # a 6-DOF body: m_b = R_x(φ)ᵀ R_y(θ)ᵀ R_z(ψ)ᵀ m_n, gyro p, q
            level = _tilted(level, depth.roll_rad, depth.pitch_rad)
            xy = self.gyro_xy_rng.standard_normal(2)
            gyro_x = depth.p_radps + cfg.gyro_sigma_radps * float(xy[0])
            gyro_y = depth.q_radps + cfg.gyro_sigma_radps * float(xy[1])
        mag = (
            level[0] + float(b[0]) + sig * float(noise[1]),
            level[1] + float(b[1]) + sig * float(noise[2]),
            level[2] + float(b[2]) + sig * float(noise[3]),
        )

        gps = None
        if t >= self.next_gps_usec:
            gps = self._gps_fix(truth, t)
            self.next_gps_usec = (t // self.gps_period_usec + 1) * self.gps_period_usec
        accel, pressure = self._depth_sensors(depth, t)
        return SensorSample(t, (gyro_x, gyro_y, gyro_z), mag, gps, accel, pressure)

    def _depth_sensors(
        self, depth: DepthTruth, t: int
    ) -> tuple[tuple[float, float, float], PressureReading | None]:
        """The accelerometer every frame and the pressure sensor at its rate, from their own
        generator: three accelerometer variates per frame, one pressure variate per reading."""
        cfg = self.config
        noise = self.depth_rng.standard_normal(3)
        g, sa = STANDARD_GRAVITY_MPS2, cfg.accel_sigma_mps2
        c_th = math.cos(depth.pitch_rad)
        accel = (
            g * math.sin(depth.pitch_rad) + sa * float(noise[0]),
            -g * c_th * math.sin(depth.roll_rad) + sa * float(noise[1]),
            -g * c_th * math.cos(depth.roll_rad) + sa * float(noise[2]),
        )
        if t < self.next_pressure_usec:
            return accel, None
        self.next_pressure_usec = (t // self.pressure_period_usec + 1) * self.pressure_period_usec
        rho_g_hpa_per_m = cfg.water_rho_kgpm3 * g * 0.01  # Pa → hPa
        # a port out of the water (a surfaced head rolling) reads the atmosphere
        p = cfg.atmosphere_hpa + rho_g_hpa_per_m * max(depth.depth_m, 0.0)
        p += cfg.pressure_sigma_hpa * float(self.depth_rng.standard_normal())
        if cfg.pressure_step_hpa > 0.0:
            p = round(p / cfg.pressure_step_hpa) * cfg.pressure_step_hpa
        reading_depth = (p - cfg.atmosphere_hpa) / rho_g_hpa_per_m
        return accel, PressureReading(p, reading_depth, cfg.water_temperature_c)

    def _gps_fix(self, truth: TruthState, t: int) -> GpsFix:
        cfg = self.config
        rng = self.rng
        u_drop, u_out = rng.random(2)
        noise = rng.standard_normal(2)
        outlier = rng.standard_normal(2)
        period_s = self.gps_period_usec * 1e-6
        if t > self.dropout_until_usec and u_drop < -math.expm1(
            -cfg.gps_dropout_rate_hz * period_s
        ):
            self.dropout_until_usec = t + round(cfg.gps_dropout_duration_s * 1e6)
        if t > self.outlier_until_usec and u_out < -math.expm1(-cfg.gps_outlier_rate_hz * period_s):
            self.outlier_until_usec = t + round(cfg.gps_outlier_duration_s * 1e6)
        t_s = t * 1e-6
        dropped = t <= self.dropout_until_usec or _in_windows(t_s, cfg.gps_dropout_windows_s)
        if dropped:
            return GpsFix(t, math.nan, math.nan, False, math.inf)
        bursting = t <= self.outlier_until_usec or _in_windows(t_s, cfg.gps_outlier_windows_s)
        sigma = cfg.gps_outlier_sigma_m if bursting else cfg.gps_sigma_m
        draw = outlier if bursting else noise
        vn = ve = math.nan
        if cfg.gps_velocity:  # the head frame's (u, v) at the antenna, rotated to NED
            c, s = math.cos(truth.psi_rad), math.sin(truth.psi_rad)
            vn = truth.u_mps * c - truth.v_mps * s
            ve = truth.u_mps * s + truth.v_mps * c
        return GpsFix(
            t,
            truth.x_m + sigma * float(draw[0]),
            truth.y_m + sigma * float(draw[1]),
            True,
            cfg.gps_sigma_m,
            vn,
            ve,
        )


def _tilted(
    v_level: tuple[float, float, float], roll_rad: float, pitch_rad: float
) -> tuple[float, float, float]:
    """A vector in the yawed, level frame seen from the body pitched by θ, then rolled by φ
    (zyx Euler angles): R_x(φ)ᵀ R_y(θ)ᵀ v (Fossen 2021, eq. 2.18)."""
    x, y, z = v_level
    ct, st = math.cos(pitch_rad), math.sin(pitch_rad)
    x, z = ct * x - st * z, st * x + ct * z
    cr, sr = math.cos(roll_rad), math.sin(roll_rad)
    return x, cr * y + sr * z, -sr * y + cr * z


def _in_windows(t_s: float, windows: tuple[tuple[float, float], ...]) -> bool:
    return any(start <= t_s < end for start, end in windows)
