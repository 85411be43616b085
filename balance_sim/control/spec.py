"""The controller's own inputs: its contacts, force profile, wiping path, wall and gains.

A :class:`ControllerSpec` is everything a push-wall controller is built from;
:func:`balance_sim.scenario.build_controller` composes it from a validated
scenario file (the controller never reads the file). The tables a user writes
(:class:`ContactSpec`, :class:`ForceProfile`, :class:`WipeSpec`) are defined
here, the lowest layer that reads them, and the scenario file uses them as its
field types, so they are validated when the file is loaded.

Units: SI (m, s, N). World frame: z up; the wall's face is the plane
x = ``wall.distance`` in front of the soles' midpoint, its normal into the
robot -x.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Annotated, Literal, NoReturn

from pydantic import Field, model_validator

from balance_sim.control import rest_to_rest as motion
from balance_sim.control.config import ControllerConfig, StrictModel
from balance_sim.control.schedule import ContactPhase, ContactSchedule
from balance_sim.exceptions import InputError
from balance_sim.robot.description import PALMS, SOLES, RobotDescription
from balance_sim.robot.sensor_config import IDEAL_SENSING, SensorsConfig

Finite = Annotated[float, Field(allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0.0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0.0, allow_inf_nan=False)]

#: Robot sites a contact may be on.
Site = Literal["r_sole", "l_sole", "r_palm", "l_palm"]


class ForceProfile(StrictModel):
    """The hand's normal-force reference, a trapezoid after an approach.

    Phases: ``approach`` (reach the wall and detect contact), ``ramp_up`` from
    0 to ``target``, ``hold``, ``ramp_down`` to 0, ``rest`` (release and stand).

    Attributes:
        target: Peak normal force, N.
        approach: s.
        ramp_up: s.
        hold: s.
        ramp_down: s.
        rest: s.
        contact_threshold: Normal force that counts as contact detected, N.
        tolerance: The hold counts as reached when its mean normal force is
            within this of ``target``, N; otherwise the run's status is
            "force-not-reached" (the fixed-CoM baseline's failure).
    """

    target: NonNegative = 60.0
    approach: Positive = 3.0
    ramp_up: Positive = 3.0
    hold: Positive = 5.0
    ramp_down: Positive = 3.0
    rest: Positive = 2.0
    contact_threshold: Positive = 3.0
    tolerance: Positive = 2.0

    @property
    def total(self) -> float:
        """Sum of the phases, s."""
        return self.approach + self.ramp_up + self.hold + self.ramp_down + self.rest


class ContactSpec(StrictModel):
    """A contact the controller may use, on a robot site.

    Its position and frame come from the observed robot at run time.

    Attributes:
        name: Unique contact name.
        site: Robot site that carries the contact frame (r_sole, l_sole,
            r_palm, l_palm).
        half_length: X, m, along the contact's length direction.
        half_width: Y, m.
        friction: The friction coefficient the controller assumes.
        mode: fixed | prescribed | sliding during the contact's active phase
            (before its first ``phase``, when it has a schedule).
        min_normal_force: Lower bound on the normal force, N.
        max_normal_force: Upper bound on the normal force, N; unbounded when absent.
        force: A hand contact's own normal-force profile (the ``[contact.force]``
            table, the fields of ``[force]``; a scenario file fills the fields
            it does not set from its ``[force]``); absent: the scenario's ``[force]``.
        press_lateral: Lateral (y) position of a hand contact's press point on
            the wall, m; absent: the scenario's ``scene.palm_lateral``.
        press_height: Height of a hand contact's press point above the soles,
            m; absent: the scenario's ``scene.palm_height``.
        phase: The contact's schedule (``[[contact.phase]]`` tables,
            :mod:`balance_sim.control.schedule`): its mode changes at each
            phase's start; empty: ``mode`` all run long.
    """

    name: Annotated[str, Field(min_length=1)]
    site: Site
    half_length: NonNegative
    half_width: NonNegative
    friction: NonNegative
    mode: Literal["fixed", "prescribed", "sliding"] = "fixed"
    min_normal_force: NonNegative = 0.0
    max_normal_force: Positive | None = None
    force: ForceProfile | None = None
    press_lateral: Finite | None = None
    press_height: Positive | None = None
    phase: tuple[ContactPhase, ...] = ()

    @property
    def schedule(self) -> ContactSchedule:
        """The contact's schedule: ``mode``, then its phases (not checked: see :mod:`schedule`)."""
        return ContactSchedule(self.mode, tuple(self.phase))

    @property
    def slides(self) -> bool:
        """Whether the contact slides at some time: mode sliding, or a sliding phase."""
        return self.mode == "sliding" or any(p.mode == "sliding" for p in self.phase)

    @model_validator(mode="after")
    def _hand_fields(self) -> ContactSpec:
        hand_only = ("force", "press_lateral", "press_height")
        given = [k for k in hand_only if getattr(self, k) is not None]
        if given and self.site not in PALMS:
            raise ValueError(
                f"{', '.join(given)}: only a hand contact (site {' or '.join(PALMS)}) has a "
                f"force profile and a press point; contact '{self.name}' is on {self.site}"
            )
        return self


