"""``clipwright serve``: the browser workbench."""

from __future__ import annotations

import argparse
import sys

from core.errors import ParameterError

NAME = "serve"
HELP = "Open the browser workbench: draw a shape, plan fixtures, run and replay, save sessions."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``clipwright serve``."""
    parser.add_argument("--host", default="127.0.0.1", help="interface to bind (default: loopback)")
    parser.add_argument("--port", type=int, default=8080, help="port to ask for (a busy one moves)")
    parser.add_argument("--session", default=None, help="session JSON file to start with")
    parser.add_argument("--sessions-dir", default="sessions", help="folder of saved sessions")
    parser.add_argument(
        "--replay", default=None, help="recording npz to replay (clipwright route --record)"
    )


def run(args: argparse.Namespace) -> int:
    """Check the options and the session, start the server, print where to open it, serve."""
    if not 0 <= args.port <= 65535:
        raise ParameterError(f"--port must be in [0, 65535], got {args.port}")
    if args.session is not None:
        # The check `clipwright session check` makes: a bad session exits 2 before any server.
        from workbench.session_store import load_session_file  # noqa: PLC0415

        load_session_file(args.session)
    from workbench.app import Workbench  # noqa: PLC0415 (viser loads only for this command)
    from workbench.security import is_loopback  # noqa: PLC0415

    if not is_loopback(args.host):
        print(
            f"clipwright serve: warning: --host {args.host} is reachable from other machines; "
            "anyone with the URL below (its token) can drive the workbench and write sessions, "
            "and plain HTTP is not encrypted",
            file=sys.stderr,
            flush=True,
        )
    bench = Workbench(
        host=args.host,
        port=args.port,
        sessions_dir=args.sessions_dir,
        session=args.session,
        replay=args.replay,
    )
    print(f"Clipwright workbench: open {bench.url} in a browser (Ctrl+C stops it)", flush=True)
    try:
        bench.serve_forever()
    finally:
        bench.stop()
    return 0
