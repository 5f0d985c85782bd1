"""dolphin-sitl --instance N: ArduPilot's -I numbering, explicit options winning."""

from __future__ import annotations

from pathlib import Path

import pytest

from firmware_py.app.udp import DEFAULT_GCS
from sitl_runner.cli import build_parser
from sitl_runner.instances import instance


def test_instance_n_moves_sysid_ports_and_run_dir() -> None:
    assert instance(0) == instance(0, 14550, 7450)
    zero, two = instance(0), instance(2)
    assert (zero.sysid, zero.gcs_port, zero.zenoh_port, zero.run_dir) == (
        1, 14550, 7450, Path("dolphin-sitl")
    )  # fmt: skip
    assert (two.sysid, two.gcs_port, two.zenoh_port, two.run_dir) == (
        3, 14570, 7470, Path("dolphin-sitl-2")
    )  # fmt: skip
    assert two.gcs_urls == ("udpout:127.0.0.1:14570", "udpout:127.0.0.1:14571")
    assert instance(0).gcs_urls == DEFAULT_GCS  # dolphin-fw's own default
    moved = instance(2, gcs_base=40000, zenoh_base=41000)  # tests put fleets on free ports
    assert (moved.gcs_port, moved.zenoh_port) == (40020, 41020)
    for bad in (-1, 201):
        with pytest.raises(ValueError):
            instance(bad)
    with pytest.raises(ValueError):
        instance(100, gcs_base=65000)


def test_launch_takes_instance_router_signing_and_explicit_options_win() -> None:
    parser = build_parser()
    args = parser.parse_args(
        ["launch", "--instance", "3", "--zenoh-router", "tcp/127.0.0.1:7447",
         "--signing-key", "k.key", "--zenoh-acl", "--sysid", "42"]
    )  # fmt: skip
    assert (args.instance, args.zenoh_router, args.signing_key, args.zenoh_acl) == (
        3, "tcp/127.0.0.1:7447", Path("k.key"), True
    )  # fmt: skip
    assert args.sysid == 42 and args.gcs is None and args.zenoh_port is None
    run = parser.parse_args(["run", "--zenoh-router", "tcp/127.0.0.1:7447", "--signing-key", "k"])
    assert (run.zenoh_router, run.signing_key) == ("tcp/127.0.0.1:7447", Path("k"))
