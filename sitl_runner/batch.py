"""Many in-process runs at once: local worker processes by default, a Dask cluster on request.

Results come back in the order of the specs; a progress bar shows how far the batch is.
A run that raises ends the batch, unless the caller passes ``on_error``: then it is handed
the run's spec and exception, the run is left out of the results and the others go on (the
tuner's judge records such a run and still writes its report). A Dask scheduler address is
the user's (``--scheduler tcp://HOST:PORT``); nothing here starts a cluster or opens a
dashboard.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from functools import partial

from sitl_runner.progress import Progress
from sitl_runner.run import RunResult, RunSpec, run_inprocess

OnError = Callable[[RunSpec, Exception], None]


def run_many(
    specs: Sequence[RunSpec],
    jobs: int = 0,
    scheduler: str | None = None,
    what: str = "runs",
    on_error: OnError | None = None,
) -> list[RunResult]:
    if scheduler is not None:
        return _run_dask(specs, scheduler, what, on_error)
    progress = Progress(len(specs), what)
    results_by_index: dict[int, RunResult] = {}
    if jobs == 1 or len(specs) <= 1:
        for i, spec in enumerate(specs):
            _collect(results_by_index, i, spec, partial(run_inprocess, spec), on_error)
            progress.advance()
    else:
        with ProcessPoolExecutor(max_workers=jobs or None) as pool:
            futures = {pool.submit(run_inprocess, spec): i for i, spec in enumerate(specs)}
            for future in as_completed(futures):
                i = futures[future]
                _collect(results_by_index, i, specs[i], future.result, on_error)
                progress.advance()
    return [results_by_index[i] for i in sorted(results_by_index)]


def _collect(
    into: dict[int, RunResult],
    index: int,
    spec: RunSpec,
    result: Callable[[], RunResult],
    on_error: OnError | None,
) -> None:
    """``into[index]`` = the run's result, or, when it raised and ``on_error`` is given,
    nothing but ``on_error(spec, exception)``."""
    try:
        into[index] = result()
    except Exception as exc:
        if on_error is None:
            raise
        on_error(spec, exc)


def _run_dask(
    specs: Sequence[RunSpec], scheduler: str, what: str, on_error: OnError | None
) -> list[RunResult]:
    try:
        from dask.distributed import Client
        from dask.distributed import as_completed as dask_completed
    except ImportError as exc:  # the `cluster` extra
        raise RuntimeError(
            "--scheduler needs dask.distributed: pip install 'robodolphin[cluster]'"
        ) from exc
    progress = Progress(len(specs), f"{what} on {scheduler}")
    with Client(scheduler) as client:
        futures = client.map(run_inprocess, list(specs), pure=False)
        index = {future.key: i for i, future in enumerate(futures)}
        results: dict[int, RunResult] = {}
        for future in dask_completed(futures):
            i = index[future.key]
            _collect(results, i, specs[i], future.result, on_error)
            progress.advance()
    return [results[i] for i in sorted(results)]
