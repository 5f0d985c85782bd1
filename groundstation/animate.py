"""A video of a run: the body swimming along the path, its track, and an XTE strip.

The frames are the web replay's (``groundstation.web.replay``): a .tlog read on the
vehicle's clock, the body drawn from the reported geometry and the pulses of
SERVO_OUTPUT_RAW, so the video shows what the page shows. One video frame is ``speed/fps``
seconds of the vehicle's clock (``speed`` 1: the run at its own pace). By default the video
covers the mission — from the first state in AUTO to the last, plus a second — and the
whole log with ``whole=True``.

A *run directory* is a directory with one .tlog in it (``dolphin-sitl experiment --animate``
leaves ``run_<Δ>L/`` with ``gcs.tlog``); when the plant's ``truth.csv`` lies beside it,
the true track is drawn too (read by its column names, ``time_usec, x_m, y_m``).

Encoding is matplotlib's: ``FFMpegWriter`` with the ffmpeg binary that ``imageio-ffmpeg``
ships inside its wheel for ``.mp4``, ``PillowWriter`` for ``.gif``. Headless (Agg).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import numpy.typing as npt
from matplotlib.animation import AbstractMovieWriter, FFMpegWriter, PillowWriter
from matplotlib.patches import Polygon

from groundstation.plot import plot_pool
from groundstation.web.replay import Replay, load_replay

FloatArray = npt.NDArray[np.float64]
Progress = Callable[[int, int], None]  # (frames done, total)
FORMATS = (".mp4", ".gif")
CLOSEUP_M = 1.6  # width of the close-up [m]
AFTER_MISSION_S = 1.0


@dataclass(frozen=True)
class RunSource:
    """What a video is made of: the log's frames and, for a simulation, the true track."""

    tlog: Path
    truth_csv: Path | None  # the plant's truth log beside it, if any


def find_tlog(path: Path) -> Path:
    """``path`` itself, or the one .tlog in the run directory ``path``."""
    if path.is_dir():
        logs = sorted(path.glob("*.tlog"))
        if len(logs) != 1:
            raise ValueError(f"{path}: a run directory holds one .tlog, found {len(logs)}")
        return logs[0]
    if not path.is_file():
        raise ValueError(f"{path}: no such file or directory")
    return path


def read_truth(path: Path, t0_vehicle_s: float) -> tuple[FloatArray, FloatArray] | None:
    """The plant's truth log as (t_s on the frames' clock, xy), or None if it is not there."""
    if not path.is_file():
        return None
    rows = np.genfromtxt(path, delimiter=",", names=True)
    if rows.size < 2:
        return None
    t = np.asarray(rows["time_usec"], dtype=float) * 1e-6 - t0_vehicle_s
    return t, np.column_stack((rows["x_m"], rows["y_m"]))


def mission_window(replay: Replay, whole: bool = False) -> tuple[int, int]:
    """Indices [first, last] of the frames to show: those with a body, within the mission
    (module docstring) unless ``whole``."""
    frames = replay.frames
    drawn = [i for i, f in enumerate(frames) if f["body"] is not None]
    if not drawn:
        raise ValueError(f"{replay.path}: no SERVO_OUTPUT_RAW with a position: nothing to draw")
    first, last = drawn[0], drawn[-1]
    auto = [i for i in drawn if frames[i]["mode"] == "AUTO"]
    if auto and not whole:
        first = auto[0]
        end_t = replay.times_s[auto[-1]] + AFTER_MISSION_S
        last = min(last, replay.index_at(end_t))
    return first, last


def writer_for(out: Path, fps: int) -> AbstractMovieWriter:
    suffix = out.suffix.lower()
    if suffix == ".gif":
        return PillowWriter(fps=fps)
    if suffix == ".mp4":
        import imageio_ffmpeg

        matplotlib.rcParams["animation.ffmpeg_path"] = imageio_ffmpeg.get_ffmpeg_exe()
        return FFMpegWriter(fps=fps, codec="libx264", extra_args=["-pix_fmt", "yuv420p"])
    raise ValueError(f"{out}: the video must be one of {', '.join(FORMATS)}")


class _Scene:
    """The artists of one map (the pool, or the close-up) and their update per frame."""

    def __init__(self, ax: Any, path_xy: FloatArray, truth: bool) -> None:
        self.ax = ax
        plot_pool(ax)
        if len(path_xy):
            ax.plot(path_xy[:, 0], path_xy[:, 1], "k--", lw=1.0, label="desired path")
            ax.plot(path_xy[:, 0], path_xy[:, 1], "k.", ms=3)
        (self.track,) = ax.plot([], [], color="#1f6fd1", lw=1.3, label="reported track")
        self.truth: Any = None
        if truth:
            (self.truth,) = ax.plot([], [], color="#c62828", lw=1.0, alpha=0.8, label="true track")
        self.hull = Polygon(np.zeros((3, 2)), closed=True, fc="#5a6b7c", ec="#223", lw=0.8)
        ax.add_patch(self.hull)
        (self.fluke,) = ax.plot([], [], color="#223", lw=2.0)
        self.flippers = [ax.plot([], [], color="#223", lw=1.6)[0] for _ in range(2)]
        (self.joints,) = ax.plot([], [], "o", color="#ffcc33", ms=2.5)
        ax.set_aspect("equal")
        if not ax.yaxis_inverted():
            ax.invert_yaxis()  # east down, north to the right (plot.py's map)

    def update(self, body: dict[str, Any], track: FloatArray, truth: FloatArray | None) -> None:
        self.track.set_data(track[:, 0], track[:, 1])
        if self.truth is not None and truth is not None:
            self.truth.set_data(truth[:, 0], truth[:, 1])
        self.hull.set_xy(np.array(body["outline"]))
        fluke = np.array(body["fluke"]).reshape(-1, 2)  # empty: no tail foil
        self.fluke.set_data(fluke[:, 0], fluke[:, 1])
        flippers = list(body["flippers"]) or [[], []]  # a vehicle without side fins
        for line, flipper in zip(self.flippers, flippers, strict=True):
            f = np.array(flipper).reshape(-1, 2)
            line.set_data(f[:, 0], f[:, 1])
        joints = np.array(body["spine"])[1:-1]
        self.joints.set_data(joints[:, 0], joints[:, 1])


