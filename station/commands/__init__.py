"""CLI subcommands, one module each, found automatically by ``station.cli``.

A command module defines ``NAME`` (the subcommand), ``HELP`` (one line), ``add_arguments(parser)``
and ``run(args) -> int`` (the exit code). Adding a command is adding a file here.
"""
