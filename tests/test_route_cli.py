"""``clipwright route`` plans its layout exactly as ``clipwright plan`` does with the same flags."""

import argparse
import dataclasses

import numpy as np
import pytest

from core.commands import route
from core.errors import InputError, ParameterError
from core.tasks.route_params import RouteFeatures

# A 200 mm wide page whose viewBox is in px (as Inkscape writes it): 1 user unit = 0.2 mm.
SVG = """<svg xmlns="http://www.w3.org/2000/svg" width="200mm" height="100mm"
 viewBox="0 0 1000 500"><path d="M 100 400 C 300 100 600 100 900 400"/></svg>"""


def _args(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    route.add_arguments(parser)
    return parser.parse_args(list(argv))


def _extent_m(layout) -> float:
    points = np.asarray(layout.points)
    return float(np.ptp(points[:, 0]))


def test_route_reads_svg_units_and_the_explicit_scale_override(tmp_path):
    shape = tmp_path / "page.svg"
    shape.write_text(SVG)
    by_units = route.layout_from_args(_args(str(shape)))
    assert _extent_m(by_units) == pytest.approx(0.8 * 0.2, rel=0.02)  # 800 px of 1000 = 160 mm
    overridden = route.layout_from_args(_args(str(shape), "--scale", "0.0005"))
    assert _extent_m(overridden) == pytest.approx(800 * 0.0005, rel=0.02)


def test_route_records_the_named_clip_part_in_every_fixture(tmp_path):
    shape = tmp_path / "page.svg"
    shape.write_text(SVG)
    layout = route.layout_from_args(_args(str(shape), "--scale", "0.001", "--clip", "CW-SC20-4"))
    assert layout.fixtures
    assert {f.clip for f in layout.fixtures} == {"CW-SC20-4"}


def test_route_refuses_an_unknown_clip_part(tmp_path):
    shape = tmp_path / "page.svg"
    shape.write_text(SVG)
    with pytest.raises(InputError):
        route.layout_from_args(_args(str(shape), "--clip", "NO-SUCH-PART"))


def test_route_help_states_the_gripper_default_route_plans_with(capsys):
    parser = argparse.ArgumentParser()
    route.add_arguments(parser)
    assert parser.parse_args(["x.csv"]).gripper == route.ROUTE_GRIPPER_M
    assert f"[{route.ROUTE_GRIPPER_M};" in " ".join(parser.format_help().split())


@pytest.mark.parametrize(("argv", "on", "off"), [
    ((), {"handover", "kinematic_carry"}, {"slack_take_up"}),
    (("--with", "slack_take_up"), {"slack_take_up", "handover"}, set()),
    (("--without", "handover", "--without", "relax"), {"seat_look"}, {"handover", "relax"}),
    (("--paper", "--with", "seat_look"), {"seat_look"}, {"handover", "slack_take_up"}),
])
def test_feature_flags_turn_additions_on_and_off(argv, on, off):
    features = route.route_params_from_args(_args("shape.csv", *argv)).features
    enabled = set(features.enabled())
    assert on <= enabled and not off & enabled


def test_an_unknown_feature_is_refused_with_the_valid_names():
    with pytest.raises(ParameterError, match="valid: .*kinematic_carry"):
        RouteFeatures().with_("stretchier")


@pytest.mark.parametrize(("argv", "span_model"), [
    ((), "beam"), (("--without", "beam_spans"), "chord"),
    (("--paper", "--with", "beam_spans"), "beam"), (("--paper",), "chord")])
def test_route_plans_on_the_span_model_its_switch_picks(tmp_path, argv, span_model):
    shape = tmp_path / "page.svg"
    shape.write_text(SVG)
    layout = route.layout_from_args(_args(str(shape), "--scale", "0.001", *argv))
    assert layout.params.span_model == span_model
    assert not hasattr(_args("x.csv"), "span_model")  # the switch, not a flag, picks it


def test_a_run_reports_beam_spans_only_for_a_layout_planned_on_it():
    from route_layouts import one_fixture_layout  # noqa: PLC0415  (tests/ is on sys.path)

    from core.tasks.route_params import RouteParams  # noqa: PLC0415  (imports the cell)
    from core.tasks.routing import Router  # noqa: PLC0415

    chord = one_fixture_layout()
    beam = dataclasses.replace(chord, params=chord.params.replace(span_model="beam"))
    params = RouteParams(use_perception=False)
    assert "beam_spans" in params.features.enabled()
    assert "beam_spans" not in Router(chord, params, record=False)._applied_features()
    assert "beam_spans" in Router(beam, params, record=False)._applied_features()


def test_the_with_flags_help_names_exactly_the_switches_off_by_default():
    parser = argparse.ArgumentParser()
    route.add_arguments(parser)
    action = next(a for a in parser._actions if a.dest == "with_")
    listed = action.help.split("off by default: ")[1].rstrip(")").split(", ")
    defaults = RouteFeatures()
    assert set(listed) == {n for n in RouteFeatures.names() if not getattr(defaults, n)}
    assert "count_search" not in listed and "slack_take_up" in listed
