"""Where scenario files are and how they are read: shipped names, ``extends``, merging.

:func:`read_scenario_tables` reads a file and the chain of files it extends
into one table (not validated: :func:`balance_sim.scenario.load_scenario`
validates it); :func:`find_scenario` resolves a shipped scenario's name.
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path
from typing import Any

from balance_sim.exceptions import InputError
from balance_sim.validation import load_toml

#: Folder of the scenarios shipped with the project.
SCENARIO_DIR = Path(str(files("balance_sim"))) / "scenarios"

#: Deepest chain of ``extends`` (a file that extends a file that extends ...).
_MAX_EXTENDS = 8


def _merged(base: dict[str, Any], child: dict[str, Any], source: Path) -> dict[str, Any]:
    """Return base with child on top: tables merged key by key, anything else replaced.

    A child's ``contact`` given as a table of tables keyed by contact name
    (``[contact.right_hand]``) changes the base's contacts of those names
    field by field instead of replacing the list.
    """
    out = dict(base)
    for key, value in child.items():
        if key == "contact" and isinstance(value, dict):
            out[key] = _contacts_by_name(base.get(key), value, source)
        elif isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merged(out[key], value, source)
        else:
            out[key] = value
    return out


def _contacts_by_name(base: Any, changes: dict[str, Any], source: Path) -> list[Any]:
    """Return the base's ``[[contact]]`` list with each named contact's fields changed."""
    if not isinstance(base, list):
        raise InputError(
            "contacts given by name ([contact.NAME]) change the contacts of the scenario "
            "this one extends; this file extends none: give them as [[contact]] tables",
            field="contact",
            source=str(source),
        )
    names = [c.get("name") for c in base if isinstance(c, dict)]
    out = [dict(c) if isinstance(c, dict) else c for c in base]
    for name, fields in changes.items():
        if name not in names:
            raise InputError(
                f"no contact named '{name}' in the scenario this one extends; "
                f"its contacts: {', '.join(map(str, names))}",
                field=f"contact.{name}",
                source=str(source),
            )
        if not isinstance(fields, dict):
            raise InputError(
                "must be a table of the contact's fields to change",
                field=f"contact.{name}",
                source=str(source),
            )
        out[names.index(name)].update(fields)
    return out


def _base_file(p: Path, base: Any) -> Path:
    """Return the file an ``extends`` names: a path relative to ``p``, or a shipped scenario."""
    if not isinstance(base, str) or not base:
        raise InputError(
            "must be a shipped scenario's name (e.g. 'push_wall') or the path of a scenario "
            "file, relative to this one",
            field="extends",
            source=str(p),
        )
    nxt = p.parent / base
    if nxt.is_file():
        return nxt
    name = base.removesuffix(".toml")
    if name in shipped_scenarios():
        return SCENARIO_DIR / f"{name}.toml"
    raise InputError(
        f"no such file: '{nxt}', and no shipped scenario '{name}' (they are: "
        f"{', '.join(shipped_scenarios())})",
        field="extends",
        source=str(p),
    )


def read_scenario_tables(path: str | Path) -> dict[str, Any]:
    """Read a scenario file with its ``extends`` chain resolved (not validated).

    ``extends = "push_wall"`` (a shipped scenario's name) or ``extends =
    "../push_wall.toml"`` (a path relative to the file) takes every field of
    that scenario and puts this file's on top: tables are merged key by key,
    any other value (numbers, strings, arrays such as ``[[contact]]`` or
    ``[[fault]]``) replaces the base's; ``[contact.NAME]`` tables change the
    base's contacts one by one (see :func:`_merged`). The fault scenarios use
    it to stay in step with the experiment they disturb.

    Raises:
        InputError: a missing base file or a cycle, naming the field ``extends``.
    """
    chain: list[Path] = []
    p = Path(path)
    layers: list[tuple[dict[str, Any], Path]] = []
    while True:
        data = load_toml(p, kind="scenario")
        chain.append(p.resolve())
        base = data.pop("extends", None)
        layers.append((data, p))
        if base is None:
            break
        nxt = _base_file(p, base)
        if nxt.resolve() in chain or len(chain) >= _MAX_EXTENDS:
            raise InputError(
                "the chain of 'extends' loops or is deeper than "
                f"{_MAX_EXTENDS}: {' -> '.join(c.name for c in chain)} -> {nxt.name}",
                field="extends",
                source=str(p),
            )
        p = nxt
    merged: dict[str, Any] = {}
    for layer, source in reversed(layers):
        merged = _merged(merged, layer, source)
    return merged


#: Files in scenarios/ that are not scenarios.
NOT_SCENARIOS = frozenset({"baselines.toml"})


def shipped_scenarios(scenario_dir: Path = SCENARIO_DIR) -> list[str]:
    """Return the names of the scenarios in scenarios/ ("push_wall", "faults/push", ...)."""
    top = [f.stem for f in sorted(scenario_dir.glob("*.toml")) if f.name not in NOT_SCENARIOS]
    sub = [
        f"{d.name}/{f.stem}"
        for d in sorted(scenario_dir.iterdir())
        if d.is_dir()
        for f in sorted(d.glob("*.toml"))
        if d.name != "stances"
    ]
    return top + sub


def find_scenario(name_or_path: str) -> Path:
    """Resolve a scenario name ("push_wall", "faults/push") or path to a file.

    Raises:
        InputError: listing the scenarios shipped in scenarios/.
    """
    p = Path(name_or_path)
    if p.suffix == ".toml" and (p.exists() or p.is_symlink()):
        return p  # a folder, a link loop, ...: load_toml says what is wrong with it
    name = name_or_path.removesuffix(".toml").replace("-", "_")
    if name in shipped_scenarios():
        return SCENARIO_DIR / f"{name}.toml"
    what = f"no such file: '{p}'" if p.suffix == ".toml" else f"no scenario '{name_or_path}'"
    raise InputError(f"{what}; give a .toml file or one of: " + ", ".join(shipped_scenarios()))
