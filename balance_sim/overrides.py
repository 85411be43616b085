"""Dotted-key overrides of a file's fields: ``--set force.target=40`` and the flags.

An override names a field by its dotted path (``force.target``,
``controller.hand.standoff``); a list of named tables (a scenario's
``[[contact]]``) is entered by the element's ``name``
(``contact.right_hand.friction``), any other list by its index
(``fault.0.time``). A ``--set`` value is read as a TOML value (``40``,
``[0.0, 0.1]``, ``true``, ``"strokes"``), or as a plain string when it is not
one (``controller.kind=fixed-com``), and then validated with the file.

Each override carries a label (``--set force.tagret=40``, ``--force``): a key
that names no field, and a value that its field refuses, are reported against
that label, not against the file.
"""

from __future__ import annotations

import itertools
import tomllib
import types
import typing
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import pydantic

from balance_sim.exceptions import InputError
from balance_sim.validation import field_path


@dataclass(frozen=True)
class Override:
    """One override: a dotted key, its value and where it was given."""

    key: str
    value: Any
    label: str


def parse_set(items: Iterable[str], flag: str = "--set") -> dict[str, Override]:
    """Parse ``KEY=VALUE`` items (repeatable ``--set``) into overrides, the last one winning.

    Raises:
        InputError: an item without ``=`` or with an empty key, naming the item.
    """
    out: dict[str, Override] = {}
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key or any(not p for p in key.split(".")):
            raise InputError(
                f"'{item}': expected KEY=VALUE with a dotted field name, "
                "e.g. --set force.target=40 or --set contact.right_hand.friction=0.3",
                field=flag,
            )
        out[key] = Override(key, _toml_value(text.strip()), f"{flag} {key}={text.strip()}")
    return out


def _toml_value(text: str) -> Any:
    """Return ``text`` read as a TOML value, or the text itself when it is not one."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def as_overrides(values: Mapping[str, Any] | None) -> dict[str, Override]:
    """Return overrides for plain ``{key: value}`` pairs (labelled ``override 'key'``)."""
    out: dict[str, Override] = {}
    for key, value in (values or {}).items():
        out[key] = (
            value if isinstance(value, Override) else Override(key, value, f"override '{key}'")
        )
    return out


def _unwrap(annotation: Any) -> Any:
    """Return the model, list or dict type inside Optional/Annotated/Union, or None."""
    origin = typing.get_origin(annotation)
    if origin is typing.Annotated:
        return _unwrap(typing.get_args(annotation)[0])
    if origin in (typing.Union, types.UnionType):
        inner = [_unwrap(a) for a in typing.get_args(annotation) if a is not type(None)]
        inner = [a for a in inner if a is not None]
        return inner[0] if len(inner) == 1 else None
    if origin in (list, dict):
        return annotation
    if isinstance(annotation, type) and issubclass(annotation, pydantic.BaseModel):
        return annotation
    return None


def check_key(model: type[pydantic.BaseModel], data: dict[str, Any], ov: Override) -> list[Any]:
    """Return the override's path in ``data`` (keys and list indices) after checking its key.

    Raises:
        InputError: a part of the key names no field (the message lists the
            fields there), or no element of a list, naming the override.
    """
    parts = ov.key.split(".")
    path: list[Any] = []
    current: Any = model
    node: Any = data
    i = 0
    while i < len(parts):
        part = parts[i]
        where = ".".join(parts[:i]) or "the top level"
        if isinstance(current, type) and issubclass(current, pydantic.BaseModel):
            fields = current.model_fields
            if part not in fields:
                raise InputError(
                    f"no field '{part}' in {where}; the fields there: {', '.join(fields)}",
                    field=ov.label,
                )
            current = _unwrap(fields[part].annotation)
            node = node.get(part) if isinstance(node, dict) else None
            path.append(part)
        elif typing.get_origin(current) is dict:
            current = _unwrap(typing.get_args(current)[1])
            node = node.get(part) if isinstance(node, dict) else None
            path.append(part)
        elif typing.get_origin(current) is list:
            index = _list_index(node, part, where, ov)
            current = _unwrap(typing.get_args(current)[0])
            node = node[index]
            path.append(index)
        else:
            raise InputError(
                f"'{'.'.join(parts[:i])}' is a value, not a table: it has no field '{part}'",
                field=ov.label,
            )
        i += 1
    return path


def _list_index(node: Any, part: str, where: str, ov: Override) -> int:
    items = node if isinstance(node, list) else []
    names = [str(x.get("name")) for x in items if isinstance(x, dict) and "name" in x]
    if part in names:
        return names.index(part)
    if part.isdigit() and int(part) < len(items):
        return int(part)
    choices = ", ".join(names) if names else f"0 to {len(items) - 1}" if items else "(none)"
    raise InputError(f"{where} has no element '{part}'; its elements: {choices}", field=ov.label)


def apply(
    model: type[pydantic.BaseModel], data: dict[str, Any], overrides: Mapping[str, Any]
) -> dict[str, str]:
    """Apply overrides to ``data`` in place, each key checked against ``model`` first.

    Returns:
        The field path each override set, as pydantic's errors name it
        (``contact[2].friction``) -> the override's label.

    Raises:
        InputError: a key that names no field (see :func:`check_key`).
    """
    blame: dict[str, str] = {}
    for ov in as_overrides(overrides).values():
        path = check_key(model, data, ov)
        node: Any = data
        for step, nxt in itertools.pairwise(path):
            child = node[step] if isinstance(step, int) else node.setdefault(step, {})
            if not isinstance(child, list if isinstance(nxt, int) else dict):
                raise InputError(f"cannot set '{ov.key}': '{step}' is not a table", field=ov.label)
            node = child
        node[path[-1]] = ov.value
        blame[field_path(tuple(path))] = ov.label
    return blame


def blamed(error_field: str, blame: Mapping[str, str]) -> str | None:
    """Return the label of the override that set ``error_field`` (or a table above it)."""
    for field, label in blame.items():
        if error_field == field or error_field.startswith((field + ".", field + "[")):
            return label
    return None
