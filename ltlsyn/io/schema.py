"""Small validation helpers for model data read from TOML.

Every helper takes a :class:`Where` (file and dotted key) so that an error
names exactly what is wrong and where, e.g.
``models/x.toml: key 'regions.r1.ball.radius': expected a positive number, got -1``.
Unknown keys are errors with the closest known key suggested: a misspelled key
must never be silently ignored.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from ltlsyn.exceptions import ModelError

__all__ = [
    "Where",
    "check_keys",
    "table",
    "number",
    "integer",
    "string",
    "vector",
    "matrix",
    "choice",
]


@dataclass(frozen=True)
class Where:
    """A position in a model: the file (or ``None``) and a dotted key."""

    file: str | None
    key: str = ""

    def __truediv__(self, part: str | int) -> Where:
        if isinstance(part, int):
            return Where(self.file, f"{self.key}[{part}]")
        return Where(self.file, f"{self.key}.{part}" if self.key else part)

    def __str__(self) -> str:
        parts = [self.file] if self.file else []
        if self.key:  # a quoted TOML key may hold a newline: show it escaped, on one line
            printable = self.key.isprintable()
            key = self.key if printable else self.key.encode("unicode_escape").decode()
            parts.append(f"key '{key}'")
        return ": ".join(parts) or "model"

    def error(self, message: str) -> ModelError:
        """A :class:`ModelError` located here."""
        return ModelError(f"{self}: {message}", file=self.file, key=self.key or None)


def _describe(value: Any) -> str:
    text = repr(value)
    if len(text) > 60:
        text = text[:57] + "..."
    return f"{type(value).__name__} {text}"


def check_keys(
    data: Mapping[str, Any],
    where: Where,
    *,
    required: Iterable[str] = (),
    optional: Iterable[str] = (),
) -> None:
    """Raise on a missing required key or on any key outside ``required ∪ optional``."""
    req, opt = list(required), list(optional)
    known = req + opt
    for key in data:
        if key not in known:
            close = difflib.get_close_matches(key, known, n=1, cutoff=0.6)
            hint = f"; did you mean '{close[0]}'?" if close else f"; known keys: {', '.join(known)}"
            raise (where / key).error(f"unknown key{hint}")
    for key in req:
        if key not in data:
            raise (where / key).error("missing; this key is required")


def table(value: Any, where: Where) -> Mapping[str, Any]:
    """``value`` as a TOML table."""
    if not isinstance(value, Mapping):
        raise where.error(f"expected a table (e.g. [{where.key}]), got {_describe(value)}")
    return value


def number(value: Any, where: Where, *, positive: bool = False, nonnegative: bool = False) -> float:
    """``value`` as a finite float (booleans are not numbers).

    Examples
    --------
    >>> number(2, Where("m.toml", "spec.epsilon"), positive=True)
    2.0
    >>> number(True, Where("m.toml", "spec.epsilon"))
    Traceback (most recent call last):
    ...
    ltlsyn.exceptions.ModelError: m.toml: key 'spec.epsilon': expected a number, got bool True
    """
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise where.error(f"expected a number, got {_describe(value)}")
    x = float(value)
    if not math.isfinite(x):
        raise where.error(f"expected a finite number, got {value!r}")
    if positive and x <= 0:
        raise where.error(f"expected a positive number, got {value!r}")
    if nonnegative and x < 0:
        raise where.error(f"expected a number ≥ 0, got {value!r}")
    return x


def integer(value: Any, where: Where, *, minimum: int | None = None) -> int:
    """``value`` as an int (no floats, no booleans)."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise where.error(f"expected an integer, got {_describe(value)}")
    if minimum is not None and value < minimum:
        raise where.error(f"expected an integer ≥ {minimum}, got {value}")
    return value


def string(value: Any, where: Where) -> str:
    """``value`` as a string."""
    if not isinstance(value, str):
        raise where.error(f"expected a string, got {_describe(value)}")
    return value


def choice(value: Any, where: Where, options: Iterable[str]) -> str:
    """``value`` as one of ``options`` (closest option suggested)."""
    opts = list(options)
    text = string(value, where)
    if text not in opts:
        close = difflib.get_close_matches(text, opts, n=1, cutoff=0.5)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        raise where.error(f"{text!r} is not one of {', '.join(opts)}{hint}")
    return text


def vector(value: Any, where: Where, *, length: int | None = None) -> tuple[float, ...]:
    """``value`` as a list of finite numbers (of the given length)."""
    if not isinstance(value, list | tuple):
        raise where.error(f"expected a list of numbers, got {_describe(value)}")
    if length is not None and len(value) != length:
        raise where.error(f"expected {length} numbers, got {len(value)}")
    if not value:
        raise where.error("expected a non-empty list of numbers")
    return tuple(number(v, where / i) for i, v in enumerate(value))


def matrix(
    value: Any, where: Where, *, rows: int | None = None, cols: int | None = None
) -> tuple[tuple[float, ...], ...]:
    """``value`` as a rectangular list of lists of finite numbers."""
    if not isinstance(value, list | tuple) or not value:
        raise where.error(f"expected a non-empty list of rows, got {_describe(value)}")
    if rows is not None and len(value) != rows:
        raise where.error(f"expected {rows} rows, got {len(value)}")
    out = tuple(vector(r, where / i, length=cols) for i, r in enumerate(value))
    width = len(out[0])
    for i, r in enumerate(out):
        if len(r) != width:
            raise (where / i).error(f"row has {len(r)} entries, row 0 has {width}; rows must match")
    return out
