"""In-process simulation: the firmware's Vehicle and the plant stepped by one loop.

No transport, but the same bytes: the plant's HIL encoder writes the frames the firmware's
decoder reads, and the firmware's SERVO_OUTPUT_RAW is decoded by the plant exactly as it is
after crossing Zenoh. Lockstep is the only timing there is, so a run is deterministic and
as fast as one core allows; tests show it gives the same trajectory as the two processes.

The ground-station side talks to the vehicle through ``InMemoryTransport`` — the same
MAVLink packets a UDP ground station would exchange, delivered in memory.
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Mapping
from typing import Any

import numpy as np

from firmware_py.app.vehicle import Vehicle, VehicleOptions
from firmware_py.config import new_param_store
from firmware_py.frame import load_frame
from firmware_py.learned.mlp import MlpPolicy
from sitl_plant.hil import HilEncoder, Home, ServoDecoder, answers_frame
from sitl_plant.plant import Plant, step
from sitl_plant.scenario import Scenario

LINK_PERIOD_S = 0.02  # the vehicle's link scheduler period, on the in-memory clock
HOLD_RESEND_S = 0.2  # a held frame is offered again this often (as dolphin-plant does)


class InProcessSim:
    """One vehicle and its plant. ``exchange()`` is one lockstep frame; ``advance()`` steps.
    ``policy``: the firmware's learned look-ahead (``dolphin-fw --policy``)."""

    def __init__(
        self,
        scenario: Scenario,
        fw_params: Mapping[str, float],
        sysid: int = 1,
        policy: MlpPolicy | None = None,
    ) -> None:
        self.scenario = scenario
        self.plant = Plant(
            scenario.plant_config(), seed=scenario.seed, initial=scenario.initial_state()
        )
        frame = load_frame(scenario.vehicle)  # the firmware takes the vehicle's frame
        params = new_param_store(frame, policy.kind if policy is not None else "")
        for name, value in fw_params.items():
            result = params.set(name, value)
            if not result.ok:
                raise ValueError(result.reason)
        self._servo_out: list[bytes] = []
        self.gcs_inbox: deque[bytes] = deque()  # ground station → vehicle
        self.gcs_outbox: deque[bytes] = deque()  # vehicle → ground station
        self.vehicle = Vehicle(
            VehicleOptions(sysid=sysid),
            send_gcs=self.gcs_outbox.append,
            send_servo=self._servo_out.append,
            recv_gcs=self._drain_inbox,
            params=params,
            frame=frame,
            policy=policy,
        )
        self.encoder = HilEncoder(sysid, Home())
        self.decoder = ServoDecoder(channels=self.plant.config.servo.channels)
        self.link_clock_s = 0.0  # the vehicle's wall clock, advanced by the ground station
        self.truth: list[tuple[int, float, float, float]] = []  # (t_us, x, y, psi) per frame
        self.estimate: list[tuple[int, float, float]] = []  # (t_us, x̂, ŷ) per tick
        self.segment: list[tuple[int, int]] = []  # (t_us, active segment) while following
        # (t_us, true depth at the pressure port, the firmware's target depth or NaN) per tick
        self.depth: list[tuple[int, float, float]] = []
        self._pwm: np.ndarray | None = None
        self._payload = b""  # the current frame's bytes, offered again while the plant waits
        self._offered_s = 0.0  # link clock when it was last offered
        self.step_ns: list[int] = []  # wall time of each plant step (benchmarks read it)

    def _drain_inbox(self) -> list[bytes]:
        out = list(self.gcs_inbox)
        self.gcs_inbox.clear()
        return out

    def service_link(self) -> None:
        """One link-scheduler loop: the vehicle reads the ground station and sends telemetry.
        While the plant waits (the ground station is busy, nobody advances), its current
        frame is offered again every ``HOLD_RESEND_S``, as a paused dolphin-plant does: the
        firmware answers the duplicate without a tick, and knows the stream is alive."""
        self.link_clock_s += LINK_PERIOD_S
        if self._payload and self.link_clock_s - self._offered_s >= HOLD_RESEND_S - 1e-9:
            self._offered_s = self.link_clock_s
            self.vehicle.on_sensor_payload(self._payload)
            self._servo_out.clear()  # the same answer again; the plant holds the first
        self.vehicle.service_link(self.link_clock_s)

    def exchange(self) -> None:
        """Offer the current frame to the firmware and keep its answer (one lockstep half)."""
        truth = self.plant.truth()  # the vehicle's position: its GPS antenna's
        self.truth.append((truth.time_usec, truth.x_m, truth.y_m, truth.psi_rad))
        sample = self.plant.sample()
        self._payload = self.encoder.sensors(sample)
        self._offered_s = self.link_clock_s
        self.vehicle.on_sensor_payload(self._payload)
        answers = [a for payload in self._servo_out for a in self.decoder.decode(payload)]
        self._servo_out.clear()
        matching = [a for a in answers if answers_frame(a.time_usec, sample.time_usec)]
        if not matching:
            raise RuntimeError(f"the firmware did not answer the frame at {sample.time_usec} µs")
        self._pwm = matching[-1].pwm_us
        report = self.vehicle.controller.last
        if report is not None:
            self.estimate.append((report.time_usec, report.nav.x_m, report.nav.y_m))
            if report.guidance is not None:
                self.segment.append((report.time_usec, report.guidance.segment))
            target = report.depth.target_m if report.depth is not None else math.nan
            self.depth.append((report.time_usec, self.plant.depth().depth_m, target))

    def advance(self) -> None:
        """Step the plant one control period with the last answer, then exchange again."""
        assert self._pwm is not None, "exchange() first"
        cfg = self.plant.config
        t0 = time.perf_counter_ns()
        self.plant.state = step(self.plant.state, self._pwm, cfg.control_period_s, cfg)
        self.step_ns.append(time.perf_counter_ns() - t0)
        self.exchange()

    @property
    def sim_s(self) -> float:
        return self.plant.state.t_s

    def arrays(self) -> dict[str, Any]:
        truth = np.array(self.truth) if self.truth else np.empty((0, 4))
        est = np.array(self.estimate) if self.estimate else np.empty((0, 3))
        est = est[np.isfinite(est[:, 1])] if len(est) else est
        segment = np.array(self.segment, dtype=np.int64).reshape(-1, 2)
        depth = np.array(self.depth, dtype=np.float64).reshape(-1, 3)
        return {
            "segment_t_usec": segment[:, 0],
            "segment": segment[:, 1],
            "truth_t_usec": truth[:, 0].astype(np.int64),
            "truth_xy": truth[:, 1:3],
            "est_t_usec": est[:, 0].astype(np.int64),
            "est_xy": est[:, 1:3],
            "depth_t_usec": depth[:, 0].astype(np.int64),
            "depth_m": depth[:, 1],  # true, at the pressure port
            "depth_target_m": depth[:, 2],  # the firmware's; NaN while depth is not controlled
        }


