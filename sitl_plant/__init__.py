"""robodolphin SITL plant: the physics of the robotic dolphin. Never imports firmware_py.

Stages (each its own module): servos → kinematics → forces → rigid_body (integrator) →
world → sensors; `plant.step` wires them. Public API:
"""

from sitl_plant.gait import Gait, gait_angles_rad, gait_pwm_us, nominal_pwm_us
from sitl_plant.plant import Plant, PlantConfig, step
from sitl_plant.sensors import GpsFix, SensorConfig, SensorModel, SensorSample
from sitl_plant.state import PlantState, TruthState, wrap_pi

__all__ = [
    "Gait",
    "GpsFix",
    "Plant",
    "PlantConfig",
    "PlantState",
    "SensorConfig",
    "SensorModel",
    "SensorSample",
    "TruthState",
    "gait_angles_rad",
    "gait_pwm_us",
    "nominal_pwm_us",
    "step",
    "wrap_pi",
]
