"""The ``clipwright`` argument parser and dispatcher for the core subcommands."""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence
from types import ModuleType

from core.errors import ClipwrightError

# Subcommand modules under core.commands, in the order `clipwright --help` lists them.
CORE_COMMANDS: tuple[str, ...] = ("plan", "calibrate", "clip_test", "route")


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line and exit status 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser(extra: Sequence[ModuleType] = ()) -> argparse.ArgumentParser:
    """Build the parser with the core subcommands plus ``extra`` command modules."""
    parser = _Parser(prog="clipwright", description="Plan and simulate cable routing into clips.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    modules = [importlib.import_module(f"core.commands.{name}") for name in CORE_COMMANDS]
    for module in [*modules, *extra]:
        cmd = sub.add_parser(module.NAME, help=module.HELP, description=module.HELP)
        module.add_arguments(cmd)
        cmd.set_defaults(_run=module.run)
    return parser


def main(argv: Sequence[str] | None = None, extra: Sequence[ModuleType] = ()) -> int:
    """Parse ``argv`` and run the chosen subcommand; returns the exit status."""
    args = build_parser(extra).parse_args(argv)
    try:
        return int(args._run(args) or 0)
    except ClipwrightError as exc:
        print(f"clipwright {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"clipwright {args.command}: interrupted", file=sys.stderr)
        return 130
