"""Subcommands of the ``clipwright`` command line.

Each module here exposes ``NAME``, ``HELP``, ``add_arguments(parser)`` and ``run(args) -> int``.
The front end (:mod:`workbench.cli`) registers them; a :class:`core.errors.ClipwrightError`
raised by ``run`` becomes a one-line message and exit status 2.
"""
