"""The regression suite's report: regress.json and regress.md."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from balance_sim.outputs import json_ready
from balance_sim.regress.cases import Outcome
from balance_sim.regress.compare import Row, fmt


@dataclass
class Report:
    """The suite's result.

    Attributes:
        rows: The table.
        outcomes: Each case's outcome.
        jobs: Worker processes used.
        wall_s: Wall-clock time of the whole suite, s.
        updated: Whether the baselines file was rewritten.
    """

    rows: list[Row]
    outcomes: list[Outcome]
    jobs: int
    wall_s: float
    updated: bool = False

    @property
    def failures(self) -> list[Row]:
        """The rows that fail."""
        return [r for r in self.rows if not r.passed]

    @property
    def passed(self) -> bool:
        """Whether every row passes."""
        return not self.failures

    def to_json(self) -> dict[str, Any]:
        """Return regress.json's content."""
        return {
            "passed": self.passed,
            "failures": len(self.failures),
            "cases": len(self.outcomes),
            "jobs": self.jobs,
            "wall_s": self.wall_s,
            "cpu_s": sum(o.cpu_s for o in self.outcomes),
            "updated_baselines": self.updated,
            "rows": [json_ready(r.__dict__) for r in self.rows],
            "outcomes": {
                o.case: {
                    "wall_s": o.wall_s,
                    "cpu_s": o.cpu_s,
                    "error": o.error,
                    "metrics": o.metrics,
                }
                for o in self.outcomes
            },
        }

    def to_markdown(self) -> str:
        """Return regress.md: the verdict, the failures, then the whole table."""
        verdict = "PASS" if self.passed else f"FAIL ({len(self.failures)} rows)"
        lines = [
            "# Regression suite",
            "",
            f"{verdict}: {len(self.outcomes)} cases on {self.jobs} jobs in {self.wall_s:.1f} s.",
            "",
        ]
        if self.failures:
            lines += ["## Regressions", ""]
            lines += [f"- `{r.case}` {r.metric}: {r.note}" for r in self.failures]
            lines.append("")
        lines += [
            "## Table",
            "",
            "| case | metric | baseline | value | tolerance | result |",
            "|---|---|---:|---:|---:|---|",
        ]
        for r in self.rows:
            result = "pass" if r.passed else f"**FAIL** {r.note}"
            exact = r.metric in ("status", "success")
            tol = fmt(r.tolerance) if r.tolerance is not None else ("exact" if exact else "-")
            if r.metric == "state_sha256":
                tol, result = "info", r.note
            lines.append(
                f"| {r.case} | {r.metric} | {fmt(r.baseline)} | {fmt(r.value)} | {tol} | {result} |"
            )
        return "\n".join(lines) + "\n"
