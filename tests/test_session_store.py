"""Sessions as data: schema, atomic save/load round trip, name validation, recordings."""

from __future__ import annotations

import json

import numpy as np
import pytest

from core.errors import SessionError
from core.planning.params import PlanParams
from core.planning.planner import plan_fixtures
from core.sim.cable import CableParams
from core.sim.clip import ClipParams
from core.tasks.route_params import routing_clip
from workbench.recording import Recording
from workbench.session_store import (
    SCHEMA,
    Session,
    SessionStore,
    load_session_file,
    validate_name,
)
from workbench.synthetic_run import synthetic_recording

SHAPE = np.column_stack([np.linspace(0.05, 0.65, 30), 0.2 + 0.05 * np.sin(np.linspace(0, 6, 30))])


@pytest.fixture(scope="module")
def layout():
    return plan_fixtures(SHAPE, PlanParams())


@pytest.mark.parametrize("name", ["a", "run_01", "Line-7", "x" * 64])
def test_valid_names_pass(name):
    assert validate_name(name) == name


@pytest.mark.parametrize("name", ["", "x" * 65, "bad name", "../etc", "a.b", "é", "a/b"])
def test_invalid_names_are_refused_with_the_rule(name):
    with pytest.raises(SessionError, match="letters, digits"):
        validate_name(name)


def test_round_trip_keeps_everything(tmp_path, layout):
    store = SessionStore(tmp_path)
    recording = synthetic_recording(layout, rate_hz=10.0)
    session = Session(
        shape=SHAPE,
        shape_source="example:polyline.csv",
        params=PlanParams(window=11, gripper=0.06),
        half_gripper=True,
        layout=layout,
        cable=CableParams(length_m=1.2, radius_m=0.0025, n_segments=30),
        clip=ClipParams(depth_m=0.025, platform_height_m=0.015),
        recording=recording,
    )
    path = store.save("demo", session)
    document = json.loads(path.read_text())
    assert path == tmp_path / "demo.json" and document["schema"] == SCHEMA
    assert [p.name for p in store.recordings_of("demo")] == [document["recording"]]
    assert document["recording"].startswith("demo.") and not document["partial_run"]
    back = store.load("demo")
    np.testing.assert_allclose(back.shape, SHAPE, atol=1e-9)
    assert back.params == session.params and back.half_gripper
    assert back.cable == session.cable and back.clip == session.clip
    assert [f.id for f in back.layout.fixtures] == [f.id for f in layout.fixtures]
    np.testing.assert_allclose(back.recording.cable_board, recording.cable_board)
    assert list(back.recording.node) == list(recording.node)
    assert store.names() == ["demo"]


def test_saving_without_a_recording_removes_a_stale_one(tmp_path, layout):
    store = SessionStore(tmp_path)
    store.save("s", Session(shape=SHAPE, recording=synthetic_recording(layout, rate_hz=5.0)))
    assert len(store.recordings_of("s")) == 1
    store.save("s", Session(shape=SHAPE))
    assert store.recordings_of("s") == []
    assert store.load("s").recording is None


def test_bad_documents_raise_session_errors(tmp_path):
    (tmp_path / "wrong.json").write_text(json.dumps({"schema": "clipwright.layout/1"}))
    with pytest.raises(SessionError, match="schema must be"):
        load_session_file(tmp_path / "wrong.json")
    (tmp_path / "broken.json").write_text("{not json")
    with pytest.raises(SessionError, match="not valid JSON"):
        load_session_file(tmp_path / "broken.json")
    with pytest.raises(SessionError, match="no such session file"):
        load_session_file(tmp_path / "missing.json")
    doc = Session(shape=SHAPE).to_dict()
    doc["params"]["window"] = 0
    (tmp_path / "badparam.json").write_text(json.dumps(doc))
    with pytest.raises(SessionError, match=r"Expected `int` >= 1 - at `\$.params.window`"):
        load_session_file(tmp_path / "badparam.json")


def test_a_failed_save_leaves_the_previous_session(tmp_path, monkeypatch):
    store = SessionStore(tmp_path)
    store.save("keep", Session(shape=SHAPE))
    before = (tmp_path / "keep.json").read_text()

    def explode(self, recording_file=None):
        raise RuntimeError("disk full")

    monkeypatch.setattr(Session, "to_dict", explode)
    with pytest.raises(RuntimeError):
        store.save("keep", Session(shape=SHAPE[:5]))
    assert (tmp_path / "keep.json").read_text() == before


