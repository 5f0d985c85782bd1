"""The run-up and the steering options (issue 13): a straight lead-in before the sine, scored
from the sine's origin; the paper's controller one option away."""

import math

import numpy as np
import pytest

from firmware_py.param_table import PAPER_SETTINGS
from sitl_runner.cli import build_parser
from sitl_runner.cli_options import spec_from_args
from sitl_runner.run import RUN_UP_SPEED_MPS, RunSpec, run_inprocess


def test_a_run_up_leads_in_straight_and_scores_only_the_sine() -> None:
    spec = RunSpec(feedback="truth", run_up_s=6.0, timeout_s=40.0, seed=1)
    plain = run_inprocess(RunSpec(feedback="truth", timeout_s=40.0, seed=1))
    lead = run_inprocess(spec)
    # the scored path is the same sine, moved ahead along the heading by the lead-in (to the
    # 1e-7° resolution of the mission items' latitude and longitude, about 1 cm)
    offset = lead.path_xy - plain.path_xy
    np.testing.assert_allclose(offset, np.broadcast_to(offset[0], offset.shape), atol=0.02)
    assert math.isclose(np.hypot(*offset[0]), 6.0 * RUN_UP_SPEED_MPS, abs_tol=0.02)
    # scoring starts when the vehicle reaches the sine's origin, seconds into the mission
    first = lead.track_xy[0]
    assert np.hypot(*(first - lead.path_xy[0])) < 0.3
    # the lead-in's seconds are not scored: fewer samples in the same simulated time
    assert lead.samples < plain.samples and lead.sim_s == plain.sim_s
    assert lead.spec.run_up_s == 6.0 and "run-up 6 s" in lead.spec.label()


def test_run_up_settings_are_checked() -> None:
    with pytest.raises(ValueError, match="run-up"):
        RunSpec(run_up_s=-1.0)
    with pytest.raises(ValueError, match="run-up"):
        RunSpec(run_up_s=45.0)  # longer than the pool
    with pytest.raises(ValueError, match="steer on"):
        RunSpec(steer_on="fins")
    spec = RunSpec(steer_on="course", amp_mode="preview")
    params = spec.firmware_params()
    assert params["LOS_FEEDBACK"] == 1.0 and params["MAP_AMP_MODE"] == 1.0
    assert RunSpec(steer_on="heading").firmware_params()["LOS_FEEDBACK"] == 0.0  # the paper
    assert RunSpec().firmware_params()["LOS_FEEDBACK"] == 1.0  # the default: the course


def test_paper_settings_are_one_option_away_and_explicit_options_win() -> None:
    parser = build_parser()
    tuned = spec_from_args(parser.parse_args(["run"]), parser)
    assert (tuned.steer_on, tuned.amp_mode, tuned.params) == ("course", "preview", ())
    paper = spec_from_args(parser.parse_args(["run", "--paper-settings"]), parser)
    params = paper.firmware_params()
    assert {name: params[name] for name in PAPER_SETTINGS} == PAPER_SETTINGS
    mixed = parser.parse_args(["run", "--paper-settings", "--course", "--param", "MAP_K=2"])
    spec = spec_from_args(mixed, parser)
    assert spec.steer_on == "course" and spec.amp_mode == "paper"
    assert spec.firmware_params()["MAP_K"] == 2.0  # --param is applied after the preset
