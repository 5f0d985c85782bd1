"""The environments' ``rgb_array`` frame: a top view of the pool, the path, the track and
the body drawn link by link.

North is to the right and east down, so the 15 × 2 m pool lies along the image.
``PIXELS_PER_M`` px per metre (the 0.758 m body is ≈ 36 px long) and ``MARGIN_PX`` of
dry land around the water. The body is the hull outline of ``groundstation.body`` — the
shape the vehicle reports (``VEH_*``) at the joint angles the firmware commands, placed at
the plant's true pose: a frame shows what happened, it is not an observation.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
from PIL import Image, ImageDraw

from sitl_plant.world import WorldConfig

FloatArray = npt.NDArray[np.float64]
PIXELS_PER_M = 48.0
MARGIN_PX = 12
LAND = (60, 60, 60)
WATER = (28, 92, 150)
WALL = (230, 230, 230)
PATH = (250, 250, 250)
TRACK = (250, 200, 40)
BODY = (240, 90, 40)


class TopView:
    """Maps NED metres of ``pool`` to pixels and draws one frame."""

    def __init__(self, pool: WorldConfig) -> None:
        self.pool = pool
        self.width = round((pool.x_max_m - pool.x_min_m) * PIXELS_PER_M) + 2 * MARGIN_PX
        self.height = round((pool.y_max_m - pool.y_min_m) * PIXELS_PER_M) + 2 * MARGIN_PX

    def pixels(self, ned_m: FloatArray) -> list[tuple[float, float]]:
        """NED points (n, 2) [m] → image (column, row) [px]."""
        col = MARGIN_PX + (ned_m[:, 0] - self.pool.x_min_m) * PIXELS_PER_M
        row = MARGIN_PX + (ned_m[:, 1] - self.pool.y_min_m) * PIXELS_PER_M
        return list(zip(col.tolist(), row.tolist(), strict=True))

    def frame(
        self, path_xy: FloatArray, track_xy: FloatArray, outline_xy: FloatArray
    ) -> npt.NDArray[np.uint8]:
        """An (height, width, 3) RGB frame: the pool, ``path_xy`` (the mission), the true
        ``track_xy`` so far and the body's ``outline_xy`` polygon, all NED [m]."""
        image = Image.new("RGB", (self.width, self.height), LAND)
        draw = ImageDraw.Draw(image)
        corners = np.array(
            [[self.pool.x_min_m, self.pool.y_min_m], [self.pool.x_max_m, self.pool.y_max_m]]
        )
        draw.rectangle(self.pixels(corners), fill=WATER, outline=WALL, width=2)
        if len(path_xy) >= 2:
            draw.line(self.pixels(path_xy), fill=PATH, width=1)
        if len(track_xy) >= 2:
            draw.line(self.pixels(track_xy), fill=TRACK, width=1)
        if len(outline_xy) >= 3:
            draw.polygon(self.pixels(outline_xy), fill=BODY, outline=BODY)
        return np.asarray(image, dtype=np.uint8)
