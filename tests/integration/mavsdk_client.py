"""A MAVSDK user's session, run as its own process by test_stock_gcs.py.

    python -m tests.integration.mavsdk_client PORT MISSION.json RESULT.json

What a MAVSDK (4.x, the native binding) user writes to fly a raw mission: connect, wait for
the autopilot, ``mission_raw.upload_mission``, ``download_mission``, ``action.arm``,
``mission_raw.start_mission``, follow ``subscribe_mission_progress`` to the end, plus a
parameter read and write. Every call is bounded with ``asyncio.wait_for``; the result (or the
first failure) goes to RESULT.json, and the process exits 0 only if everything succeeded.

It runs in a process of its own because MAVSDK is native code on threads of its own: a
crash or a call stuck inside it must not take the test runner down, and the test can then
prove that nothing the session started outlives it (MAVSDK 4 has no mavsdk_server process).
"""

from __future__ import annotations

import asyncio
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync
from mavsdk.asyncio.plugins.param import ParamAsync
from mavsdk.plugins.mission_raw import MissionItem

FIELDS = (
    "seq",
    "frame",
    "command",
    "current",
    "autocontinue",
    "param1",
    "param2",
    "param3",
    "param4",
    "x",
    "y",
    "z",
    "mission_type",
)


def item_dict(item: Any) -> dict[str, Any]:
    out = {name: getattr(item, name) for name in FIELDS}
    # JSON has no NaN: None stands for it (param4 "unchanged yaw" is NaN)
    return {k: None if isinstance(v, float) and math.isnan(v) else v for k, v in out.items()}


def to_item(d: dict[str, Any]) -> MissionItem:
    values = {k: math.nan if v is None else v for k, v in d.items()}
    return MissionItem(**values)


async def session(port: int, mission: list[dict[str, Any]], result: dict[str, Any]) -> None:
    t0 = time.monotonic()

    def mark(step: str) -> None:
        result["steps"].append([step, round(time.monotonic() - t0, 3)])

    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as sdk:
        result["mavsdk_version"] = await sdk.version()
        await asyncio.wait_for(sdk.add_any_connection(f"udpin://127.0.0.1:{port}"), 10)
        system = await asyncio.wait_for(sdk.first_autopilot(timeout_s=30.0), 35)
        if system is None:
            raise RuntimeError("no autopilot within 30 s")
        mark("connected")
        mission_raw = MissionRawAsync(system)
        action, param = ActionAsync(system), ParamAsync(system)
        progress: list[list[float]] = []
        finished = asyncio.Event()
        total = len(mission)

        async def follow() -> None:
            async for p in mission_raw.subscribe_mission_progress():
                progress.append([round(time.monotonic() - t0, 3), p.current, p.total])
                if p.total == total and p.current == total:
                    finished.set()

        follower = asyncio.create_task(follow())
        try:
            await asyncio.wait_for(mission_raw.upload_mission([to_item(d) for d in mission]), 30)
            mark("uploaded")
            downloaded = await asyncio.wait_for(mission_raw.download_mission(), 30)
            result["downloaded"] = [item_dict(i) for i in downloaded]
            mark("downloaded")
            result["gamma_before"] = await asyncio.wait_for(param.get_param_float("LOS_GAMMA"), 10)
            await asyncio.wait_for(param.set_param_float("LOS_GAMMA", 0.07), 10)
            result["gamma_after"] = await asyncio.wait_for(param.get_param_float("LOS_GAMMA"), 10)
            # an INT32 parameter: bytewise on the wire, as MAVSDK expects from a non-ArduPilot
            result["loop_hz"] = await asyncio.wait_for(param.get_param_int("SCHED_LOOP_HZ"), 10)
            mark("params")
            await asyncio.wait_for(action.arm(), 10)
            mark("armed")
            await asyncio.wait_for(mission_raw.start_mission(), 10)
            mark("started")
            await asyncio.wait_for(finished.wait(), 60)
            mark("finished")
            # a little later, the vehicle reports the mission complete (and MISSION_CURRENT
            # must not have moved the progress off the end)
            deadline = time.monotonic() + 10
            while not await mission_raw.is_mission_finished():
                if time.monotonic() > deadline:
                    raise RuntimeError("is_mission_finished() stayed False")
                await asyncio.sleep(0.1)  # a bounded wait for a condition
            result["is_mission_finished"] = True
            last = await mission_raw.mission_progress()
            result["final_progress"] = [last.current, last.total]
        finally:
            result["progress"] = progress
            follower.cancel()
            mission_raw.destroy()
            action.destroy()
            param.destroy()


def main(argv: list[str]) -> int:
    port, mission_path, result_path = int(argv[0]), Path(argv[1]), Path(argv[2])
    mission = json.loads(mission_path.read_text())
    result: dict[str, Any] = {"steps": [], "error": ""}
    try:
        asyncio.run(session(port, mission, result))
    except BaseException as exc:  # reported to the test, which fails with it
        result["error"] = f"{type(exc).__name__}: {exc}"
    result_path.write_text(json.dumps(result, indent=1))
    return 0 if not result["error"] else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
