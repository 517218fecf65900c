"""CLI subcommands: one module per command, each with ``add_arguments(parser)`` and
``run(args, progress) -> dict`` (the JSON object of SPEC §9). Registered in
``workbench.cli.COMMANDS``; imported lazily so ``workbench geometry`` never loads viser.
"""