class WipeSpec(StrictModel):
    """The ``[wipe]`` table: the palm slides along the wall during the force hold.

    The palm presses on the wall at the press point (the scenario's
    ``scene.palm_lateral`` and ``scene.palm_height``, :class:`WallSpec`);
    ``start`` seconds into the hold it starts to slide along the path and
    stops at its end, still pressing; the hold then goes on until the ramp
    down. Every motion starts and ends at rest: the speed rises to
    ``speed`` over ``accel_time`` (a quarter sine) and falls the same way.

    Attributes:
        pattern: "strokes": horizontal back-and-forth strokes along the wall
            (the first one towards +y), each ``stroke_length`` long; "circle":
            ``turns`` turns of a circle of ``radius`` whose centre is
            ``radius`` above the press point, starting there towards +y.
        start: Time from the start of the hold to the start of sliding, s.
        speed: Cruise speed along the path, m/s.
        accel_time: Time from rest to ``speed`` (and back), s.
        stroke_length: m (strokes).
        strokes: Number of strokes (strokes).
        radius: m (circle).
        turns: Number of turns (circle).
        friction_source: Kinetic friction coefficient the centroidal QP uses
            for the sliding palm: "configured" (the palm contact's
            ``friction``) or "estimated" (the online estimate from the
            measured tangential / normal force ratio; both are logged).
        estimate_time: Time constant of the online friction estimate, s.
        estimate_min_speed: Planned speed below which the estimate is not
            updated, m/s. Near a stroke's reversal the palm lags its path
            and its measured |f_t| / f_n scatters (0.08 to 0.33 below
            0.05 m/s on wipe.toml's strokes, 0.29 to 0.33 above: the
            ``ctl/hand_ft_*`` and ``ctl/path_v*`` series of ``balance-sim
            wipe``), so the kinetic friction is learnt at speed.
        min_speed: Planned speed below which the palm counts as sticking
            (at a stroke's reversal): its contact is prescribed (friction
            free in the cone) instead of sliding, m/s.
        sliding_direction: The velocity the sliding palm's friction opposes in
            the centroidal QP, while the path moves (above ``min_speed``):
            "measured", the observed palm's (it lags the path at a stroke's
            reversal), or "planned", the path's (``preview`` ahead).
        preview: The centroidal QP's sliding direction (and whether the
            palm slides or sticks) is the path's planned velocity this far
            ahead, s; the palm's own command follows the path at the tick's
            time; with ``sliding_direction = "planned"`` only. Default 0: a
            preview makes the QP's friction point along the palm's real
            motion before each reversal (see wipe.toml's comment).
    """

    pattern: Literal["strokes", "circle"] = "strokes"
    start: NonNegative = 1.0
    speed: Annotated[float, Field(gt=0.0, le=0.5, allow_inf_nan=False)] = 0.1
    accel_time: Annotated[float, Field(gt=0.0, le=5.0, allow_inf_nan=False)] = 0.5
    stroke_length: Annotated[float, Field(gt=0.0, le=0.6, allow_inf_nan=False)] = 0.3
    strokes: Annotated[int, Field(ge=1, le=1000)] = 4
    radius: Annotated[float, Field(gt=0.0, le=0.3, allow_inf_nan=False)] = 0.1
    turns: Annotated[float, Field(gt=0.0, le=100.0, allow_inf_nan=False)] = 1.0
    friction_source: Literal["configured", "estimated"] = "configured"
    estimate_time: Positive = 0.5
    estimate_min_speed: Positive = 0.05
    min_speed: Positive = 0.01
    preview: Annotated[float, Field(ge=0.0, le=5.0, allow_inf_nan=False)] = 0.0
    sliding_direction: Literal["measured", "planned"] = "measured"

    @property
    def segment_length(self) -> float:
        """Length of one motion from rest to rest, m (a stroke, or the whole circle)."""
        if self.pattern == "strokes":
            return self.stroke_length
        return 2.0 * math.pi * self.radius * self.turns

    @property
    def segments(self) -> int:
        """Number of motions from rest to rest."""
        return self.strokes if self.pattern == "strokes" else 1

    @property
    def segment_time(self) -> float:
        """Duration of one motion, s: L / v + 2 T_a (1 - 2 / pi)."""
        return motion.duration(self.segment_length, self.speed, self.accel_time)

    @property
    def duration(self) -> float:
        """Sliding time, s."""
        return self.segments * self.segment_time

    @model_validator(mode="after")
    def _reaches_speed(self) -> WipeSpec:
        need = motion.min_length(self.speed, self.accel_time)
        if self.segment_length < need:
            raise ValueError(
                f"a {self.pattern} motion of {self.segment_length:.3g} m is too short to reach "
                f"speed {self.speed} m/s and stop again within accel_time {self.accel_time} s: "
                f"it needs >= 4 accel_time speed / pi = {need:.3g} m"
            )
        return self


