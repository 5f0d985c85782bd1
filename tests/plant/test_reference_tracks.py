"""The results do not drift: the plant flies the stored 60 s reference tracks to 1e-9.

The tracks (tests/plant/reference_tracks.py) were recorded with the plant of issue 12 before
issue 19 compiled it; the compiled plant may sum in another order, so the comparison allows
1e-9 — m for positions, rad for angles, and the same in their rates — far below anything a
run reports (tracking errors are given to 1e-4 m) and far above rounding (1e-15 per step).
"""

import numpy as np
import pytest

from tests.plant.reference_tracks import COLUMNS, FIXTURE, run, scenarios

TOLERANCE = 1e-9  # [m], [rad], [m/s], [rad/s] and the foil states' units
STORED = np.load(FIXTURE)


def test_fixture_has_every_scenario_and_column() -> None:
    assert [str(c) for c in STORED["columns"]] == list(COLUMNS)
    for name in scenarios():
        assert STORED[name].shape == (301, len(COLUMNS))
    assert STORED["pool_full"][-1, -1] > 0  # the pool runs reach a wall


@pytest.mark.parametrize("name", list(scenarios()))
def test_plant_flies_the_reference_track(name: str) -> None:
    stored = STORED[name]
    track = run(name)
    assert track.shape == stored.shape
    np.testing.assert_array_equal(track[:, 0], stored[:, 0])  # the clock, µs
    np.testing.assert_array_equal(track[:, -1], stored[:, -1])  # wall contacts
    deviation = np.abs(track[:, 1:-1] - stored[:, 1:-1])
    worst = np.unravel_index(int(np.argmax(deviation)), deviation.shape)
    assert deviation.max() <= TOLERANCE, (
        f"{name}: {COLUMNS[1 + worst[1]]} off by {deviation.max():.3e} at row {worst[0]}"
    )
