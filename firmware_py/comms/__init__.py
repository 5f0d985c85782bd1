"""The vehicle side of the MAVLink ground-station protocols, transport-free.

Everything here is a plain object fed decoded pymavlink messages and an explicit monotonic
time ``now_s``; replies leave through an injected ``send(msg)`` callable. No sockets, threads,
sleeps or clock reads: the firmware process owns the link and the clock.

MAVLink 2 must be selected before pymavlink is first imported, so it is done here, in the
package's one entry point, before any submodule imports pymavlink.
"""

import os

os.environ["MAVLINK20"] = "1"
