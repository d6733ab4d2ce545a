"""``clipwright export``: a layout or saved session -> the line engineer's drawing and tables.

Writes ``board.dxf`` (1:1, mm), ``board.pdf`` (the same drawing tiled 1:1 over A4 or A3 pages),
``bom.csv`` and ``fixtures.csv`` into ``--out-dir`` (see :mod:`core.export`). Only argparse-level
modules are imported at top level (see :mod:`core.cli`); the export loads inside :func:`run`.
"""

from __future__ import annotations

import argparse
from pathlib import Path

NAME = "export"
HELP = "Export a layout (or saved session) as a 1:1 DXF and tiled PDF, a BOM and a fixture table."

PAPERS: tuple[str, ...] = ("A4", "A3")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The input document, the output folder, the paper and the drawing's name."""
    parser.add_argument("layout", type=Path,
                        help="layout JSON (clipwright.layout/1) or saved session JSON")
    parser.add_argument("--out-dir", type=Path, required=True,
                        help="folder for board.dxf, board.pdf, bom.csv and fixtures.csv")
    parser.add_argument("--paper", choices=PAPERS, default=PAPERS[0],
                        help=f"paper the PDF is tiled over at 1:1 [{PAPERS[0]}]")
    parser.add_argument("--session-name",
                        help="name in the title block [the session's or file's name]")


def run(args: argparse.Namespace) -> int:
    """Read and check the document, build every file, then write them."""
    import dataclasses  # noqa: PLC0415  (heavy modules load only to run)

    from core.export.document import read_export_source  # noqa: PLC0415
    from core.export.job import build_job  # noqa: PLC0415
    from core.export.writer import write_export  # noqa: PLC0415

    source = read_export_source(args.layout)
    if args.session_name:
        source = dataclasses.replace(source, name=args.session_name)
    job = build_job(source)
    files = write_export(job, args.out_dir, args.paper)
    fixtures = sum(not p.is_holder for p in job.placements)
    print(f"{args.layout}: {fixtures} clips + {len(job.placements) - fixtures} holders, cut "
          f"length {job.cut_length_m * 1e3:.0f} mm; board.pdf is {files.grid.count} "
          f"{args.paper} tiles ({files.grid.rows} x {files.grid.columns}) + a cover; wrote "
          f"{', '.join(p.name for p in files[:4])} to {args.out_dir}")
    return 0
