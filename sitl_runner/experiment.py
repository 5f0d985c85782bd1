"""The paper's experiment, v2: Table II and Fig. 8 reproduced, and every claim tested.

The paper's 12 configurations — Δ ∈ {1.5, 1.75, 2.0}·L × {LOS, ALOS} × {maximum amplitude,
amplitude control} — run on both plant models (``paper``: eq. 1–5 as written; ``full``:
the articulated body, docs/plant.md) and in still water and a cross current (0.05 m/s across
the path's base course, the disturbance ALOS is for), K seeds each (5 by default). EKF
feedback by default; the steering choices of docs/tuning.md (``--course``/``--heading``,
``--amp-mode``, ``--run-up``) are options that apply to every run and are written beside
the numbers. Runs are in-process (identical to two processes over Zenoh,
tests/integration/test_transport_identity.py), in parallel on local workers or a Dask
cluster.

Each of the paper's claims becomes paired comparisons over the seeds (``comparisons``):
"ALOS vs LOS at 1.75 L: −18 % [−24, −11]" and a verdict only when the 95 % interval
excludes 0.

With the paper's set (``--paper-set``, what ``make run`` does) the same grid also runs in
the paper's own setting — its controller (``--paper-settings``: heading feedback, eq. 15
on the heading error, k = 1, X = 30°, b = 1, R = 0.25 m) on its plant (eq. 1–5, ``--models
paper``) — with the same seeds, currents and feedback, and summary.md opens with a table
of which claim holds in which setting.

Writes, in the output directory:
    table2.csv            one row per run
    table2.md             Table II (Δ = 1.75 L) per plant model and current, the paper's
                          numbers beside ours, and the whole grid
    summary.md            every claim of the paper, tested (with the paper's set: first,
                          the claims in both settings side by side)
    paper/                with the paper's set: the same files for the paper's setting
    fig8_<model>_<Δ>L.png the four configurations per look-ahead and model (still water);
                          fig8_<Δ>L.png is the full model's (the paper's figure names)
    error_<model>_<Δ>L.png their tracking error over time
    forest.png            the paired differences with their intervals
"""

from __future__ import annotations

import csv
import math
import statistics
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import vehicles
from firmware_py.frame import Frame
from sitl_runner.batch import run_many
from sitl_runner.comparisons import PairedDifference, paired_difference
from sitl_runner.figures import plot_errors, plot_fig8, plot_forest
from sitl_runner.run import RunResult, RunSpec, paper_steering

LOOKAHEADS_L = (1.5, 1.75, 2.0)
GUIDANCE = ("los", "alos")
AMPLITUDE_CONTROL = (False, True)
PLANT_MODELS = ("full",)  # the validated plant (docs/validation.md); --models paper,full adds
# the paper's eq. 1–5, on which the defaults (tuned on the full model) do not finish (README)
CROSS_CURRENTS_MPS = (0.0, 0.05)  # across the path's base course (east, the pool's width)
PAPER_LOOKAHEAD_L = 1.75
PAPER_BEST_RMSE_M = 0.0893  # Table II: ALOS with amplitude control at 1.75 L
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
    "lookahead_L", "guidance", "amplitude_control", "feedback", "plant_model", "current_mps",
    "seed", "rmse_m", "mae_m", "max_error_m", "est_rmse_m", "rmse_first_period_m",
    "rmse_after_first_period_m", "completed", "mission_s", "sim_s", "wall_s", "steer_on",
    "amp_mode", "run_up_s",
)  # fmt: skip


