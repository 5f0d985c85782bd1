"""The paper's experiment: Table II and Fig. 8, reproduced and extended.

The grid is Δ ∈ {1.5, 1.75, 2.0}·L × {LOS, ALOS} × {maximum amplitude, amplitude control},
EKF feedback by default (truth feedback on request), K seeds per configuration. Runs are
in-process (shown identical to the two processes over Zenoh lockstep by
tests/integration/test_transport_identity.py) and run in parallel on local worker processes
or on a Dask cluster.

Writes, in the output directory:
    table2.csv    one row per run
    table2.md     the paper's Table II (Δ = 1.75 L) with our numbers beside it, and the grid
    fig8_1.5L.png, fig8_1.75L.png, fig8_2.0L.png   the four configurations per look-ahead
    error_1.5L.png, error_1.75L.png, error_2.0L.png  their tracking error over time
    summary.md    what our results agree and disagree with in the paper
"""

from __future__ import annotations

import csv
import statistics
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from groundstation.metrics import distance_to_polyline
from sitl_runner.batch import run_many
from sitl_runner.figures import plot_errors, plot_fig8
from sitl_runner.run import RunResult, RunSpec

LOOKAHEADS_L = (1.5, 1.75, 2.0)
GUIDANCE = ("los", "alos")
AMPLITUDE_CONTROL = (False, True)
PAPER_LOOKAHEAD_L = 1.75
# Table II of the paper (Δ = 1.75 L): (guidance, amplitude control) → (RMSE, MAE) [m]
PAPER_TABLE2: dict[tuple[str, bool], tuple[float, float]] = {
    ("los", False): (0.1351, 0.1122),
    ("los", True): (0.1181, 0.0975),
    ("alos", False): (0.1176, 0.0954),
    ("alos", True): (0.0893, 0.0712),
}
ROW_NAMES = {
    ("los", False): "Traditional LOS",
    ("los", True): "Traditional LOS with Amplitude Control",
    ("alos", False): "Adaptive LOS",
    ("alos", True): "Adaptive LOS with Amplitude Control",
}
CSV_FIELDS = (
    "lookahead_L", "guidance", "amplitude_control", "feedback", "plant_model", "seed",
    "rmse_m", "mae_m",
    "max_error_m", "est_rmse_m", "rmse_first_period_m", "rmse_after_first_period_m",
    "completed", "mission_s", "sim_s", "wall_s",
)  # fmt: skip


def split_by_first_period(r: RunResult) -> tuple[float, float]:
    """RMSE [m] over the first sine period of the path (the vehicle starts there from rest)
    and over the rest: where the error of a run comes from."""
    if len(r.track_xy) == 0:
        return float("nan"), float("nan")
    error = distance_to_polyline(r.path_xy, r.track_xy)
    base = r.path_xy[-1] - r.path_xy[0]
    along = (r.track_xy - r.path_xy[0]) @ (base / np.linalg.norm(base))
    first = along < np.linalg.norm(base) / r.spec.periods
    parts = [error[first], error[~first]]
    rmse = [float(np.sqrt(np.mean(p**2))) if p.size else float("nan") for p in parts]
    return rmse[0], rmse[1]


def grid_specs(
    feedback: str = "ekf", seeds: int = 1, timeout_s: float = 200.0, plant_model: str = "full"
) -> list[RunSpec]:
    return [
        RunSpec(
            guidance=guidance,
            lookahead_L=lookahead,
            amp_control=amp,
            feedback=feedback,
            seed=seed,
            timeout_s=timeout_s,
            plant_model=plant_model,
        )
        for lookahead in LOOKAHEADS_L
        for guidance in GUIDANCE
        for amp in AMPLITUDE_CONTROL
        for seed in range(seeds)
    ]


@dataclass(frozen=True)
class Cell:
    """The runs of one configuration (one per seed)."""

    lookahead_L: float
    guidance: str
    amp_control: bool
    runs: tuple[RunResult, ...]

    def mean(self, attr: str) -> float:
        return statistics.fmean(getattr(r, attr) for r in self.runs)

    def spread(self, attr: str) -> float:
        values = [getattr(r, attr) for r in self.runs]
        return statistics.stdev(values) if len(values) > 1 else 0.0

    def shown(self, attr: str) -> str:
        text = f"{self.mean(attr):.4f}"
        if len(self.runs) > 1:
            text += f" ± {self.spread(attr):.4f}"
        return text

    @property
    def completed(self) -> bool:
        return all(r.completed for r in self.runs)


def cells(results: Sequence[RunResult]) -> dict[tuple[float, str, bool], Cell]:
    groups: dict[tuple[float, str, bool], list[RunResult]] = {}
    for r in results:
        key = (r.spec.lookahead_L, r.spec.guidance, r.spec.amp_control)
        groups.setdefault(key, []).append(r)
    return {k: Cell(*k, tuple(v)) for k, v in groups.items()}


