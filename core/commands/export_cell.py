"""``clipwright export-cell``: the simulated routing cell of a layout as plain MJCF with its meshes.

The cell is the one ``clipwright route`` simulates for the layout (the planned fixtures, the
assistive fixtures, both Pandas, the cable laid out at its start), written by MuJoCo's own
``MjSpec.to_xml``. Values the cell sets on the compiled model after building it (the cable's
twist damping) are carried back into the spec with ``MjSpec.copy_back``. Every mesh is copied
into ``<stem>_meshes/`` beside the XML and named relative to it (the compiler's ``meshdir``), so
the folder can be moved or sent as a whole and opens in ``python -m mujoco.viewer`` or any
MJCF reader.
"""

from __future__ import annotations

import argparse
from pathlib import Path

NAME = "export-cell"
HELP = "Write the simulated routing cell of a layout (or session) as MJCF, meshes beside it."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The layout and the output file."""
    parser.add_argument("layout", type=Path,
                        help="clipwright.layout/1 JSON (or a saved session holding a layout)")
    parser.add_argument("--mjcf", type=Path, required=True,
                        help="the MJCF file to write; meshes go to <stem>_meshes/ beside it")


def run(args: argparse.Namespace) -> int:
    """Build the route cell for the layout and write it."""
    from core.export.document import read_export_source  # noqa: PLC0415  (heavy: run only)

    source = read_export_source(args.layout)
    xml_path, meshes = export_cell(source.layout, args.mjcf, clip=source.session_clip)
    print(f"wrote {xml_path} and {meshes} meshes in {mesh_dir(xml_path)}")
    return 0


def mesh_dir(xml_path: Path) -> Path:
    """The folder beside ``xml_path`` that holds its meshes."""
    return xml_path.with_name(f"{xml_path.stem}_meshes")


def export_cell(layout: object, xml_path: Path, clip: object | None = None) -> tuple[Path, int]:
    """Write the routing cell of ``layout`` to ``xml_path``; returns the path and mesh count.

    Args:
        layout: The planned :class:`core.planning.layout.Layout`.
        xml_path: Where the MJCF goes.
        clip: The :class:`core.sim.clip.ClipParams` of the fixtures; None: the routing clip.

    Raises:
        SceneError: The layout does not fit the cell (overhang, reach, overlap).
    """
    import dataclasses  # noqa: PLC0415

    from core.atomic import write_atomic  # noqa: PLC0415
    from core.tasks.route_params import RouteParams  # noqa: PLC0415
    from core.tasks.route_scene import build_route_scene  # noqa: PLC0415

    params = RouteParams() if clip is None else dataclasses.replace(RouteParams(), clip=clip)
    with _captured_specs() as specs:
        scene, _cable = build_route_scene(layout, params)
    spec = specs[-1]  # the cell's own spec is the last one compiled
    spec.copy_back(scene.model)
    count = _bundle_meshes(spec, mesh_dir(xml_path))
    write_atomic(xml_path, _relative_meshes(spec.to_xml(), mesh_dir(xml_path)))
    return xml_path, count


class _captured_specs:  # noqa: N801  (used as a context manager, like contextlib's)
    """Collect every ``MjSpec`` compiled inside the block.

    The scene builder returns the compiled model only; its spec, which ``to_xml`` needs, is
    the one it compiled last.
    """

    def __enter__(self) -> list:
        import mujoco  # noqa: PLC0415

        self._original = mujoco.MjSpec.compile
        specs: list = []
        original = self._original

        def compile_and_keep(spec, *args, **kwargs):  # noqa: ANN001, ANN002, ANN003, ANN202
            specs.append(spec)
            return original(spec, *args, **kwargs)

        mujoco.MjSpec.compile = compile_and_keep
        return specs

    def __exit__(self, *exc: object) -> None:
        import mujoco  # noqa: PLC0415

        mujoco.MjSpec.compile = self._original


def _bundle_meshes(spec: object, folder: Path) -> int:
    """Copy each mesh file of ``spec`` into ``folder`` and point the spec at the copies."""
    import shutil  # noqa: PLC0415

    folder.mkdir(parents=True, exist_ok=True)
    base = Path(spec.modelfiledir or ".") / (spec.meshdir or "")
    copied: dict[Path, str] = {}
    for mesh in spec.meshes:
        if not mesh.file:
            continue
        source = Path(mesh.file)
        source = source if source.is_absolute() else base / source
        if source not in copied:
            name = f"{source.parent.name}_{source.name}"
            while name in copied.values():
                name = f"_{name}"
            shutil.copyfile(source, folder / name)
            copied[source] = name
        mesh.file = str(folder.resolve() / copied[source])
    return len(copied)


def _relative_meshes(xml: str, folder: Path) -> str:
    """``xml`` with every mesh file named relative to the XML through ``meshdir``."""
    import xml.etree.ElementTree as ET  # noqa: N817, PLC0415

    root = ET.fromstring(xml)
    compiler = root.find("compiler")
    if compiler is None:
        compiler = ET.Element("compiler")
        root.insert(0, compiler)
    compiler.set("meshdir", folder.name)
    for mesh in root.iter("mesh"):
        if mesh.get("file"):
            mesh.set("file", Path(mesh.get("file")).name)
    return ET.tostring(root, encoding="unicode")