def test_recording_npz_loads_without_pickle_and_validates(tmp_path, layout):
    rec = synthetic_recording(layout, rate_hz=10.0)
    path = rec.save(tmp_path / "r.npz")
    with np.load(path, allow_pickle=False) as data:
        assert data["node"].dtype.kind == "U"
        assert data["q_leader"].shape == (len(rec), 9)
    assert len(Recording.load(path)) == len(rec)
    with pytest.raises(SessionError, match="strictly increasing"):
        Recording(**{**_arrays(rec), "t": np.zeros(len(rec))})
    with pytest.raises(SessionError, match="q_leader must have shape"):
        Recording(**{**_arrays(rec), "q_leader": np.zeros((len(rec), 7))})
    (tmp_path / "junk.npz").write_bytes(b"junk")
    with pytest.raises(SessionError, match="not a readable npz"):
        Recording.load(tmp_path / "junk.npz")


def test_primitive_stepping_finds_every_node_change(layout):
    rec = synthetic_recording(layout, rate_hz=10.0)
    starts = rec.primitive_starts()
    assert starts[0] == 0
    assert all(rec.node[i] != rec.node[i - 1] for i in starts[1:])
    assert rec.next_primitive(0) == starts[1]
    assert rec.next_primitive(starts[1]) == starts[2]
    assert rec.previous_primitive(starts[2] + 1) == starts[2]
    assert rec.previous_primitive(starts[2]) == starts[1]
    assert rec.next_primitive(len(rec) - 1) == len(rec) - 1


def _arrays(rec: Recording) -> dict:
    from workbench.recording import ARRAYS

    return {name: getattr(rec, name) for name in ARRAYS}


def test_bundled_example_session_matches_a_fresh_plan():
    """The session `make run` opens must not drift from what the planner gives today."""
    import importlib.util
    from pathlib import Path

    from workbench.session_store import load_session_file

    path = Path("assets/sessions/make_example.py")
    spec = importlib.util.spec_from_file_location("make_example", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    fresh = module.example_session().layout
    stored = load_session_file("assets/sessions/example.json").layout
    assert [(f.id, f.reason) for f in stored.fixtures] == [(f.id, f.reason) for f in fresh.fixtures]
    for a, b in zip(stored.fixtures, fresh.fixtures, strict=True):
        assert abs(a.position - b.position).max() < 1e-6


def test_a_version_1_document_loads_onto_the_core_parameters(tmp_path):
    doc = Session(shape=SHAPE, params=PlanParams(linear_density=0.05)).to_dict()
    doc["schema"] = "clipwright.session/1"
    doc["cable"] = {"length": 1.2, "radius": 0.0025, "friction": 0.4}
    doc["clip"] = {
        "depth": 0.025, "entry_gap": 0.003, "jaw_stiffness": 2e4, "platform_height": 0.01
    }
    del doc["run_layout"], doc["partial_run"]  # /1 had neither
    (tmp_path / "old.json").write_text(json.dumps(doc))
    back = load_session_file(tmp_path / "old.json")
    assert (back.cable.length_m, back.cable.radius_m, back.cable.friction) == (1.2, 0.0025, 0.4)
    # The /1 settings had no material: the cable takes the planner's density and EI.
    assert back.cable.linear_density_kg_m == 0.05
    assert back.cable.bending_stiffness_Nm2 == pytest.approx(back.params.bending_stiffness)
    assert back.clip.platform_height_m == 0.01 and back.clip.jaw_stiffness_N_m == 2e4
    assert back.clip.retention_N == ClipParams().retention_N
    doc["cable"]["colour"] = "grey"
    (tmp_path / "odd.json").write_text(json.dumps(doc))
    with pytest.raises(SessionError, match=r"unknown field `colour` - at `\$.cable`"):
        load_session_file(tmp_path / "odd.json")


def test_a_run_on_its_own_cell_keeps_that_layout(tmp_path, layout):
    from core.experiments.clip_setup import ClipSetupParams, experiment_layout

    own = experiment_layout(ClipSetupParams(), np.array([0.35, 0.2]), np.array([1.0, 0.0]))
    store = SessionStore(tmp_path)
    recording = synthetic_recording(layout, rate_hz=5.0)
    store.save("own", Session(shape=SHAPE, layout=layout, recording=recording, run_layout=own))
    back = store.load("own")
    assert [f.id for f in back.run_layout.fixtures] == ["F1"]
    np.testing.assert_allclose(back.run_layout.fixture_positions, [[0.35, 0.2]])
    assert [f.id for f in back.layout.fixtures] == [f.id for f in layout.fixtures]
    assert store.load("own").run_layout is not None and Session(shape=SHAPE).run_layout is None


def test_a_new_session_and_a_document_without_clip_settings_get_the_routing_clip(tmp_path):
    assert Session(shape=SHAPE).clip == routing_clip()
    doc = Session(shape=SHAPE, clip=ClipParams()).to_dict()
    (tmp_path / "clip.json").write_text(json.dumps(doc))
    assert load_session_file(tmp_path / "clip.json").clip == ClipParams()  # stored: kept
    del doc["clip"]
    (tmp_path / "no_clip.json").write_text(json.dumps(doc))
    assert load_session_file(tmp_path / "no_clip.json").clip == routing_clip()
