import json
import math
import os
from pathlib import Path

import pytest

from firmware_py import persist
from firmware_py.config import controller_config, new_param_store
from firmware_py.param_table import PAPER_SETTINGS, PARAMS
from firmware_py.params import MAX_NAME_LEN, ParamDef, ParamFileError, ParamType
from firmware_py.steering import AmplitudeMode, Feedback

REPO = Path(__file__).resolve().parents[2]


def test_every_name_is_mavlink_sized_and_unique() -> None:
    names = [d.name for d in PARAMS]
    assert len(names) == len(set(names))
    assert all(0 < len(n) <= MAX_NAME_LEN for n in names)
    assert all(d.description and (d.unit or d.ptype is ParamType.INT) for d in PARAMS)


def test_the_paper_settings_give_the_papers_configuration() -> None:
    store = new_param_store()
    for name, value in PAPER_SETTINGS.items():
        assert store.set(name, value).ok, name
    cfg = controller_config(store.values())
    assert cfg.guidance.lookahead_m == pytest.approx(1.75 * 0.758)
    assert cfg.cpg.freq_hz == 0.6
    assert cfg.mapping.yaw_max_rad == pytest.approx((math.radians(30),) * 3)
    assert [round(math.degrees(a)) for a in cfg.mapping.amp_max_rad] == [0, 0, 0, 0, 20, 40, 60]
    assert (cfg.mapping.gauss_b_rad, cfg.mapping.gauss_c_rad) == (1.0, 0.0)
    assert cfg.steering.feedback is Feedback.HEADING
    assert cfg.steering.amplitude_mode is AmplitudeMode.PAPER


def test_the_defaults_differ_from_the_paper_only_in_the_tuned_settings() -> None:
    """The defaults are the tuned controller (docs/tuning.md); what the paper fixes and
    nothing tunes — the look-ahead, the CPG, the fluke's amplitudes — stays the paper's."""
    defaults = new_param_store().values()
    changed = {name for name, value in PAPER_SETTINGS.items() if defaults[name] != value}
    assert changed == set(PAPER_SETTINGS)
    cfg = controller_config(defaults)
    assert cfg.guidance.lookahead_m == pytest.approx(1.75 * 0.758)
    assert [round(math.degrees(a)) for a in cfg.mapping.amp_max_rad] == [0, 0, 0, 0, 20, 40, 60]
    assert cfg.steering.feedback is Feedback.COURSE


@pytest.mark.parametrize(
    ("name", "value", "reason"),
    [
        ("LOS_GAMMA", math.nan, "finite"),
        ("LOS_GAMMA", math.inf, "finite"),
        ("LOS_GAMMA", -1.0, "outside"),
        ("LOS_DELTA_L", 100.0, "outside"),
        ("SCHED_LOOP_HZ", 50.5, "integer"),
        ("NO_SUCH_PARAM", 1.0, "unknown"),
        ("SRV1_MIN", 1600, "min < trim < max"),  # in range, but incoherent with the trim
        ("VEH_J3_STA", 0.25, "increase strictly"),  # J3 ahead of J2: no body
        ("VEH_FLK_LE", 0.9, "between J7"),  # the fluke behind the tail tip
    ],
)
def test_bad_values_are_refused_with_a_reason_and_never_stored(
    name: str, value: float, reason: str
) -> None:
    store = new_param_store()
    before = store.values()
    version = store.version
    result = store.set(name, value)
    assert not result.ok
    assert reason in result.reason
    assert store.values() == before
    assert store.version == version
    if name in store:
        assert result.value == before[name]


def test_good_value_is_stored_with_its_type() -> None:
    store = new_param_store()
    assert store.set("SCHED_LOOP_HZ", 100.0).ok
    assert store["SCHED_LOOP_HZ"] == 100 and isinstance(store["SCHED_LOOP_HZ"], int)
    assert store.set("LOS_DELTA_L", 2).ok
    assert isinstance(store["LOS_DELTA_L"], float)


def test_save_and_load_round_trip(tmp_path: Path) -> None:
    store = new_param_store()
    store.set("LOS_GAMMA", 0.08)
    store.set("SRV3_REV", 1)
    store.save(tmp_path / "params.json")
    fresh = new_param_store()
    assert fresh.load(tmp_path / "params.json") == []
    assert fresh.values() == store.values()


def test_load_skips_unknown_and_refused_entries_with_warnings(tmp_path: Path) -> None:
    path = tmp_path / "params.json"
    body = {
        "format": "robodolphin-params",
        "version": 1,
        "params": {"LOS_GAMMA": 0.2, "OLD_NAME": 3, "MAP_K": -5, "CPG_FREQ": "fast"},
    }
    path.write_text(json.dumps(body))
    store = new_param_store()
    warnings = store.load(path)
    assert store["LOS_GAMMA"] == 0.2
    assert (
        store["MAP_K"] == next(d.default for d in PARAMS if d.name == "MAP_K")
        and store["CPG_FREQ"] == 0.6
    )
    assert len(warnings) == 3


@pytest.mark.parametrize("content", [b"", b'{"format": "robodolphin-params", "par', b"\x00\xff"])
def test_a_torn_or_foreign_file_is_refused_and_changes_nothing(
    tmp_path: Path, content: bytes
) -> None:
    path = tmp_path / "params.json"
    path.write_bytes(content)
    store = new_param_store()
    store.set("LOS_GAMMA", 0.3)
    before = store.values()
    with pytest.raises(ParamFileError):
        store.load(path)
    assert store.values() == before


def test_a_write_that_dies_midway_leaves_the_old_file_intact(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # Given a saved parameter file
    path = tmp_path / "params.json"
    store = new_param_store()
    store.set("LOS_GAMMA", 0.07)
    store.save(path)
    old = path.read_bytes()
    # when the next save dies after writing part of the data (the crash is simulated by an
    # fsync that fails after the bytes were written to the temporary file)
    store.set("LOS_GAMMA", 0.09)

    def dying_fsync(fd: int) -> None:
        raise OSError("power lost")

    monkeypatch.setattr(persist.os, "fsync", dying_fsync)
    with pytest.raises(OSError, match="power lost"):
        store.save(path)
    monkeypatch.undo()
    # then the old file is still there, complete, and no temporary file is left behind
    assert path.read_bytes() == old
    assert sorted(os.listdir(tmp_path)) == ["params.json"]
    reread = new_param_store()
    reread.load(path)
    assert reread["LOS_GAMMA"] == 0.07


def test_param_def_checks_itself() -> None:
    with pytest.raises(ValueError, match="1–16"):
        ParamDef("A_NAME_LONGER_THAN_16", ParamType.FLOAT, 0.0, "m", 0.0, 1.0, "x")
    with pytest.raises(ValueError, match="outside"):
        ParamDef("X", ParamType.FLOAT, 2.0, "m", 0.0, 1.0, "x")


def test_docs_parameters_md_is_generated_from_the_table() -> None:
    doc = (REPO / "docs" / "parameters.md").read_text()
    assert new_param_store().markdown() in doc, "run: python -m firmware_py.param_table"
