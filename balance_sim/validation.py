"""Loading and validating the files a user writes (scenarios, stances).

Files are TOML, validated with pydantic models whose fields carry their
bounds. Every problem becomes one :class:`~balance_sim.exceptions.InputError`
paragraph that names the file, the field (``contact[1].normal``) and what is
allowed, so that the CLI can print it and exit 2 without a traceback.
"""

from __future__ import annotations

import json
import math
import tomllib
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, TypeVar

import pydantic

from balance_sim.exceptions import InputError

M = TypeVar("M", bound=pydantic.BaseModel)


#: The kinds of file the program reads, each with the top-level keys that mark it.
FILE_KINDS: dict[str, tuple[str, ...]] = {
    "scenario": ("scene", "force", "controller", "wipe", "fault", "success", "extends"),
    "stance": ("mass", "com_height", "com_bounds", "gravity"),
    "baselines": ("cases", "variants", "defaults"),
}

#: What each kind of file is for, for the message that refuses another kind.
_KIND_USE = {
    "scenario": "a scenario (for 'balance-sim run')",
    "stance": "a stance (for 'balance-sim support-area' and 'centroidal')",
    "baselines": "a regression baselines file (for 'balance-sim regress --baselines')",
}


def file_kind(data: dict[str, Any]) -> str | None:
    """Return which kind of file ``data`` looks like (a key of :data:`FILE_KINDS`), or None."""
    for kind, keys in FILE_KINDS.items():
        if any(k in data for k in keys):
            return kind
    contacts = data.get("contact")
    if isinstance(contacts, list) and contacts and isinstance(contacts[0], dict):
        if "site" in contacts[0]:
            return "scenario"
        if "position" in contacts[0]:
            return "stance"
    return None


def load_toml(path: str | Path, kind: str | None = None) -> dict[str, Any]:
    """Read a TOML file.

    Args:
        path: The file.
        kind: The kind of file expected (a key of :data:`FILE_KINDS`); a file
            that looks like another kind is refused, naming both.

    Raises:
        InputError: if the file is missing, a folder, unreadable, not UTF-8
            text, not valid TOML, or another kind of file than ``kind``.
    """
    p = Path(path)
    expected = f"expected {_KIND_USE.get(kind or '', 'a TOML file')}"
    if p.is_dir():
        raise InputError(f"is a folder, not a file ({expected})", source=str(p))
    if not p.exists() and not p.is_symlink():
        raise InputError(f"no such file: '{p}' ({expected})")
    if p.exists() and not p.is_file():
        raise InputError(f"not a regular file (a pipe, a device, ...): {expected}", source=str(p))
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise InputError(f"cannot be read: {exc.strerror} ({expected})", source=str(p)) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(
            f"not UTF-8 text (byte 0x{raw[exc.start]:02x} at offset {exc.start}): "
            f"{expected}, a TOML text file",
            source=str(p),
        ) from None
    if "\x00" in text:
        raise InputError(f"a binary file (it holds NUL bytes), not TOML: {expected}", source=str(p))
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"not valid TOML: {exc} ({expected})", source=str(p)) from None
    found = file_kind(data)
    if kind is not None and found is not None and found != kind:
        raise InputError(
            f"this is {_KIND_USE[found]}, not {_KIND_USE[kind].split(' (')[0]}: {expected}",
            source=str(p),
        )
    return data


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


def validate(
    model: type[M],
    data: dict[str, Any],
    source: str | Path,
    blame: Callable[[str], str | None] | None = None,
) -> M:
    """Validate ``data`` against a pydantic ``model``.

    Args:
        model: The pydantic model of the file.
        data: The parsed TOML.
        source: The file's path, for the message.
        blame: Returns the label of the override that set a field (dotted
            name), or None: a problem in an overridden field names the
            override instead of the file.

    Returns:
        The validated model.

    Raises:
        InputError: naming the file (or the override), every offending field
            and what is allowed.
    """
    try:
        return model.model_validate(data)
    except pydantic.ValidationError as exc:
        errors = exc.errors()
        parts, labels = [], []
        for e in errors:
            name = field_path(e["loc"])
            label = blame(name) if blame is not None else None
            labels.append(label)
            parts.append(f"field '{name}': {_describe(e)}")
        if all(labels) and len(set(labels)) == 1:
            where = str(labels[0])
        else:
            where = str(source)
            parts = [f"{lb}: {p}" if lb else p for lb, p in zip(labels, parts, strict=True)]
        head = f"{where}: " if len(parts) == 1 else f"{where}: {len(parts)} problems: "
        raise InputError(head + "; ".join(parts)) from None


def _toml_key(key: str) -> str:
    return key if key and all(c.isalnum() or c in "_-" for c in key) else json.dumps(key)


def _toml_inline(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        if isinstance(value, float) and not math.isfinite(value):
            raise ValueError(f"TOML cannot hold {value}")
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml_inline(v) for v in value) + "]"
    if isinstance(value, dict):
        items = (f"{_toml_key(k)} = {_toml_inline(v)}" for k, v in value.items() if v is not None)
        return "{ " + ", ".join(items) + " }"
    raise TypeError(f"no TOML form for {type(value).__name__}")


def _is_table_list(value: Any) -> bool:
    return isinstance(value, list) and bool(value) and all(isinstance(v, dict) for v in value)


def dump_toml(data: Mapping[str, Any], _prefix: str = "") -> str:
    """Return ``data`` as TOML text that :func:`tomllib.loads` reads back equal.

    None values are left out (TOML has no null); tables become ``[a.b]``
    sections, lists of tables ``[[a]]`` sections (their own sub-tables inline).
    """
    lines: list[str] = []
    tables: list[tuple[str, Any]] = []
    for key, value in data.items():
        if value is None:
            continue
        if isinstance(value, dict) or _is_table_list(value):
            tables.append((key, value))
        else:
            lines.append(f"{_toml_key(key)} = {_toml_inline(value)}")
    for key, value in tables:
        name = f"{_prefix}{_toml_key(key)}"
        if isinstance(value, dict):
            lines += ["", f"[{name}]", dump_toml(value, name + ".").strip("\n")]
        else:
            for item in value:
                body = (
                    f"{_toml_key(k)} = {_toml_inline(v)}" for k, v in item.items() if v is not None
                )
                lines += ["", f"[[{name}]]", *body]
    return "\n".join(lines).strip("\n") + "\n"
