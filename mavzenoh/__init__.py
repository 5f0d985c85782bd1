"""MAVLink frames over Zenoh: the wire between dolphin-fw and dolphin-plant.

Shared by both processes the way pymavlink is: it knows nothing of firmware or physics,
only how to open a loopback-only Zenoh session, the key scheme, and how to move payloads
without ever blocking Zenoh's receive thread.
"""

from mavzenoh.config import ZenohEndpoints, session_config
from mavzenoh.keys import VehicleKeys
from mavzenoh.link import FrameLink

__all__ = ["FrameLink", "VehicleKeys", "ZenohEndpoints", "session_config"]
