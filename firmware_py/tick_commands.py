"""Commands from outside the guidance, kept beside ``firmware_py.controller``: a gait, a
look-ahead or a mapping residual that a learning agent (``robodolphin_gym``) or a test sets
in place of what the tick would compute. ``Controller`` inherits these; each is checked
here and taken by the tick (``Controller._follow``) from the next tick on."""

from __future__ import annotations

import math

from firmware_py import cpg
from firmware_py.frame import Frame
from firmware_py.mapping import MappingResidual
from firmware_py.tick_types import LookaheadCommand


class OutsideCommands:
    frame: Frame
    _gait_command: cpg.CpgCommand | None
    _lookahead_command: LookaheadCommand | None
    _mapping_residual: MappingResidual | None

    def command_gait(self, command: cpg.CpgCommand | None) -> None:
        """Drive the CPG to ``command`` instead of the mapping's targets (eq. 14–15) while the
        mission is followed; None gives the mapping back. For steering from below the
        guidance — a learning agent's gait (``robodolphin_gym``'s Gait-v0), a test — with
        the rest of the tick as in flight: guidance still runs (the mission's progress, the
        fence's course), and the CPG, the servo mapping and the failsafes act on these
        targets as on the mapping's. Amplitudes R̄ ≥ 0 and offsets X̄ of the gait joints
        (the dolphin's 1–7) [rad], one finite value per joint each; HOLD, FAILSAFE and
        STANDBY ignore them."""
        if command is not None:
            command = cpg.checked_command(command, self.frame.n_gait)
        self._gait_command = command

    def command_lookahead(self, command: LookaheadCommand | None) -> None:
        """Steer by ``command``'s look-ahead instead of the configured law's (None gives the
        law back): a learning agent's action (``robodolphin_gym``'s PathFollow-v1), which
        takes precedence over a learned policy (``LOS_DELTA_MODE`` = 2)."""
        if command is not None:
            base = command.lookahead_m
            if not (math.isfinite(command.scale) and command.scale > 0.0):
                raise ValueError(f"look-ahead scale must be positive, got {command.scale}")
            if base is not None and not (math.isfinite(base) and base > 0.0):
                raise ValueError(f"look-ahead must be positive, got {base}")
        self._lookahead_command = command

    def command_mapping(self, residual: MappingResidual | None) -> None:
        """Add ``residual`` to eq. 14–15's targets at every following tick (None: the
        mapping as configured): a learning agent's mapping function (Mapping-v0)."""
        if residual is not None and not (
            math.isfinite(residual.offset) and math.isfinite(residual.gain)
        ):
            raise ValueError(f"mapping residual must be finite, got {residual}")
        self._mapping_residual = residual
