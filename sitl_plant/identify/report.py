"""What identification reports: the fitted values with their uncertainty, what the log cannot
determine, the held-out segments predicted by the file's and the fitted model, plots; and
the fitted vehicle file with its provenance.

The held-out judgement is an open-loop prediction (no heading observer, no sway projection:
what a user's simulation will do), from each held-out segment's measured start:

* speed error: the mean speed over the window, predicted against measured (path length of
  the positions one second apart over the time) [m/s and % of the measured];
* heading error: the RMS of the wrapped heading difference over the window [deg];
* position drift: the position error at the window's end, per 10 s of window [m].
"""

from __future__ import annotations

import datetime
import hashlib
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import tomlkit

import vehicles
from sitl_plant.identify.fit import Coefficient, FitResult, candidate_config
from sitl_plant.identify.logs import FlightLog
from sitl_plant.identify.segments import Segment, Track, replay, wrap
from vehicles.coefficients import set_coefficient


@dataclass(frozen=True)
class Prediction:
    """How well a model predicts one held-out segment, open loop."""

    segment: int
    speed_measured_mps: float
    speed_predicted_mps: float
    heading_rms_deg: float
    drift_m_per_10s: float

    @property
    def speed_error_mps(self) -> float:
        return abs(self.speed_predicted_mps - self.speed_measured_mps)


def _speed(t: np.ndarray, x: np.ndarray, y: np.ndarray) -> float:
    """Mean speed from positions about one second apart [m/s]."""
    if t.size < 2:
        return math.nan
    keep = [0]
    for i in range(1, t.size):
        if t[i] - t[keep[-1]] >= 1.0:
            keep.append(i)
    if len(keep) < 2:
        keep = [0, t.size - 1]
    k = np.array(keep)
    return float(np.sum(np.hypot(np.diff(x[k]), np.diff(y[k]))) / (t[k[-1]] - t[k[0]]))


def judge(segment: Segment, track: Track) -> Prediction:
    dx, dy = track.x_m - segment.x_m, track.y_m - segment.y_m
    return Prediction(
        segment=segment.index,
        speed_measured_mps=_speed(segment.pose_t_s, segment.x_m, segment.y_m),
        speed_predicted_mps=_speed(segment.pose_t_s, track.x_m, track.y_m),
        heading_rms_deg=float(
            np.degrees(np.sqrt(np.mean(wrap(track.psi_rad - segment.psi_rad) ** 2)))
        ),
        drift_m_per_10s=float(math.hypot(dx[-1], dy[-1]) * 10.0 / segment.length_s),
    )


def summary(preds: Sequence[Prediction]) -> dict[str, float]:
    """Means over the held-out segments."""
    if not preds:
        return {}
    speed = np.array([p.speed_error_mps for p in preds])
    measured = np.array([p.speed_measured_mps for p in preds])
    return {
        "speed_error_mps": float(np.mean(speed)),
        "speed_error_pct": float(100 * np.mean(speed / np.maximum(measured, 1e-6))),
        "heading_rms_deg": float(np.mean([p.heading_rms_deg for p in preds])),
        "drift_m_per_10s": float(np.mean([p.drift_m_per_10s for p in preds])),
    }


@dataclass(frozen=True)
class HeldOut:
    prior: list[Prediction]
    fitted: list[Prediction]
    prior_tracks: dict[int, Track]
    fitted_tracks: dict[int, Track]

    @property
    def drift_ratio(self) -> float:
        """The fitted model's mean position drift over the file's [-] (≤ 0.25: the issue's)."""
        p, f = summary(self.prior), summary(self.fitted)
        return (
            f["drift_m_per_10s"] / p["drift_m_per_10s"]
            if p and p["drift_m_per_10s"] > 0
            else math.nan
        )


def held_out(
    doc: Any, coefs: Sequence[Coefficient], result: FitResult, segments: Sequence[Segment]
) -> HeldOut:
    """The held-out segments predicted open loop by the file's and by the fitted values."""
    held = [s for s in segments if s.held_out]
    prior_cfg = candidate_config(doc, coefs, [c.prior for c in coefs])
    fitted_cfg = candidate_config(doc, coefs, result.values)
    pt = {s.index: replay(s, prior_cfg) for s in held}
    ft = {s.index: replay(s, fitted_cfg) for s in held}
    return HeldOut(
        prior=[judge(s, pt[s.index]) for s in held],
        fitted=[judge(s, ft[s.index]) for s in held],
        prior_tracks=pt,
        fitted_tracks=ft,
    )


# -- the fitted vehicle file ----------------------------------------------------------------


