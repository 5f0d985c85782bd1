"""The tracking error of DESIGN.md: distance to the nearest point of the path polyline."""

from __future__ import annotations

import numpy as np
import pytest

from groundstation.metrics import distance_to_polyline


def test_distance_to_polyline() -> None:
    path = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 5.0]])
    points = np.array([[5.0, 2.0], [12.0, 3.0], [-3.0, -4.0], [10.0, 2.5]])
    distances = distance_to_polyline(path, points)
    # beside the first leg; nearest is the second leg; before the start; on the corner leg
    assert distances == pytest.approx([2.0, 2.0, 5.0, 0.0])
