"""`dolphin-sitl tune`: the controller's gains tuned by Optuna, judged on held-out seeds.

The paper's future work — setting the look-ahead against the body length — done as a
black-box study (Optuna's TPE sampler) over firmware parameters (names as
docs/parameters.md): the look-ahead LOS_DELTA_L [L], the mapping gain MAP_K, the ALOS gain
LOS_GAMMA, the switching radius WP_RADIUS, the preview time MAP_PREV_TAU, the yaw offsets
MAP_X1 = MAP_X3 = MAP_X4 and the amplitude Gaussian's width MAP_GAUSS_B (each where the
scenario uses it). A trial flies the scenario on the training seeds; its value is their
mean RMSE. Trials are pruned seed by seed by the Wilcoxon signed-rank pruner (each seed is
an "instance" compared with the same seed of the best trial so far), and run in parallel
worker processes (or on a Dask cluster) that share one study stored in a file (an Optuna
journal, or SQLite for a ``.db`` path), so a study can be stopped and resumed.

The study never sees the held-out seeds: the best parameters and the defaults are flown on
them afterwards and compared pair by pair (bootstrap interval, ``comparisons``), and the
look-ahead is profiled there — the best Δ moved by ±10 % and ±20 % — to say which Δ in body
lengths cannot be told from the best. A profile point outside the parameter's range (the
firmware's table: a best Δ near 0.25 L times 0.8) is skipped, and the report says so; a
held-out run that raises is recorded in the report with its error, and the judge goes on
with the seeds that ran. Only the controller is tuned, never the plant.
"""

from __future__ import annotations

import json
import math
import random
import sys
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import vehicles
from firmware_py.frame import Frame
from firmware_py.param_table import params_for
from sitl_runner.batch import run_many
from sitl_runner.comparisons import PairedDifference, paired_difference
from sitl_runner.run import RunResult, RunSpec, run_inprocess

# name → (low, high, log scale). MAP_X stands for every steering joint's offset alike (the
# dolphin's MAP_X1 = MAP_X3 = MAP_X4); its range is the dolphin's, and a vehicle with a
# smaller MAP_Xn range takes a quarter of its range to its maximum (`bounds`).
SPACE: dict[str, tuple[float, float, bool]] = {
    "LOS_DELTA_L": (0.25, 3.0, False),  # the parameter table's own lower bound
    "MAP_K": (0.3, 10.0, True),
    "LOS_GAMMA": (0.002, 0.5, True),
    "WP_RADIUS": (0.05, 0.45, False),
    "MAP_PREV_TAU": (0.5, 12.0, False),
    "MAP_X": (15.0, 60.0, False),
    "MAP_GAUSS_B": (0.3, 3.0, True),
}
# A run that did not reach its last waypoint scores its RMSE so far plus this [m]: worse than
# any finished run of interest, yet still ranked by how well it went (a flat penalty would
# give the sampler nothing to learn from).
INCOMPLETE_PENALTY_M = 0.5
DELTA_PROFILE = (0.8, 0.9, 1.1, 1.2)  # the best Δ times these, on the held-out seeds


def space_for(spec: RunSpec, names: Sequence[str] | None = None) -> list[str]:
    """The parameters that act in ``spec``'s scenario (or those asked for)."""
    if names:
        unknown = [n for n in names if n not in SPACE]
        if unknown:
            raise ValueError(f"cannot tune {unknown}; tunable: {', '.join(SPACE)}")
        return list(names)
    out = ["LOS_DELTA_L", "MAP_K", "WP_RADIUS", "MAP_X"]
    if spec.guidance == "alos":
        out.append("LOS_GAMMA")
    if spec.amp_control:
        out.append("MAP_GAUSS_B")
        if spec.amp_mode == "preview":
            out.append("MAP_PREV_TAU")
    return out


def bounds(name: str, vehicle: str = vehicles.DEFAULT) -> tuple[float, float, bool]:
    """A parameter's search range for a vehicle (SPACE, with MAP_X inside its table's)."""
    low, high, log = SPACE[name]
    if name == "MAP_X":
        top = vehicles.load(vehicle).control.steering_offset_max_deg
        if top < high:
            low, high = 0.25 * top, top
    return low, high, log


