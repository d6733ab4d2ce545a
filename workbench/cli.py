"""Entry point of the ``clipwright`` console script: the core subcommands plus the UI ones.

Commands are named by module path and imported only when chosen (see :mod:`core.cli` for the
rules a command module follows); adding a UI command is one line in :data:`WORKBENCH_COMMANDS`.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

from core import cli

#: Command modules of the workbench, after the core ones in ``clipwright --help``.
WORKBENCH_COMMANDS: tuple[str, ...] = (
    "workbench.serve_command", "workbench.replay_command", "workbench.session_command"
)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``clipwright`` with ``argv`` (default: the process arguments)."""
    return cli.main(argv, extra=WORKBENCH_COMMANDS)


if __name__ == "__main__":
    sys.exit(main())
