"""``clipwright replay``: a recorded run as a standalone HTML page and/or a Rerun file.

The recording is any ``clipwright route --record`` npz (``clipwright.recording/1`` or the
format before it), read within the recording bounds.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from core.errors import InputError

NAME = "replay"
HELP = "Write a recorded run (npz) as a standalone HTML page (--html) or a Rerun file (--rerun)."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The recording and the outputs."""
    parser.add_argument("recording", type=Path, help="the run's npz (clipwright route --record)")
    parser.add_argument("--html", type=Path, default=None,
                        help="write a page that plays the run in a browser, no server needed")
    parser.add_argument("--rerun", type=Path, default=None,
                        help="write a Rerun .rrd file (needs the extra clipwright[rerun])")
    parser.add_argument("--fps", type=float, default=10.0,
                        help="frames per second of simulated time in the page [10]")
    parser.add_argument("--arm-detail", choices=("collision", "visual"), default="collision",
                        help="arm meshes in the page: coarse (light for software WebGL) or the "
                             "full visual ones [collision]")


def run(args: argparse.Namespace) -> int:
    """Read the recording, write what was asked for."""
    if args.html is None and args.rerun is None:
        raise InputError("replay: give --html run.html and/or --rerun run.rrd")
    from core.recording.run_recording import RunRecording  # noqa: PLC0415  (heavy: run only)

    recording = RunRecording.load(args.recording)
    span = f"{len(recording)} frames, {recording.t[-1] - recording.t[0]:.1f} s"
    if args.rerun is not None:
        from core.recording.rerun_writer import write_rrd  # noqa: PLC0415

        print(f"wrote {write_rrd(recording, args.rerun)} ({span})")
    if args.html is not None:
        from workbench.replay_html import write_replay_html  # noqa: PLC0415

        path = write_replay_html(recording, args.html, fps=args.fps, detail=args.arm_detail)
        print(f"wrote {path} ({span})")
    return 0