def firmware_params(
    point: dict[str, float], vehicle: str = vehicles.DEFAULT
) -> tuple[tuple[str, float], ...]:
    """A study's point as firmware parameters (MAP_X → every steering joint's offset, the
    dolphin's three yaw offsets)."""
    out: list[tuple[str, float]] = []
    steering = Frame.from_vehicle(vehicles.load(vehicle)).steering_numbers
    for name, value in point.items():
        if name == "MAP_X":
            out += [(f"MAP_X{j}", value) for j in steering]
        else:
            out.append((name, value))
    return tuple(out)


def out_of_range(point: dict[str, float], vehicle: str = vehicles.DEFAULT) -> str:
    """Why the firmware would refuse ``point`` (a parameter outside the vehicle's table's
    range), or ""."""
    defs = {d.name: d for d in params_for(Frame.from_vehicle(vehicles.load(vehicle)))}
    for name, value in firmware_params(point, vehicle):
        _, reason = defs[name].check(value)
        if reason:
            return reason
    return ""


def with_point(base: RunSpec, point: dict[str, float], seed: int) -> RunSpec:
    """``base`` flown with the point's parameters (the look-ahead as the spec's own) on a seed."""
    params = dict(base.params)
    params.update(
        firmware_params({k: v for k, v in point.items() if k != "LOS_DELTA_L"}, base.vehicle)
    )
    delta = point.get("LOS_DELTA_L", base.lookahead_L)
    return replace(base, seed=seed, lookahead_L=delta, params=tuple(params.items()))


def score(result: RunResult) -> float:
    """One run's score [m]: its RMSE, plus INCOMPLETE_PENALTY_M if it did not finish."""
    rmse = result.rmse_m if math.isfinite(result.rmse_m) else 1.0
    return rmse if result.completed else rmse + INCOMPLETE_PENALTY_M


def run_value(spec: RunSpec) -> float:
    return score(run_inprocess(spec))


@dataclass(frozen=True)
class TuneSettings:
    """A study: the scenario, what is tuned, on which seeds, how many trials, where it lives."""

    base: RunSpec
    storage: Path  # a journal file, or a SQLite file when it ends in .db
    study_name: str = "robodolphin"
    trials: int = 60  # this invocation's trials (a resumed study keeps its earlier ones)
    train_seeds: tuple[int, ...] = (0, 1, 2, 3)
    test_seeds: tuple[int, ...] = (100, 101, 102, 103, 104)
    space: tuple[str, ...] = ()  # empty: space_for(base)
    sampler_seed: int = 0
    workers: int = 2

    def __post_init__(self) -> None:
        if self.trials < 1 or self.workers < 1:
            raise ValueError("need at least one trial and one worker")
        if not self.train_seeds or not self.test_seeds:
            raise ValueError("need training and held-out seeds")
        if set(self.train_seeds) & set(self.test_seeds):
            raise ValueError("held-out seeds must not be training seeds")


def _storage(path: Path) -> Any:
    import optuna

    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix == ".db":
        return optuna.storages.RDBStorage(f"sqlite:///{path}")
    from optuna.storages.journal import JournalFileBackend

    return optuna.storages.JournalStorage(JournalFileBackend(str(path)))


RESUME_SEED_STRIDE = 1000  # a resumed run's sampler seeds: past every worker's of earlier runs


def _study(s: TuneSettings, sampler_seed: int) -> Any:
    import warnings

    import optuna

    # the Wilcoxon pruner is marked experimental since Optuna 3.6; it is the one made for
    # scores over problem instances (here: seeds)
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    return optuna.create_study(
        study_name=s.study_name,
        storage=_storage(s.storage),
        direction="minimize",
        sampler=optuna.samplers.TPESampler(seed=sampler_seed, multivariate=True),
        pruner=optuna.pruners.WilcoxonPruner(p_threshold=0.1, n_startup_steps=2),
        load_if_exists=True,
    )


def _objective(s: TuneSettings, names: Sequence[str]) -> Callable[[Any], float]:
    import optuna

    def objective(trial: Any) -> float:
        point = {}
        for name in names:
            low, high, log = bounds(name, s.base.vehicle)
            point[name] = trial.suggest_float(name, low, high, log=log)
        seeds = list(s.train_seeds)
        random.Random(trial.number).shuffle(seeds)  # the Wilcoxon pruner's advice
        values = []
        for seed in seeds:
            value = run_value(with_point(s.base, point, seed))
            values.append(value)
            trial.report(value, step=seed)
            if trial.should_prune():
                raise optuna.TrialPruned()
        return sum(values) / len(values)

    return objective


