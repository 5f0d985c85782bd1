"""Fitting named coefficients of a vehicle file to a log's segments.

The residuals are the replayed tracks' departures from the measured ones, segment by segment
(`segments.replay`): the antenna's position error over ``POSITION_SCALE_M`` and the wrapped
heading error over ``HEADING_SCALE_RAD`` at every measured sample of every window. Their sum
of squares is minimised within the vehicle file's bounds by scipy's ``least_squares`` (trust
region reflective, the bounds handled by the method itself).

Why least squares and not CMA-ES: the objective *is* a sum of squared residuals of a
deterministic model in a handful of coefficients, which is what trust-region least squares is
for — it needs n + 1 replays of the log per iteration where CMA-ES needs a population of ~8
per generation over dozens of generations, and its Jacobian at the optimum is the
uncertainty and identifiability analysis (correlations, a flat direction) the report needs.
scipy is a dependency already (filterpy's). CMA-ES would earn its cost on a multimodal
objective; the profiles the report draws show whether this one is.

Uncertainty: a bootstrap over segments — B resamplings of the fitted segments with
replacement, each refitted by one Gauss–Newton step from the fit with the per-segment
Jacobians (the linearised bootstrap: a full refit per replicate would cost B fits). A
coefficient is *identifiable* when its bootstrap standard error is at most
``IDENTIFIABLE_REL_STD`` of its value, it is not nearly collinear with another (|correlation|
≤ ``MAX_CORRELATION``) and the fit did not end on a bound; the others keep the file's value
and the rest are fitted again without them.

The replays run in worker processes, the segments split between them.
"""

from __future__ import annotations

import copy
import itertools
import math
import multiprocessing
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any, TypeAlias

import numpy as np
from scipy.optimize import least_squares

import vehicles
from sitl_plant.forces import hoerner_form_factor
from sitl_plant.geometry import helmbold_lift_slope
from sitl_plant.identify.segments import Segment, Track, replay, wrap
from sitl_plant.plant import PlantConfig
from sitl_plant.world import WorldConfig
from vehicles.coefficients import CoefficientError, coefficient_value, locate, set_coefficient
from vehicles.load import from_document

Values: TypeAlias = "Sequence[float] | np.ndarray"  # one value per coefficient

POSITION_SCALE_M = 0.05  # a position error of this much weighs one unit [m]
HEADING_SCALE_RAD = math.radians(3.0)  # a heading error of this much weighs one unit [rad]
IDENTIFIABLE_REL_STD = 0.05  # bootstrap standard error ≤ 5 % of the value (±10 % at 95 %)
MAX_CORRELATION = 0.95  # |correlation| above this: the log cannot tell the two apart
AT_BOUND_REL = 1e-3  # a fitted value this close to a bound (relative to the range) sits on it


class FitInputError(ValueError):
    """A --fit name or bound identification cannot use."""


@dataclass(frozen=True)
class Coefficient:
    name: str
    prior: float  # the file's value (a rule's, such as Helmbold's, evaluated) [its unit]
    lower: float
    upper: float
    rule: str = ""  # the rule the file named instead of a number ("helmbold", "hoerner")


def effective_value(
    doc: Mapping[str, Any], vehicle: vehicles.Vehicle, name: str
) -> tuple[float, str]:
    """A coefficient's number, with the rule the file names in its place evaluated as the
    plant evaluates it: (value, rule or "")."""
    value = coefficient_value(doc, name)
    if not isinstance(value, str):
        return float(value), ""
    if value == "hoerner":
        g = PlantConfig.from_vehicle(vehicle).geometry
        return hoerner_form_factor(2.0 * g.spheroid_b_m / g.length_m), value
    slopes = {
        helmbold_lift_slope(f.aspect_ratio)
        for table, _ in locate(doc, name)
        for f in vehicle.foils
        if f.name == table["name"]
    }
    if len(slopes) != 1:
        listed = ", ".join(f"{s:.3f}" for s in sorted(slopes))
        raise FitInputError(
            f"{name!r}: the foils' Helmbold slopes differ ({listed}); fit each foil by its own name"
        )
    return slopes.pop(), value


