"""One module per ``balance-sim`` subcommand.

Each module defines ``NAME`` (the subcommand), ``HELP`` (one line),
``add_arguments(parser)`` and ``run(args) -> int`` (the exit code). Raise
:class:`balance_sim.exceptions.InputError` for bad input: the CLI prints its
message and exits 2.
"""
