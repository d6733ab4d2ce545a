"""Entry point of the ``clipwright`` console script: the core subcommands plus ``serve``."""

from __future__ import annotations

import sys
from collections.abc import Sequence

from core import cli


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``clipwright`` with ``argv`` (default: the process arguments)."""
    from workbench import serve_command  # noqa: PLC0415  (keeps `clipwright plan` free of viser)

    return cli.main(argv, extra=(serve_command,))


if __name__ == "__main__":
    sys.exit(main())
