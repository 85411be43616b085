"""Loading and validating the files a user writes (scenarios, stances).

Files are TOML, validated with pydantic models whose fields carry their
bounds. Every problem becomes one :class:`~balance_sim.exceptions.InputError`
paragraph that names the file, the field (``contact[1].normal``) and what is
allowed, so that the CLI can print it and exit 2 without a traceback.
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any, TypeVar

import pydantic

from balance_sim.exceptions import InputError

M = TypeVar("M", bound=pydantic.BaseModel)


def load_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file.

    Raises:
        InputError: if the file is missing, unreadable or not valid TOML.
    """
    p = Path(path)
    if not p.is_file():
        raise InputError(f"no such file: '{p}' (expected a TOML file)")
    try:
        with p.open("rb") as f:
            return tomllib.load(f)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{p}: not valid TOML: {exc}") from None
    except OSError as exc:
        raise InputError(f"{p}: cannot be read: {exc.strerror}") from None


def field_path(loc: tuple[int | str, ...]) -> str:
    """Return a dotted field name with list indices: ('contact', 1, 'x') -> contact[1].x."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += f".{part}" if out else str(part)
    return out or "(top level)"


def _describe(error: Any) -> str:
    kind = error["type"]
    msg = str(error["msg"])
    if kind == "extra_forbidden":
        return "unknown field (check its spelling against the documented fields)"
    if kind == "missing":
        return "missing required field"
    if kind == "finite_number":
        return "must be a finite number (not NaN or infinite)"
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, ") :]
    return msg[0].lower() + msg[1:] if msg else kind


def validate(model: type[M], data: dict[str, Any], source: str | Path) -> M:
    """Validate ``data`` against a pydantic ``model``.

    Args:
        model: The pydantic model of the file.
        data: The parsed TOML.
        source: The file's path, for the message.

    Returns:
        The validated model.

    Raises:
        InputError: naming the file, every offending field and what is allowed.
    """
    try:
        return model.model_validate(data)
    except pydantic.ValidationError as exc:
        errors = exc.errors()
        parts = [f"field '{field_path(e['loc'])}': {_describe(e)}" for e in errors]
        head = f"{source}: " if len(parts) == 1 else f"{source}: {len(parts)} problems: "
        raise InputError(head + "; ".join(parts)) from None
