"""From parameter values to the SI configuration of every stage — the one place where
degrees become radians and body lengths become metres."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from enum import IntEnum

from firmware_py.body import body_shape_problem
from firmware_py.cpg import CpgConfig
from firmware_py.depth import (
    DepthConfig,
    DepthControlConfig,
    DepthFence,
    DepthFilterConfig,
    PressureConfig,
)
from firmware_py.ekf import EkfConfig
from firmware_py.failsafe import FailsafeConfig, FenceConfig, GcsAction
from firmware_py.frame import DOLPHIN, Frame
from firmware_py.guidance.lookahead import AdaptiveLookahead, LookaheadMode
from firmware_py.guidance.los import GuidanceConfig, Switching
from firmware_py.guidance.vertical import VerticalConfig
from firmware_py.mapping import MappingConfig
from firmware_py.param_table import params_for
from firmware_py.params import ParamStore, Value
from firmware_py.servo import ServoChannel, ServoConfig
from firmware_py.steering import AmplitudeMode, Feedback, SteeringConfig


class EstimatorType(IntEnum):
    DIRECT = 0  # the latest fix and compass as they come: truth feedback on ideal sensors
    EKF = 1


@dataclass(frozen=True)
class ControllerConfig:
    loop_hz: int
    estimator: EstimatorType
    body_length_m: float
    lookahead_mode: LookaheadMode
    guidance: GuidanceConfig
    steering: SteeringConfig
    mapping: MappingConfig
    cpg: CpgConfig
    servo: ServoConfig
    ekf: EkfConfig
    failsafe: FailsafeConfig
    fence: FenceConfig
    depth: DepthConfig = field(default_factory=DepthConfig)


def controller_config(p: Mapping[str, Value], frame: Frame = DOLPHIN) -> ControllerConfig:
    """Build every stage's configuration for a vehicle's frame; raises ``ValueError`` if the
    values are not coherent (each stage's constructor checks its own invariants)."""
    rad = math.radians
    body_length = float(p["VEH_LENGTH"])
    lookahead_mode = LookaheadMode(int(p["LOS_DELTA_MODE"]))
    adaptive_lookahead = None
    if lookahead_mode is LookaheadMode.ADAPTIVE:
        adaptive_lookahead = AdaptiveLookahead(
            min_m=float(p["LOS_DMIN_L"]) * body_length,
            max_m=float(p["LOS_DMAX_L"]) * body_length,
            gamma_per_m2=float(p["LOS_DGAMMA"]) / (body_length * body_length),
        )
    guidance = GuidanceConfig(
        lookahead_m=float(p["LOS_DELTA_L"]) * body_length,
        adaptive=bool(p["LOS_ADAPTIVE"]),
        gamma=float(p["LOS_GAMMA"]),
        beta_max_rad=rad(p["LOS_BETA_MAX"]),
        switching=Switching(int(p["WP_SWITCH"])),
        switch_radius_m=float(p["WP_RADIUS"]),
        adaptive_lookahead=adaptive_lookahead,
    )
    steering = SteeringConfig(
        feedback=Feedback(int(p["LOS_FEEDBACK"])),
        course_min_speed_mps=float(p["LOS_CRS_MINSPD"]),
        course_tau_s=float(p["LOS_CRS_TAU"]),
        amplitude_mode=AmplitudeMode(int(p["MAP_AMP_MODE"])),
        preview_tau_s=float(p["MAP_PREV_TAU"]),
    )
    mapping = MappingConfig(
        k_per_rad=float(p["MAP_K"]),
        yaw_max_rad=tuple(rad(p[f"MAP_X{j}"]) for j in frame.steering_numbers),
        amp_max_rad=tuple(rad(p[f"CPG_AMP{frame.joint_number(k)}"]) for k in range(frame.n_gait)),
        amplitude_control=bool(p["MAP_AMP_CTRL"]),
        gauss_b_rad=float(p["MAP_GAUSS_B"]),
        gauss_c_rad=float(p["MAP_GAUSS_C"]),
        steering=frame.steering,
        propulsion=frame.propulsion,
    )
    cpg = CpgConfig(
        freq_hz=float(p["CPG_FREQ"]),
        amp_gain=float(p["CPG_AMP_GAIN"]),
        offset_gain=float(p["CPG_OFS_GAIN"]),
        coupling=float(p["CPG_COUPLING"]),
        lag_rad=rad(p["CPG_LAG"]),
        n_joints=frame.n_gait,
    )
    servo = ServoConfig(
        channels=tuple(
            ServoChannel(
                min_us=int(p[f"SRV{n}_MIN"]),
                trim_us=int(p[f"SRV{n}_TRIM"]),
                max_us=int(p[f"SRV{n}_MAX"]),
                reversed=bool(p[f"SRV{n}_REV"]),
                slew_dps=float(p[f"SRV{n}_SLEW"]),
            )
            for n in frame.channels
        ),
        us_per_deg=float(p["SRV_US_PER_DEG"]),
    )
    return ControllerConfig(
        loop_hz=int(p["SCHED_LOOP_HZ"]),
        estimator=EstimatorType(int(p["EST_TYPE"])),
        body_length_m=body_length,
        lookahead_mode=lookahead_mode,
        guidance=guidance,
        steering=steering,
        mapping=mapping,
        cpg=cpg,
        servo=servo,
        ekf=ekf_config(p),
        failsafe=FailsafeConfig(
            sensor_timeout_s=float(p["FS_SENSOR_TMO"]),
            sensor_resume=bool(p["FS_SENSOR_RESUME"]),
            gcs_timeout_s=float(p["FS_GCS_TMO"]),
            gcs_action=GcsAction(int(p["FS_GCS_ACT"])),
        ),
        fence=FenceConfig(
            enabled=bool(p["FENCE_ENABLE"]),
            x_min_m=float(p["FENCE_X_MIN"]),
            x_max_m=float(p["FENCE_X_MAX"]),
            y_min_m=float(p["FENCE_Y_MIN"]),
            y_max_m=float(p["FENCE_Y_MAX"]),
            margin_m=float(p["FENCE_MARGIN"]),
            predict_s=float(p["FENCE_PREDICT"]),
            turn_radius_m=float(p["FENCE_TURN_R"]),
            nose_m=float(p["VEH_ANT_NOSE"]),  # the estimate is the GPS antenna's position
            circle_clear_m=float(p["VEH_LENGTH"]),  # the bent body's reach while circling
        ),
        depth=depth_config(p),
    )


def depth_config(p: Mapping[str, Value]) -> DepthConfig:
    """The depth filter, controller and fence in SI units."""
    rad = math.radians
    return DepthConfig(
        filter=DepthFilterConfig(
            sigma_m=float(p["DPT_NOISE"]),
            q_acc=float(p["DPT_Q_ACC"]),
            gate_sigma=float(p["DPT_GATE"]),
            reject_timeout_s=float(p["DPT_REJ_TIME"]),
            sigma_max_m=float(p["DPT_SMAX"]),
            pressure=PressureConfig(float(p["DPT_P_SURF"]), float(p["DPT_RHO"])),
        ),
        control=DepthControlConfig(
            kp_rad_per_m=float(p["DPT_KP"]),
            ki_rad_per_m_s=float(p["DPT_KI"]),
            kw_rad_per_mps=float(p["DPT_KW"]),
            pitch_max_rad=rad(p["DPT_PITCH_MAX"]),
            k_pitch=float(p["DPT_KPITCH"]),
            flipper_max_rad=rad(p["DPT_FLIP_MAX"]),
        ),
        fence=DepthFence(float(p["FENCE_DPT_MIN"]), float(p["FENCE_DPT_MAX"])),
        vertical=VerticalConfig(
            lookahead_m=float(p["DPT_DELTA_L"]) * float(p["VEH_LENGTH"]),
            gamma=float(p["DPT_GAMMA"]),
            alpha_max_rad=rad(p["DPT_ALPHA_MAX"]),
        ),
    )


def ekf_config(p: Mapping[str, Value]) -> EkfConfig:
    """The estimator's tuning in SI units (degrees → radians here, as everywhere)."""
    rad = math.radians
    return EkfConfig(
        gps_sigma_m=float(p["EKF_GPS_NOISE"]),
        heading_sigma_rad=rad(p["EKF_HDG_NOISE"]),
        gyro_sigma_radps=rad(p["EKF_GYR_NOISE"]),
        gyro_bias_init_radps=rad(p["EKF_GB_INIT"]),
        q_acc=float(p["EKF_Q_ACC"]),
        q_yaw=rad(p["EKF_Q_YAW"]),
        q_gyro_bias=rad(p["EKF_Q_GBIAS"]),
        gate_sigma=float(p["EKF_GATE"]),
        reject_timeout_s=float(p["EKF_REJ_TIME"]),
        pos_sigma_max_m=float(p["EKF_POS_SMAX"]),
        heading_sigma_max_rad=rad(p["EKF_HDG_SMAX"]),
        velocity_sigma_max_mps=float(p["EKF_VEL_SMAX"]),
    )


def coherence(frame: Frame, policy_kind: str = "") -> Callable[[Mapping[str, Value]], str]:
    """The store's check of a whole table for ``frame``: the frame's structure unchanged
    (it is the vehicle file's), the learned look-ahead only with a policy file loaded
    (``policy_kind`` "lookahead"), a body that can be drawn, every stage constructible."""

    def check(p: Mapping[str, Value]) -> str:
        if int(p["LOS_DELTA_MODE"]) == LookaheadMode.LEARNED and policy_kind != "lookahead":
            return (
                "LOS_DELTA_MODE 2 (learned) needs a look-ahead policy file "
                "(dolphin-fw --policy FILE)"
            )
        structure = {"VEH_NJOINT": frame.n_joints, "VEH_N_BODY": frame.n_body}
        structure |= {f"VEH_J{j}_CH": c for j, c in enumerate(frame.channels, start=1)}
        structure |= {
            f"VEH_J{j}_AXIS": 0 if frame.yaw[j - 1] else 1 for j in range(1, frame.n_body + 1)
        }
        for name, value in structure.items():
            if int(p[name]) != value:
                return f"{name} is the vehicle's frame ({value}, its file), not a setting"
        stations = [float(p[f"VEH_J{j}_STA"]) for j in range(1, frame.n_body + 1)]
        shape = body_shape_problem(float(p["VEH_LENGTH"]), stations, float(p["VEH_FLK_LE"]))
        if shape:
            return shape
        try:
            controller_config(p, frame)
        except ValueError as exc:
            return str(exc)
        return ""

    return check


def new_param_store(frame: Frame = DOLPHIN, policy_kind: str = "") -> ParamStore:
    """A store of the vehicle's whole table at its defaults, refusing incoherent
    combinations (the dolphin's unless another frame is given); with ``policy_kind``
    ("lookahead": a policy file is loaded) the learned mode may be chosen."""
    return ParamStore(params_for(frame), validator=coherence(frame, policy_kind))
