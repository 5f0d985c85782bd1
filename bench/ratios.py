"""The ratios of issue 29: what is left around the tick and the plant, the same on any machine.

Each is computed from figures `make bench` has measured (after every section has run, so a
partial run ``--only`` takes the other sections' figures from the previous JSON), and is
null with ``<key>_reason`` when one of its inputs was not measured:

    inprocess_efficiency     rtf_inprocess ÷ its bound 20 ms / (tick_us_p50 +
                             plant_step_us_p50): the in-process run against the tick and the
                             plant step alone, back to back, at their medians; 1 means nothing
                             else is paid (set-up, codecs, recorder, Python around both)
    lockstep_over_inprocess  rtf_lockstep_zenoh_loop ÷ rtf_inprocess: two processes over
                             Zenoh lockstep (from the release at t = 0) against one
    tick_p99_over_p50        tick_us_p99 ÷ tick_us_p50: how uneven the tick is
    gym_vec_scaling          written by the gym section (bench/gym_steps.py), beside
                             gym_vec_yardstick: what a perfectly parallel job scaled to at
                             that moment (the machine's share of it)
    process_ready_s          written by the speed section (bench/startup.py): the slowest
                             process ready — firmware, plant, sweep worker
    peer_step_ratio          written by the speed section (bench/peer.py): our plant step ÷
                             PythonVehicleSimulator's REMUS 100 step, one process
    six_dof_over_planar_step written by the speed section (bench/plant_step.py, issue 25):
                             the 6-DOF step under water ÷ the planar full step, the
                             dolphin's gait in alternating blocks; at the surface beside it

``RATIO_ROWS`` is what docs/benchmarks.md's ratio table shows: each ratio, its goal (issue 29)
and the absolute figures it comes from.
"""

from __future__ import annotations

import math
from typing import Any

from bench.common import CONTROL_PERIOD_US, Figures

# (ratio key, how it reads, goal, the figures beside it)
RATIO_ROWS: tuple[tuple[str, str, str, tuple[str, ...]], ...] = (
    (
        "inprocess_efficiency",
        "in-process real-time factor ÷ its bound 20 ms / (tick p50 + plant step p50)",
        "≥ 0.8",
        ("rtf_inprocess", "tick_us_p50", "plant_step_us_p50"),
    ),
    (
        "lockstep_over_inprocess",
        "lockstep over Zenoh (loop) ÷ in-process",
        "≥ 0.5",
        (
            "rtf_lockstep_zenoh_loop",
            "rtf_inprocess",
            "step_cpu_firmware_us",
            "step_cpu_firmware_main_us",
            "step_cpu_plant_us",
            "step_cpu_plant_main_us",
        ),
    ),
    ("tick_p99_over_p50", "tick p99 ÷ tick p50", "≤ 2.5", ("tick_us_p99", "tick_us_p50")),
    (
        "process_ready_s",
        "slowest process ready (firmware, plant, sweep worker) [s]",
        "≤ 1.0",
        ("process_ready_fw_s", "process_ready_plant_s", "process_ready_worker_s"),
    ),
    (
        "gym_vec_scaling",
        "vectorised gym steps/s ÷ single, one environment per core",
        "≥ 1.6",
        (
            "gym_vec_steps_per_s",
            "gym_steps_per_s",
            "gym_vec_worker_busy",
            "gym_vec_barrier",
            "gym_vec_yardstick",
        ),
    ),
    (
        "six_dof_over_planar_step",
        "6-DOF plant step under water ÷ planar full step, the dolphin (issue 25)",
        "≤ 2",
        (
            "plant_step_6dof_us",
            "plant_step_planar_us",
            "six_dof_surface_over_planar_step",
            "plant_step_6dof_surface_us",
        ),
    ),
    (
        "peer_step_ratio",
        "our plant step ÷ PythonVehicleSimulator's REMUS 100 step, one process",
        "≤ 0.5",
        ("peer_plant_step_us_p50", "peer_step_us_p50"),
    ),
)


def _number(results: dict[str, Any], key: str) -> float | None:
    value = results.get(key)
    if isinstance(value, int | float) and math.isfinite(value):
        return float(value)
    return None


def derived(results: dict[str, Any]) -> Figures:
    """The ratios computed from ``results`` (the JSON so far); null with a reason for any
    whose inputs are missing."""
    figures = Figures()

    def ratio(key: str, num: float | None, den: float | None, inputs: str) -> None:
        if num is None or den is None or den == 0.0:
            figures.unmeasured(key, f"needs {inputs}, not all measured")
        else:
            figures.add(key, [num / den])

    rtf = _number(results, "rtf_inprocess")
    tick, step = _number(results, "tick_us_p50"), _number(results, "plant_step_us_p50")
    bound = CONTROL_PERIOD_US / (tick + step) if tick is not None and step is not None else None
    ratio("inprocess_efficiency", rtf, bound, "rtf_inprocess, tick_us_p50, plant_step_us_p50")
    ratio(
        "lockstep_over_inprocess",
        _number(results, "rtf_lockstep_zenoh_loop"),
        rtf,
        "rtf_lockstep_zenoh_loop, rtf_inprocess",
    )
    ratio(
        "tick_p99_over_p50",
        _number(results, "tick_us_p99"),
        tick,
        "tick_us_p99, tick_us_p50",
    )
    return figures
