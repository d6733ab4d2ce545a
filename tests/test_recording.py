"""The clipwright.recording/1 npz: round trip, old files, unknown schemas, bounds from headers."""

from __future__ import annotations

import io
import zipfile

import numpy as np
import pytest

from core.control.gripper import GripperState
from core.errors import ClipwrightError, RecordingError, SessionError
from core.recording import SCHEMA, RecordingBounds, RecordingContext, RunRecording
from core.recording.schema import CORE_FIELDS, FIELDS
from core.sim.cell_state import ArmState, CellState, ClipStatus
from core.sim.scene import BoardParams
from core.tasks.events import RouteEvent
from core.tasks.recording import Recorder
from workbench.recording import Recording

FINGERS = {"leader": np.array([0.02, 0.02]), "follower": np.array([0.03, 0.03])}


def _arm(name: str, k: int) -> ArmState:
    eye = np.eye(4)
    return ArmState(name, np.full(7, 0.01 * k), np.zeros(7), np.zeros(7), eye, eye, eye,
                    np.full(6, 0.5), np.full(6, -0.25), np.full(6, 100.0 + k),
                    GripperState(0.04, 0.04, 0.0, False))


def _states(n: int):
    for k in range(n):
        clips = (ClipStatus("F1", "seated" if k >= n // 2 else "empty"), ClipStatus("F2", "empty"))
        yield CellState(k * 1e-3, _arm("leader", k), _arm("follower", k),
                        np.full((5, 3), 0.001 * k), clips)


def _context(k: int = 2) -> RecordingContext:
    board = BoardParams()
    return RecordingContext(board.base_pose("leader"), board.base_pose("follower"),
                            np.array([board.length, board.width, board.thickness]),
                            np.tile(np.eye(4), (k, 1, 1)), np.full((k, 3), 0.02),
                            np.array([[0.0, 0.1], [0.5, 0.1]]))


def _recorded(context: RecordingContext | None = None, events=None) -> RunRecording:
    recorder = Recorder(rate_hz=50.0, context=context)
    for k, state in enumerate(_states(1000)):
        recorder.sample(state, "stretch" if k < 500 else "push_in", FINGERS)
    return recorder.recording(events=events)


def test_recorder_writes_every_group_of_the_schema_and_it_round_trips(tmp_path) -> None:
    events = [RouteEvent(0.1, "clipped", "F1", 1, "F1 seated"), RouteEvent(0.5, "released",
                                                                            None, 0, "done")]
    path = _recorded(_context(), events).save(tmp_path / "run.npz")
    with np.load(path, allow_pickle=False) as data:
        assert str(data["schema"]) == SCHEMA
        assert set(data.files) == {f.name for f in FIELDS}
        assert data["stiffness_leader"].shape == (50, 6)
        assert data["clip_seated"].shape == (50, 2) and data["clip_seated"].dtype == bool
    back = RunRecording.load(path)
    assert back.rate_hz == 50.0
    np.testing.assert_allclose(back.stiffness_follower[:, 0], 100.0 + 20 * np.arange(50))
    np.testing.assert_allclose(back.wrench_true_leader, -0.25)
    assert list(back.clip_name) == ["F1", "F2"]
    assert back.clip_seated[:, 0].tolist() == [False] * 25 + [True] * 25
    assert not back.clip_seated[:, 1].any()
    assert back.events[0] == (0.1, "clipped", "F1", 1, "F1 seated")
    assert back.events[1].fixture == ""
    np.testing.assert_allclose(back.context.T_board_base_follower,
                               BoardParams().base_pose("follower"))
    assert back.context.shape_board.shape == (2, 2)


def test_groups_the_writer_lacks_are_left_out_and_read_as_none(tmp_path) -> None:
    back = RunRecording.load(_recorded().save(tmp_path / "run.npz"))
    assert back.context is None and back.events is None
    assert back.stiffness_leader is not None  # every cell state carries it


def test_a_recording_from_before_the_schema_still_loads(tmp_path) -> None:
    n = 4
    old = {"t": np.arange(n) * 0.02, "q_leader": np.zeros((n, 9)), "q_follower": np.ones((n, 9)),
           "wrench_leader": np.zeros((n, 6)), "wrench_follower": np.zeros((n, 6)),
           "cable_board": np.zeros((n, 3, 3)), "node": np.array(["a", "a", "b", "b"])}
    np.savez_compressed(tmp_path / "old.npz", **old)
    back = RunRecording.load(tmp_path / "old.npz")
    assert not back.has_schema and back.stiffness_leader is None and back.context is None
    np.testing.assert_allclose(back.q_follower, 1.0)
    assert list(Recording.load(tmp_path / "old.npz").primitive_starts()) == [0, 2]


def test_an_unknown_schema_and_a_missing_array_are_refused(tmp_path) -> None:
    arrays = _recorded().to_arrays()
    np.savez(tmp_path / "future.npz", **{**arrays, "schema": np.array("clipwright.recording/9")})
    with pytest.raises(RecordingError, match=r"recording/9.*valid.*recording/1"):
        RunRecording.load(tmp_path / "future.npz")
    np.savez(tmp_path / "partial.npz", **{k: v for k, v in arrays.items() if k != "node"})
    with pytest.raises(RecordingError, match=r"lacks arrays \['node'\]"):
        RunRecording.load(tmp_path / "partial.npz")


def _header_only_npz(path, arrays: dict[str, tuple[tuple[int, ...], str]]) -> None:
    """An npz whose members are npy headers claiming ``shape`` with no data behind them."""
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, (shape, dtype) in arrays.items():
            buffer = io.BytesIO()
            np.lib.format.write_array_header_1_0(
                buffer, {"descr": np.dtype(dtype).str, "fortran_order": False, "shape": shape})
            archive.writestr(f"{name}.npy", buffer.getvalue())


def test_frames_over_the_bound_are_refused_from_the_header_before_inflating(tmp_path) -> None:
    # The header claims 10^9 frames with no data: loading the data would fail differently.
    huge = 10**9
    _header_only_npz(tmp_path / "big.npz", {"t": ((huge,), "<f8"), "node": ((huge,), "<U8")})
    with pytest.raises(RecordingError, match=r"t has 1000000000 frames; at most 100000"):
        RunRecording.load(tmp_path / "big.npz")
    with pytest.raises(SessionError, match="at most 100000"):
        Recording.load(tmp_path / "big.npz")


def test_total_size_text_width_and_objects_are_bounded(tmp_path) -> None:
    _header_only_npz(tmp_path / "wide.npz", {"cable_board": ((90_000, 4000, 3), "<f8")})
    with pytest.raises(RecordingError, match=r"inflate to 8240 MiB; at most 512 MiB"):
        RunRecording.load(tmp_path / "wide.npz")
    _header_only_npz(tmp_path / "text.npz", {"node": ((3,), "<U5000")})
    with pytest.raises(RecordingError, match="5000 characters; at most 1024"):
        RunRecording.load(tmp_path / "text.npz")
    _header_only_npz(tmp_path / "obj.npz", {"node": ((3,), "|O")})
    with pytest.raises(RecordingError, match="Python objects"):
        RunRecording.load(tmp_path / "obj.npz")
    _header_only_npz(tmp_path / "rank.npz", {"q_leader": ((3,), "<f8")})
    with pytest.raises(RecordingError, match=r"q_leader must have 2 dimensions"):
        RunRecording.load(tmp_path / "rank.npz")
    tight = RecordingBounds(max_frames=10)
    path = _recorded().save(tmp_path / "run.npz")
    with pytest.raises(RecordingError, match="50 frames; at most 10"):
        RunRecording.load(path, tight)


def test_not_an_npz_and_not_a_regular_file_are_refused(tmp_path) -> None:
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(RecordingError, match="not a readable npz"):
        RunRecording.load(tmp_path / "junk.npz")
    with pytest.raises(RecordingError, match="regular file"):
        RunRecording.load(tmp_path)
    with pytest.raises(RecordingError, match="no such recording"):
        RunRecording.load(tmp_path / "missing.npz")


def test_the_value_checks_shapes_and_clip_counts() -> None:
    rec = _recorded(_context())
    arrays = {name: getattr(rec, name) for name in CORE_FIELDS}
    with pytest.raises(RecordingError, match=r"stiffness_leader must have shape \(50, 6\)"):
        RunRecording(**arrays, stiffness_leader=np.zeros((50, 3)))
    with pytest.raises(RecordingError, match="2 clip names but 3 clip poses"):
        RunRecording(**arrays, clip_name=rec.clip_name, clip_seated=rec.clip_seated,
                     context=_context(3))
    assert issubclass(RecordingError, ClipwrightError)


def test_the_workbench_reads_the_new_file_frame_by_frame(tmp_path) -> None:
    path = _recorded(_context()).save(tmp_path / "run.npz")
    replay = Recording.load(path)
    assert replay.frame(30).node == "push_in"
    assert replay.context is not None and replay.stiffness_leader.shape == (50, 6)