def _worker(
    s: TuneSettings, names: Sequence[str], trials: int, worker: int, resumed_at: int = 0
) -> int:
    """One worker process: its share of the trials on the shared study, which held
    ``resumed_at`` trials when this run began. Its sampler's seed differs by worker and by
    resumption: a resumed study seeded as it began would sample its first random points
    again."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = _study(s, s.sampler_seed + worker + RESUME_SEED_STRIDE * resumed_at)

    def say(study: Any, trial: Any) -> None:
        state = trial.state.name.lower()
        value = "" if trial.value is None else f" {trial.value:.4f} m"
        print(f"trial {trial.number}: {state}{value}", file=sys.stderr, flush=True)

    study.optimize(_objective(s, names), n_trials=trials, callbacks=[say])
    return trials


def run_study(s: TuneSettings, scheduler: str | None = None) -> Any:
    """Run ``s.trials`` trials in ``s.workers`` processes (or Dask tasks) on the shared study;
    return the study."""
    names = s.space or tuple(space_for(s.base))
    # create it (and check the storage) before the workers start; a resumed study's trials
    resumed_at = len(_study(s, s.sampler_seed).trials)
    shares = [
        s.trials // s.workers + (1 if i < s.trials % s.workers else 0) for i in range(s.workers)
    ]
    shares = [n for n in shares if n > 0]
    if scheduler is not None:
        from dask.distributed import Client

        with Client(scheduler) as client:
            futures = [
                client.submit(_worker, s, names, n, i, resumed_at, pure=False)
                for i, n in enumerate(shares)
            ]
            client.gather(futures)
    elif len(shares) == 1:
        _worker(s, names, shares[0], 0, resumed_at)
    else:
        with ProcessPoolExecutor(max_workers=len(shares)) as pool:
            list(
                pool.map(
                    _worker,
                    [s] * len(shares),
                    [names] * len(shares),
                    shares,
                    range(len(shares)),
                    [resumed_at] * len(shares),
                )
            )
    return _study(s, s.sampler_seed)


@dataclass
class TuneReport:
    """What `dolphin-sitl tune --json` writes (parameter names as docs/parameters.md)."""

    best_params: dict[str, float]
    best_rmse_m: float | None  # mean over the held-out seeds (None: every run failed)
    default_rmse_m: float | None  # the scenario with the firmware's defaults, held-out seeds
    improvement: str  # best vs defaults, paired over the held-out seeds, with its interval
    improvement_excludes_zero: bool
    best_lookahead_L: float
    lookahead_L_indistinguishable: list[float]  # Δ in body lengths not told from the best
    train_best_rmse_m: float
    trials_complete: int
    trials_pruned: int
    train_seeds: list[int]
    test_seeds: list[int]
    storage: str
    scenario: dict[str, Any] = field(default_factory=dict)
    # each point of the look-ahead profile: factor, lookahead_L, verdict ("not told apart",
    # "worse", "better", "skipped": outside the range, "failed": no run of it finished),
    # and the paired difference to the best (or the reason it has none)
    lookahead_profile: list[dict[str, Any]] = field(default_factory=list)
    # held-out runs that raised: which point ("tuned", "defaults", "Δ × 0.8"), seed, error
    failed_runs: list[dict[str, Any]] = field(default_factory=list)


def _held_out(
    base: RunSpec,
    point: dict[str, float],
    seeds: Sequence[int],
    jobs: int,
    what: str,
    failures: list[dict[str, Any]],
) -> dict[int, float]:
    """Scores by seed of ``point`` on the held-out ``seeds``; a run that raises is appended
    to ``failures`` (``what`` names the point) and has no score."""

    def failed(spec: RunSpec, exc: Exception) -> None:
        error = f"{type(exc).__name__}: {exc}"
        failures.append({"what": what, "seed": spec.seed, "error": error})
        print(f"held-out run {what}, seed {spec.seed} failed: {error}", file=sys.stderr)

    specs = [with_point(base, point, seed) for seed in seeds]
    results = run_many(specs, jobs, what=f"held-out runs ({what})", on_error=failed)
    return {r.spec.seed: score(r) for r in results}


def _mean(values: dict[int, float]) -> float | None:
    return sum(values.values()) / len(values) if values else None


def judge(study: Any, s: TuneSettings, jobs: int = 0) -> TuneReport:
    """Fly the best point and the defaults on the held-out seeds; profile the look-ahead.
    Whatever happens to a held-out run, the report is made (``failed_runs``)."""
    import optuna

    complete = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
    pruned = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.PRUNED,))
    if not complete:
        raise RuntimeError("no trial of the study completed: nothing to judge")
    best = study.best_trial
    point = dict(best.params)
    failures: list[dict[str, Any]] = []

    def held_out(what: str, p: dict[str, float]) -> dict[int, float]:
        return _held_out(s.base, p, s.test_seeds, jobs, what, failures)

    tuned = held_out("tuned", point)
    default = held_out("defaults", {})
    vs_default: PairedDifference = paired_difference("tuned vs defaults", tuned, default)
    delta = point.get("LOS_DELTA_L", s.base.lookahead_L)
    same = [delta]
    profile: list[dict[str, Any]] = []
    for factor in DELTA_PROFILE:
        what = f"Δ × {factor}"
        moved = {**point, "LOS_DELTA_L": delta * factor}
        entry: dict[str, Any] = {"factor": factor, "lookahead_L": delta * factor}
        reason = out_of_range(moved, s.base.vehicle)
        if reason:
            profile.append({**entry, "verdict": "skipped", "reason": reason})
            continue
        diff = paired_difference(what, held_out(what, moved), tuned)
        if diff.n == 0:
            verdict = "failed"
        elif not diff.excludes_zero:
            verdict = "not told apart"
            same.append(delta * factor)
        else:
            verdict = "better" if diff.high_rel < 0.0 else "worse"
        profile.append({**entry, "verdict": verdict, "difference": diff.shown(), "seeds": diff.n})
    best_params = dict(firmware_params(dict(point), s.base.vehicle))
    scenario = asdict(s.base)
    scenario["mission_file"] = None if s.base.mission_file is None else str(s.base.mission_file)
    return TuneReport(
        best_params=best_params,
        best_rmse_m=_mean(tuned),
        default_rmse_m=_mean(default),
        improvement=vs_default.shown(),
        improvement_excludes_zero=vs_default.excludes_zero and vs_default.mean_rel < 0.0,
        best_lookahead_L=delta,
        lookahead_L_indistinguishable=sorted(same),
        train_best_rmse_m=float(best.value),
        trials_complete=len(complete),
        trials_pruned=len(pruned),
        train_seeds=list(s.train_seeds),
        test_seeds=list(s.test_seeds),
        storage=str(s.storage),
        scenario=scenario,
        lookahead_profile=profile,
        failed_runs=failures,
    )


def _metres(value: float | None) -> str:
    return "n/a (no run finished)" if value is None else f"{value:.4f} m"


def format_report(r: TuneReport) -> str:
    params = ", ".join(f"{k} = {v:.4g}" for k, v in r.best_params.items())
    lo, hi = min(r.lookahead_L_indistinguishable), max(r.lookahead_L_indistinguishable)
    lines = [
        f"{r.trials_complete} trials complete, {r.trials_pruned} pruned ({r.storage})",
        f"best: {params}",
        f"training seeds {r.train_seeds}: RMSE {r.train_best_rmse_m:.4f} m",
        f"held-out seeds {r.test_seeds}: tuned {_metres(r.best_rmse_m)}, defaults "
        f"{_metres(r.default_rmse_m)}; tuned vs defaults {r.improvement}"
        f"{'' if r.improvement_excludes_zero else ' (not shown to be better)'}",
        f"look-ahead: Δ = {r.best_lookahead_L:.2f} L; not told apart from it on the held-out "
        f"seeds: {lo:.2f}–{hi:.2f} L",
    ]
    for point in r.lookahead_profile:
        if point["verdict"] in ("skipped", "failed"):
            why = point.get("reason") or "none of its held-out runs finished"
            lines.append(
                f"  profile point Δ × {point['factor']} = {point['lookahead_L']:.3f} L "
                f"{point['verdict']}: {why}"
            )
    if r.failed_runs:
        lines.append(f"{len(r.failed_runs)} held-out runs failed (failed_runs in the JSON):")
        lines += [f"  {f['what']}, seed {f['seed']}: {f['error']}" for f in r.failed_runs]
    return "\n".join(lines)


def write_json(r: TuneReport, path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(asdict(r), indent=2, default=float) + "\n")