def sha256_of(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def fitted_file_text(
    base_text: str,
    coefs: Sequence[Coefficient],
    result: FitResult,
    provenance: Mapping[str, Any],
) -> str:
    """The base file's text (its comments kept) with the identifiable coefficients fitted
    and the provenance block written (a refit replaces an earlier one)."""
    doc = tomlkit.parse(base_text)
    for c, value, free in zip(coefs, result.values, result.free, strict=True):
        if free:
            set_coefficient(doc, c.name, float(_round(value)))
    ident = doc.get("identification")
    if ident is None:
        ident = tomlkit.table()
        doc["identification"] = ident
    if "provenance" in ident:
        del ident["provenance"]
    block = tomlkit.table()
    for key, value in provenance.items():
        block[key] = value
    fitted = tomlkit.aot()
    for i, c in enumerate(coefs):
        row = tomlkit.table()
        row["name"] = c.name
        row["value"] = float(_round(result.values[i]))
        row["prior"] = float(_round(c.prior))
        row["std"] = float(_round(result.std[i])) if math.isfinite(result.std[i]) else 0.0
        row["identifiable"] = bool(result.free[i])
        fitted.append(row)
    block["fitted"] = fitted
    ident["provenance"] = block
    return tomlkit.dumps(doc)


def _round(x: float) -> float:
    return float(f"{x:.6g}")


def provenance_of(
    log: FlightLog, log_path: Path, base: Path, command: str, n_fit: int, n_held: int
) -> dict[str, Any]:
    return {
        "log": str(log_path),
        "log_sha256": sha256_of(log_path),
        "command": command,
        "date": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "base_vehicle": str(base),
        "segments": n_fit,
        "held_out_segments": n_held,
    }


def write_fitted(path: Path, text: str) -> vehicles.Vehicle:
    """Write the fitted file (atomically) once the loader accepts it; returns it loaded."""
    vehicle = vehicles.loads(text, source=path)  # refuses before anything is written
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)
    return vehicle


# -- the report -----------------------------------------------------------------------------


def report_data(
    log: FlightLog,
    coefs: Sequence[Coefficient],
    result: FitResult,
    judged: HeldOut,
    segments: Sequence[Segment],
) -> dict[str, Any]:
    rows = []
    for i, c in enumerate(coefs):
        rows.append(
            {
                "name": c.name,
                "prior": c.prior,
                "rule": c.rule,
                "bounds": [c.lower, c.upper],
                "first_fit": float(result.first_values[i]),
                "value": float(result.values[i]),
                "std": float(result.std[i]),
                "identifiable": bool(result.free[i]),
                "reason": result.reasons.get(c.name, ""),
                "profile": result.profiles.get(c.name, []),
            }
        )
    return {
        "log": {
            "source": log.source,
            "sysid": log.sysid,
            "duration_s": log.duration_s,
            "pulse_rate_hz": log.pulse_rate_hz,
            "position_source": log.position_source,
            "heading_source": log.heading_source,
            "counts": vars(log.counts),
        },
        "segments": {
            "fitted": sum(not s.held_out for s in segments),
            "held_out": sum(s.held_out for s in segments),
            "length_s": segments[0].length_s if segments else 0.0,
        },
        "coefficients": rows,
        "correlation": np.asarray(result.correlation).tolist(),
        "cost": {"file": result.cost_prior, "fitted": result.cost_fit},
        "replays": result.evaluations,
        "held_out": {
            "file": summary(judged.prior),
            "fitted": summary(judged.fitted),
            "drift_ratio": judged.drift_ratio,
            "per_segment": {
                "file": [vars(p) for p in judged.prior],
                "fitted": [vars(p) for p in judged.fitted],
            },
        },
    }


