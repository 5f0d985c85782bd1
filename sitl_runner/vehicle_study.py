"""Is the paper's "1.75 L is appropriate" a property of body length, or of one robot?

``dolphin-sitl experiment --vehicles dolphin,fish,eel`` flies the paper's mission — its sine
path in each vehicle's own body lengths (firmware_py.guidance.path.paper_path_for) — with
each vehicle's tuned controller (its file's ``[parameters]``; docs/tuning.md), ALOS with
amplitude control (the paper's best configuration), at the look-aheads
Δ ∈ {0.5, 1, 1.5, 1.75, 2, 3}·L, K seeds each, in still water on the full plant.

Per vehicle, the look-ahead with the smallest mean RMSE (in body lengths, so that the
vehicles compare) is its best; every other look-ahead is compared with it over the paired
seeds (``comparisons``). The vehicle's "best band" is the best look-ahead and those the
experiment cannot tell from it (interval containing 0). If every vehicle's band contains one
common look-ahead in body lengths, the data are consistent with a property of body length;
if the bands are disjoint, the best look-ahead depends on the robot. summary.md says which,
with the intervals; rmse_vs_lookahead.png shows it.
"""

from __future__ import annotations

import csv
import math
import statistics
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import vehicles
from sitl_runner.batch import run_many
from sitl_runner.comparisons import PairedDifference, paired_difference
from sitl_runner.run import RunResult, RunSpec

STUDY_LOOKAHEADS_L = (0.5, 1.0, 1.5, 1.75, 2.0, 3.0)
PAPER_LOOKAHEAD_L = 1.75
CSV_FIELDS = (
    "vehicle", "length_m", "lookahead_L", "seed", "rmse_m", "rmse_L", "mae_m", "completed",
    "mission_s", "wall_s",
)  # fmt: skip


@dataclass(frozen=True)
class StudySettings:
    """What the cross-vehicle study runs."""

    vehicles: tuple[str, ...] = ("dolphin", "fish", "eel")
    lookaheads_L: tuple[float, ...] = STUDY_LOOKAHEADS_L
    seeds: int = 5
    feedback: str = "ekf"
    timeout_s: float = 300.0
    params: tuple[tuple[str, float], ...] = ()  # further firmware parameters for every run

    def __post_init__(self) -> None:
        if self.seeds < 1 or not self.vehicles or len(self.lookaheads_L) < 2:
            raise ValueError("the study needs a vehicle, a seed and two look-aheads")


def study_specs(s: StudySettings) -> list[RunSpec]:
    """Every run, in a fixed order."""
    return [
        RunSpec(
            vehicle=vehicle,
            guidance="alos",
            lookahead_L=lookahead,
            amp_control=True,
            feedback=s.feedback,
            seed=seed,
            timeout_s=s.timeout_s,
            params=s.params,
        )
        for vehicle in s.vehicles
        for lookahead in s.lookaheads_L
        for seed in range(s.seeds)
    ]


@dataclass(frozen=True)
class VehicleVerdict:
    """One vehicle's look-ahead curve and its best band."""

    vehicle: str
    length_m: float
    mean_rmse_L: dict[float, float]  # look-ahead → mean RMSE over the seeds [L]
    sd_rmse_L: dict[float, float]
    completed: dict[float, int]  # look-ahead → runs that reached the last waypoint
    runs: dict[float, int]
    best_L: float
    against_best: dict[float, PairedDifference]  # every other look-ahead vs the best
    band_L: tuple[float, ...]  # the best and those not shown different from it


def _rmse_L(r: RunResult, length_m: float) -> float:
    """A run's RMSE in body lengths; a run that did not finish counts as no result."""
    return r.rmse_m / length_m if r.completed else math.nan


