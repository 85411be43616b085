"""One module per ``balance-sim`` subcommand.

Each module defines ``NAME`` (the subcommand), ``HELP`` (one line),
``add_arguments(parser)`` and ``run(args) -> int`` (the exit code). Raise
:class:`balance_sim.exceptions.InputError` for bad input: the CLI prints its
message and exits :data:`EXIT_BAD_INPUT`.
"""

#: Exit codes of every command: success.
EXIT_OK = 0
#: A run or check that completed but failed its criteria (where a command says so).
EXIT_FAILED = 1
#: Bad input: one paragraph on stderr, no traceback.
EXIT_BAD_INPUT = 2
#: A problem without solution (e.g. a stance with no static equilibrium).
EXIT_INFEASIBLE = 3
