"""The ``clipwright`` argument parser and dispatcher for the core subcommands.

Rules for command modules (``core/commands/<name>.py``, or any module named in ``extra``):

- A command module defines ``NAME`` and ``HELP`` as plain string literals, ``add_arguments(parser)``
  and ``run(args) -> int``. ``NAME`` is the module's name with ``_`` written ``-``.
- **A command module imports only argparse-level things at top level** (argparse, pathlib,
  core.errors, core.validate, core.planning.params). Heavy modules (the planner, matplotlib,
  MuJoCo, viser, the simulator) are imported inside ``run()``.
- Adding a command is one line: its module path in :data:`CORE_COMMANDS` (or in the ``extra``
  list of :mod:`workbench.cli` for UI commands).

``NAME`` and ``HELP`` are read from the module's source without importing it, and only the chosen
command's module is imported, so ``clipwright --help`` stays fast whatever one command imports.
A :class:`core.errors.ClipwrightError` raised by ``run`` becomes one line and exit status 2.
"""

from __future__ import annotations

import argparse
import ast
import importlib
import importlib.util
import sys
from collections.abc import Sequence
from pathlib import Path
from types import ModuleType

from core.errors import ClipwrightError

#: Subcommand modules, in the order ``clipwright --help`` lists them.
CORE_COMMANDS: tuple[str, ...] = (
    "core.commands.plan",
    "core.commands.calibrate",
    "core.commands.clip_test",
    "core.commands.route",
    "core.commands.export_cell",
    "core.commands.export",
)


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line and exit status 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message}\n")


def command_info(command: str | ModuleType) -> tuple[str, str]:
    """``(NAME, HELP)`` of a command module, read from its source without importing it."""
    if isinstance(command, ModuleType):
        return command.NAME, command.HELP
    spec = importlib.util.find_spec(command)
    if spec is None or spec.origin is None:
        raise ImportError(f"no command module {command!r}")
    values: dict[str, str] = {}
    for node in ast.parse(Path(spec.origin).read_text(encoding="utf-8")).body:
        if isinstance(node, ast.Assign) and len(node.targets) == 1:
            target = node.targets[0]
            if isinstance(target, ast.Name) and target.id in ("NAME", "HELP"):
                values[target.id] = ast.literal_eval(node.value)
    if set(values) != {"NAME", "HELP"}:
        raise ImportError(f"command module {command!r} must define NAME and HELP as literals")
    return values["NAME"], values["HELP"]


def build_parser(
    extra: Sequence[str | ModuleType] = (), argv: Sequence[str] | None = None
) -> argparse.ArgumentParser:
    """The parser with the core subcommands plus ``extra`` command modules (paths or modules).

    Only the command named by ``argv[0]`` is imported and given its arguments; with
    ``argv=None`` every command is (for tools that inspect the whole parser).
    """
    parser = _Parser(prog="clipwright", description="Plan and simulate cable routing into clips.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    chosen = argv[0] if argv else None
    for command in (*CORE_COMMANDS, *extra):
        name, help_text = command_info(command)
        cmd = sub.add_parser(name, help=help_text, description=help_text)
        if argv is None or name == chosen:
            module = (command if isinstance(command, ModuleType)
                      else importlib.import_module(command))
            module.add_arguments(cmd)
            cmd.set_defaults(_run=module.run)
    return parser


def main(argv: Sequence[str] | None = None, extra: Sequence[str | ModuleType] = ()) -> int:
    """Parse ``argv`` and run the chosen subcommand; returns the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser(extra, argv).parse_args(argv)
    try:
        return int(args._run(args) or 0)
    except ClipwrightError as exc:
        print(f"clipwright {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"clipwright {args.command}: interrupted", file=sys.stderr)
        return 130