def verdicts(results: Sequence[RunResult], s: StudySettings) -> list[VehicleVerdict]:
    out = []
    for vehicle in s.vehicles:
        length = vehicles.load(vehicle).length_m
        by: dict[float, dict[int, float]] = {d: {} for d in s.lookaheads_L}
        done: dict[float, int] = dict.fromkeys(s.lookaheads_L, 0)
        runs: dict[float, int] = dict.fromkeys(s.lookaheads_L, 0)
        for r in results:
            if r.spec.vehicle == vehicle:
                d = r.spec.lookahead_L
                by[d][r.spec.seed] = _rmse_L(r, length)
                runs[d] += 1
                done[d] += int(r.completed)
        means = {d: _finite_mean(v.values()) for d, v in by.items()}
        sds = {d: _finite_sd(v.values()) for d, v in by.items()}
        # the best: the smallest mean among look-aheads every seed of which finished
        complete = [d for d in s.lookaheads_L if done[d] == runs[d] and runs[d] > 0]
        candidates = complete or [d for d in s.lookaheads_L if math.isfinite(means[d])]
        if not candidates:
            best = math.nan
            against: dict[float, PairedDifference] = {}
            band: tuple[float, ...] = ()
        else:
            best = min(candidates, key=lambda d: means[d])
            against = {
                d: paired_difference(f"{vehicle}: Δ = {d:g} L vs {best:g} L", by[d], by[best])
                for d in s.lookaheads_L
                if d != best
            }
            band = tuple(
                d
                for d in s.lookaheads_L
                if d == best or (d in complete and not against[d].excludes_zero)
            )
        out.append(VehicleVerdict(vehicle, length, means, sds, done, runs, best, against, band))
    return out


def _finite_mean(values: Any) -> float:
    v = [x for x in values if math.isfinite(x)]
    return statistics.fmean(v) if v else math.nan


def _finite_sd(values: Any) -> float:
    v = [x for x in values if math.isfinite(x)]
    return statistics.stdev(v) if len(v) > 1 else math.nan


def answer(verdicts_: Sequence[VehicleVerdict]) -> str:
    """The study's answer, from the bands. A vehicle whose band is its whole sweep (no
    look-ahead shown better than another) constrains nothing: a common band needs two
    vehicles that do. A best at the sweep's edge is said, its optimum may lie beyond."""
    bands = [set(v.band_L) for v in verdicts_ if v.band_L]
    if len(bands) < 2:
        return "Fewer than two vehicles finished their missions: no comparison across bodies."
    common = set.intersection(*bands)
    names = ", ".join(v.vehicle for v in verdicts_)
    flat = [v.vehicle for v in verdicts_ if v.band_L and set(v.band_L) == set(v.mean_rmse_L)]
    sensitive = [v for v in verdicts_ if v.band_L and v.vehicle not in flat]
    notes = []
    if flat:
        notes.append(
            f" {_names(flat)} track{'s' if len(flat) == 1 else ''} as well at every "
            f"look-ahead of the sweep: none is shown better than another at 95 %."
        )
    for v in sensitive:
        sweep = sorted(v.mean_rmse_L)
        if v.best_L in (sweep[0], sweep[-1]):
            notes.append(
                f" The {v.vehicle}'s best, {v.best_L:g} L, is at the sweep's edge: its "
                "optimum may lie beyond."
            )
    if common and len(sensitive) < 2:
        which = f"only the {sensitive[0].vehicle}'s" if sensitive else "no vehicle's"
        band = (
            f" (best band {', '.join(f'{d:g}' for d in sensitive[0].band_L)} L)"
            if sensitive
            else ""
        )
        return (
            f"Not decided across bodies: {which} tracking depends on the look-ahead{band}, "
            f"so the bands of {names} overlap without showing a common optimum in body "
            f"lengths.{''.join(notes)}"
        )
    if common:
        shown = ", ".join(f"{d:g}" for d in sorted(common))
        tail = (
            " The paper's 1.75 L is among them."
            if PAPER_LOOKAHEAD_L in common
            else " The paper's 1.75 L is not among them for every vehicle."
        )
        return (
            f"Consistent with a property of body length: every vehicle ({names}) has a "
            f"look-ahead of {shown} L within its best band (not shown different from its "
            f"best at 95 %).{tail}{''.join(notes)}"
        )
    return (
        f"The best look-ahead depends on the robot: no look-ahead in body lengths lies within "
        f"the best band of every vehicle ({names}).{''.join(notes)}"
    )


