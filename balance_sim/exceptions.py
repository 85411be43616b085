"""Exceptions of balance-sim.

Every error that a user can cause (a bad scenario or stance file, a bad flag,
an unknown frame name) is a :class:`BalanceSimError` whose message is one
paragraph naming the file or field and the allowed values. The CLI prints that
message and exits with status 2, without a traceback. Controller faults that
happen during a run (an infeasible QP, a NaN reading, a fall) are not
exceptions that escape the run: they end up in the run's status.
"""

from __future__ import annotations

from collections.abc import Iterable


class BalanceSimError(Exception):
    """Base class of the errors raised by balance-sim."""


class InputError(BalanceSimError):
    """Bad input: a file, a field or a command-line argument.

    Attributes:
        field: Dotted name of the offending field ("contact[0].normal"), or the
            flag ("--duration"), when known.
        source: File the field comes from, when there is one.
    """

    def __init__(self, message: str, *, field: str | None = None, source: str | None = None):
        self.field = field
        self.source = source
        where = ""
        if source is not None and field is not None:
            where = f"{source}: field '{field}': "
        elif source is not None:
            where = f"{source}: "
        elif field is not None:
            where = f"'{field}': "
        super().__init__(where + message)


class ModelError(BalanceSimError):
    """The robot model lacks a name that the code needs (site, body, sensor)."""

    def __init__(self, kind: str, name: str, available: Iterable[str]):
        self.kind = kind
        self.name = name
        self.available = sorted(available)
        super().__init__(
            f"{kind} '{name}' does not exist in the model; available: " + ", ".join(self.available)
        )


class AssumptionError(InputError):
    """A method was asked for outside the assumptions it is valid under.

    For instance the paper's CoM support area needs every fixed contact to be a
    flat foot on one common floor height.
    """


class InfeasibleError(BalanceSimError):
    """A problem has no solution (e.g. a stance without static equilibrium).

    Attributes:
        payload: Whatever the raiser had at hand for a post-mortem (a problem,
            a solver result).
    """

    def __init__(self, message: str, payload: object = None):
        self.payload = payload
        super().__init__(message)