def format_report(data: Mapping[str, Any]) -> str:
    """The report as Markdown."""
    lg = data["log"]
    counts = ", ".join(f"{k.replace('_', ' ')} {v}" for k, v in lg["counts"].items() if v)
    lines = [
        "# Identification report",
        "",
        f"Log: `{lg['source']}` (system id {lg['sysid']}), {lg['duration_s']:.1f} s; "
        f"pulses at {lg['pulse_rate_hz']:.1f} Hz, positions from {lg['position_source']}, "
        f"headings from {lg['heading_source']}; {counts or 'nothing wrong with it'}.",
        f"Segments: {data['segments']['fitted']} fitted, {data['segments']['held_out']} "
        f"held out, {data['segments']['length_s']:.1f} s each; {data['replays']} replays of "
        f"the fitted segments; cost {data['cost']['file']:.4g} (file) → "
        f"{data['cost']['fitted']:.4g} (fitted).",
        "",
        "| coefficient | file | bounds | fitted | ± std | identifiable |",
        "|---|---|---|---|---|---|",
    ]
    for r in data["coefficients"]:
        prior = f"{r['prior']:.4g}" + (f" ({r['rule']})" if r["rule"] else "")
        ok = "yes" if r["identifiable"] else f"no: {r['reason']} (kept at the file's)"
        lines.append(
            f"| `{r['name']}` | {prior} | {r['bounds'][0]:g}–{r['bounds'][1]:g} | "
            f"{r['first_fit']:.4g} | {r['std']:.2g} | {ok} |"
        )
    names = [r["name"] for r in data["coefficients"]]
    if len(names) > 1:
        lines += ["", "Correlation of the fitted coefficients:", ""]
        lines.append("| | " + " | ".join(f"`{n}`" for n in names) + " |")
        lines.append("|---" * (len(names) + 1) + "|")
        for n, row in zip(names, data["correlation"], strict=True):
            lines.append(f"| `{n}` | " + " | ".join(f"{v:+.2f}" for v in row) + " |")
    h = data["held_out"]
    if h["file"]:
        lines += [
            "",
            "Held-out segments, predicted open loop from their measured start:",
            "",
            "| model | speed error m/s | % | heading RMS ° | drift m per 10 s |",
            "|---|---|---|---|---|",
        ]
        for label, key in (("the file's", "file"), ("fitted", "fitted")):
            m = h[key]
            lines.append(
                f"| {label} | {m['speed_error_mps']:.4f} | {m['speed_error_pct']:.1f} | "
                f"{m['heading_rms_deg']:.2f} | {m['drift_m_per_10s']:.3f} |"
            )
        lines.append("")
        lines.append(f"Fitted drift / the file's: {h['drift_ratio']:.2f}")
    return "\n".join(lines) + "\n"


def write_report(
    directory: Path, data: Mapping[str, Any], judged: HeldOut, segments: Sequence[Segment]
) -> list[Path]:
    """report.md, report.json and the plots in ``directory``."""
    directory.mkdir(parents=True, exist_ok=True)
    out = [directory / "report.md", directory / "report.json"]
    out[0].write_text(format_report(data), encoding="utf-8")
    out[1].write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
    out += _plots(directory, data, judged, segments)
    return out


def _plots(
    directory: Path, data: Mapping[str, Any], judged: HeldOut, segments: Sequence[Segment]
) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    held = [s for s in segments if s.held_out][:6]
    if held:
        cols = min(3, len(held))
        rows = math.ceil(len(held) / cols)
        fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.8 * rows), squeeze=False)
        for ax, s in zip(axes.flat, held, strict=False):
            p, f = judged.prior_tracks[s.index], judged.fitted_tracks[s.index]
            ax.plot(s.y_m, s.x_m, "k.", ms=3, label="measured")
            ax.plot(p.grid_y_m, p.grid_x_m, "--", color="tab:gray", label="the file's model")
            ax.plot(f.grid_y_m, f.grid_x_m, "-", color="tab:blue", label="fitted")
            ax.set_title(f"segment {s.index} (t = {s.t0_s:.0f} s)", fontsize=9)
            ax.set_xlabel("east [m]")
            ax.set_ylabel("north [m]")
            ax.set_aspect("equal", adjustable="datalim")
        for ax in list(axes.flat)[len(held) :]:
            ax.axis("off")
        axes.flat[0].legend(fontsize=7)
        fig.suptitle("Held-out segments: predicted open loop over measured")
        fig.tight_layout()
        paths.append(directory / "tracks.png")
        fig.savefig(paths[-1], dpi=110)
        plt.close(fig)
    coefs = data["coefficients"]
    if coefs and coefs[0]["profile"]:
        fig, axes = plt.subplots(1, len(coefs), figsize=(3.6 * len(coefs), 3.2), squeeze=False)
        for ax, r in zip(axes.flat, coefs, strict=True):
            v = [pt[0] for pt in r["profile"]]
            c = [pt[1] for pt in r["profile"]]
            ax.plot(v, c, "o-")
            ax.axvline(r["prior"], color="tab:gray", ls="--", lw=1)
            ax.set_title(r["name"], fontsize=8)
            ax.set_xlabel("value")
            ax.set_ylabel("cost")
        fig.suptitle("Cost through the fit, one coefficient at a time (dashed: the file's)")
        fig.tight_layout()
        paths.append(directory / "profiles.png")
        fig.savefig(paths[-1], dpi=110)
        plt.close(fig)
    return paths