@dataclass(frozen=True)
class ExperimentSettings:
    """What the experiment runs. Defaults: `make run`."""

    seeds: int = 5
    feedback: str = "ekf"
    plant_models: tuple[str, ...] = PLANT_MODELS
    cross_currents_mps: tuple[float, ...] = CROSS_CURRENTS_MPS
    steer_on: str = "course"  # applies to every run (docs/tuning.md); the paper: "heading"
    amp_mode: str = "preview"  # how "amplitude control" runs; the paper: "paper" (eq. 15 now)
    run_up_s: float = 0.0
    timeout_s: float = 200.0
    params: tuple[tuple[str, float], ...] = field(default=())  # further firmware parameters
    vehicle: str = vehicles.DEFAULT  # the paper's dolphin, or another vehicle (its grid)

    def __post_init__(self) -> None:
        if self.seeds < 1:
            raise ValueError("the experiment needs at least one seed")
        if not self.plant_models or not self.cross_currents_mps:
            raise ValueError("the experiment needs at least one plant model and one current")


def papers_setting(s: ExperimentSettings) -> ExperimentSettings:
    """``s`` in the paper's own setting: its controller on its plant (eq. 1–5), with the
    same seeds, currents, feedback, run-up and timeout (``--paper-set``)."""
    steer_on, amp_mode, paper = paper_steering(Frame.from_vehicle(vehicles.load(s.vehicle)))
    params = (*paper, *s.params)  # a parameter given for the experiment still overrides
    return replace(s, plant_models=("paper",), steer_on=steer_on, amp_mode=amp_mode, params=params)


def grid_specs(s: ExperimentSettings) -> list[RunSpec]:
    """Every run of the experiment, in a fixed order."""
    return [
        RunSpec(
            guidance=guidance,
            lookahead_L=lookahead,
            amp_control=amp,
            feedback=s.feedback,
            seed=seed,
            timeout_s=s.timeout_s,
            plant_model=model,
            current_n_mps=(0.0, current),
            steer_on=s.steer_on,
            amp_mode=s.amp_mode,
            run_up_s=s.run_up_s,
            params=s.params,
            vehicle=s.vehicle,
        )
        for model in s.plant_models
        for current in s.cross_currents_mps
        for lookahead in LOOKAHEADS_L
        for guidance in GUIDANCE
        for amp in AMPLITUDE_CONTROL
        for seed in range(s.seeds)
    ]


def cross_current(r: RunResult) -> float:
    return r.spec.current_n_mps[1]


CellKey = tuple[str, float, float, str, bool]  # model, current, look-ahead, guidance, amp


def cell_key(r: RunResult) -> CellKey:
    s = r.spec
    return (s.plant_model, cross_current(r), s.lookahead_L, s.guidance, s.amp_control)


@dataclass(frozen=True)
class Cell:
    """The runs of one configuration (one per seed)."""

    key: CellKey
    runs: tuple[RunResult, ...]

    def _values(self, attr: str) -> list[float]:
        return [v for r in self.runs if math.isfinite(v := float(getattr(r, attr)))]

    def mean(self, attr: str) -> float:
        values = self._values(attr)
        return statistics.fmean(values) if values else math.nan

    def spread(self, attr: str) -> float:
        values = self._values(attr)
        return statistics.stdev(values) if len(values) > 1 else 0.0

    def shown(self, attr: str) -> str:
        values = self._values(attr)
        if not values:
            return "n/a"
        text = f"{self.mean(attr):.4f}"
        if len(values) > 1:
            text += f" ± {self.spread(attr):.4f}"
        return text

    def by_seed(self, attr: str = "rmse_m") -> dict[int, float]:
        return {r.spec.seed: float(getattr(r, attr)) for r in self.runs}

    @property
    def completed(self) -> bool:
        return all(r.completed for r in self.runs)


def cells(results: Sequence[RunResult]) -> dict[CellKey, Cell]:
    groups: dict[CellKey, list[RunResult]] = {}
    for r in results:
        groups.setdefault(cell_key(r), []).append(r)
    return {k: Cell(k, tuple(v)) for k, v in groups.items()}


