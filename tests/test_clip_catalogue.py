"""The clip catalogue: the bundled entries are the simulator's clips; errors name the field."""

import json
from types import SimpleNamespace

import pytest

from core.cli import main
from core.clips.catalogue import CATALOGUE_PATH, load_catalogue
from core.clips.choice import choose_clip, layout_clip
from core.errors import InputError, SceneError
from core.planning.layout import Layout
from core.sim.clip import ClipParams
from core.tasks.route_params import RouteParams, routing_clip
from core.tasks.route_scene import build_route_scene


@pytest.fixture(scope="module")
def catalogue():
    return load_catalogue()


def _write(tmp_path, mutate):
    doc = json.loads(CATALOGUE_PATH.read_text())
    mutate(doc)
    path = tmp_path / "catalogue.json"
    path.write_text(json.dumps(doc))
    return path


def test_bundled_entries_are_the_routing_clip_and_the_experiments_2cm_clip(catalogue):
    by_depth = {round(c.params.depth_m, 4): c for c in catalogue.clips}
    assert by_depth[0.012].params == routing_clip()
    assert by_depth[0.02].params == ClipParams()  # the clip experiment's default clip
    routing = by_depth[0.012]
    # Known sizes: hold depth (lip radius 1.5 mm + seat 12 mm) / 2, base = seat + 2 mm walls.
    assert routing.hold_depth_m == pytest.approx(0.00675)
    assert routing.base_m[:2] == pytest.approx((0.016, 0.016))
    assert routing.base_extent_u_m() == pytest.approx((-0.014, 0.002))
    assert catalogue.parts[0] == routing.part  # the routing cell's clip is preferred


def test_choice_by_diameter_and_by_part(catalogue):
    assert choose_clip(catalogue, 0.004).params == routing_clip()
    other = catalogue.parts[1]
    assert choose_clip(catalogue, 0.004, part=other).part == other
    with pytest.raises(InputError, match="no clip .* takes a 8 mm cable; parts: CW-RC12-4"):
        choose_clip(catalogue, 0.008)
    with pytest.raises(InputError, match="unknown clip part 'NOPE'"):
        choose_clip(catalogue, 0.004, part="NOPE")
    with pytest.raises(InputError, match="takes cables of 3.5-4.5 mm, not 6 mm"):
        choose_clip(catalogue, 0.006, part=other)


@pytest.mark.parametrize(("mutate", "message"), [
    (lambda d: d["clips"][1]["sim"].update(depth_m="deep"),
     r"Expected `float`, got `str` - at `\$.clips\[1\].sim.depth_m`"),
    (lambda d: d["clips"][0].update(hold_depth_mm=7.0),
     r"`\$.clips\[0\].hold_depth_mm`: 7 mm, but the simulated clip .* is 6.75 mm"),
    (lambda d: d["clips"][0]["sim"].pop("friction"),
     r"missing required field `friction` - at `\$.clips\[0\].sim`"),
    (lambda d: d["clips"][0]["cable_diameter_mm"].update(min=2.0),
     r"`\$.clips\[0\].cable_diameter_mm`: \[2, 4.5\] mm must lie above the mouth's 3 mm gap"),
    (lambda d: d["clips"][1].update(part=d["clips"][0]["part"]),
     "part numbers must be unique; repeated: CW-RC12-4"),
    (lambda d: d["clips"][0].update(colour="red"), r"unknown field `colour`"),
    (lambda d: d["clips"][0]["sim"].update(depth_m=0.004),
     r"`\$.clips\[0\].sim`: depth_m \(0.004 m\) leaves no seat"),
])
def test_bad_catalogue_is_refused_naming_the_file_and_field(tmp_path, mutate, message):
    path = _write(tmp_path, mutate)
    with pytest.raises(InputError, match=message) as error:
        load_catalogue(path)
    assert str(path) in str(error.value) and "\n" not in str(error.value)


def test_the_simulator_builds_the_recorded_part(catalogue):
    routing, deep = catalogue.parts
    fixtures = [SimpleNamespace(clip=deep), SimpleNamespace(clip=deep)]
    assert layout_clip(fixtures, routing_clip(), catalogue) == ClipParams()
    assert layout_clip([SimpleNamespace(clip=None)], routing_clip(), catalogue) == routing_clip()
    assert layout_clip([SimpleNamespace()], ClipParams(), catalogue) == ClipParams()
    with pytest.raises(SceneError, match="different clip parts"):
        layout_clip([SimpleNamespace(clip=deep), SimpleNamespace(clip=routing)], ClipParams())
    with pytest.raises(InputError, match="unknown clip part 'X'"):
        layout_clip([SimpleNamespace(clip="X")], ClipParams(), catalogue)


def test_plan_records_the_chosen_part_per_fixture(tmp_path, capsys):
    default, named = tmp_path / "default.json", tmp_path / "named.json"
    shape = "assets/shapes/route_demo.csv"
    assert main(["plan", shape, "--out", str(default)]) == 0
    assert main(["plan", shape, "--out", str(named), "--clip", "CW-SC20-4"]) == 0
    assert {f.clip for f in Layout.load(default).fixtures} == {"CW-RC12-4"}  # by 4 mm
    assert {f.clip for f in Layout.load(named).fixtures} == {"CW-SC20-4"}
    assert "clip CW-SC20-4" in capsys.readouterr().out
    assert main(["plan", shape, "--cable-diameter", "0.008", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "takes a 8 mm cable" in err
    assert not (tmp_path / "x").exists()


@pytest.mark.slow
def test_the_routing_cell_builds_the_recorded_clip(tmp_path):
    path = tmp_path / "named.json"
    assert main(["plan", "assets/shapes/route_demo.csv", "--gripper", "0.13", "--out",
                 str(path), "--clip", "CW-SC20-4"]) == 0
    scene, _ = build_route_scene(Layout.load(path), RouteParams())
    assert len(scene.clips) == len(Layout.load(path).fixtures) + 2  # A0 and AE too
    assert {c.params for c in scene.clips} == {ClipParams()}  # the 2 cm clip, not routing_clip


def test_the_catalogues_plain_sim_numbers_are_the_simulators_clip_fields():
    import dataclasses  # noqa: PLC0415

    from core.clips.catalogue import SimClip  # noqa: PLC0415
    from core.clips.choice import DEFAULT_CABLE_DIAMETER_M  # noqa: PLC0415
    from core.sim.cable import CableParams  # noqa: PLC0415

    assert SimClip.__struct_fields__ == tuple(f.name for f in dataclasses.fields(ClipParams))
    assert DEFAULT_CABLE_DIAMETER_M == CableParams().diameter_m


def test_reading_the_catalogue_without_the_simulator_check_keeps_the_parts(tmp_path):
    # The size mismatch is only found against the simulated clip; the plain read keeps the
    # part and builds the ClipParams only when asked.
    path = _write(tmp_path, lambda d: d["clips"][0].update(hold_depth_mm=7.0))
    plain = load_catalogue(path, check_simulated=False)
    assert plain.parts == load_catalogue(check_simulated=False).parts
    assert "params" not in vars(plain.clips[1])
    assert plain.clips[1].params == ClipParams()
    with pytest.raises(InputError, match="hold_depth_mm"):
        load_catalogue(path)