def render(
    source: RunSource,
    out: Path,
    *,
    fps: int = 20,
    speed: float = 1.0,
    whole: bool = False,
    title: str | None = None,
    progress: Progress | None = None,
    dpi: int = 100,
) -> int:
    """Write the video ``out`` (.mp4 or .gif); the number of frames written."""
    if not (fps > 0 and speed > 0):
        raise ValueError("fps and speed must be positive")
    writer = writer_for(out, fps)
    replay = load_replay(source.tlog, rate_hz=fps / speed)
    first, last = mission_window(replay, whole)
    frames = replay.frames[first : last + 1]
    t = np.array(replay.times_s[first : last + 1])
    xy = np.array([[f["x_m"], f["y_m"]] for f in frames], dtype=float)
    xte = np.array([np.nan if f["xte_m"] is None else f["xte_m"] for f in frames], dtype=float)
    path_xy = np.array([[w["x_m"], w["y_m"]] for w in replay.mission["items"]], dtype=float)
    path_xy = path_xy.reshape(-1, 2)
    truth_log = read_truth(source.truth_csv, replay.t0_vehicle_s) if source.truth_csv else None
    have_truth = truth_log is not None

    fig: Any = plt.figure(figsize=(10, 6.4))
    grid = fig.add_gridspec(2, 2, height_ratios=[1.0, 1.35], width_ratios=[1.0, 1.15])
    ax_pool = fig.add_subplot(grid[0, :])
    ax_close = fig.add_subplot(grid[1, 0])
    ax_xte = fig.add_subplot(grid[1, 1])
    scenes = [_Scene(ax_pool, path_xy, have_truth), _Scene(ax_close, path_xy, have_truth)]
    pool = replay.mission["pool"]
    ax_pool.set_xlim(pool["x_m"][0] - 0.4, pool["x_m"][1] + 0.4)
    ax_pool.set_ylim(pool["y_m"][1] + 0.4, pool["y_m"][0] - 0.4)
    ax_pool.set_xlabel("north x [m]")
    ax_pool.set_ylabel("east y [m]")
    ax_pool.legend(loc="upper right", fontsize="x-small")
    ax_close.set_title("close up (joints: yellow)", fontsize="small")
    ax_xte.plot(t - t[0], xte, color="0.8", lw=1.0)
    (xte_now,) = ax_xte.plot([], [], color="#1f6fd1", lw=1.4)
    cursor = ax_xte.axvline(0.0, color="#c62828", lw=0.8)
    ax_xte.axhline(0.0, color="0.6", lw=0.6)
    ax_xte.set_xlabel("time [s]")
    ax_xte.set_ylabel("cross-track error [m]")
    ax_xte.grid(True, lw=0.3)
    heading = fig.suptitle("", fontsize="small")
    name = title or source.tlog.name
    fig.tight_layout()
    try:
        with writer.saving(fig, str(out), dpi):
            for i, frame in enumerate(frames):
                truth = None
                if truth_log is not None:
                    truth_t, truth_xy = truth_log
                    truth = truth_xy[(truth_t >= t[0]) & (truth_t <= t[i])]
                for scene in scenes:
                    scene.update(frame["body"], xy[: i + 1], truth)
                half = CLOSEUP_M / 2
                ax_close.set_xlim(xy[i, 0] - half, xy[i, 0] + half)
                ax_close.set_ylim(xy[i, 1] + 0.6 * half, xy[i, 1] - 0.6 * half)
                xte_now.set_data(t[: i + 1] - t[0], xte[: i + 1])
                cursor.set_xdata([t[i] - t[0]])
                heading.set_text(
                    f"{name}   t = {t[i] - t[0]:5.1f} s   mode {frame['mode']}   "
                    f"item {frame['mission_current']}/{frame['mission_count']}"
                )
                writer.grab_frame()
                if progress is not None:
                    progress(i + 1, len(frames))
    finally:
        plt.close(fig)
    return len(frames)


def run_source(path: Path) -> RunSource:
    """The .tlog at ``path`` (or in the run directory ``path``) and the truth beside it."""
    tlog = find_tlog(path)
    truth_csv = tlog.parent / "truth.csv"
    return RunSource(tlog, truth_csv if truth_csv.is_file() else None)
