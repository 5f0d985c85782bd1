"""The identification study (issue 26; docs/identification.md): a robot whose truth we know.

"The real robot" is the dolphin's file with named coefficients moved by 20–40 %. It flies
the identification programme (mode SYSID) as real processes — dolphin-plant with its sensor
noise and dolphin-fw, over Zenoh — in open water (the programme's straight runs are longer
than the pool), while ``dolphin-gcs record`` records the tlog a user would record; then
``dolphin-plant identify`` fits the default file to that log.

    python -m bench.identify_study --out results/identify [--speedup S] [--fit NAMES]

Lockstep by default (the plant waits for each of the firmware's answers, so that what the
log says was sent is what the plant applied, however busy the machine); ``--speedup S``
runs in real time ×S instead.

The perturbed file, the tlog, the identification's report and fitted file, and
``study.json`` (truth, fitted values, errors) go to ``--out``.
"""

from __future__ import annotations

import argparse
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import tomlkit

import vehicles
from sitl_plant.scenario import Scenario
from sitl_runner.launcher import SitlConfig, SitlProcesses, free_udp_port
from vehicles.coefficients import set_coefficient
from vehicles.maneuvers import identification_programme, programme_duration_s

# the robot's truth: (coefficient, the factor its value is moved by), 20–40 % each
PERTURBATION = (
    ("hull.cross_flow_cn", 1.3),
    ("hull.form_factor", 1.25),
    ("foils.fluke.lift_slope_per_rad", 0.75),
    ("joints.*.servo.bandwidth_radps", 0.65),
)
DEFAULT_FIT = ",".join(name for name, _ in PERTURBATION)
ARM_TRIES = 30  # arming is refused until the estimate is valid: try again, once a second
SIM_S = 160.0  # simulated: the start, the programme (130 s) and its end in HOLD


def perturbed_file(out: Path) -> tuple[Path, dict[str, float], dict[str, float]]:
    """The robot's file, and the file's values and the truth of each coefficient."""
    from sitl_plant.identify.fit import effective_value

    base = vehicles.resolve(vehicles.DEFAULT)
    text = base.read_text(encoding="utf-8")
    doc = tomlkit.parse(text)
    vehicle = vehicles.load(vehicles.DEFAULT)
    prior, truth = {}, {}
    for name, factor in PERTURBATION:
        value, _rule = effective_value(tomlkit.parse(text).unwrap(), vehicle, name)
        prior[name], truth[name] = value, value * factor
        set_coefficient(doc, name, round(value * factor, 6))
    path = out / "robot.toml"
    path.write_text(tomlkit.dumps(doc), encoding="utf-8")
    vehicles.load(str(path))  # the robot's file is a valid vehicle
    return path, prior, truth


def gcs(*args: str) -> int:
    cmd = [sys.executable, "-m", "groundstation.cli", *args]
    return subprocess.run(cmd, timeout=60).returncode


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m bench.identify_study", description=__doc__)
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--speedup", type=float, default=0.0, help="real time ×S (0: lockstep)")
    p.add_argument("--fit", default=DEFAULT_FIT, help="the coefficients to identify")
    p.add_argument("--seed", type=int, default=1, help="the plant's sensor-noise seed")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--max-replays", type=int, default=30, help="the optimiser's budget")
    p.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a firmware parameter (repeatable), e.g. EST_TYPE=0: the measurements as they come",
    )
    args = p.parse_args(argv)
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    robot, prior, truth = perturbed_file(out)
    params = {}
    for item in args.param:
        name, _, value = item.partition("=")
        params[name.strip()] = float(value)
    steps = identification_programme(vehicles.load(str(robot)))
    flight_s = programme_duration_s(steps)
    record_port, command_port = free_udp_port(), free_udp_port()
    config = SitlConfig(
        run_dir=out / "run",
        zenoh_port=0,
        gcs_urls=(f"udpout:127.0.0.1:{record_port}", f"udpout:127.0.0.1:{command_port}"),
        realtime=args.speedup > 0,
        speedup=args.speedup or 1.0,
        duration_s=SIM_S,
        scenario=Scenario(vehicle=str(robot), open_water=True, seed=args.seed),
        fw_params={"FENCE_ENABLE": 0, **params},  # open water: no pool to fence
    )
    tlog = out / "flight.tlog"
    connect = ("--connect", f"udpin:127.0.0.1:{command_port}")
    assert flight_s < SIM_S - 20.0
    with SitlProcesses(config) as procs:
        procs.wait_ready()
        recorder = subprocess.Popen(
            [sys.executable, "-m", "groundstation.cli", "record", str(tlog),
             "--connect", f"udpin:127.0.0.1:{record_port}", "--stream-hz", "100"],
            # Ctrl-C's signal ends it (a shell's background job would inherit it ignored)
            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
        )  # fmt: skip
        try:
            for _ in range(ARM_TRIES):
                if gcs("arm", *connect) == 0:
                    break
                time.sleep(1.0)
            else:
                raise RuntimeError("the vehicle did not arm")
            if gcs("mode", "SYSID", *connect) != 0:
                raise RuntimeError("SYSID refused")
            while not procs.plant_finished():  # the plant stops after SIM_S simulated
                time.sleep(1.0)
        finally:
            recorder.send_signal(signal.SIGINT)  # record ends its file as on Ctrl-C
            recorder.wait(30.0)
    fitted = out / "fitted.toml"
    ident = [
        sys.executable, "-m", "sitl_plant.cli", "identify", "--log", str(tlog),
        "--fit", args.fit, "--out", str(fitted), "--report", str(out / "report"),
        "--workers", str(args.workers), "--max-replays", str(args.max_replays),
    ]  # fmt: skip
    subprocess.run(ident, check=True)
    report = json.loads((out / "report" / "report.json").read_text(encoding="utf-8"))
    rows = []
    for c in report["coefficients"]:
        name = c["name"]
        row = {
            "name": name,
            "file": prior[name],
            "truth": truth[name],
            "first_fit": c["first_fit"],  # every named coefficient fitted together
            "fitted": c["value"],  # the identifiable ones refitted; the others the file's
            "std": c["std"],
            "identifiable": c["identifiable"],
            "reason": c["reason"],
            "first_fit_error_pct": 100.0 * (c["first_fit"] - truth[name]) / truth[name],
            "error_pct": 100.0 * (c["value"] - truth[name]) / truth[name],
        }
        rows.append(row)
        print(
            f"{name}: file {prior[name]:.4g}, truth {truth[name]:.4g}; all fitted "
            f"{c['first_fit']:.4g} ({row['first_fit_error_pct']:+.1f} %); result "
            f"{c['value']:.4g} ± {c['std']:.2g} ({row['error_pct']:+.1f} %), "
            f"{'identifiable' if c['identifiable'] else 'not identifiable: ' + c['reason']}"
        )
    study = {"perturbation": dict(PERTURBATION), "coefficients": rows, "report": report}
    (out / "study.json").write_text(json.dumps(study, indent=2), encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
