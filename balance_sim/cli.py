"""The ``balance-sim`` command line.

Exit codes (:mod:`balance_sim.commands`): 0 success; 1 a run or check that
completed but failed its criteria (where a command says so); 2 bad input (one
paragraph on stderr, no traceback); 3 a problem without solution (e.g. a
stance with no static equilibrium).
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence
from types import ModuleType
from typing import Any, NoReturn

from balance_sim import __version__
from balance_sim.commands import EXIT_BAD_INPUT, EXIT_FAILED
from balance_sim.exceptions import BalanceSimError, InputError

#: Subcommand modules under balance_sim.commands, in the order ``--help`` lists them.
COMMANDS: tuple[str, ...] = (
    "stand",
    "replay",
    "centroidal",
    "support-area",
    "push-wall",
    "run",
    "bench",
    "sweep",
    "soak",
    "regress",
    "wipe",
    "paper",
)


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one paragraph and exit 2; no abbreviated flags."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs["allow_abbrev"] = False
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def _load(name: str) -> ModuleType:
    return importlib.import_module(f"balance_sim.commands.{name.replace('-', '_')}")


def build_parser() -> argparse.ArgumentParser:
    """Return the parser with every subcommand registered."""
    parser = _Parser(
        prog="balance-sim",
        description="Humanoid balance with pushing and sliding hand contacts, in MuJoCo.",
    )
    parser.add_argument("--version", action="version", version=f"balance-sim {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in COMMANDS:
        module = _load(name)
        p = sub.add_parser(module.NAME, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(_run=module.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI and return its exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "_run", None) is None:
        parser.print_help(sys.stderr)
        return EXIT_BAD_INPUT
    try:
        return int(args._run(args))
    except InputError as exc:
        print(f"balance-sim {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BalanceSimError as exc:
        print(f"balance-sim {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        print(f"balance-sim {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
