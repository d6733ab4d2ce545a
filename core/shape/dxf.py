"""Read a desired shape from a DXF drawing: the open polyline or spline of the cable's layer.

The path is the first open ``LWPOLYLINE``, ``POLYLINE`` or ``SPLINE`` in the model space on the
chosen layer: the one named by ``layer``; else ``CABLE`` when the drawing has an open curve on
it; else the first open curve on any layer. Closed outlines (a closed flag, or ends within
:data:`CLOSED_TOLERANCE_M` of each other) are never taken: they are boards and parts, not
cables. Bulges (arcs) and splines are flattened to within :data:`FLATTEN_TOLERANCE_M`.

Coordinates are in the drawing's units, ``$INSUNITS``, converted to metres; a drawing without
units (``$INSUNITS`` 0) is read at ``scale`` metres per drawing unit (the command's
``--scale``, 1 mm by default). x and y are taken as drawn (y up, as on the board); z is
dropped.
"""

from __future__ import annotations

import io

import numpy as np

from core.errors import ShapeError

#: Layer the cable's path is looked for on first.
CABLE_LAYER = "CABLE"
#: Entity types that can carry the path.
PATH_TYPES: tuple[str, ...] = ("LWPOLYLINE", "POLYLINE", "SPLINE")
#: Largest distance between a flattened arc or spline and the drawn curve, in [m].
FLATTEN_TOLERANCE_M = 1e-5
#: Ends closer than this make a curve closed, in [m].
CLOSED_TOLERANCE_M = 1e-6
_METERS = 6  # ezdxf InsertUnits.Meters


def load_dxf(data: bytes, source: str, scale: float, layer: str | None = None) -> np.ndarray:
    """Parse the cable's path from the bytes of a DXF file.

    Args:
        data: The file's content (ASCII or binary DXF).
        source: The file's name, for the messages.
        scale: Metres per drawing unit for a drawing without ``$INSUNITS``.
        layer: Layer of the path; None for ``CABLE`` when it has one, else the first open curve.

    Returns:
        The path's points in [m], x right and y up as drawn.  # (N, 2)

    Raises:
        ShapeError: The file is not DXF, names unknown units, or has no open curve on the
            layer (the message lists the layers that have one).
    """
    # ezdxf takes 0.6 s to import; every shape load imports this module's loader.
    from ezdxf import recover, units  # noqa: PLC0415
    from ezdxf.lldxf.const import DXFError  # noqa: PLC0415

    try:
        doc, _ = recover.read(io.BytesIO(data))
    except (DXFError, ValueError, UnicodeDecodeError) as exc:
        raise ShapeError(f"{source}: not a readable DXF file ({exc})") from None
    code = int(doc.header.get("$INSUNITS", 0))
    if code == 0:
        metres_per_unit = scale
    else:
        try:
            metres_per_unit = units.conversion_factor(code, _METERS)
        except (KeyError, ValueError, IndexError):
            raise ShapeError(f"{source}: unknown drawing units $INSUNITS={code}") from None
    entity = _path_entity(doc, source, layer, metres_per_unit)
    return _flatten(entity, metres_per_unit)[:, :2] * metres_per_unit


def _path_entity(doc, source: str, layer: str | None, metres_per_unit: float):
    """The path's entity: see the module docstring for the choice."""
    candidates = [e for e in doc.modelspace() if e.dxftype() in PATH_TYPES
                  and not _is_closed(e, metres_per_unit)]
    if layer is not None:
        on_layer = [e for e in candidates if e.dxf.layer.upper() == layer.upper()]
        if not on_layer:
            raise ShapeError(f"{source}: no open LWPOLYLINE, POLYLINE or SPLINE on layer "
                             f"{layer!r}; {_offer(candidates)}")
        return on_layer[0]
    on_cable = [e for e in candidates if e.dxf.layer.upper() == CABLE_LAYER]
    if on_cable:
        return on_cable[0]
    if not candidates:
        raise ShapeError(f"{source}: no open LWPOLYLINE, POLYLINE or SPLINE in the model space "
                         f"(closed outlines are never the path)")
    return candidates[0]


def _offer(candidates: list) -> str:
    layers = sorted({e.dxf.layer for e in candidates})
    return ("layers with an open curve: " + ", ".join(layers)) if layers else (
        "the drawing has no open curve at all (closed outlines are never the path)")


def _is_closed(entity, metres_per_unit: float) -> bool:
    kind = entity.dxftype()
    if kind == "LWPOLYLINE":
        flagged = entity.closed
    elif kind == "POLYLINE":
        if entity.is_polygon_mesh or entity.is_poly_face_mesh:
            return True  # surfaces, never a path
        flagged = entity.is_closed
    else:
        flagged = entity.closed
    if flagged:
        return True
    points = _flatten(entity, metres_per_unit)
    if len(points) < 2:
        return True  # a degenerate entity cannot be the path either
    gap_m = float(np.linalg.norm(points[-1] - points[0])) * metres_per_unit
    return gap_m < CLOSED_TOLERANCE_M


def _flatten(entity, metres_per_unit: float) -> np.ndarray:
    """The entity's vertices in world coordinates, arcs and splines flattened, (N, 3)."""
    from ezdxf import path  # noqa: PLC0415  (see load_dxf)

    distance = FLATTEN_TOLERANCE_M / metres_per_unit
    try:
        drawn = path.make_path(entity)
    except (TypeError, ValueError) as exc:
        raise ShapeError(f"{entity.dxftype()} on layer {entity.dxf.layer!r} cannot be read "
                         f"({exc})") from None
    return np.array([tuple(v) for v in drawn.flattening(distance)], dtype=float).reshape(-1, 3)
