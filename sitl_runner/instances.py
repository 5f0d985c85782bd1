"""Several simulated vehicles on one machine, numbered as ArduPilot's ``sim_vehicle.py -I N``.

Instance N gets system id 1 + N, the ground-station ports 14550 + 10·N (a live view, a
stock GCS) and 14551 + 10·N (``dolphin-gcs`` commands), the plant's Zenoh port 7450 + 10·N
and the run directory ``dolphin-sitl-N`` (instance 0 keeps the plain defaults: ports 14550
and 14551, 7450, ``dolphin-sitl``). An option given explicitly always wins over
the instance's default. The base ports are parameters, so that tests can put a fleet on
free ports instead of the fixed ones.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

GCS_BASE_PORT = 14550
COMMAND_PORT_OFFSET = 1  # the second output, for one-shot commands: 14551 + 10·N
ZENOH_BASE_PORT = 7450
PORT_STRIDE = 10  # ArduPilot's SITL moves every port by 10 per instance
MAX_INSTANCE = 200  # keeps sysid ≤ 201 and the ports below 65536 from the defaults


@dataclass(frozen=True)
class Instance:
    sysid: int
    gcs_port: int  # where the firmware sends (udpout) and a live view listens (udpin)
    zenoh_port: int
    run_dir: Path

    @property
    def command_port(self) -> int:
        """The second output, where ``dolphin-gcs`` commands listen."""
        return self.gcs_port + COMMAND_PORT_OFFSET

    @property
    def gcs_urls(self) -> tuple[str, str]:
        """The firmware's outputs: the live view's port, then the commands' port."""
        return (f"udpout:127.0.0.1:{self.gcs_port}", f"udpout:127.0.0.1:{self.command_port}")


def instance(n: int, gcs_base: int = GCS_BASE_PORT, zenoh_base: int = ZENOH_BASE_PORT) -> Instance:
    """The defaults of instance ``n`` (0…MAX_INSTANCE); ValueError outside that range or
    when a port would pass 65535."""
    if not 0 <= n <= MAX_INSTANCE:
        raise ValueError(f"instance must be 0…{MAX_INSTANCE}, got {n}")
    gcs, zenoh = gcs_base + PORT_STRIDE * n, zenoh_base + PORT_STRIDE * n
    if not (0 < gcs < 65536 - COMMAND_PORT_OFFSET and 0 < zenoh < 65536):
        raise ValueError(f"instance {n}: ports {gcs}, {zenoh} are not valid")
    return Instance(1 + n, gcs, zenoh, Path("dolphin-sitl" if n == 0 else f"dolphin-sitl-{n}"))
