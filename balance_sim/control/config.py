"""The controller's settings and gains: the ``[controller]`` table of a scenario.

Every gain has bounds and units. Where a value comes from the authors' public
mc_rtc controller (SaeidSamadi/SlidingContact_CentroidalQP) or from mc_rtc's
stabilizer it says so; the others are our choices, with the reason next to
them. The IK is first order (mink): a task "stiffness" K (1/s) becomes the
mink task gain ``min(1, K * dt)``, i.e. the task's error decays as exp(-K t).

The scenario file's ``[controller]`` table is a :class:`ControllerConfig`,
validated when the file is loaded (errors name the file and the field,
``controller.hand.admittance_push``).
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field


class StrictModel(BaseModel):
    """A table of a file a user writes: unknown fields refused, frozen once validated."""

    model_config = ConfigDict(extra="forbid", frozen=True)


class ComGains(StrictModel):
    """The CoM task: the paper's second-order behaviour, tracked by the IK.

    The centroidal QP's CoM ``u`` drives a second-order reference
    ``x'' = K (u - x) + D (u' - x')`` with ``D = 2 zeta sqrt(K)``
    (:class:`~balance_sim.control.filters.ComReference`), as mc_rtc's CoMTask
    drives its model's CoM; the whole-body IK, run on the observed robot,
    tracks ``x`` with ``x'`` fed forward (an integral loop of rate
    ``ik_rate``), as the servos track mc_rtc's model. In push_wall the real
    CoM lags the QP's CoM by 0.26 s (``com_lag_s``; 0.475 s with the former
    0.1 m/s slew limit and 0.5 s filter).

    Attributes:
        weight: mink cost of the CoM task, 1/m (a cost c weighs the squared
            error by c^2, as mc_rtc's weight does). 100: the CoM dominates
            posture (cost 1/rad scale) and yields only to the feet and the
            palm's position axes. The IK, closed on the observed robot, meets
            every task it can, so a weight only splits an error that cannot
            be met: 600 (the authors' 2000 against their palm's 500, i.e.
            cost ratio 2 against our palm's 300) changes push_wall's
            com_lag_s, com_hysteresis_m and hold rmse by under 5 % (``run
            push_wall --set controller.com.weight=600``, measured with the
            feed-forward on).
        stiffness: K, 1/s^2: the authors' 60 (their CoMTask's stiffness).
        damping_ratio: zeta: 1, critically damped (mc_rtc's default damping
            2 sqrt(K)): a step of ``u`` is followed without overshoot.
        max_speed: Limit of each component of the QP CoM's velocity ``u'``
            fed forward (mc_rtc's ``refVel``), m/s; 0 (the default, as the
            authors' task): none. The reference then lags a ramp of ``u`` by
            D / K = 0.26 s, and the CoM at one force differs between the
            force's rise and its fall by about twice that lag times the CoM's
            speed (29 mm in push_wall, ``com_hysteresis_m``). Fed forward (0.1 with
            ``feed_time`` 0.3: ``run push_wall --set
            controller.com.max_speed=0.1``) the lag falls to 0.04 s and the
            hysteresis to 1 cm, but the CoM's acceleration at the ramps'
            corners rises from 0.19 to 0.33 m/s^2: the static QP plans no
            force for it, the palm's force error follows about -20 kg x a
            (tests/control/test_controllers.py), the palm unloads to 0 N
            where the ramp starts from the 5 N preload and the force peaks at
            70 N where it ends (the CoM 10 mm past its target).
        feed_time: Time constant of the low-pass of the fed-forward
            velocity, s (0: none).
        lead: How far ahead along the reference the IK aims, s: the IK's CoM
            target is ``x + lead x'``, so that the body, which reaches a
            joint command with a delay (one control tick of sensing latency,
            then the position servos), lands on the reference ``x`` itself.
            0.015: with 0 the ground-truth CoM lags the reference by 0.01 s
            (push_wall), 0.015 s (wipe) and 0.02 s (push_wall_g1) over their
            3 s ramps (``com_tracking_lag_s``, e.g. ``run push_wall --set
            controller.com.lead=0``); with 0.015 by at most a tick.
        ik_rate: Rate of the IK's integral loop that moves the real CoM onto
            the reference, 1/s: its error decays with a 0.4 s time
            constant, below the body's servo bandwidth (tens of rad/s); the
            reference's velocity is fed forward, so a moving reference is
            tracked without the lag v / rate.
    """

    weight: float = Field(default=100.0, gt=0.0, le=1e5, allow_inf_nan=False)
    stiffness: float = Field(default=60.0, gt=0.0, le=400.0, allow_inf_nan=False)
    damping_ratio: float = Field(default=1.0, ge=0.5, le=5.0, allow_inf_nan=False)
    max_speed: float = Field(default=0.0, ge=0.0, le=1.0, allow_inf_nan=False)
    feed_time: float = Field(default=0.3, ge=0.0, le=2.0, allow_inf_nan=False)
    lead: float = Field(default=0.015, ge=0.0, le=0.1, allow_inf_nan=False)
    ik_rate: float = Field(default=2.5, gt=0.0, le=200.0, allow_inf_nan=False)


class PostureGains(StrictModel):
    """Posture task towards half-sitting.

    Attributes:
        weight: mink cost, 1/rad. 1: a regulariser (the paper's posture task
            only removes the redundancy).
        free_arm_weight: mink cost of the free arm's joints, 1/rad. 30: with
            the regulariser's cost the IK swings the free arm forward to move
            the CoM (cheap), until the free palm touches the wall and takes
            part of the push.
        stiffness: 1/s. 0.3: the posture can never be met while the other
            tasks hold, and on the observed robot every task is an integral
            loop, so the posture's pull becomes a steady drift that the other
            loops balance with a steady error: a force bias that grows with
            this rate.
    """

    weight: float = Field(default=1.0, ge=0.0, le=1e4, allow_inf_nan=False)
    free_arm_weight: float = Field(default=30.0, ge=0.0, le=1e4, allow_inf_nan=False)
    stiffness: float = Field(default=0.3, ge=0.0, le=200.0, allow_inf_nan=False)


class FeetGains(StrictModel):
    """Both sole tasks (fixed contacts).

    Attributes:
        position_weight: mink cost, 1/m. 1000: the soles dominate every other
            task, as a contact constraint would.
        orientation_weight: mink cost, 1/rad.
        stiffness: 1/s. The observer anchors the soles, so their error is
            small; 20 /s brings a foot back flat within 0.1 s.
    """

    position_weight: float = Field(default=1000.0, gt=0.0, le=1e6, allow_inf_nan=False)
    orientation_weight: float = Field(default=300.0, gt=0.0, le=1e6, allow_inf_nan=False)
    stiffness: float = Field(default=20.0, gt=0.0, le=200.0, allow_inf_nan=False)


class WaistGains(StrictModel):
    """Waist (floating base) and torso orientation tasks: keep them upright.

    Attributes:
        weight: mink cost of the waist, 1/rad. 30: the pelvis stays level, so
            that the CoM moves by translating the hips rather than by bending
            (bending would pull the hand off the wall).
        torso_weight: mink cost of the torso, 1/rad, towards its half-sitting
            lean. Without it the chest leans back to its joint limit and yaws
            until the free palm touches the wall; a larger weight biases the
            force more (an unmet task's pull, see PostureGains); 3.
        stiffness: 1/s.
    """

    weight: float = Field(default=30.0, ge=0.0, le=1e5, allow_inf_nan=False)
    torso_weight: float = Field(default=3.0, ge=0.0, le=1e5, allow_inf_nan=False)
    stiffness: float = Field(default=2.0, ge=0.0, le=200.0, allow_inf_nan=False)


class HandGains(StrictModel):
    """Right palm: reach, admittance along the wall normal, compliance in the wall plane.

    Attributes:
        position_weight: mink cost, 1/m. 300: the tasks that cannot be met
            (posture, torso) pull on every other task with a steady error;
            on the admittance axis that error is a steady velocity, i.e. a
            force bias, which a larger weight makes smaller.
        orientation_weight: mink cost, 1/rad.
        stiffness: Rate of the palm's position-controlled axes, 1/s (below
            the body's 11 rad/s pitching mode on the ankle servos).
        admittance_push: Gain A of p_dot = A (f_des - f) along the wall
            normal when pushing, m/s per N (the authors' 0.003).
        admittance_wipe: The same when sliding (the authors' 0.002).
        tangential_admittance: Compliance in the wall plane, m/s per N of
            tangential force: the palm yields to friction so that the wall
            does not drag it (and the body) along. 0.002: as soft as the
            normal axis.
        rotational_admittance: Compliance about the palm's tilt axes in
            contact, rad/s per N m: the palm lies flat on the wall instead of
            pressing on an edge.
        max_speed: Speed limit of the admittance and the approach, m/s.
        approach_speed: Speed of the palm towards the wall after reaching
            the pre-contact pose, m/s.
        contact_speed: Speed at which the palm touches the wall, m/s. The
            wall's contact is stiff (10 ms time constant): the impact force
            grows with the speed, so the palm slows down near the expected
            wall.
        slowdown_distance: Distance from the expected wall face below which
            the approach slows from approach_speed to contact_speed, m.
        preload: Normal force kept between contact and the ramp, N: a palm
            that hovers at 0 N loses the wall and hits it again when the ramp
            starts.
        preload_time: Time over which the preload enters after the touch
            (min-jerk), s; 0: stepped in at the touch. A preload stepped in
            moves the centroidal QP's CoM by h F / (m g) = 14 mm at once (5 N
            at 1.1 m), and the body's reaction to the CoM's start can carry
            the palm off the wall. 0.5 s: the QP's CoM starts with zero
            acceleration, and in push_wall the contact
            stays closed without an impact (tests/control/test_controllers.py).
        standoff: Distance of the pre-contact pose from the wall, m.
        reach_time: Time to move the palm from its posture to the
            pre-contact pose, s.
    """

    position_weight: float = Field(default=300.0, gt=0.0, le=1e5, allow_inf_nan=False)
    orientation_weight: float = Field(default=5.0, ge=0.0, le=1e5, allow_inf_nan=False)
    stiffness: float = Field(default=4.0, gt=0.0, le=200.0, allow_inf_nan=False)
    admittance_push: float = Field(default=0.003, ge=0.0, le=0.05, allow_inf_nan=False)
    admittance_wipe: float = Field(default=0.002, ge=0.0, le=0.05, allow_inf_nan=False)
    tangential_admittance: float = Field(default=0.002, ge=0.0, le=0.05, allow_inf_nan=False)
    rotational_admittance: float = Field(default=0.05, ge=0.0, le=1.0, allow_inf_nan=False)
    max_speed: float = Field(default=0.1, gt=0.0, le=1.0, allow_inf_nan=False)
    approach_speed: float = Field(default=0.05, gt=0.0, le=0.5, allow_inf_nan=False)
    contact_speed: float = Field(default=0.005, gt=0.0, le=0.5, allow_inf_nan=False)
    slowdown_distance: float = Field(default=0.015, ge=0.0, le=0.3, allow_inf_nan=False)
    preload: float = Field(default=5.0, ge=0.0, le=50.0, allow_inf_nan=False)
    preload_time: float = Field(default=0.5, ge=0.0, le=5.0, allow_inf_nan=False)
    standoff: float = Field(default=0.04, ge=0.0, le=0.3, allow_inf_nan=False)
    reach_time: float = Field(default=1.5, ge=0.1, le=30.0, allow_inf_nan=False)


class FootForceGains(StrictModel):
    """Foot force difference control (Kajita et al., IROS 2010).

    Attributes:
        admittance: A_z, s/kg (m/s per N of force-difference error); the
            authors' 1e-4, capped at mc_rtc's stabilizer limit 5e-4.
        damping: Rate at which the offset z returns to 0, 1/s (mc_rtc's
            dfzDamping ranges 0 to a few Hz); 1 /s.
        max_offset: Limit of |z|, m: a few millimetres of servo deflection
            shift the whole weight.
        max_speed: Limit of |z_dot|, m/s.
    """

    admittance: float = Field(default=1e-4, ge=0.0, le=5e-4, allow_inf_nan=False)
    damping: float = Field(default=1.0, ge=0.0, le=20.0, allow_inf_nan=False)
    max_offset: float = Field(default=0.01, gt=0.0, le=0.05, allow_inf_nan=False)
    max_speed: float = Field(default=0.02, gt=0.0, le=0.2, allow_inf_nan=False)


class IkSettings(StrictModel):
    """Differential IK (mink) settings.

    Attributes:
        solver: The IK's QP solver: "daqp" (the solver of record, the joint
            limits as simple bounds), or another solver through qpsolvers.
        damping: Levenberg-Marquardt damping, added to every DoF.
        max_joint_speed: Limit of the command's joint rates, rad/s.
        max_deflection: Limit of |command - encoder| per joint, rad; bounds
            the windup of the integral loop when the robot cannot follow
            (a tipping baseline) at ten times the half-sitting servo sag.
        closed_loop: Run the IK on the observed robot (true, see
            balance_sim.control.whole_body) or on its own integrated
            configuration (false: the open-loop IK, for comparison only).
    """

    solver: Literal["daqp", "quadprog", "osqp", "proxqp"] = "daqp"
    damping: float = Field(default=1e-3, ge=0.0, le=10.0, allow_inf_nan=False)
    max_joint_speed: float = Field(default=3.0, gt=0.0, le=20.0, allow_inf_nan=False)
    max_deflection: float = Field(default=0.15, gt=0.0, le=1.0, allow_inf_nan=False)
    closed_loop: bool = True


class ControllerConfig(StrictModel):
    """The ``[controller]`` table.

    Attributes:
        kind: "centroidal-qp" (the paper's controller) or "fixed-com" (the
            baseline: CoM held at its initial value, no QP, even feet split).
        com_target: Desired CoM of the QP: "centroid" of the CoM support area
            (the paper's CSA, ``csa_method``), or "chebyshev": the centre of
            the largest disc in the exact region, and the QP maximises the
            radius of a ball of balanced CoM positions
            (:mod:`balance_sim.balance.centroidal.chebyshev`). Only
            "chebyshev" applies on a sloped floor.
        csa_method: CoM support area: "paper" (shifted, scaled feet hull) or
            "exact" (projection of the equilibrium polytope).
        com_reach: Half side of the reachable-CoM box of the centroidal QP
            (``com_bounds``), centred on the initial CoM, m. 0.2: with the
            palm on the wall at 0.5 m and 1.1 m high, the whole-body IK
            follows a CoM target moved forward up to about there, where the
            right arm is straight. The other directions use the same half
            side: the soles' support (0.12 m behind, 0.17 m sideways) binds
            there first.
        cop_margin: Margin of the feet's CoP to the soles' edges when the
            controller looks for the largest hand force it can balance, m
            (see balance_sim.control.force_limit). 0.03: an eighth of the
            sole's length; a CoP on the edge is the edge of tipping, and the
            CoM lags its target by a few centimetres while it moves (the
            filter's v * 0.5 s).
        qp_com_weight: CoM weight of the centroidal QP, m^-2 (see
            balance_sim.balance.centroidal). 1e4, the QP's own default.
        qp_radius_weight: Weight w_r of the Chebyshev radius, m^-1 (the
            ``chebyshev`` target only); 1e6, the QP's own default.
        com: See :class:`ComGains`.
        posture: See :class:`PostureGains`.
        feet: See :class:`FeetGains`.
        waist: See :class:`WaistGains`.
        hand: See :class:`HandGains`.
        foot_force: See :class:`FootForceGains`.
        ik: See :class:`IkSettings`.
    """

    kind: Literal["centroidal-qp", "fixed-com"] = "centroidal-qp"
    com_target: Literal["centroid", "chebyshev"] = "centroid"
    csa_method: Literal["paper", "exact"] = "paper"
    qp_com_weight: float = Field(default=1e4, gt=0.0, le=1e9, allow_inf_nan=False)
    qp_radius_weight: float = Field(default=1e6, gt=0.0, le=1e9, allow_inf_nan=False)
    com_reach: float = Field(default=0.2, gt=0.0, le=1.0, allow_inf_nan=False)
    cop_margin: float = Field(default=0.03, ge=0.0, le=0.1, allow_inf_nan=False)
    com: ComGains = ComGains()
    posture: PostureGains = PostureGains()
    feet: FeetGains = FeetGains()
    waist: WaistGains = WaistGains()
    hand: HandGains = HandGains()
    foot_force: FootForceGains = FootForceGains()
    ik: IkSettings = IkSettings()


def task_gain(stiffness: float, dt: float) -> float:
    """Return mink's task gain for a first-order rate ``stiffness`` (1/s) at period dt (s)."""
    return min(1.0, max(0.0, stiffness * dt))
