"""Session documents and files that must be refused in one line: types, bounds, links, FIFOs."""

from __future__ import annotations

import copy
import json
import os
import time

import numpy as np
import pytest

from core.errors import SessionError
from core.planning.params import BOUNDS, PlanParams
from core.planning.planner import plan_fixtures
from workbench.session_store import Session, SessionStore, load_session_file
from workbench.synthetic_run import synthetic_recording

SHAPE = np.column_stack([np.linspace(0.05, 0.65, 30), 0.2 + 0.05 * np.sin(np.linspace(0, 6, 30))])


@pytest.fixture(scope="module")
def layout():
    return plan_fixtures(SHAPE, PlanParams())


@pytest.fixture(scope="module")
def document(layout):
    return Session(shape=SHAPE, layout=layout).to_dict()


def _set(doc: dict, path: tuple, value: object) -> dict:
    out = copy.deepcopy(doc)
    node = out
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return out


HOSTILE = [
    (("layout", "converged"), "false", r"Expected `bool`, got `str` - at `\$.layout.converged`"),
    (("half_gripper",), "false", r"Expected `bool`, got `str` - at `\$.half_gripper`"),
    (("params", "step"), "0.005", r"Expected `float`, got `str` - at `\$.params.step`"),
    (("params", "passes"), 3.0, r"Expected `int`, got `float` - at `\$.params.passes`"),
    (("params", "passes"), 10**9, rf"<= {int(BOUNDS['passes'].hi)} - at `\$.params.passes`"),
    (("params", "window"), 10**7, rf"<= {int(BOUNDS['window'].hi)} - at `\$.params.window`"),
    (("params", "step"), 1e-9, r">= 1e-05 - at `\$.params.step`"),
    (("shape", "points"), [[0.1, 0.2, 0.3]] * 4, r"length 2 - at `\$.shape.points\[0\]`"),
    (("shape", "points"), [[1e300, 0.0]] * 4, r"<= 100.0 - at `\$.shape.points\[0\]\[0\]`"),
    (("layout", "fixtures", 0, "reason"), "bogus", r"at `\$.layout.fixtures\[0\].reason`"),
    (("cable", "colour"), "grey", r"unknown field `colour` - at `\$.cable`"),
    (("extra",), 1, r"unknown field `extra`"),
    (("recording",), "../elsewhere/x.npz", r"not a recording file name"),
    (("schema",), "clipwright.session/9", r"schema must be 'clipwright.session/2'"),
    (("partial_run",), True, r"a partial run needs its recording - at `\$.partial_run`"),
]


@pytest.mark.parametrize(("path", "value", "message"), HOSTILE)
def test_a_hostile_value_is_refused_naming_its_json_path(tmp_path, document, path, value, message):
    (tmp_path / "s.json").write_text(json.dumps(_set(document, path, value)))
    with pytest.raises(SessionError, match=message) as info:
        load_session_file(tmp_path / "s.json")
    assert "\n" not in str(info.value)


def test_nan_and_overflow_are_not_json_numbers(tmp_path, document):
    text = json.dumps(document).replace('"shape_cost": ', '"shape_cost": NaN, "x": ', 1)
    (tmp_path / "nan.json").write_text(text)
    with pytest.raises(SessionError, match="not valid JSON"):
        load_session_file(tmp_path / "nan.json")
    (tmp_path / "big.json").write_text(json.dumps(_set(document, ("layout", "max_span"), 1))
                                       .replace('"max_span": 1', '"max_span": 1e999'))
    with pytest.raises(SessionError, match=r"out of range - at `\$.layout.max_span`"):
        load_session_file(tmp_path / "big.json")


@pytest.mark.parametrize("where", ["top", "params", "unknown key"])
def test_a_document_nested_100k_deep_fails_at_once_in_one_line(tmp_path, where):
    deep = "[" * 100_000 + "]" * 100_000
    text = {
        "top": deep,
        "params": '{"schema": "clipwright.session/2", "shape": {"points": []}, "params": ' + deep,
        "unknown key": '{"schema": "clipwright.session/2", "zz": ' + deep + "}",
    }[where]
    (tmp_path / "deep.json").write_text(text)
    start = time.perf_counter()
    with pytest.raises(SessionError) as info:
        load_session_file(tmp_path / "deep.json")
    assert time.perf_counter() - start < 1.0
    assert "\n" not in str(info.value) and "deep.json" in str(info.value)


def test_valid_v2_and_v1_documents_keep_loading(tmp_path, document):
    (tmp_path / "v2.json").write_text(json.dumps(document))
    assert load_session_file(tmp_path / "v2.json").layout is not None
    v1 = {k: v for k, v in document.items() if k not in ("run_layout", "partial_run")}
    v1 |= {"schema": "clipwright.session/1", "cable": {"length": 1.1}, "clip": {"depth": 0.02}}
    (tmp_path / "v1.json").write_text(json.dumps(v1))
    assert load_session_file(tmp_path / "v1.json").cable.length_m == 1.1
    assert load_session_file("assets/sessions/example.json").layout is not None


def test_a_link_out_of_the_folder_is_neither_listed_nor_read(tmp_path, document):
    inside, outside = tmp_path / "sessions", tmp_path / "elsewhere"
    inside.mkdir(), outside.mkdir()
    (outside / "secret.json").write_text(json.dumps(document))
    (inside / "real.json").write_text(json.dumps(document))
    (inside / "out.json").symlink_to(outside / "secret.json")
    (inside / "alias.json").symlink_to(inside / "real.json")
    store = SessionStore(inside)
    assert store.names() == ["alias", "real"]
    with pytest.raises(SessionError, match="outside the sessions folder"):
        store.load("out")
    assert store.load("alias").layout is not None


def test_a_fifo_a_folder_and_a_device_are_refused_without_blocking(tmp_path, document):
    os.mkfifo(tmp_path / "x.json")
    (tmp_path / "d.json").mkdir()
    (tmp_path / "null.json").symlink_to("/dev/null")
    (tmp_path / "ok.json").write_text(json.dumps(document))
    store = SessionStore(tmp_path)
    assert store.names() == ["ok"]
    with pytest.raises(SessionError, match="a FIFO, not a regular file"):
        store.load("x")
    with pytest.raises(SessionError, match="a folder, not a regular file"):
        store.load("d")
    with pytest.raises(SessionError, match="outside the sessions folder"):
        store.load("null")


def test_a_recording_that_is_a_fifo_or_a_link_out_is_refused(tmp_path, layout):
    store = SessionStore(tmp_path)
    store.save("run", Session(shape=SHAPE, recording=synthetic_recording(layout, rate_hz=5.0)))
    (recording,) = store.recordings_of("run")
    recording.unlink()
    os.mkfifo(recording)
    with pytest.raises(SessionError, match="FIFO"):
        store.load("run")
    recording.unlink()
    recording.symlink_to("/dev/zero")
    with pytest.raises(SessionError, match="outside the sessions folder"):
        store.load("run")
