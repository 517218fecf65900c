"""Session files (issue 6 acceptance): round trip, refusals that name the problem and
leave the file untouched, confinement to the sessions folder, migration hook."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from workbench import session as S
from workbench.session import Session, SessionStore, load_session

EXAMPLES = Path(__file__).resolve().parents[1] / "sessions"


def _sample() -> Session:
    return Session(name="t", dsnm={"cycles": 7},
                   presets={"design": "fscm474a", "wing": None},
                   results={}, ui={"tab": "wing", "camera": {"position": [0.1, -0.5, -0.3],
                                                           "look_at": [0, 0.25, 0], "up": [0, 0, -1]},
                                   "playback_speed": 0.5, "loop": False})


def test_round_trip_equality(tmp_path):
    store = SessionStore(tmp_path)
    s = _sample()
    p = store.save_as(s, "a.json")
    s2 = store.open("a.json")
    assert s2 == s
    # and the bytes are stable through a second save
    b1 = p.read_bytes()
    store.save(s2)
    assert p.read_bytes() == b1
    assert json.loads(b1)["schema"] == "session/1"


def _example_sessions() -> list[str]:
    """Files in sessions/ that declare the session schema (study and rig files live there too)."""
    names = []
    for p in sorted(EXAMPLES.glob("*.json")):
        try:
            schema = json.loads(p.read_text(encoding="utf-8")).get("schema", "")
        except (ValueError, AttributeError):
            schema = "session/?"  # unreadable: let the test below fail on it
        if str(schema).startswith("session/"):
            names.append(p.name)
    return names


@pytest.mark.parametrize("name", _example_sessions() or ["(none)"])
def test_example_sessions_open_and_round_trip(name, tmp_path):
    if name == "(none)":
        pytest.fail("no example sessions found in sessions/")
    store = SessionStore(EXAMPLES)
    s = store.open(name)
    assert store.warnings == []
    assert s.design is not None or s.wing is not None
    out = SessionStore(tmp_path)
    out.save_as(s, name)
    assert out.open(name) == s


def test_required_examples_exist():
    names = set(_example_sessions())
    assert {"ga10-41-wing.json", "fscm474a-design.json", "benchtop-csa40.json"} <= names


def _write(tmp_path, text: str, name="bad.json") -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def _refused(tmp_path, text: str, *words: str):
    store = SessionStore(tmp_path)
    p = _write(tmp_path, text)
    before = p.read_bytes()
    mtime = p.stat().st_mtime_ns
    with pytest.raises(ValueError) as ei:
        store.open("bad.json")
    msg = str(ei.value)
    for w in words:
        assert w in msg, msg
    assert p.read_bytes() == before and p.stat().st_mtime_ns == mtime
    assert store.current is None
    return msg


def test_truncated_file_refused(tmp_path):
    text = json.dumps(_sample().to_dict(), indent=2)
    _refused(tmp_path, text[: len(text) // 2], "not valid JSON", "line")


def test_wrong_version_refused(tmp_path):
    d = _sample().to_dict()
    d["schema"] = "session/99"
    _refused(tmp_path, json.dumps(d), "'schema'", "session/99")
    del d["schema"]
    _refused(tmp_path, json.dumps(d), "'schema'", "missing")


def test_wrong_types_refused_naming_field(tmp_path):
    d = _sample().to_dict()
    d["dsnm"]["cycles"] = "seven"
    _refused(tmp_path, json.dumps(d), "dsnm.cycles", "seven")
    d = _sample().to_dict()
    d["ui"]["camera"]["position"] = [0, 1]
    _refused(tmp_path, json.dumps(d), "ui.camera.position")
    d = _sample().to_dict()
    d["ui"]["playback_speed"] = -1
    _refused(tmp_path, json.dumps(d), "ui.playback_speed")
    d = _sample().to_dict()
    d["bogus"] = 1
    _refused(tmp_path, json.dumps(d), "bogus")
    d = _sample().to_dict()
    d["wing"] = [1, 2]
    _refused(tmp_path, json.dumps(d), "'wing'")


def test_nan_refused(tmp_path):
    d = _sample().to_dict()
    text = json.dumps(d).replace('"playback_speed": 0.5', '"playback_speed": NaN')
    assert "NaN" in text
    _refused(tmp_path, text, "NaN")


def test_bad_design_refused_by_its_own_class(tmp_path):
    pytest.importorskip("geometry.ccm")
    d = json.loads((EXAMPLES / "fscm474a-design.json").read_text())
    key = next(k for k in d["design"] if k.startswith("rc"))
    d["design"][key] = 1.0  # 1 m radius: out of bounds
    _refused(tmp_path, json.dumps(d), "'design'")


def test_bad_wing_refused_by_its_own_class(tmp_path):
    pytest.importorskip("geometry.wing")
    d = json.loads((EXAMPLES / "ga10-41-wing.json").read_text())
    d["wing"]["not_a_field"] = 3
    _refused(tmp_path, json.dumps(d), "'wing'")


def test_paths_outside_folder_refused(tmp_path):
    store = SessionStore(tmp_path / "sessions")
    outside = tmp_path / "elsewhere.json"
    S.save_session(_sample(), outside)
    for name in ["../elsewhere.json", str(outside), "/etc/passwd", "results/../../elsewhere.json"]:
        with pytest.raises(ValueError, match="outside"):
            store.open(name)
        with pytest.raises(ValueError, match="outside"):
            store.save_as(_sample(), name)
    (tmp_path / "sessions" / "link.json").symlink_to(outside)
    with pytest.raises(ValueError, match="outside"):
        store.open("link.json")
    # a result reference that escapes the folder is refused too
    d = _sample().to_dict()
    d["results"] = {"dsnm": {"kind": "dsnm", "file": "../../x.npz"}}
    p = tmp_path / "sessions" / "esc.json"
    p.write_text(json.dumps(d))
    with pytest.raises(ValueError, match="results.dsnm.file"):
        store.open("esc.json")


def test_results_by_reference_and_missing_file_dropped(tmp_path):
    store = SessionStore(tmp_path)
    path, rel = store.new_result_file("w.json", "dsnm")
    assert path.parent == tmp_path.resolve() / "results"
    path.write_bytes(b"x")
    s = _sample().with_(results={"dsnm": {"kind": "dsnm", "file": rel, "summary": {"cycles_run": 5}}})
    store.save_as(s, "w.json")
    assert store.open("w.json").results["dsnm"]["file"] == rel
    path2, rel2 = store.new_result_file("w.json", "dsnm")
    assert rel2 != rel
    path.unlink()
    s3 = store.open("w.json")
    assert s3.results == {} and "missing" in store.warnings[0]


def test_autosave_never_touches_the_users_file(tmp_path):
    store = SessionStore(tmp_path)
    p = store.save_as(_sample(), "mine.json")
    before = p.read_bytes()
    a = store.autosave(_sample().with_(name="edited"))
    assert p.read_bytes() == before
    assert store.autosave_for("mine.json") == a
    assert load_session(a).name == "edited"
    assert "mine.json" in store.list() and all(".autosave" not in n for n in store.list())
    store.save(_sample())
    assert store.autosave_for("mine.json") is None


def test_migration_hook_is_followed(tmp_path, monkeypatch):
    monkeypatch.setitem(S.MIGRATIONS, "session/0", lambda d: {**d, "schema": "session/0.5", "ui": {}})
    monkeypatch.setitem(S.MIGRATIONS, "session/0.5", lambda d: {**d, "schema": "session/1"})
    d = _sample().to_dict()
    d["schema"] = "session/0"
    p = _write(tmp_path, json.dumps(d), "old.json")
    before = p.read_bytes()
    s = SessionStore(tmp_path).open("old.json")
    assert s.ui == {} and s.dsnm == {"cycles": 7}
    assert p.read_bytes() == before  # migration happens in memory only
    # a cycle in the migration table is refused rather than looping
    monkeypatch.setitem(S.MIGRATIONS, "session/0.5", lambda d: {**d, "schema": "session/0"})
    with pytest.raises(ValueError, match="schema"):
        SessionStore(tmp_path).open("old.json")


def test_save_refuses_invalid_and_keeps_old_file(tmp_path):
    store = SessionStore(tmp_path)
    p = store.save_as(_sample(), "k.json")
    before = p.read_bytes()
    bad = Session(name="k", dsnm={"cycles": 0})
    with pytest.raises(ValueError, match="dsnm.cycles"):
        store.save(bad)
    assert p.read_bytes() == before


def test_list_offers_only_session_files_and_says_why_not_others(tmp_path):
    """"Open file" lists session files only (every check load_session makes); study, rig,
    damaged and invalid JSON files are left out with the reason."""
    store = SessionStore(tmp_path)
    store.save_as(_sample(), "good.json")
    _write(tmp_path, json.dumps({"schema": "study/1", "family": "zdt1"}), "a.study.json")
    _write(tmp_path, json.dumps({"schema": "rig/1", "kind": "benchtop"}), "rig.json")
    _write(tmp_path, '{"schema": "session/1", "name": ', "truncated.json")
    bad = _sample().to_dict()
    bad["dsnm"] = {"cycles": -3}
    _write(tmp_path, json.dumps(bad), "bad-field.json")
    _write(tmp_path, "[1, 2]", "list.json")
    names, others = store.scan()
    assert names == store.list() == ["good.json"]
    assert set(others) == {"a.study.json", "rig.json", "truncated.json", "bad-field.json", "list.json"}
    assert "study file" in others["a.study.json"] and "rig" in others["rig.json"]
    assert "not valid JSON" in others["truncated.json"]
    assert "dsnm" in others["bad-field.json"]            # the field is named
    # every name listed opens, every name left out is refused by open() too
    store.open("good.json")
    for n in ("truncated.json", "bad-field.json", "list.json"):
        with pytest.raises(ValueError):
            store.open(n)