def coefficients_for(
    doc: Mapping[str, Any], vehicle: vehicles.Vehicle, names: Sequence[str]
) -> list[Coefficient]:
    """The named coefficients with their priors and the file's bounds; `FitInputError`
    names what is wrong."""
    if len(set(names)) != len(names):
        raise FitInputError(f"--fit names a coefficient twice: {', '.join(names)}")
    out = []
    for name in names:
        try:
            prior, rule = effective_value(doc, vehicle, name)
        except CoefficientError as exc:
            raise FitInputError(f"--fit {exc}") from None
        if name not in vehicle.bounds:
            have = ", ".join(vehicle.bounds) or "none"
            raise FitInputError(
                f"--fit {name!r}: the vehicle file gives it no bounds; add them to its "
                f"[[identification.coefficients]] (bounded now: {have})"
            )
        lo, hi = vehicle.bounds[name]
        if not lo < prior < hi:
            raise FitInputError(
                f"--fit {name!r}: its value {prior:g} is not inside its bounds [{lo:g}, {hi:g}]"
            )
        out.append(Coefficient(name, prior, lo, hi, rule))
    return out


def candidate_document(
    doc: Mapping[str, Any], coefficients: Sequence[Coefficient], values: Values
) -> Any:
    """A copy of the document with the coefficients set to ``values``."""
    out = copy.deepcopy(doc)
    for c, v in zip(coefficients, values, strict=True):
        set_coefficient(out, c.name, float(v))
    return out


def candidate_config(
    doc: Mapping[str, Any], coefficients: Sequence[Coefficient], values: Values
) -> PlantConfig:
    """The plant of the candidate, in open water (a log's walls are not the model's)."""
    vehicle = from_document(candidate_document(doc, coefficients, values), key="candidate")
    base = PlantConfig.from_vehicle(vehicle)
    return replace(base, world=WorldConfig.open_water())


def residuals(segment: Segment, track: Track) -> np.ndarray:
    """The weighted residuals of one replay: position (x, y) then heading."""
    return np.concatenate(
        [
            (track.x_m - segment.x_m) / POSITION_SCALE_M,
            (track.y_m - segment.y_m) / POSITION_SCALE_M,
            wrap(track.psi_rad - segment.psi_rad) / HEADING_SCALE_RAD,
        ]
    )


# -- the replays, spread over worker processes ------------------------------------------

_WORKER: dict[str, Any] = {}


def _init_worker(doc: Any, coefficients: list[Coefficient], segments: list[Segment]) -> None:
    _WORKER.update(doc=doc, coefficients=coefficients, segments=segments, cache={})


def _config(values: tuple[float, ...]) -> PlantConfig:
    cache = _WORKER["cache"]
    if values not in cache:
        if len(cache) > 8:
            cache.clear()
        cache[values] = candidate_config(_WORKER["doc"], _WORKER["coefficients"], values)
    return cache[values]  # type: ignore[no-any-return]


#: The replays' heading observer (`segments.replay`), 4 rad/s: the open-loop body's yaw
#: divergence (e-folding in ~1.5 s) is what it must outrun; chosen on synthetic logs with a
#: compass's noise, where 1, 2, 4 and 8 rad/s biased the cross-flow coefficient less and
#: less (docs/identification.md).
OBSERVER_RADPS = 4.0


def _replay_task(args: tuple[tuple[float, ...], list[int]]) -> list[tuple[int, np.ndarray]]:
    values, which = args
    config = _config(values)
    segs = _WORKER["segments"]
    return [(i, residuals(segs[i], replay(segs[i], config, OBSERVER_RADPS))) for i in which]


