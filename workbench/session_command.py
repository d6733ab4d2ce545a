"""``clipwright session check FILE``: validate a saved session and its recording, in one line.

The check is the server's own load (:func:`workbench.session_store.load_session_file`): the
same typed schema, the same bounds, the same refusal of links out of the file's folder and of
anything but regular files. It prints one line and exits 0 when the session loads, or prints
the reason and exits 2.
"""

from __future__ import annotations

import argparse

NAME = "session"
HELP = "Work with saved workbench sessions: `session check FILE` validates one."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``clipwright session``."""
    actions = parser.add_subparsers(dest="action", required=True)
    check = actions.add_parser(
        "check",
        help="validate a session document and its recording (exit 0 valid, 2 invalid)",
        description="Validate a session document and its recording; one line, exit 0 or 2.",
    )
    check.add_argument("file", metavar="FILE", help="the session JSON (NAME.json)")


def run(args: argparse.Namespace) -> int:
    """Check ``args.file``; a ClipwrightError becomes the CLI's one line and exit status 2."""
    from workbench.session_store import load_session_file  # noqa: PLC0415 (heavy imports)

    session = load_session_file(args.file)
    print(f"{args.file}: valid session: {describe(session)}")
    return 0


def describe(session: object) -> str:
    """A one-line summary of a loaded session."""
    parts = [f"{len(session.shape)} control points"]
    if session.layout is not None:
        parts.append(f"a layout of {len(session.layout.fixtures)} fixtures")
    if session.recording is not None:
        partial = " (partial run)" if session.partial_run else ""
        parts.append(f"a recording of {len(session.recording)} frames{partial}")
    return ", ".join(parts)