class InMemoryTransport:
    """A ground-station transport (send/recv of pymavlink messages) wired to an
    ``InProcessSim``: whenever the ground station waits, the vehicle's link loop runs."""

    def __init__(self, sim: InProcessSim, source_system: int = 255, source_component: int = 190):
        from pymavlink.dialects.v20 import common as mavlink

        self.sim = sim
        self.mav: Any = mavlink.MAVLink(
            None, srcSystem=source_system, srcComponent=source_component
        )
        self._parser: Any = mavlink.MAVLink(None)
        self._parser.robust_parsing = True
        self._received: deque[Any] = deque()
        self.sent_packets: list[bytes] = []
        self.received_packets: list[bytes] = []

    def send(self, msg: Any) -> None:
        packet = bytes(msg.pack(self.mav))
        self.mav.seq = (self.mav.seq + 1) % 256  # as MAVLink.send does
        self.sent_packets.append(packet)
        self.sim.gcs_inbox.append(packet)

    def recv(self, timeout_s: float) -> Any:
        # Each wait gives the vehicle up to timeout / 20 ms link loops to answer.
        for _ in range(max(1, math.ceil(timeout_s / LINK_PERIOD_S))):
            if not self._received:
                self._pull()
            if self._received:
                return self._received.popleft()
            self.sim.service_link()
        return None

    def _pull(self) -> None:
        while self.sim.gcs_outbox:
            packet = self.sim.gcs_outbox.popleft()
            self.received_packets.append(packet)
            for msg in self._parser.parse_buffer(packet) or []:
                if msg.get_type() != "BAD_DATA":
                    self._received.append(msg)
