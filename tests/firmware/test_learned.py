"""The firmware's learned and adaptive look-ahead (LOS_DELTA_MODE 1 and 2): Lekkas & Fossen's
law, the MLP weight file (read, checked, refused with the reason), its forward pass against
stable-baselines3's deterministic predict, and the learned mode chosen only with a policy."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from firmware_py.config import controller_config, new_param_store
from firmware_py.guidance.lookahead import (
    AdaptiveLookahead,
    absolute_lookahead_L,
    adaptive_lookahead,
    residual_scale,
)
from firmware_py.guidance.los import GuidanceConfig, GuidanceState, los_step
from firmware_py.guidance.path import WaypointPath
from firmware_py.learned.mlp import PolicyFileError, load_policy, save_policy
from firmware_py.learned.observation import LOOKAHEAD_VIEW, field_names
from tests.gym.test_learning_envs import random_policy_file

DATA = Path(__file__).parent / "data"
STRAIGHT = WaypointPath(np.array([[0.0, 0.0], [10.0, 0.0]]))


def test_adaptive_lookahead_is_lekkas_and_fossens_law() -> None:
    law = AdaptiveLookahead(min_m=0.5, max_m=2.0, gamma_per_m2=3.0)
    assert adaptive_lookahead(0.0, law) == pytest.approx(2.0)  # on the path: Δmax
    assert adaptive_lookahead(5.0, law) == pytest.approx(0.5, abs=1e-12)  # far: Δmin
    assert adaptive_lookahead(0.4, law) == pytest.approx(1.5 * math.exp(-0.48) + 0.5)
    assert adaptive_lookahead(-0.4, law) == adaptive_lookahead(0.4, law)
    with pytest.raises(ValueError, match="Δmin ≤ Δmax"):
        AdaptiveLookahead(min_m=2.0, max_m=1.0, gamma_per_m2=1.0)
    # in guidance: the course of eq. 8 with Δ(y_e) of this update's cross-track error
    cfg = GuidanceConfig(lookahead_m=9.0, adaptive_lookahead=law)
    _, out = los_step(STRAIGHT, GuidanceState(), 1.0, 0.4, 0.02, cfg)
    assert out.lookahead_m == adaptive_lookahead(0.4, law)
    assert out.course_rad == pytest.approx(-math.atan(0.4 / out.lookahead_m))


def test_the_parameters_make_the_law_in_body_lengths() -> None:
    values = new_param_store().values()  # (a shorter body: the stage configuration alone)
    values.update(LOS_DELTA_MODE=1, LOS_DMIN_L=0.5, LOS_DMAX_L=2.0, LOS_DGAMMA=4.0, VEH_LENGTH=0.5)
    law = controller_config(values).guidance.adaptive_lookahead
    assert law is not None
    assert (law.min_m, law.max_m) == (0.25, 1.0)
    assert law.gamma_per_m2 == pytest.approx(16.0)  # 4 per L², L = 0.5 m
    assert controller_config(new_param_store().values()).guidance.adaptive_lookahead is None


def test_residual_and_absolute_actions() -> None:
    assert residual_scale(0.0, 3.0) == 1.0
    assert residual_scale(1.0, 3.0) == pytest.approx(3.0)
    assert residual_scale(-1.0, 3.0) == pytest.approx(1 / 3)
    assert absolute_lookahead_L(-1.0, 0.5, 4.0) == pytest.approx(0.5)
    assert absolute_lookahead_L(0.0, 0.5, 4.0) == pytest.approx(math.sqrt(2.0))
    assert absolute_lookahead_L(7.0, 0.5, 4.0) == pytest.approx(4.0)  # clipped


def test_the_learned_mode_is_refused_without_a_policy() -> None:
    reason = new_param_store().set("LOS_DELTA_MODE", 2).reason
    assert "needs a look-ahead policy" in reason and "--policy" in reason
    assert new_param_store(policy_kind="lookahead").set("LOS_DELTA_MODE", 2).ok


def test_a_policy_file_round_trips_and_computes_its_mlp(tmp_path: Path) -> None:
    policy = load_policy(random_policy_file(tmp_path / "p.npz", seed=3))
    assert policy.kind == "lookahead" and policy.decision_period_s == 0.5
    assert policy.n_parameters == 8 * 16 + 16 + 16 * 16 + 16 + 16 + 1
    assert (tmp_path / "p.npz").stat().st_size < 10_000  # kilobytes
    obs = np.linspace(-1.0, 1.0, len(LOOKAHEAD_VIEW)).astype(np.float32)
    x = np.clip((obs - policy.obs_mean) / np.sqrt(policy.obs_var + 1e-8), -10, 10)
    for w, b in zip(policy.weights[:-1], policy.biases[:-1], strict=True):
        x = np.tanh(w @ x.astype(np.float32) + b)
    expected = np.clip(policy.weights[-1] @ x + policy.biases[-1], -1, 1)
    np.testing.assert_allclose(policy.act(obs), expected, atol=1e-6)
    assert policy.act(obs).dtype == np.float32
    assert policy.lookahead(0.0) == (1.75, 1.0)


def _corrupt(
    tmp_path: Path, name: str, meta: dict | None = None, drop: tuple[str, ...] = (), **changes
) -> Path:
    """A good policy file with ``meta`` entries changed, arrays replaced and ``drop`` left out."""
    good = np.load(random_policy_file(tmp_path / "good.npz"))
    arrays = {k: good[k] for k in good.files}
    body = json.loads(str(arrays["meta"]))
    body.update(meta or {})
    arrays["meta"] = np.array(json.dumps(body))
    arrays.update(changes)
    for key in drop:
        arrays.pop(key)
    path = tmp_path / name
    np.savez(path, **arrays)
    return path


@pytest.mark.parametrize(
    ("case", "message"),
    [
        ("missing", "not a readable .npz"),
        ("text", "not a readable .npz"),
        ("observation", "this firmware builds"),
        ("shape", "do not take 16 inputs"),
        ("nan", "NaN or infinite"),
        ("kind", "'kind' must be one of"),
        ("no_meta", "no 'meta' entry"),
        ("outputs", "a look-ahead takes 1"),
        ("ratio", "'ratio' = 0.5 outside"),
    ],
)
def test_a_malformed_policy_file_is_refused_with_the_reason(tmp_path, case, message) -> None:
    rng = np.random.default_rng(0)
    path = {
        "missing": lambda: tmp_path / "nowhere.npz",
        "text": lambda: (tmp_path / "t.npz", (tmp_path / "t.npz").write_text("hello"))[0],
        "observation": lambda: _corrupt(tmp_path, "o.npz", meta={"observation": ["x"]}),
        "shape": lambda: _corrupt(tmp_path, "s.npz", W1=rng.normal(size=(16, 15))),
        "nan": lambda: _corrupt(tmp_path, "n.npz", b0=np.full(16, np.nan)),
        "kind": lambda: _corrupt(tmp_path, "k.npz", meta={"kind": "mapping-v9"}),
        "no_meta": lambda: _corrupt(tmp_path, "m.npz", drop=("meta",)),
        "outputs": lambda: _corrupt(tmp_path, "u.npz", W2=rng.normal(size=(2, 16)), b2=np.zeros(2)),
        "ratio": lambda: _corrupt(tmp_path, "r.npz", meta={"ratio": 0.5}),
    }[case]()
    with pytest.raises(PolicyFileError, match=message) as info:
        load_policy(path)
    assert str(path) in str(info.value)


def test_dolphin_fw_refuses_a_bad_policy_at_start_with_exit_code_2(tmp_path: Path) -> None:
    bad = tmp_path / "bad.npz"
    bad.write_text("not a policy")
    cases = [
        (["--policy", str(bad)], "not a readable .npz"),
        (["--policy", str(tmp_path / "absent.npz")], "No such file"),
        (["--param", "LOS_DELTA_MODE=2"], "needs a look-ahead policy"),
    ]
    for extra, message in cases:
        out = subprocess.run(
            [sys.executable, "-m", "firmware_py.app.main", "--state-dir", str(tmp_path / "s"),
             "--gcs", "udpout:127.0.0.1:9", *extra],
            capture_output=True, text=True, timeout=120,
        )  # fmt: skip
        assert out.returncode == 2, out.stdout + out.stderr
        assert message in out.stderr


def test_dolphin_sitl_run_refuses_a_bad_policy_before_it_starts(tmp_path: Path) -> None:
    bad = _corrupt(tmp_path, "bad.npz", meta={"observation": ["cross_track_m"]})
    out = subprocess.run(
        [sys.executable, "-m", "sitl_runner.cli", "run", "--inprocess", "--policy", str(bad)],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert out.returncode == 2 and "this firmware builds" in out.stderr


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_the_firmware_mlp_is_sb3s_deterministic_predict_on_recorded_observations(algo) -> None:
    # A fixture recorded by `dolphin-sitl learn` (robodolphin_gym/train.py, record_fixture):
    # a validation mission's observations and stable-baselines3's deterministic actions on
    # them, with the policy file exported from the same model; no torch needed here.
    policy = load_policy(DATA / f"sb3-{algo}-lookahead-policy.npz")
    fixture = np.load(DATA / f"sb3-{algo}-predict-fixture.npz")
    assert len(fixture["observations"]) >= 20
    ours = np.array([policy.act(obs) for obs in fixture["observations"]])
    np.testing.assert_allclose(ours, fixture["actions"], rtol=0, atol=1e-6)
    assert float(np.ptp(fixture["actions"])) > 1e-3  # the actions do vary


def test_save_policy_rejects_nothing_it_cannot_read_back(tmp_path: Path) -> None:
    weights = [np.zeros((4, len(LOOKAHEAD_VIEW))), np.zeros((1, 4))]
    meta = {
        "kind": "lookahead", "action": "absolute", "low_L": 0.5, "high_L": 4.0,
        "decision_period_s": 0.5, "observation": list(field_names(LOOKAHEAD_VIEW)),
        "activation": "relu", "squash": "tanh", "obs_clip": 10.0, "obs_epsilon": 1e-8,
    }  # fmt: skip
    n = len(LOOKAHEAD_VIEW)
    biases = [np.zeros(4), np.zeros(1)]
    save_policy(tmp_path / "a.npz", weights, biases, np.zeros(n), np.ones(n), meta)
    policy = load_policy(tmp_path / "a.npz")
    assert policy.lookahead(0.0) == (pytest.approx(math.sqrt(2.0)), 1.0)
