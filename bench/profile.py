"""Profiles of the paper's mission with pyinstrument (``pip install -e '.[bench]'``).

    python -m bench.profile [--out-dir bench/profiles] [--processes]

Writes ``inprocess.txt`` (firmware and plant stepped by one loop) and, with
``--processes``, ``plant.txt`` and ``fw.txt``: the two processes of a lockstep run over
Zenoh, each started under ``python -m pyinstrument``. docs/performance.md reads them.
"""

from __future__ import annotations

import argparse
import tempfile
from collections.abc import Callable
from pathlib import Path

from bench.common import SPEC

INTERVAL_S = 0.0005


def _profiler() -> type:
    try:
        from pyinstrument import Profiler
    except ImportError as exc:
        raise SystemExit("bench.profile needs pyinstrument: pip install -e '.[bench]'") from exc
    return Profiler  # type: ignore[no-any-return]


def inprocess(out: Path) -> None:
    from sitl_runner.run import run_inprocess

    profiler = _profiler()(interval=INTERVAL_S)
    profiler.start()
    result = run_inprocess(SPEC)
    profiler.stop()
    head = f"# in-process, {SPEC.label()}: rtf {result.rtf:.1f} under the profiler\n"
    out.write_text(head + profiler.output_text(unicode=True, color=False))


def processes(out_dir: Path) -> None:
    import sitl_runner.launcher as launcher
    from sitl_runner.run import run_processes

    _profiler()  # fail early when pyinstrument is missing

    def wrapped(original: Callable[[launcher.SitlConfig], list[str]], name: str) -> Callable:  # type: ignore[type-arg]
        def command(config: launcher.SitlConfig) -> list[str]:
            cmd = original(config)  # [python, "-m", module, ...]
            report = str(out_dir / f"{name}.txt")
            return [cmd[0], "-m", "pyinstrument", "-i", str(INTERVAL_S), "-r", "text",
                    "-o", report, *cmd[1:]]  # fmt: skip

        return command

    plant_cmd, fw_cmd = launcher.SitlConfig.plant_command, launcher.SitlConfig.fw_command
    launcher.SitlConfig.plant_command = wrapped(plant_cmd, "plant")  # type: ignore[method-assign]
    launcher.SitlConfig.fw_command = wrapped(fw_cmd, "fw")  # type: ignore[method-assign]
    try:
        with tempfile.TemporaryDirectory() as tmp:
            run_processes(SPEC, Path(tmp))
    finally:
        launcher.SitlConfig.plant_command = plant_cmd  # type: ignore[method-assign]
        launcher.SitlConfig.fw_command = fw_cmd  # type: ignore[method-assign]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench.profile", description=__doc__)
    parser.add_argument("--out-dir", type=Path, default=Path("bench/profiles"))
    parser.add_argument("--processes", action="store_true", help="also profile the processes")
    args = parser.parse_args(argv)
    args.out_dir.mkdir(parents=True, exist_ok=True)
    inprocess(args.out_dir / "inprocess.txt")
    if args.processes:
        processes(args.out_dir)
    print(f"profiles in {args.out_dir}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