@dataclass(frozen=True)
class WallSpec:
    """Where the wall is and where the palm presses on it.

    Attributes:
        distance: Distance along +x from the midpoint of the soles to the
            wall's face, m.
        palm_height: Height of the press point above the soles, m.
        palm_lateral: Lateral (y) position of the press point, m.
    """

    distance: float
    palm_height: float
    palm_lateral: float


#: The sites the push-wall controller needs a contact on: the soles.
REQUIRED_SITES = SOLES
#: The palm sites; the push-wall controller takes one hand contact or more, on these.
PALM_SITES = PALMS
#: The modes a hand contact may have: its normal force is regulated (prescribed
#: or sliding); a "fixed" palm (its force left to the QP) is not a hand behaviour.
HAND_MODES = ("prescribed", "sliding")


@dataclass(frozen=True)
class HandSpec:
    """One hand contact with what it presses with and where.

    Attributes:
        contact: The hand's contact (on a palm site).
        force: Its normal-force profile: the contact's ``[contact.force]``,
            or the scenario's ``[force]``.
        press: Its press point on the wall (lateral y, height above the soles), m.
    """

    contact: ContactSpec
    force: ForceProfile
    press: tuple[float, float]

    @property
    def site(self) -> str:
        """The hand's palm site."""
        return str(self.contact.site)

    @property
    def name(self) -> str:
        """The hand contact's name."""
        return self.contact.name


def hand_specs(
    contacts: Sequence[ContactSpec], force: ForceProfile, wall: WallSpec
) -> tuple[HandSpec, ...]:
    """Return the hand contacts (on a palm site) in the file's order: the first is "the hand".

    Args:
        contacts: Every contact of the scenario.
        force: The scenario's ``[force]``, for the hands without their own.
        wall: The scenario's press point, for the hands without their own.
    """
    return tuple(
        HandSpec(
            c,
            c.force if c.force is not None else force,
            (
                wall.palm_lateral if c.press_lateral is None else float(c.press_lateral),
                wall.palm_height if c.press_height is None else float(c.press_height),
            ),
        )
        for c in contacts
        if c.site in PALM_SITES
    )


def _overlap(a: HandSpec, b: HandSpec) -> bool:
    """Tell whether two hands' pads overlap on the wall (palm x is up, y lateral)."""
    dy, dz = abs(a.press[0] - b.press[0]), abs(a.press[1] - b.press[1])
    ca, cb = a.contact, b.contact
    return dy < ca.half_width + cb.half_width and dz < ca.half_length + cb.half_length