class Replayer:
    """Replays of the segments for candidate values, in ``workers`` processes (1: here)."""

    def __init__(
        self,
        doc: Any,
        coefficients: Sequence[Coefficient],
        segments: Sequence[Segment],
        workers: int = 1,
    ) -> None:
        self.coefficients = list(coefficients)
        self.segments = list(segments)
        self.workers = max(1, min(workers, len(self.segments)))
        self.evaluations = 0
        self.doc = doc
        init = (doc, self.coefficients, self.segments)
        self._pool: Any = None
        if self.workers > 1:
            method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
            ctx = multiprocessing.get_context(method)
            self._pool = ctx.Pool(self.workers, initializer=_init_worker, initargs=init)
        else:
            _init_worker(*init)

    def per_segment(self, values: Values, which: Sequence[int]) -> dict[int, np.ndarray]:
        """Residuals of each segment in ``which`` for the coefficients at ``values``."""
        key = tuple(float(v) for v in values)
        self.evaluations += 1
        chunks = [list(which[k :: self.workers]) for k in range(self.workers)]
        tasks = [(key, chunk) for chunk in chunks if chunk]
        results = self._pool.map(_replay_task, tasks) if self._pool else map(_replay_task, tasks)
        return {i: r for chunk in results for i, r in chunk}

    def tracks(self, values: Values, which: Sequence[int]) -> dict[int, Track]:
        """The replays themselves (for the report), here in this process."""
        config = candidate_config(self.doc, self.coefficients, values)
        return {i: replay(self.segments[i], config, OBSERVER_RADPS) for i in which}

    def close(self) -> None:
        if self._pool is not None:
            self._pool.close()
            self._pool.join()
            self._pool = None

    def __enter__(self) -> Replayer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


@dataclass(frozen=True)
class FitResult:
    names: tuple[str, ...]
    values: np.ndarray  # fitted values (the prior where not identifiable)
    free: tuple[bool, ...]  # fitted (identifiable) or kept at the file's value
    std: np.ndarray  # bootstrap standard error of each (of the first, full fit)
    correlation: np.ndarray  # (n, n) of the first fit
    at_bound: tuple[bool, ...]
    cost_prior: float  # ½ Σ r² of the fit segments with the file's values
    cost_fit: float
    profiles: dict[str, list[tuple[float, float]]]  # name → [(value, cost)]
    evaluations: int
    first_values: np.ndarray  # the first fit (all named coefficients free)
    reasons: dict[str, str]  # why a coefficient is not identifiable


def _stacked(per: Mapping[int, np.ndarray], which: Sequence[int]) -> np.ndarray:
    return np.concatenate([per[i] for i in which])


def _least_squares(
    replayer: Replayer, which: Sequence[int], coefficients: Sequence[Coefficient],
    free: Sequence[int], fixed: np.ndarray, start: np.ndarray, max_nfev: int,
) -> tuple[np.ndarray, Any]:  # fmt: skip
    """Minimise over the ``free`` coefficients (in units of their priors)."""
    priors = np.array([c.prior for c in coefficients])

    def values_of(z: np.ndarray) -> np.ndarray:
        v = fixed.copy()
        v[list(free)] = z * priors[list(free)]
        return v

    def fun(z: np.ndarray) -> np.ndarray:
        return _stacked(replayer.per_segment(values_of(z), which), which)

    lo = np.array([coefficients[i].lower / coefficients[i].prior for i in free])
    hi = np.array([coefficients[i].upper / coefficients[i].prior for i in free])
    z0 = np.clip(start[list(free)] / priors[list(free)], lo + 1e-9, hi - 1e-9)
    sol = least_squares(
        fun, z0, bounds=(lo, hi), method="trf", diff_step=1e-3, x_scale=1.0,
        max_nfev=max_nfev, xtol=1e-4, ftol=1e-6,
    )  # fmt: skip
    return values_of(sol.x), sol


def bootstrap(
    jac_rows: Sequence[np.ndarray], res_rows: Sequence[np.ndarray], replicates: int, seed: int
) -> np.ndarray:
    """(replicates, n) one-step Gauss–Newton refits of segment resamplings, as offsets from the
    fit (in the Jacobian's units)."""
    rng = np.random.default_rng(seed)
    n_seg = len(jac_rows)
    ata = np.array([j.T @ j for j in jac_rows])
    atb = np.array([j.T @ r for j, r in zip(jac_rows, res_rows, strict=True)])
    out = []
    for _ in range(replicates):
        pick = rng.integers(0, n_seg, n_seg)
        a, b = ata[pick].sum(axis=0), atb[pick].sum(axis=0)
        out.append(-np.linalg.lstsq(a, b, rcond=None)[0])
    return np.array(out)


