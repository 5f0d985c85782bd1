"""The third dimension of the firmware (issue 25): depth from the external pressure sensor,
its Kalman filter, the depth fence, and the depth controller that turns a commanded depth
into the flippers' dive-plane angle.

By stage: ``pressure`` (a reading → a depth, and what counts as a reading), ``filter``
(``DepthFilter``: depth and vertical speed, gated, with the health rules of the horizontal
EKF), ``control`` (``DepthController``: depth → pitch command → dive-plane angle), ``stage``
(``DepthStage``: what the control tick asks of them). No I/O, no clock: time comes with the
frames, as everywhere in the firmware.
"""

from firmware_py.depth.control import DepthControlConfig, DepthController
from firmware_py.depth.filter import DepthEstimate, DepthFilter, DepthFilterConfig
from firmware_py.depth.pressure import PressureConfig, depth_from_pressure, plausible_pressure
from firmware_py.depth.stage import DepthConfig, DepthFence, DepthReport, DepthStage

__all__ = [
    "DepthConfig",
    "DepthControlConfig",
    "DepthController",
    "DepthEstimate",
    "DepthFence",
    "DepthFilter",
    "DepthFilterConfig",
    "DepthReport",
    "DepthStage",
    "PressureConfig",
    "depth_from_pressure",
    "plausible_pressure",
]