def write_csv(results: Sequence[RunResult], path: Path) -> None:
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=CSV_FIELDS)
        writer.writeheader()
        for r in results:
            writer.writerow(
                {
                    "lookahead_L": r.spec.lookahead_L,
                    "guidance": r.spec.guidance,
                    "amplitude_control": r.spec.amp_control,
                    "feedback": r.spec.feedback,
                    "plant_model": r.spec.plant_model,
                    "current_mps": cross_current(r),
                    "seed": r.spec.seed,
                    "rmse_m": f"{r.rmse_m:.6f}",
                    "mae_m": f"{r.mae_m:.6f}",
                    "max_error_m": f"{r.max_error_m:.6f}",
                    "est_rmse_m": f"{r.est_rmse_m:.6f}",
                    "rmse_first_period_m": f"{r.rmse_first_period_m:.6f}",
                    "rmse_after_first_period_m": f"{r.rmse_after_first_period_m:.6f}",
                    "completed": r.completed,
                    "mission_s": f"{r.mission_s:.2f}",
                    "sim_s": f"{r.sim_s:.2f}",
                    "wall_s": f"{r.wall_s:.2f}",
                    "steer_on": r.spec.steer_on,
                    "amp_mode": r.spec.amp_mode,
                    "run_up_s": r.spec.run_up_s,
                }
            )


def _water(current: float) -> str:
    return "still water" if current == 0.0 else f"{current:g} m/s cross current"


def _setting_line(s: ExperimentSettings) -> str:
    amp = "eq. 15 on the bend ahead (preview)" if s.amp_mode == "preview" else "eq. 15"
    run_up = f"{s.run_up_s:g} s run-up" if s.run_up_s > 0 else "start from rest"
    return (
        f"{s.feedback.upper()} feedback, steering on the {s.steer_on}, amplitude control by "
        f"{amp}, {run_up}; {s.seeds} seed{'s' if s.seeds > 1 else ''} per configuration "
        "(mean ± standard deviation); tracking error of the true position (DESIGN.md)."
    )


