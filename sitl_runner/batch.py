"""Many in-process runs at once: local worker processes by default, a Dask cluster on request.

Results come back in the order of the specs; a progress bar shows how far the batch is.
A Dask scheduler address is the user's (``--scheduler tcp://HOST:PORT``); nothing here
starts a cluster or opens a dashboard.
"""

from __future__ import annotations

from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed

from sitl_runner.progress import Progress
from sitl_runner.run import RunResult, RunSpec, run_inprocess


def run_many(
    specs: Sequence[RunSpec], jobs: int = 0, scheduler: str | None = None, what: str = "runs"
) -> list[RunResult]:
    if scheduler is not None:
        return _run_dask(specs, scheduler, what)
    progress = Progress(len(specs), what)
    if jobs == 1 or len(specs) <= 1:
        results = []
        for spec in specs:
            results.append(run_inprocess(spec))
            progress.advance()
        return results
    results_by_index: dict[int, RunResult] = {}
    with ProcessPoolExecutor(max_workers=jobs or None) as pool:
        futures = {pool.submit(run_inprocess, spec): i for i, spec in enumerate(specs)}
        for future in as_completed(futures):
            results_by_index[futures[future]] = future.result()
            progress.advance()
    return [results_by_index[i] for i in range(len(specs))]


def _run_dask(specs: Sequence[RunSpec], scheduler: str, what: str) -> list[RunResult]:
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
            results[index[future.key]] = future.result()
            progress.advance()
    return [results[i] for i in range(len(specs))]
