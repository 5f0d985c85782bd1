"""How often replayed QGC (tests/qgc_replay.py) ends its connect with no mode list on a lossy
link, and how often the one re-request a streamed AVAILABLE_MODES_MONITOR would buy it
(mainline QGC's first monitor after the connect) gets the list: the figures of
docs/mavlink.md, "QGroundControl on a lossy link". Seeded loss, simulated time.

    python -m tests.qgc_modes_under_loss [--loss 0.2] [--seeds 20]
"""

from __future__ import annotations

import argparse

from tests.firmware.comms.test_qgc_connect import Link

MONITOR_PERIOD_S = 1 / 0.3  # AVAILABLE_MODES_MONITOR's nominal rate (its message doc)
LISTEN_S = 60.0  # after the connect: eighteen monitors


def connect(loss: float, seed: int, monitor: bool) -> tuple[bool, bool]:
    """(a mode list at the end of the connect, a mode list after the monitors)."""
    link = Link(loss, seed, monitor_period_s=MONITOR_PERIOD_S if monitor else 0.0)
    link.preload_mission(20)
    link.run(link.qgc.connect())
    first = bool(link.qgc.seen.modes)
    if monitor:
        link.run(link.qgc.monitor_modes(LISTEN_S), limit_s=2 * LISTEN_S)
    return first, bool(link.qgc.seen.modes)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--loss", type=float, default=0.2, help="packets dropped each way")
    parser.add_argument("--seeds", type=int, default=20, help="seeds 0 … N−1")
    args = parser.parse_args()
    for monitor in (False, True):
        runs = [connect(args.loss, seed, monitor) for seed in range(args.seeds)]
        what = "monitor streamed" if monitor else "as the vehicle is"
        print(
            f"{what}: {sum(a for a, _ in runs)}/{len(runs)} connects end with the mode list"
            + (f", {sum(b for _, b in runs)}/{len(runs)} after the monitors" if monitor else "")
        )


if __name__ == "__main__":
    main()