def table2_markdown(grid: dict[CellKey, Cell], s: ExperimentSettings) -> str:
    lines = [
        "# Table II — tracking error at Δ = 1.75 L",
        "",
        f"Ours: {_setting_line(s)} Paper: Webots, Table II.",
        "",
    ]
    for model in s.plant_models:
        for current in s.cross_currents_mps:
            lines += [
                f"## {model} plant model, {_water(current)}",
                "",
                "| Items | paper RMSE [m] | paper MAE [m] | our RMSE [m] | our MAE [m] "
                "| after the 1st period [m] | completed |",
                "|---|---|---|---|---|---|---|",
            ]
            for key, (p_rmse, p_mae) in PAPER_TABLE2.items():
                cell = grid[(model, current, PAPER_LOOKAHEAD_L, *key)]
                lines.append(
                    f"| {ROW_NAMES[key]} | {p_rmse:.4f} | {p_mae:.4f} | {cell.shown('rmse_m')} "
                    f"| {cell.shown('mae_m')} | {cell.shown('rmse_after_first_period_m')} "
                    f"| {'yes' if cell.completed else 'NO'} |"
                )
            lines.append("")
    lines += [
        "## The whole grid",
        "",
        "| model | current [m/s] | Δ [L] | guidance | amplitude | RMSE [m] | MAE [m] "
        "| after 1st period [m] | estimate RMSE [m] | mission [s] | completed |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for cell_id in sorted(grid):
        c = grid[cell_id]
        model, current, lookahead, guidance, amp = cell_id
        lines.append(
            f"| {model} | {current:g} | {lookahead:g} | {guidance.upper()} "
            f"| {'control' if amp else 'maximum'} | {c.shown('rmse_m')} | {c.shown('mae_m')} "
            f"| {c.shown('rmse_after_first_period_m')} | {c.shown('est_rmse_m')} "
            f"| {c.mean('mission_s'):.1f} | {'yes' if c.completed else 'NO'} |"
        )
    return "\n".join(lines) + "\n"


def claim_comparisons(grid: dict[CellKey, Cell], s: ExperimentSettings) -> list[PairedDifference]:
    """The paper's claims as paired differences (a vs b: a − b relative to b)."""
    out: list[PairedDifference] = []
    amp_name = {False: "max amplitude", True: "amp control"}

    def rmse(model: str, current: float, la: float, g: str, amp: bool) -> dict[int, float]:
        return grid[(model, current, la, g, amp)].by_seed()

    for model in s.plant_models:
        for current in s.cross_currents_mps:
            where = f"({model}, {_water(current)})"
            for amp in AMPLITUDE_CONTROL:
                for la in LOOKAHEADS_L:
                    out.append(
                        paired_difference(
                            f"ALOS vs LOS at {la:g} L, {amp_name[amp]} {where}",
                            rmse(model, current, la, "alos", amp),
                            rmse(model, current, la, "los", amp),
                        )
                    )
            for g in GUIDANCE:
                for la in LOOKAHEADS_L:
                    out.append(
                        paired_difference(
                            f"amp control vs max amplitude, {g.upper()} at {la:g} L {where}",
                            rmse(model, current, la, g, True),
                            rmse(model, current, la, g, False),
                        )
                    )
                for amp in AMPLITUDE_CONTROL:
                    for other in (1.5, 2.0):
                        out.append(
                            paired_difference(
                                f"1.75 L vs {other:g} L, {g.upper()} {amp_name[amp]} {where}",
                                rmse(model, current, PAPER_LOOKAHEAD_L, g, amp),
                                rmse(model, current, other, g, amp),
                            )
                        )
    return out


def _find(items: Sequence[PairedDifference], prefix: str) -> list[PairedDifference]:
    return [d for d in items if d.label.startswith(prefix)]


def _tally(items: Sequence[PairedDifference]) -> str:
    smaller = sum(d.verdict == "a smaller" for d in items)
    larger = sum(d.verdict == "a larger" for d in items)
    unclear = len(items) - smaller - larger
    return f"smaller in {smaller}, larger in {larger}, no difference shown in {unclear}"


def summary_markdown(
    grid: dict[CellKey, Cell], comparisons: Sequence[PairedDifference], s: ExperimentSettings
) -> str:
    """Each of the paper's claims, tested (every verdict here is computed)."""
    lines = [
        "# What our results say about the paper's",
        "",
        f"{_setting_line(s)} Numbers in table2.md, runs in table2.csv, the intervals in "
        'forest.png. A comparison reads "a vs b: mean of (a − b)/b over paired seeds '
        '[95 % bootstrap interval]"; a verdict is given only when the interval excludes 0.',
        "",
    ]
    for model in s.plant_models:
        for current in s.cross_currents_mps:
            where = f"({model}, {_water(current)})"
            here = [d for d in comparisons if d.label.endswith(where)]
            best = grid[(model, current, PAPER_LOOKAHEAD_L, "alos", True)]
            aim = best.mean("rmse_m")
            at_paper = [grid[(model, current, PAPER_LOOKAHEAD_L, *k)] for k in PAPER_TABLE2]
            smallest = min(at_paper, key=lambda c: c.mean("rmse_m"))
            lines += [f"## {model} plant model, {_water(current)}", ""]
            for title, prefix in (
                ("*ALOS has smaller errors than LOS at all look-aheads.*", "ALOS vs LOS"),
                ("*Amplitude control lowers the error.*", "amp control vs"),
                ("*A look-ahead of 1.75 L is the best of the three.*", "1.75 L vs"),
            ):
                found = _find(here, prefix)
                lines.append(f"* {title} The first named is {_tally(found)}:")
                lines += [f"  * {d.label.removesuffix(' ' + where)}: {d.shown()} — "
                          f"{d.verdict}" for d in found]  # fmt: skip
            lines.append(
                f"* *ALOS with amplitude control has the smallest error at 1.75 L.* Smallest "
                f"mean: {ROW_NAMES[(smallest.key[3], smallest.key[4])]} "
                f"({smallest.mean('rmse_m'):.4f} m)."
            )
            lines.append(
                f"* *The paper's {PAPER_BEST_RMSE_M} m RMSE for ALOS with amplitude control at "
                f"1.75 L.* Ours: {best.shown('rmse_m')} m, "
                f"{'at or below' if aim <= PAPER_BEST_RMSE_M else 'above'} it; after the "
                f"first sine period {best.shown('rmse_after_first_period_m')} m."
            )
            done = sum(c.completed for k, c in grid.items() if k[:2] == (model, current))
            total = sum(1 for k in grid if k[:2] == (model, current))
            lines += [f"* Configurations whose every run reached the last waypoint: {done} of "
                      f"{total}.", ""]  # fmt: skip
    lines += [
        "Differences in kind, not only in numbers: the paper's robot swims in Webots with its "
        "joints' drag and damping identified on the real machine; ours is the per-link model "
        "of docs/plant.md (unsteady foils, strip added mass; the articulated full model or the "
        "paper's straight-body eq. 1–5) with a 3-DOF rigid body, so absolute errors are not "
        "expected to match — the comparisons above are what carries over.",
    ]
    return "\n".join(lines) + "\n"


# The paper's claims that paired comparisons test: (claim, the comparisons' label prefix)
CLAIMS = (
    ("ALOS beats LOS at every look-ahead", "ALOS vs LOS"),
    ("amplitude control beats maximum amplitude", "amp control vs"),
    ("1.75 L beats 1.5 and 2 L", "1.75 L vs"),
)


@dataclass(frozen=True)
class Setting:
    """One verdict set: a name, what ran, and its comparisons."""

    name: str  # e.g. "tuned defaults, full plant"
    settings: ExperimentSettings
    grid: dict[CellKey, Cell]
    comparisons: tuple[PairedDifference, ...]

    @staticmethod
    def of(name: str, results: Sequence[RunResult], s: ExperimentSettings) -> Setting:
        grid = cells(results)
        return Setting(name, s, grid, tuple(claim_comparisons(grid, s)))


def claim_verdict(found: Sequence[PairedDifference]) -> str:
    """One cell of the claims table: how many comparisons bear the claim out (interval
    below 0), how many go against it (above 0), and the intervals of those that do either."""
    holds = [d for d in found if d.verdict == "a smaller"]
    against = [d for d in found if d.verdict == "a larger"]
    if holds and not against:
        word = "**holds**" if len(holds) == len(found) else "partly"
    elif against:
        word = "**against**" if not holds else "mixed"
    else:
        word = "not shown"
    shown = "; ".join(
        f"{_short(d.label)} {d.shown()}" for d in (*holds, *against)
    )  # fmt: skip
    return f"{word}: {len(holds)} of {len(found)} for, {len(against)} against" + (
        f" ({shown})" if shown else ""
    )


def _short(label: str) -> str:
    """'ALOS vs LOS at 1.5 L, max amplitude (full, still water)' → '1.5 L, max amplitude'."""
    text = label.rsplit(" (", 1)[0]
    for prefix in ("ALOS vs LOS at ", "amp control vs max amplitude, ", "1.75 L vs "):
        text = text.removeprefix(prefix)
    return text


def claims_markdown(sets: Sequence[Setting]) -> str:
    """Which of the paper's claims holds in which setting, with the intervals: one row per
    claim, one column per setting and water."""
    columns = [
        (st, model, current)
        for st in sets
        for model in st.settings.plant_models
        for current in st.settings.cross_currents_mps
    ]
    head = " | ".join(f"{st.name}, {model} plant, {_water(c)}" for st, model, c in columns)
    lines = [
        "## The paper's claims in each setting",
        "",
        "A claim holds where every paired comparison it makes shows the paper's direction "
        "(95 % interval excluding 0), partly where some do and none goes against it; the "
        "intervals listed are those that exclude 0 (a − b relative to b, over paired seeds).",
        "",
        f"| claim | {head} |",
        "|---|" + "---|" * len(columns),
    ]
    for claim, prefix in CLAIMS:
        cells_ = [
            claim_verdict(
                [
                    d
                    for d in _find(st.comparisons, prefix)
                    if d.label.endswith(f"({model}, {_water(c)})")
                ]
            )
            for st, model, c in columns
        ]
        lines.append(f"| {claim} | " + " | ".join(cells_) + " |")
    best = []
    for st, model, c in columns:
        at = [st.grid[(model, c, PAPER_LOOKAHEAD_L, *k)] for k in PAPER_TABLE2]
        smallest = min(at, key=lambda cell: cell.mean("rmse_m"))
        alos_amp = st.grid[(model, c, PAPER_LOOKAHEAD_L, "alos", True)]
        verdict = "yes" if smallest is alos_amp else "no"
        best.append(
            f"{verdict}: smallest {ROW_NAMES[(smallest.key[3], smallest.key[4])]} "
            f"{smallest.mean('rmse_m'):.3f} m; ALOS with amplitude control "
            f"{alos_amp.shown('rmse_m')} m"
        )
    lines.append(
        "| ALOS with amplitude control is the best at 1.75 L (mean) | " + " | ".join(best) + " |"
    )
    return "\n".join(lines) + "\n"


def run_experiment(
    out_dir: Path,
    settings: ExperimentSettings | None = None,
    jobs: int = 0,
    scheduler: str | None = None,
    paper_set: bool = False,
) -> list[RunResult]:
    """The grid of ``settings`` (default: ``make run``'s) into ``out_dir``; with
    ``paper_set`` also the same grid in the paper's own setting (``papers_setting``) into
    ``out_dir/paper``, both in one batch. Returns every result, the default set's first."""
    s = settings if settings is not None else ExperimentSettings()
    out_dir.mkdir(parents=True, exist_ok=True)
    specs = grid_specs(s)
    paper = papers_setting(s)
    extra = grid_specs(paper) if paper_set else []
    total = len(specs) + len(extra)
    results = run_many([*specs, *extra], jobs, scheduler, what=f"experiment ({total} runs)")
    mine, papers = results[: len(specs)], results[len(specs) :]
    if not paper_set:
        write_results(mine, out_dir, s)
        return results
    write_results(papers, out_dir / "paper", paper)
    both = (
        Setting.of("tuned defaults", mine, s),
        Setting.of("the paper's controller", papers, paper),
    )
    write_results(mine, out_dir, s, claims_markdown(both))
    return results


def write_results(
    results: Sequence[RunResult], out_dir: Path, s: ExperimentSettings, claims: str = ""
) -> None:
    """table2.csv, table2.md, summary.md (``claims`` first, when given) and the figures
    (module docstring)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    write_csv(results, out_dir / "table2.csv")
    grid = cells(results)
    comparisons = claim_comparisons(grid, s)
    (out_dir / "table2.md").write_text(table2_markdown(grid, s))
    summary = summary_markdown(grid, comparisons, s)
    if claims:
        title, _, rest = summary.partition("\n\n")
        summary = f"{title}\n\n{claims}\n{rest}"
    (out_dir / "summary.md").write_text(summary)
    still = min(s.cross_currents_mps, key=abs)
    for model in s.plant_models:
        for lookahead in LOOKAHEADS_L:
            first_seed = [
                r
                for r in results
                if r.spec.plant_model == model
                and cross_current(r) == still
                and r.spec.lookahead_L == lookahead
                and r.spec.seed == 0
            ]
            plot_fig8(first_seed, lookahead, out_dir / fig8_name(lookahead, model))
            plot_errors(first_seed, lookahead, out_dir / f"error_{model}_{lookahead}L.png")
            if model == "full" or len(s.plant_models) == 1:
                plot_fig8(first_seed, lookahead, out_dir / fig8_name(lookahead))
    plot_forest(
        [d for d in comparisons if math.isfinite(d.mean_rel) and "1.75 L" in d.label],
        out_dir / "forest.png",
    )


def fig8_name(lookahead_L: float, model: str | None = None) -> str:
    """fig8_1.75L.png, or fig8_full_1.75L.png per model (str keeps the ".0" of 2.0)."""
    return f"fig8_{lookahead_L}L.png" if model is None else f"fig8_{model}_{lookahead_L}L.png"
