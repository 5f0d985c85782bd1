"""The vehicle's body as the firmware believes it: its length L, in one place.

Look-ahead Δ is given in multiples of L (``LOS_DELTA_L``), and the fence puts the nose L/2
ahead of the position estimate. The ``VEH_LENGTH`` parameter defaults to this value and is
what the controller uses, so another vehicle is one parameter away. The plant's geometry
(``sitl_plant/geometry.py``) is the physical truth on the other side of the hardware
boundary and keeps its own number, as a real robot would.
"""

from __future__ import annotations

BODY_LENGTH_M = 0.758  # L, nose to fluke tip [m]; paper Table I
