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
        message: What is wrong, without the file and the field.
    """

    def __init__(self, message: str, *, field: str | None = None, source: str | None = None):
        self.message = message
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


class SolverError(BalanceSimError):
    """A QP solver failed, or its answer does not pass its own check.

    A backend's own exceptions are re-raised as this one, so callers never
    see a solver's error types. The payload is kept for a post-mortem.

    Attributes:
        problem: The problem being solved, when there is one.
        result: The result the failure was found in, when there is one.
    """

    def __init__(self, message: str, problem: object = None, result: object = None):
        self.problem = problem
        self.result = result
        super().__init__(message)


class InfeasibleError(SolverError):
    """The problem has no solution (e.g. a stance without static equilibrium).

    Raised by a result's ``check()`` when an LP has shown that the
    constraints have no solution at all; ``problem`` and ``result`` as for
    :class:`SolverError`.
    """