def fit(
    replayer: Replayer,
    which: Sequence[int],
    *,
    replicates: int = 200,
    seed: int = 0,
    max_nfev: int = 60,
    progress: Callable[[str], None] = lambda _: None,
) -> FitResult:
    """Fit the replayer's coefficients on the segments ``which``, judge which the log
    determines, and fit again with the others at the file's values."""
    coefs = replayer.coefficients
    n = len(coefs)
    priors = np.array([c.prior for c in coefs])
    cost_prior = 0.5 * float(np.sum(_stacked(replayer.per_segment(priors, which), which) ** 2))
    progress(f"the file's values: cost {cost_prior:.4g} on {len(which)} segments")
    values, sol = _least_squares(replayer, which, coefs, range(n), priors, priors, max_nfev)
    progress(f"fitted all {n}: cost {sol.cost:.4g} after {sol.nfev} replays of the log")
    # per-segment rows of the Jacobian (in units of the priors) for the bootstrap
    sizes = [replayer.segments[i].x_m.size * 2 + replayer.segments[i].psi_rad.size for i in which]
    edges = np.cumsum([0, *sizes])
    jac = np.asarray(sol.jac)
    jac_rows = [jac[a:b] for a, b in itertools.pairwise(edges)]
    res_rows = [sol.fun[a:b] for a, b in itertools.pairwise(edges)]
    offsets = bootstrap(jac_rows, res_rows, replicates, seed) * priors
    std = offsets.std(axis=0, ddof=1) if replicates > 1 else np.full(n, np.nan)
    with np.errstate(invalid="ignore", divide="ignore"):
        cov = np.linalg.pinv(jac.T @ jac)
        d = np.sqrt(np.diag(cov))
        corr = cov / np.outer(d, d)
    corr = np.nan_to_num(corr)
    span = np.array([c.upper - c.lower for c in coefs])
    at_bound = tuple(
        bool(min(v - c.lower, c.upper - v) <= AT_BOUND_REL * s)
        for v, c, s in zip(values, coefs, span, strict=True)
    )
    reasons: dict[str, str] = {}
    for i, c in enumerate(coefs):
        rel = std[i] / abs(values[i])
        others = [abs(corr[i, j]) for j in range(n) if j != i]
        if at_bound[i]:
            reasons[c.name] = f"the fit ends on its bound ({values[i]:.4g})"
        elif not rel <= IDENTIFIABLE_REL_STD:
            reasons[c.name] = f"bootstrap standard error {100 * rel:.1f} % of its value"
        elif others and max(others) > MAX_CORRELATION:
            j = max((j for j in range(n) if j != i), key=lambda j: abs(corr[i, j]))
            reasons[c.name] = f"correlation {corr[i, j]:+.2f} with {coefs[j].name}"
    free = tuple(c.name not in reasons for c in coefs)
    final = values.copy()
    if not all(free):
        final[~np.array(free)] = priors[~np.array(free)]
        idx = [i for i in range(n) if free[i]]
        if idx:
            final, sol2 = _least_squares(replayer, which, coefs, idx, final, values, max_nfev)
            progress(
                f"fitted again without the {n - len(idx)} the log cannot determine: "
                f"cost {sol2.cost:.4g}"
            )
    cost_fit = 0.5 * float(np.sum(_stacked(replayer.per_segment(final, which), which) ** 2))
    profiles = _profiles(replayer, which, coefs, values)
    return FitResult(
        names=tuple(c.name for c in coefs),
        values=final,
        free=free,
        std=std,
        correlation=corr,
        at_bound=at_bound,
        cost_prior=cost_prior,
        cost_fit=cost_fit,
        profiles=profiles,
        evaluations=replayer.evaluations,
        first_values=values,
        reasons=reasons,
    )


PROFILE_STEPS = (0.8, 0.9, 1.0, 1.1, 1.2)  # × the fitted value, the others held


def _profiles(
    replayer: Replayer, which: Sequence[int], coefs: Sequence[Coefficient], values: np.ndarray
) -> dict[str, list[tuple[float, float]]]:
    """The cost along each coefficient through the fit, the others held there: a flat one is
    a coefficient the log does not determine."""
    out: dict[str, list[tuple[float, float]]] = {}
    for i, c in enumerate(coefs):
        points = []
        for f in PROFILE_STEPS:
            v = values.copy()
            v[i] = min(max(values[i] * f, c.lower), c.upper)
            cost = 0.5 * float(np.sum(_stacked(replayer.per_segment(v, which), which) ** 2))
            points.append((float(v[i]), cost))
        out[c.name] = points
    return out


def default_workers() -> int:
    return max(1, min(len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else 1, 8))
