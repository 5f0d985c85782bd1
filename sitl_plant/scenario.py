"""A simulation scenario: what differs between runs of the plant (pose, seed, water, faults).

The same ``Scenario`` builds the in-process plant and the command line of a
``dolphin-plant run`` process, so both start from identical settings.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace

import vehicles
from sitl_plant.plant import PlantConfig
from sitl_plant.rigid_body import PLANT_MODELS, SIX_DOF
from sitl_plant.sensors import SensorConfig
from sitl_plant.state import PlantState

Window = tuple[float, float]


@dataclass(frozen=True)
class Scenario:
    seed: int = 0
    # start pose of the vehicle's position (its GPS antenna, geometry.py), NED [m]; default:
    # 1 m into the pool's south end
    x_m: float = 1.0
    y_m: float = 1.0
    psi_deg: float = 0.0  # start heading [deg]; 0 = north, along the pool
    current_n_mps: tuple[float, float] = (0.0, 0.0)  # uniform current, north and east [m/s]
    ideal_sensors: bool = False  # exact fix and velocity every period, no noise (truth feedback)
    gps_sigma_m: float = 0.1
    gps_rate_hz: float = 5.0
    gps_dropouts_s: tuple[Window, ...] = ()  # (start, end) windows of sim time [s]
    gps_outliers_s: tuple[Window, ...] = ()
    gps_outlier_sigma_m: float = 3.0
    gps_outlier_rate_hz: float = 0.0  # random outlier bursts: Poisson rate [1/s] …
    gps_outlier_duration_s: float = 0.1  # … each this long (0.1 s: one fix at 5 Hz)
    open_water: bool = False  # no pool walls
    # frames per second = the firmware's SCHED_LOOP_HZ (they must agree); None: the
    # vehicle's control rate (its file's; the dolphin's 50 Hz)
    loop_hz: int | None = None
    plant_model: str = "full"  # rigid-body model: "full" | "paper" (sitl_plant/rigid_body.py)
    vehicle: str = vehicles.DEFAULT  # a shipped vehicle's name or a vehicle file (vehicles)

    def __post_init__(self) -> None:
        if self.plant_model not in PLANT_MODELS:
            raise ValueError(f"plant model must be one of {PLANT_MODELS}, got {self.plant_model!r}")
        values = (self.x_m, self.y_m, self.psi_deg, *self.current_n_mps, self.gps_sigma_m)
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f"scenario values must be finite, got {values}")
        if self.loop_hz is not None and not 1 <= self.loop_hz <= 1000:
            raise ValueError(f"loop rate must be 1–1000 Hz, got {self.loop_hz}")
        for start, end in self.gps_dropouts_s + self.gps_outliers_s:
            if not 0.0 <= start < end:
                raise ValueError(f"fault window ({start}, {end}) needs 0 ≤ start < end")

    @property
    def rate_hz(self) -> int:
        """The frame rate: ``loop_hz``, or the vehicle's control rate."""
        if self.loop_hz is not None:
            return self.loop_hz
        return vehicles.load(self.vehicle).control.control_rate_hz

    def plant_config(self) -> PlantConfig:
        # the period in whole µs, as the firmware reckons it (1 000 000 // SCHED_LOOP_HZ)
        base = replace(
            _vehicle_plant(self.vehicle), control_period_s=(1_000_000 // self.rate_hz) * 1e-6
        )
        sensors = replace(
            base.sensors,
            gps_sigma_m=self.gps_sigma_m,
            gps_rate_hz=self.gps_rate_hz,
            gps_dropout_windows_s=self.gps_dropouts_s,
            gps_outlier_windows_s=self.gps_outliers_s,
            gps_outlier_sigma_m=self.gps_outlier_sigma_m,
            gps_outlier_rate_hz=self.gps_outlier_rate_hz,
            gps_outlier_duration_s=self.gps_outlier_duration_s,
        )
        if self.ideal_sensors:
            sensors = ideal(sensors, base.control_period_s)
        world = replace(base.world, walls=not self.open_water, current_n_mps=self.current_n_mps)
        config = replace(base, sensors=sensors, world=world).with_model(self.plant_model)
        return six_dof_trim(config, vehicles.load(self.vehicle).trim)

    def initial_state(self) -> PlantState:
        """At rest with the antenna at (x_m, y_m): the body origin is behind it."""
        psi = math.radians(self.psi_deg)
        config = _vehicle_plant(self.vehicle)
        back = config.geometry.antenna_x_b_m
        return config.initial_state(
            self.x_m - back * math.cos(psi), self.y_m - back * math.sin(psi), psi
        )

    def to_args(self) -> list[str]:
        """The ``dolphin-plant run`` options that reproduce this scenario."""
        args = [
            "--seed", str(self.seed),
            "--start", f"{self.x_m!r},{self.y_m!r},{self.psi_deg!r}",
            "--current", f"{self.current_n_mps[0]!r},{self.current_n_mps[1]!r}",
            "--gps-sigma", repr(self.gps_sigma_m),
            "--gps-rate", repr(self.gps_rate_hz),
            "--outlier-sigma", repr(self.gps_outlier_sigma_m),
            "--outlier-rate", repr(self.gps_outlier_rate_hz),
            "--outlier-duration", repr(self.gps_outlier_duration_s),
            "--loop-hz", str(self.rate_hz),
            "--model", self.plant_model,
            "--vehicle", self.vehicle,
        ]  # fmt: skip
        for start, end in self.gps_dropouts_s:
            args += ["--gps-dropout", f"{start!r}:{end!r}"]
        for start, end in self.gps_outliers_s:
            args += ["--gps-outliers", f"{start!r}:{end!r}"]
        if self.ideal_sensors:
            args.append("--ideal-sensors")
        if self.open_water:
            args.append("--open-water")
        return args


@functools.lru_cache(maxsize=16)
def _vehicle_plant(vehicle: str) -> PlantConfig:
    """The default plant of a vehicle (built once per name or file)."""
    if vehicle == vehicles.DEFAULT:
        return PlantConfig()
    return PlantConfig.from_vehicle(vehicles.load(vehicle))


def six_dof_trim(config: PlantConfig, trim: vehicles.Trim | None) -> PlantConfig:
    """The 6-DOF plant ballasted as the vehicle file's [trim] says: its mass ρ V (1 − margin)
    of the water its hull displaces, every link's centre of gravity ``ballast_below_m`` below
    its centre of buoyancy. A planar model, or a file without [trim], is returned as it is
    (the paper's 6 kg dolphin floats: the surface swimmer the planar models are)."""
    if config.rigid_body.model != SIX_DOF or trim is None:
        return config
    from sitl_plant import six_dof  # here: six_dof builds on the plant

    neutral = six_dof.neutral_trim(config, trim.ballast_below_m)
    mass = neutral.geometry.mass_kg * (1.0 - trim.buoyancy_margin)
    return replace(neutral, geometry=replace(neutral.geometry, mass_kg=mass))


def ideal(sensors: SensorConfig, control_period_s: float) -> SensorConfig:
    """Perfect sensors: an exact fix, with the exact velocity over ground, every control
    period; no noise, no bias."""
    return replace(
        sensors,
        gps_rate_hz=1.0 / control_period_s,
        gps_sigma_m=0.0,
        gps_velocity=True,
        gyro_sigma_radps=0.0,
        gyro_bias_sigma_radps=0.0,
        gyro_bias_walk_radps_sqrt_s=0.0,
        mag_sigma_gauss=0.0,
        mag_bias_sigma_gauss=0.0,
    )


def parse_pair(text: str, name: str) -> tuple[float, float]:
    parts = text.split(",")
    if len(parts) != 2:
        raise ValueError(f"{name}: expected A,B, got {text!r}")
    a, b = (float(p) for p in parts)
    return a, b


def parse_window(text: str) -> Window:
    start, sep, end = text.partition(":")
    if not sep:
        raise ValueError(f"expected START:END in seconds, got {text!r}")
    return float(start), float(end)
