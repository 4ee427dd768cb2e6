"""What :func:`~ltlsyn.certificate.certify` finds: checks passed per kind, and failures.

Examples
--------
>>> tally = Tally()
>>> tally.check(False, CheckKind.EXIT, "cell 3, vertex 1", "n . xdot > 0", -0.5)
False
>>> print(tally.report(0.0).first_failure)
exit: cell 3, vertex 1: n . xdot > 0 fails by -0.5
"""

from __future__ import annotations

import enum
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

__all__ = ["CheckKind", "Finding", "CertificateReport", "Tally"]


class CheckKind(enum.StrEnum):
    """What a check is about (see the module docstring)."""

    ROUTE = "route"
    EXIT = "exit"
    INVARIANCE = "invariance"
    INPUT = "input"
    TIME_BOUND = "time_bound"
    LABEL = "label"
    WORKSPACE = "workspace"
    RUN = "run"
    LOG_NORM = "log_norm"
    TRIGGER = "trigger"


@dataclass(frozen=True, kw_only=True)
class Finding:
    """One failed check: what, where, which condition, and by how much."""

    kind: CheckKind
    where: str
    condition: str
    by: float

    def __str__(self) -> str:
        return f"{self.kind.value}: {self.where}: {self.condition} fails by {self.by:.3g}"


@dataclass(frozen=True, kw_only=True)
class CertificateReport:
    """The outcome of :func:`certify`: checks passed per kind, the failures, the time."""

    passed: Mapping[CheckKind, int]
    failures: tuple[Finding, ...]
    seconds: float

    @property
    def ok(self) -> bool:
        """Whether every check holds."""
        return not self.failures

    @property
    def first_failure(self) -> Finding | None:
        """The first failed check, if any."""
        return self.failures[0] if self.failures else None

    def summary(self) -> str:
        """A few lines for the command line."""
        counts = ", ".join(f"{n} {k.value}" for k, n in self.passed.items() if n)
        if self.ok:
            return f"certificate holds: {counts} checks passed in {self.seconds:.2f} s"
        return (
            f"certificate FAILS: {len(self.failures)} failed check(s), first: "
            f"{self.failures[0]}\n({counts} checks passed)"
        )


@dataclass
class Tally:
    """Counts passed checks per kind and keeps the failures."""

    passed: dict[CheckKind, int] = field(default_factory=lambda: dict.fromkeys(CheckKind, 0))
    failures: list[Finding] = field(default_factory=list)

    def check(self, ok: bool, kind: CheckKind, where: str, condition: str, by: Any = 0.0) -> bool:
        """Count a passed check, or keep the failure; returns ``ok``."""
        if ok:
            self.passed[kind] += 1
        else:
            self.failures.append(Finding(kind=kind, where=where, condition=condition, by=float(by)))
        return ok

    def report(self, seconds: float) -> CertificateReport:
        """The report of the checks made so far."""
        return CertificateReport(passed=self.passed, failures=tuple(self.failures), seconds=seconds)
