"""What a sweep varies: its parameters, their grid or seeded sample, one scenario per case.

Each axis is a parameter of :data:`PARAMS` with a list of values (a grid over
every combination) or a range (lo, hi) sampled uniformly (a list is then
sampled from its values), seeded by the sweep's seed. What the parameters
change in the base scenario (scenarios/push_wall.toml by default):

- ``push``: N, a push on the torso along -x (backwards, adding to the wall's
  reaction; negative: forwards) for ``push_duration`` s, at the spec's
  ``push_time`` (default: the middle of the hold);
- ``push_duration``: s (default :data:`PUSH_DURATION`);
- ``wall_friction`` / ``floor_friction``: MuJoCo's coefficient of the wall /
  floor (the controller's assumed contact friction is left as the file says);
- ``mass_error``: the plant's links are off by a seeded +/- fraction
  (a ``mass-error`` fault with that scale, seeded by the sweep's seed);
- ``mass_seed``: the seed of that draw instead (whole numbers), to sweep draws;
- ``force``: the hand's normal-force target, N;
- ``noise``: the sensors' noise level, ``robot.sensors.noise_scale`` (the
  factor on every white noise's standard deviation; no effect under ideal
  sensing);
- any scenario field by its dotted key (``scene.wall_distance``,
  ``controller.kind``, ``force.hold``): the values set that field, validated
  with the file when the case's scenario is loaded.

``SweepSpec.overrides`` (``--set``) are dotted-key overrides of every case.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from balance_sim.exceptions import InputError
from balance_sim.scenario import ForceProfile, LoadedScenario, load_scenario, read_scenario_tables


@dataclass(frozen=True)
class Param:
    """A sweepable parameter: unit, allowed range, meaning."""

    unit: str
    lo: float
    hi: float
    doc: str


PARAMS: dict[str, Param] = {
    "push": Param("N", -1000.0, 1000.0, "push on the torso along -x"),
    "push_duration": Param("s", 1e-3, 5.0, "duration of the push"),
    "wall_friction": Param("", 0.0, 5.0, "wall friction coefficient"),
    "floor_friction": Param("", 0.0, 5.0, "floor friction coefficient"),
    "mass_error": Param("", 0.0, 0.9, "+/- fraction of each link's mass"),
    "mass_seed": Param("", 0.0, 2.0**31, "seed of the mass-error draw (default --seed)"),
    "force": Param("N", 0.0, 1000.0, "hand normal-force target"),
    "noise": Param("", 0.0, 100.0, "factor on every sensor noise's std"),
}

#: An axis: a list of values (a grid), or a (lo, hi) range to sample.
Axis = list[Any] | tuple[float, float]

#: Default push duration, s.
PUSH_DURATION = 0.2


@dataclass
class SweepSpec:
    """What to sweep.

    Attributes:
        scenario: The base scenario file.
        axes: Parameter name (of :data:`PARAMS`, or a scenario field's dotted
            key) -> its values (grid) or (lo, hi) range (sample).
        samples: Number of random cases; None for the full grid.
        seed: Seed of the sample and of the mass-error draws.
        duration: Override of the scenario's duration, s.
        push_time: When the push starts, s; None: the middle of the hold.
        overrides: Dotted-key overrides of every case (``--set``).
    """

    scenario: Path
    axes: dict[str, Axis]
    samples: int | None = None
    seed: int = 0
    duration: float | None = None
    push_time: float | None = None
    overrides: dict[str, Any] = field(default_factory=dict)


def unit_of(name: str) -> str:
    """Return an axis' unit ("" for a dotted scenario key or a unitless parameter)."""
    param = PARAMS.get(name)
    return param.unit if param is not None else ""


def cases_of(spec: SweepSpec) -> list[dict[str, Any]]:
    """Return the cases (parameter name -> value): the grid, or the seeded sample."""
    names = list(spec.axes)
    if spec.samples is None:
        grids = [spec.axes[n] for n in names]
        return [dict(zip(names, combo, strict=True)) for combo in itertools.product(*grids)]
    rng = np.random.default_rng(spec.seed)
    out = []
    for _ in range(spec.samples):
        case = {}
        for n in names:
            axis = spec.axes[n]
            if isinstance(axis, tuple):
                case[n] = float(rng.uniform(axis[0], axis[1]))
            else:
                case[n] = axis[int(rng.integers(len(axis)))]
        out.append(case)
    return out


def case_scenario(spec: SweepSpec, case: dict[str, Any]) -> LoadedScenario:
    """Return the validated scenario of one case.

    Raises:
        InputError: a case the scenario refuses (e.g. a push after the end).
    """
    raw = read_scenario_tables(spec.scenario)
    faults = list(raw.get("fault", []))
    overrides: dict[str, Any] = dict(spec.overrides)
    overrides.update({k: v for k, v in case.items() if k not in PARAMS})
    if spec.duration is not None:
        overrides["duration"] = spec.duration
    if "force" in case:
        overrides["force.target"] = case["force"]
    if "noise" in case:
        overrides["robot.sensors.noise_scale"] = case["noise"]
    for name in ("wall_friction", "floor_friction"):
        if name in case:
            overrides[f"scene.{name}"] = case[name]
    if case.get("mass_error", 0.0) > 0.0:
        seed = case.get("mass_seed", spec.seed)
        if seed != int(seed):
            raise InputError(f"must be whole numbers, got {seed}", field="--param mass_seed")
        faults.append({"kind": "mass-error", "scale": case["mass_error"], "seed": int(seed)})
    if case.get("push", 0.0) != 0.0:
        if spec.push_time is not None:
            t_push = spec.push_time
        else:
            f = raw.get("force", {})
            prof = ForceProfile.model_validate(f) if isinstance(f, dict) else ForceProfile()
            t_push = prof.approach + prof.ramp_up + 0.5 * prof.hold
        faults.append(
            {
                "time": t_push,
                "kind": "push",
                "force": [-case["push"], 0.0, 0.0],
                "duration": case.get("push_duration", PUSH_DURATION),
            }  # on the robot's torso (the fault's default body)
        )
    if faults:
        overrides["fault"] = faults
    return load_scenario(spec.scenario, overrides)