@dataclass(frozen=True)
class ControllerSpec:
    """Everything a push-wall controller is built from.

    Attributes:
        robot: The robot's description.
        contacts: The contacts it uses: one on each of :data:`REQUIRED_SITES`
            (mode fixed) and one or more on the palms (:data:`PALM_SITES`,
            :data:`HAND_MODES`), whose pads do not overlap on the wall.
        force: The scenario's normal-force profile (a hand's own
            ``[contact.force]`` replaces it for that hand).
        wall: The wall and the scenario's press point (a hand's own
            ``press_lateral`` / ``press_height`` replace it for that hand).
        config: The gains and settings (the ``[controller]`` table).
        control_period: s.
        observer: State estimator kind (see
            :func:`balance_sim.robot.observer.make_observer`).
        sensors: How the sensors read (:mod:`balance_sim.robot.sensor_config`);
            the plant's setting, so that the controller processes what it gets.
        wipe: The wiping path (each sliding hand follows it from its press
            point); None: the palms only push.
        feet_width: Initial distance between the soles' centres, m; None: the
            standing keyframe's (see :func:`balance_sim.control.stance.stance_qpos`).
        floor_slope_deg: The floor's slope, deg (``scene.floor_slope_deg``):
            the initial posture has the soles flat on it.
        source: The file the spec comes from, named in error messages.

    Raises:
        InputError: a site with two contacts, a sole without a contact or
            not fixed, no hand contact, a hand contact "fixed", two hands
            whose pads overlap (field ``contact``).
    """

    robot: RobotDescription
    contacts: tuple[ContactSpec, ...]
    force: ForceProfile
    wall: WallSpec
    config: ControllerConfig
    control_period: float
    observer: str = "kinematic-inertial"
    sensors: SensorsConfig = IDEAL_SENSING
    wipe: WipeSpec | None = None
    feet_width: float | None = None
    floor_slope_deg: float = 0.0
    source: str | None = None

    def __post_init__(self) -> None:
        """Check that every contact is one the controller uses (see Raises)."""
        sites = [c.site for c in self.contacts]
        for twice in sorted({s for s in sites if sites.count(s) > 1}):
            both = ", ".join(f"'{c.name}'" for c in self.contacts if c.site == twice)
            self._refuse(f"contacts {both} are both on site {twice}; one contact per site")
        for required in REQUIRED_SITES:
            c = self.contact_on(required)
            if c.mode != "fixed":
                self._refuse(
                    f"contact '{c.name}' on {c.site} has mode '{c.mode}': the push-wall "
                    "controller keeps the soles on the floor; allowed: 'fixed'"
                )
        hands = self.hands
        if not hands:
            self._refuse(
                "the push-wall controller needs a hand contact, on "
                f"{' or '.join(PALM_SITES)}; the scenario has none"
            )
        for h in hands:
            if h.contact.mode not in HAND_MODES:
                self._refuse(
                    f"contact '{h.name}' on {h.site} has mode '{h.contact.mode}': the "
                    "push-wall controller regulates a hand's normal force; allowed: "
                    + " or ".join(f"'{m}'" for m in HAND_MODES)
                )
        for i, a in enumerate(hands):
            for b in hands[i + 1 :]:
                if _overlap(a, b):
                    self._refuse(
                        f"contacts '{a.name}' and '{b.name}' press at overlapping wall points "
                        f"(y = {a.press[0]:g} and {b.press[0]:g} m, height {a.press[1]:g} "
                        f"and {b.press[1]:g} m): give each hand its own press_lateral "
                        "(or press_height) so that their pads do not overlap"
                    )

    def _refuse(self, message: str) -> NoReturn:
        raise InputError(message, field="contact", source=self.source)

    @property
    def hands(self) -> tuple[HandSpec, ...]:
        """The hand contacts, in the file's order (:func:`hand_specs`)."""
        return hand_specs(self.contacts, self.force, self.wall)

    @property
    def palm_site(self) -> str:
        """Return the site of the first hand contact."""
        return self.hands[0].site

    def contact_on(self, site: str) -> ContactSpec:
        """Return the contact on ``site``.

        Raises:
            InputError: no contact on that site (field ``contact``).
        """
        for c in self.contacts:
            if c.site == site:
                return c
        raise InputError(
            f"no contact on site '{site}'; the push-wall controller needs contacts on "
            + ", ".join(REQUIRED_SITES)
            + " and on a palm",
            field="contact",
            source=self.source,
        )