def write_csv(results: Sequence[RunResult], path: Path) -> None:
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=CSV_FIELDS)
        writer.writeheader()
        for r in results:
            first, rest = split_by_first_period(r)
            writer.writerow(
                {
                    "rmse_first_period_m": f"{first:.6f}",
                    "rmse_after_first_period_m": f"{rest:.6f}",
                    "lookahead_L": r.spec.lookahead_L,
                    "guidance": r.spec.guidance,
                    "amplitude_control": r.spec.amp_control,
                    "feedback": r.spec.feedback,
                    "plant_model": r.spec.plant_model,
                    "seed": r.spec.seed,
                    "rmse_m": f"{r.rmse_m:.6f}",
                    "mae_m": f"{r.mae_m:.6f}",
                    "max_error_m": f"{r.max_error_m:.6f}",
                    "est_rmse_m": f"{r.est_rmse_m:.6f}",
                    "completed": r.completed,
                    "mission_s": f"{r.mission_s:.2f}",
                    "sim_s": f"{r.sim_s:.2f}",
                    "wall_s": f"{r.wall_s:.2f}",
                }
            )


def table2_markdown(grid: dict[tuple[float, str, bool], Cell], feedback: str) -> str:
    n = len(next(iter(grid.values())).runs)
    seeds = f"{n} seed{'s' if n > 1 else ''}, mean ± standard deviation" if n > 1 else "1 seed"
    lines = [
        "# Table II — tracking error at Δ = 1.75 L",
        "",
        f"Ours: {feedback.upper()} feedback, {_model_name(grid)}, {seeds}; tracking error of "
        "the true position (DESIGN.md). Paper: Webots, Table II.",
        "",
        "| Items | paper RMSE [m] | paper MAE [m] | our RMSE [m] | our MAE [m] | completed |",
        "|---|---|---|---|---|---|",
    ]
    for key, (p_rmse, p_mae) in PAPER_TABLE2.items():
        cell = grid[(PAPER_LOOKAHEAD_L, *key)]
        lines.append(
            f"| {ROW_NAMES[key]} | {p_rmse:.4f} | {p_mae:.4f} | {cell.shown('rmse_m')} "
            f"| {cell.shown('mae_m')} | {'yes' if cell.completed else 'NO'} |"
        )
    lines += [
        "",
        "## The whole grid",
        "",
        "| Δ [L] | guidance | amplitude | RMSE [m] | MAE [m] | estimate RMSE [m] | mission [s] "
        "| completed |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for grid_key in sorted(grid):
        c = grid[grid_key]
        lines.append(
            f"| {c.lookahead_L:g} | {c.guidance.upper()} "
            f"| {'control' if c.amp_control else 'maximum'} | {c.shown('rmse_m')} "
            f"| {c.shown('mae_m')} | {c.shown('est_rmse_m')} | {c.mean('mission_s'):.1f} "
            f"| {'yes' if c.completed else 'NO'} |"
        )
    return "\n".join(lines) + "\n"


def _model_name(grid: dict[tuple[float, str, bool], Cell]) -> str:
    models = sorted({r.spec.plant_model for c in grid.values() for r in c.runs})
    return " and ".join(f"{m} plant model" for m in models)


def _verdict(ok: bool) -> str:
    return "**agrees**" if ok else "**disagrees**"


def summary_markdown(grid: dict[tuple[float, str, bool], Cell], feedback: str) -> str:
    """Each of the paper's claims, checked against our numbers (nothing here is fixed
    text: every verdict is computed)."""

    def rmse(lookahead: float, guidance: str, amp: bool) -> float:
        return grid[(lookahead, guidance, amp)].mean("rmse_m")

    best_per_config: dict[tuple[str, bool], float] = {}
    for g in GUIDANCE:
        for a in AMPLITUDE_CONTROL:
            errors = {la: rmse(la, g, a) for la in LOOKAHEADS_L}
            best_per_config[(g, a)] = min(errors, key=errors.__getitem__)
    alos_better = [
        (la, a) for la in LOOKAHEADS_L for a in AMPLITUDE_CONTROL
        if rmse(la, "alos", a) < rmse(la, "los", a)
    ]  # fmt: skip
    amp_better = [
        (la, g) for la in LOOKAHEADS_L for g in GUIDANCE
        if rmse(la, g, True) < rmse(la, g, False)
    ]  # fmt: skip
    ours = {k: rmse(PAPER_LOOKAHEAD_L, *k) for k in PAPER_TABLE2}
    best_key = min(ours, key=lambda k: ours[k])
    aim = ours[("alos", True)]
    n_cfg = len(LOOKAHEADS_L) * len(AMPLITUDE_CONTROL)
    all_done = all(c.completed for c in grid.values())
    aim_runs = grid[(PAPER_LOOKAHEAD_L, "alos", True)].runs
    first, rest = (
        statistics.fmean(v) for v in zip(*map(split_by_first_period, aim_runs), strict=True)
    )
    at_paper = [grid[(PAPER_LOOKAHEAD_L, *k)] for k in PAPER_TABLE2]
    spread_of_means = max(c.mean("rmse_m") for c in at_paper) - min(
        c.mean("rmse_m") for c in at_paper
    )
    seed_sd = statistics.fmean(c.spread("rmse_m") for c in at_paper)
    lines = [
        "# What our results say about the paper's",
        "",
        f"{feedback.upper()} feedback, {_model_name(grid)}; numbers in table2.md, runs in "
        "table2.csv.",
        "",
        "1. *A look-ahead of 1.75 L is the best of the three.* Best look-ahead per "
        "configuration: "
        + ", ".join(f"{ROW_NAMES[k]} {la} L" for k, la in best_per_config.items())
        + f" — {_verdict(all(la == PAPER_LOOKAHEAD_L for la in best_per_config.values()))}"
        f" ({sum(la == PAPER_LOOKAHEAD_L for la in best_per_config.values())} of 4).",
        f"2. *ALOS has smaller errors than LOS at all look-aheads.* ALOS beats LOS in "
        f"{len(alos_better)} of {n_cfg} cases — {_verdict(len(alos_better) == n_cfg)}.",
        f"3. *Amplitude control lowers the error.* It does in {len(amp_better)} of {n_cfg} "
        f"cases — {_verdict(len(amp_better) == n_cfg)}.",
        f"4. *ALOS with amplitude control has the smallest error at 1.75 L.* Our smallest: "
        f"{ROW_NAMES[best_key]} ({ours[best_key]:.4f} m) — "
        f"{_verdict(best_key == ('alos', True))}.",
        f"5. *The paper's 0.0893 m RMSE for ALOS with amplitude control at 1.75 L.* Ours: "
        f"{aim:.4f} m — {'at or below' if aim <= 0.0893 else 'above'} it "
        f"({(aim - 0.0893) / 0.0893:+.0%}).",
        f"6. Every run reached its last waypoint: {'yes' if all_done else 'NO'}.",
        f"7. *Where the error comes from* (ALOS with amplitude control, 1.75 L): "
        f"RMSE {first:.4f} m over the first sine period, where the robot starts from rest "
        f"at the path's origin and meets the first bend before it is up to speed, and "
        f"{rest:.4f} m over the rest of the path ({'below' if rest <= 0.0893 else 'above'} "
        f"the paper's 0.0893 m). error_1.75L.png shows it over time.",
        f"8. *Are the configurations different at all?* At 1.75 L the four mean RMSEs span "
        f"{spread_of_means:.4f} m; "
        + (
            f"the seed-to-seed standard deviation is {seed_sd:.4f} m, so "
            + (
                "the differences are within the noise of the runs."
                if spread_of_means <= seed_sd
                else "the differences are larger than the noise of the runs."
            )
            if seed_sd > 0
            else "with one seed per configuration the noise of a run is not known (use --seeds K)."
        ),
        "",
        "Differences in kind, not only in numbers: the paper's robot swims in Webots with "
        "its joints' drag and damping identified on the real machine; ours is the "
        "per-link model of docs/plant.md (unsteady foils, strip added mass; the articulated "
        "full model or the paper's straight-body eq. 1-5), with a 3-DOF rigid body, so "
        "absolute errors are not expected to match — the orderings above are the "
        "comparison that carries over.",
    ]
    return "\n".join(lines) + "\n"


def run_experiment(
    out_dir: Path,
    feedback: str = "ekf",
    seeds: int = 1,
    jobs: int = 0,
    scheduler: str | None = None,
    timeout_s: float = 200.0,
    plant_model: str = "full",
) -> list[RunResult]:
    out_dir.mkdir(parents=True, exist_ok=True)
    specs = grid_specs(feedback, seeds, timeout_s, plant_model)
    results = run_many(specs, jobs, scheduler, what=f"experiment ({len(specs)} runs)")
    write_csv(results, out_dir / "table2.csv")
    grid = cells(results)
    (out_dir / "table2.md").write_text(table2_markdown(grid, feedback))
    (out_dir / "summary.md").write_text(summary_markdown(grid, feedback))
    for lookahead in LOOKAHEADS_L:
        first_seed = [r for r in results if r.spec.lookahead_L == lookahead and r.spec.seed == 0]
        plot_fig8(first_seed, lookahead, out_dir / fig8_name(lookahead))
        plot_errors(first_seed, lookahead, out_dir / f"error_{lookahead}L.png")
    return results


def fig8_name(lookahead_L: float) -> str:
    """fig8_1.5L.png, fig8_1.75L.png, fig8_2.0L.png (str keeps the ".0")."""
    return f"fig8_{lookahead_L}L.png"