def _names(items: Sequence[str]) -> str:
    """ "a", "a and b", "a, b and c"; capitalised."""
    text = items[0] if len(items) == 1 else f"{', '.join(items[:-1])} and {items[-1]}"
    return "The " + text


def write_csv(results: Sequence[RunResult], path: Path) -> None:
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=CSV_FIELDS)
        writer.writeheader()
        for r in results:
            length = vehicles.load(r.spec.vehicle).length_m
            writer.writerow(
                {
                    "vehicle": r.spec.vehicle,
                    "length_m": length,
                    "lookahead_L": r.spec.lookahead_L,
                    "seed": r.spec.seed,
                    "rmse_m": f"{r.rmse_m:.6f}",
                    "rmse_L": f"{r.rmse_m / length:.6f}",
                    "mae_m": f"{r.mae_m:.6f}",
                    "completed": int(r.completed),
                    "mission_s": f"{r.mission_s:.2f}",
                    "wall_s": f"{r.wall_s:.2f}",
                }
            )


def summary_markdown(verdicts_: Sequence[VehicleVerdict], s: StudySettings) -> str:
    lines = [
        "# Is 1.75 L a property of body length?",
        "",
        f"The paper's mission in each vehicle's body lengths, ALOS with amplitude control, "
        f"{s.feedback.upper()} feedback, the full plant, still water, {s.seeds} seeds per "
        f"look-ahead; each vehicle with its own tuned gains (its file's [parameters]). RMSE "
        f"in body lengths (runs that did not finish count as no result). Against the best: "
        f"the paired relative difference over the seeds, 95 % bootstrap interval.",
        "",
        f"**{answer(verdicts_)}**",
        "",
    ]
    for v in verdicts_:
        lines += [
            f"## {v.vehicle} (L = {v.length_m:g} m): best Δ = {v.best_L:g} L; "
            f"band {', '.join(f'{d:g}' for d in v.band_L) or 'none'} L",
            "",
            "| Δ [L] | RMSE [L] (mean ± sd) | finished | vs the best |",
            "|---|---|---|---|",
        ]
        for d in s.lookaheads_L:
            mean, sd = v.mean_rmse_L[d], v.sd_rmse_L[d]
            shown = "—" if d == v.best_L else v.against_best[d].shown()
            cell = f"{mean:.4f} ± {sd:.4f}" if math.isfinite(mean) else "n/a"
            lines.append(f"| {d:g} | {cell} | {v.completed[d]}/{v.runs[d]} | {shown} |")
        lines.append("")
    return "\n".join(lines)


def plot_study(verdicts_: Sequence[VehicleVerdict], out: Path, dpi: int = 120) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    for v in verdicts_:
        ds = sorted(v.mean_rmse_L)
        ax.errorbar(
            ds,
            [v.mean_rmse_L[d] for d in ds],
            yerr=[v.sd_rmse_L[d] if math.isfinite(v.sd_rmse_L[d]) else 0.0 for d in ds],
            marker="o",
            capsize=3,
            label=f"{v.vehicle} ({v.length_m:g} m): best {v.best_L:g} L",
        )
    ax.axvline(PAPER_LOOKAHEAD_L, color="k", ls="--", lw=0.8, label="the paper's 1.75 L")
    ax.set_xlabel("look-ahead Δ [body lengths]")
    ax.set_ylabel("tracking RMSE [body lengths]")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out


def run_study(
    s: StudySettings, out_dir: Path, jobs: int = 0, scheduler: str | None = None
) -> tuple[list[VehicleVerdict], list[Path]]:
    """Run every spec, write the CSV, summary.md and the plot; return the verdicts and the
    files written."""
    out_dir.mkdir(parents=True, exist_ok=True)
    results = run_many(study_specs(s), jobs, scheduler, what="runs (vehicles)")
    found = verdicts(results, s)
    written = [out_dir / "vehicles.csv", out_dir / "summary.md"]
    write_csv(results, written[0])
    written[1].write_text(summary_markdown(found, s) + "\n")
    written.append(plot_study(found, out_dir / "rmse_vs_lookahead.png"))
    return found, written
