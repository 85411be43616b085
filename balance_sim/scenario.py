"""Scenario files: one experiment each (scenarios/*.toml).

A scenario names the robot and the scene geometry (wall distance and friction,
palm height and lateral position), the contacts (the stance file's fields for
sizes, friction and modes; positions and frames come from the robot's sites
at run time), the hand's normal-force profile, the controller and its gains,
the control period and physics timestep, the duration, the seed and the
success criteria. Everything is validated on load; every error names the file,
the field and the allowed values (exit 2 in the CLI).
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator
from pydantic_core import InitErrorDetails, PydanticCustomError

from balance_sim import overrides as _overrides
from balance_sim import reach
from balance_sim.control.config import ControllerConfig
from balance_sim.control.schedule import check_hand, check_schedule
from balance_sim.control.sole_schedule import check_feet_apart, check_sole
from balance_sim.control.spec import (
    PALM_SITES,
    ContactSpec,
    ControllerSpec,
    ForceProfile,
    HandSpec,
    WallSpec,
    WipeSpec,
    hand_specs,
)
from balance_sim.exceptions import InputError
from balance_sim.robot.robots import DEFAULT_ROBOT, ROBOT_NAMES, get_robot
from balance_sim.robot.sensor_config import SensorsConfig
from balance_sim.scenario_files import (
    NOT_SCENARIOS,
    SCENARIO_DIR,
    find_scenario,
    read_scenario_tables,
    shipped_scenarios,
)
from balance_sim.sim.fault_tables import Fault, check_fault_tables
from balance_sim.statuses import STATUSES
from balance_sim.validation import dump_toml, validate

if TYPE_CHECKING:
    from balance_sim.control.interface import Controller
    from balance_sim.robot.observer import GroundTruthSource

Finite = Annotated[float, Field(allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0.0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0.0, allow_inf_nan=False)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class RobotSpec(_Strict):
    """The robot and how the controller estimates its state.

    Attributes:
        model: The robot, by name (:data:`balance_sim.robot.robots.ROBOT_NAMES`).
        observer: "kinematic-inertial" (IMU + stance soles, as mc_rtc) or
            "ground-truth" (the simulator's state; for debugging only).
        force_sensor_filter: What the force/torque sensors report each
            control tick: "tick-mean", their mean over the tick's physics
            steps (as a sensor's own low-pass filter would; it removes the
            control-rate ripple's aliasing, see balance_sim.sim.plant), or
            "none", the instantaneous value at the tick.
        sensors: How the sensors read (``[robot.sensors]``, see
            :mod:`balance_sim.robot.sensor_config`); realistic by default.
    """

    model: str = DEFAULT_ROBOT
    observer: Literal["kinematic-inertial", "ground-truth"] = "kinematic-inertial"
    force_sensor_filter: Literal["tick-mean", "none"] = "tick-mean"
    sensors: SensorsConfig = SensorsConfig()

    @field_validator("model")
    @classmethod
    def _known_robot(cls, name: str) -> str:
        if name not in ROBOT_NAMES:
            raise ValueError(f"unknown robot {name!r}; allowed: {', '.join(ROBOT_NAMES)}")
        return name


class SceneSpec(_Strict):
    """Scene geometry and contact materials.

    Attributes:
        wall_distance: Distance along +x from the midpoint of the soles to the
            wall surface, m.
        wall_friction: Friction coefficient of the wall in MuJoCo.
        floor_friction: Friction coefficient of the floor in MuJoCo.
        palm_height: Height of the palm contact point above the soles, m.
        palm_lateral: Lateral (y) position of the palm contact point, m.
        wall_timeconst: Time constant of the palm-wall contact in MuJoCo
            (solref, critically damped), s. 0.01: a stiff wall (about 0.5
            MN/m: metrics.json's palm_pad_stiffness_N_per_m on push_wall's
            ramp). A sliding palm needs a softer one: on that stiff
            contact the friction, through the arm's compliance, makes the
            palm hop at about 150 Hz (10 um off the wall and back: the normal
            force chatters between 0 and 45 N, measured); at 0.1 a padded
            hand (11 to 14 kN/m on wipe's ramp).
        floor_slope_deg: Slope of the floor, deg, in [-15, 15]: the floor
            plane turned about the world y axis through the origin, rising
            towards +x (the wall) when positive. On a slope the robot starts
            with its soles flat on the floor (the stance IK of
            :func:`balance_sim.control.stance.stance_qpos`), and the paper's
            CSA, which assumes a flat floor, does not apply: it needs
            ``controller.com_target = "chebyshev"``.
    """

    wall_distance: Positive = 0.45
    wall_friction: NonNegative = 0.3
    floor_friction: NonNegative = 1.0
    palm_height: Positive = 1.0
    palm_lateral: Finite = -0.2
    wall_timeconst: Annotated[float, Field(ge=0.002, le=1.0, allow_inf_nan=False)] = 0.01
    floor_slope_deg: Annotated[float, Field(ge=-15.0, le=15.0, allow_inf_nan=False)] = 0.0


class StanceSpec(_Strict):
    """How the robot stands at the start.

    Attributes:
        feet_width: Distance between the two soles' centres (y), m; absent:
            the half-sitting keyframe's (0.157 m). When set, the initial
            configuration is half-sitting with the hips rolled out: the
            whole-body IK (:func:`balance_sim.control.stance.stance_qpos`)
            places both soles flat on the floor, this far apart, the waist
            upright and centred between them.
    """

    feet_width: Annotated[float, Field(ge=0.14, le=0.6, allow_inf_nan=False)] | None = None


class Bound(_Strict):
    """Allowed range of one metric (either end optional).

    Attributes:
        min: Lowest allowed value.
        max: Highest allowed value.
        relative_to: ``min`` and ``max`` are offsets from this value: a number
            field of the scenario (dotted, ``"force.target"``: "within 2 N of
            force.target" is ``min = -2.0``, ``max = 2.0``, and stays right
            under ``--set force.target=40``), or another metric of the run
            (``"metrics.force_limit_N"``).
        checked: False: the criterion is not checked (a scenario that extends
            another turns off an inherited criterion this way; say why).
    """

    min: Finite | None = None
    max: Finite | None = None
    relative_to: str | None = None
    checked: bool = True


def _field_error(field: str, message: str, value: Any) -> ValidationError:
    """Return a validation error located at ``field`` (a cross-check that names one field)."""
    error = PydanticCustomError("scenario", message.replace("{", "{{").replace("}", "}}"))
    return ValidationError.from_exception_data(
        "Scenario", [InitErrorDetails(type=error, loc=(field,), input=value)]
    )


class Scenario(_Strict):
    """A whole scenario file.

    Attributes:
        name: Scenario name (used for the default output folder).
        description: One line for humans.
        seed: Seed of every random draw of the run.
        duration: Simulated time, s; default the force profile's total.
        control_period: Controller period, s (HRP-4 runs at 200 Hz: 0.005).
        timestep: Physics timestep, s; must divide the control period.
        robot: See :class:`RobotSpec`.
        scene: See :class:`SceneSpec`.
        contact: The contacts, see :class:`~balance_sim.control.spec.ContactSpec`.
        force: See :class:`~balance_sim.control.spec.ForceProfile`.
        controller: Controller settings and gains, see
            :class:`~balance_sim.control.config.ControllerConfig`.
        success: Success criteria: metric name -> allowed range.
        expected_status: Run statuses that count as success (``--check``
            fails on any other); empty: any status.
        fault: Faults injected on purpose (``[[fault]]`` tables), see
            :mod:`balance_sim.sim.fault_tables`.
        stance: See :class:`StanceSpec`.
        wipe: See :class:`~balance_sim.control.spec.WipeSpec`; absent: the palm
            only pushes.
    """

    name: Annotated[str, Field(min_length=1, pattern=r"^[A-Za-z0-9_.-]+$")]
    description: str = ""
    seed: Annotated[int, Field(ge=0)] = 0
    duration: Positive | None = None
    control_period: Positive = 0.005
    timestep: Positive = 0.001
    robot: RobotSpec = RobotSpec()
    scene: SceneSpec = SceneSpec()
    contact: Annotated[list[ContactSpec], Field(min_length=1)]
    force: ForceProfile = ForceProfile()
    controller: ControllerConfig = ControllerConfig()
    success: dict[str, Bound] = Field(default_factory=dict)
    expected_status: list[Literal[STATUSES]] = Field(default_factory=list)  # type: ignore[valid-type]
    fault: list[Fault] = Field(default_factory=list)
    stance: StanceSpec = StanceSpec()
    wipe: WipeSpec | None = None

    @model_validator(mode="before")
    @classmethod
    def _hand_profiles_inherit(cls, data: Any) -> Any:
        """A hand's ``[contact.force]`` takes the fields it does not set from ``[force]``."""
        if not isinstance(data, dict):
            return data
        base, contacts = data.get("force", {}), data.get("contact")
        if not isinstance(base, dict) or not isinstance(contacts, list):
            return data
        merged = [
            {**c, "force": {**base, **c["force"]}}
            if isinstance(c, dict) and isinstance(c.get("force"), dict)
            else c
            for c in contacts
        ]
        return {**data, "contact": merged}

    @model_validator(mode="after")
    def _known_encoder_joints(self) -> Scenario:
        joints = get_robot(self.robot.model).joints
        given = self.robot.sensors.encoders.joints
        unknown = sorted(set(given) - set(joints))
        if unknown:
            raise _field_error(
                "robot.sensors.encoders.joints",
                f"no joint {', '.join(map(repr, unknown))} on robot {self.robot.model!r}; "
                f"allowed: {', '.join(joints)}",
                given,
            )
        return self

    @model_validator(mode="after")
    def _cross_checks(self) -> Scenario:
        ratio = self.control_period / self.timestep
        if abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1:
            raise ValueError(
                f"timestep ({self.timestep} s) must divide control_period "
                f"({self.control_period} s) a whole number of times, e.g. 0.001 or 0.0025 "
                "for 0.005"
            )
        if self.duration is not None and self.duration < self.control_period:
            raise _field_error(
                "duration",
                f"must be at least one control period (control_period = {self.control_period} "
                f"s), got {self.duration} s",
                self.duration,
            )
        if (
            self.scene.floor_slope_deg != 0.0
            and self.controller.kind == "centroidal-qp"
            and self.controller.com_target == "centroid"
        ):
            raise _field_error(
                "controller.com_target",
                f"is 'centroid', the paper's CoM support area, which assumes a flat floor; "
                f"scene.floor_slope_deg is {self.scene.floor_slope_deg:g}: allowed on a slope "
                "'chebyshev' (the largest ball of balanced CoM positions), or "
                "scene.floor_slope_deg = 0",
                self.controller.com_target,
            )
        names = [c.name for c in self.contact]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"duplicate contact names: {', '.join(dup)}; names must be unique")
        sites = [c.site for c in self.contact]
        for twice in sorted({s for s in sites if sites.count(s) > 1}):
            both = ", ".join(f"'{c.name}'" for c in self.contact if c.site == twice)
            raise ValueError(f"contacts {both} are both on site {twice}; one contact per site")
        self._check_schedules()
        if self.wipe is not None and not any(c.slides for c in self.contact):
            hands = [f"'{c.name}' ({c.mode})" for c in self.contact if c.site in PALM_SITES]
            raise ValueError(
                "the [wipe] path is for a sliding hand, and no contact has mode 'sliding' "
                f"(hand contacts: {', '.join(hands) or 'none'}): set a hand's mode to "
                "'sliding', or remove [wipe]"
            )
        if self.wipe is not None:
            for i, c in enumerate(self.contact):
                own = c.force is not None
                if c.phase or c.mode != "sliding":
                    continue  # only a hand on the pattern path needs room for it in its hold
                hold = c.force.hold if c.force is not None else self.force.hold
                if self.wipe.start + self.wipe.duration > hold:
                    where = f"contact[{i}].force.hold" if own else "force.hold"
                    raise ValueError(
                        f"wipe.start + the sliding time ({self.wipe.start} + "
                        f"{self.wipe.duration:.3g} s) must fit in {where} ({hold} s): "
                        "lengthen the hold or shorten the path"
                    )
        for i, c in enumerate(self.contact):
            if c.mode == "sliding" and self.wipe is None and not c.phase:
                raise ValueError(
                    f"contact[{i}].mode is 'sliding' but the scenario has no [wipe] table, "
                    "whose path gives the sliding direction: add one, or use mode 'fixed' "
                    "or 'prescribed'"
                )
        for metric, bound in self.success.items():
            if bound.relative_to is not None and not bound.relative_to.startswith("metrics."):
                value = self._number(bound.relative_to)
                if value is None:
                    raise ValueError(
                        f"success.{metric}.relative_to: '{bound.relative_to}' is not a number "
                        "field of the scenario nor 'metrics.<name>'; allowed e.g. 'force.target', "
                        "'scene.palm_height', 'metrics.force_limit_N'"
                    )
        for i, f in enumerate(self.fault):
            if f.time >= self.sim_duration:
                raise ValueError(
                    f"fault[{i}].time ({f.time} s) is not before the end of the run "
                    f"({self.sim_duration} s): allowed 0 <= time < duration"
                )
        return self

    def _check_schedules(self) -> None:
        """Refuse a contact schedule that cannot run (:mod:`balance_sim.control.schedule`)."""
        try:
            schedules, soles = {}, {}
            for c in self.contact:
                if not c.phase:
                    continue
                schedules[c.name] = check_schedule(c.name, c.mode, c.phase)
                if c.site not in PALM_SITES:
                    if self.scene.floor_slope_deg != 0.0:
                        raise InputError(
                            f"a sole's schedule needs a level floor; scene.floor_slope_deg is "
                            f"{self.scene.floor_slope_deg:g}: allowed 0 with sole phases",
                            field=f"contact.{c.name}.phase",
                        )
                    check_sole(c.name, schedules[c.name])
                    soles[c.name] = schedules[c.name]
            check_feet_apart(soles)
            for h in self.hands:
                if h.name in schedules:
                    f = h.force
                    hold = (f.approach + f.ramp_up, f.approach + f.ramp_up + f.hold)
                    sticking = (self.wipe or WipeSpec()).min_speed
                    check_hand(h.name, schedules[h.name], hold, sticking)
        except InputError as e:
            raise _field_error(e.field or "contact", e.message, None) from None

    @property
    def hands(self) -> tuple[HandSpec, ...]:
        """The hand contacts with their profiles and press points, in the file's order."""
        sc = self.scene
        return hand_specs(
            self.contact, self.force, WallSpec(sc.wall_distance, sc.palm_height, sc.palm_lateral)
        )

    @property
    def substeps(self) -> int:
        """Physics steps per control tick."""
        return round(self.control_period / self.timestep)

    @property
    def sim_duration(self) -> float:
        """Simulated time, s: ``duration``, or the longest hand's force profile."""
        if self.duration is not None:
            return self.duration
        return max((h.force.total for h in self.hands), default=self.force.total)

    def _number(self, dotted: str) -> float | None:
        """Return the number field at a dotted path ("force.target"), or None."""
        node: Any = self
        for part in dotted.split("."):
            node = getattr(node, part, None) if isinstance(node, BaseModel) else None
        ok = isinstance(node, int | float) and not isinstance(node, bool)
        return float(node) if ok else None

    def success_bounds(
        self, metrics: Mapping[str, Any] | None = None
    ) -> dict[str, tuple[float | None, float | None]]:
        """Return each checked success criterion's absolute range: metric -> (min, max).

        A bound ``relative_to`` a field is that field's value plus ``min`` and
        ``max``; relative to ``metrics.<name>``, that metric's value in
        ``metrics`` (NaN when it is missing or not a number: the criterion fails).
        """
        out: dict[str, tuple[float | None, float | None]] = {}
        for metric, b in self.success.items():
            if not b.checked:
                continue
            base: float | None = 0.0
            if b.relative_to is not None and b.relative_to.startswith("metrics."):
                value = (metrics or {}).get(b.relative_to.removeprefix("metrics."))
                ok = isinstance(value, int | float) and not isinstance(value, bool)
                base = float(value) if ok else math.nan  # type: ignore[arg-type]
            elif b.relative_to is not None:
                base = self._number(b.relative_to)
            assert base is not None  # checked on load
            lo = None if b.min is None else base + b.min
            hi = None if b.max is None else base + b.max
            out[metric] = (lo, hi)
        return out

    def variant(self) -> str:
        """Return the run's variant as a name: scenario, robot, controller, pattern, force.

        E.g. ``push_wall-hrp4-centroidal-qp-60N``, ``wipe-hrp4-centroidal-qp-circle-30N``.
        """
        parts = [self.name, self.robot.model, self.controller.kind, *self._pattern()]
        return "-".join([*parts, f"{self.force.target:g}N"])

    def variant_label(self) -> str:
        """Return the scenario and its variant for a title: "wipe (hrp4, circle, 30 N)"."""
        parts = [self.robot.model, *self._pattern()]
        return f"{self.name} ({', '.join(parts)}, {self.force.target:g} N)"

    def _pattern(self) -> list[str]:
        """Return [the wipe pattern] when a hand follows it (mode sliding, no phases), else []."""
        on_pattern = any(c.mode == "sliding" and not c.phase for c in self.contact)
        return [self.wipe.pattern] if self.wipe is not None and on_pattern else []

    def to_toml(self) -> str:
        """Return the resolved scenario as a TOML file that loads back to an equal scenario."""
        head = f"# The resolved scenario {self.name!r} (every field; no extends).\n"
        return head + dump_toml(self.model_dump(mode="json"))

    def digest(self) -> str:
        """Return a SHA-256 of the validated scenario (canonical JSON), for logs."""
        blob = json.dumps(self.model_dump(mode="json"), sort_keys=True).encode()
        return hashlib.sha256(blob).hexdigest()


@dataclass(frozen=True)
class LoadedScenario:
    """A validated scenario and where it came from."""

    scenario: Scenario
    source: Path


def build_controller(
    loaded: LoadedScenario, *, ground_truth: Callable[[], GroundTruthSource] | None = None
) -> Controller:
    """Return the controller a scenario asks for (the runner's default factory).

    Args:
        loaded: The validated scenario.
        ground_truth: The plant's ground truth; used only by the
            "ground-truth" observer (``robot.observer``).

    Raises:
        InputError: the scenario lacks a contact the controller needs (field
            ``contact``).
    """
    from balance_sim.control.factory import make_controller

    return make_controller(controller_spec(loaded), ground_truth=ground_truth)


def controller_spec(loaded: LoadedScenario) -> ControllerSpec:
    """Return the controller's specification composed from a validated scenario.

    Raises:
        InputError: the scenario lacks a contact the controller needs (field
            ``contact``).
    """
    sc = loaded.scenario
    return ControllerSpec(
        robot=get_robot(sc.robot.model),
        contacts=tuple(sc.contact),
        force=sc.force,
        wall=WallSpec(sc.scene.wall_distance, sc.scene.palm_height, sc.scene.palm_lateral),
        config=sc.controller,
        control_period=sc.control_period,
        observer=sc.robot.observer,
        sensors=sc.robot.sensors,
        wipe=sc.wipe,
        feet_width=sc.stance.feet_width,
        floor_slope_deg=sc.scene.floor_slope_deg,
        source=str(loaded.source),
    )


def load_scenario(path: str | Path, overrides: Mapping[str, Any] | None = None) -> LoadedScenario:
    """Load and validate a scenario file, with optional dotted-key overrides.

    The file may extend another one (see :func:`read_scenario_tables`).

    Args:
        path: The TOML file.
        overrides: e.g. ``{"force.target": 40.0, "contact.right_hand.friction":
            0.3}`` or the :class:`~balance_sim.overrides.Override` objects of
            :func:`~balance_sim.overrides.parse_set`, applied before
            validation; see :mod:`balance_sim.overrides`.

    Raises:
        InputError: naming the file, the field and what is allowed; a key
            that names no field, or a value its field refuses, names the
            override instead.
    """
    data = read_scenario_tables(path)
    blame = _overrides.apply(Scenario, data, overrides or {})
    check_fault_tables(data.get("fault"), path)
    scenario = validate(Scenario, data, path, blame=lambda f: _overrides.blamed(f, blame))
    check_reach(scenario, path)
    return LoadedScenario(scenario, Path(path))


def check_reach(scenario: Scenario, source: str | Path) -> None:
    """Refuse a wall point that a palm contact's arm cannot reach (:func:`reach.check_reach`).

    Raises:
        InputError: naming the scene fields and the reachable wall distances.
    """
    for hand in scenario.hands:
        point = (scenario.scene.wall_distance, *hand.press)
        reach.check_reach(scenario.robot.model, [(hand.name, hand.site)], point, str(source))


__all__ = [
    "NOT_SCENARIOS",
    "SCENARIO_DIR",
    "Bound",
    "LoadedScenario",
    "RobotSpec",
    "Scenario",
    "SceneSpec",
    "StanceSpec",
    "build_controller",
    "controller_spec",
    "find_scenario",
    "load_scenario",
    "read_scenario_tables",
    "shipped_scenarios",
]
