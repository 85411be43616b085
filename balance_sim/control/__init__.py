"""The whole-body controller: tasks, admittance, foot force control, state machine.

Entry point: :func:`balance_sim.control.factory.make_controller` builds the
controller a scenario's ``[controller]`` table asks for (validated by
:mod:`balance_sim.control.config`); both variants implement
:class:`balance_sim.control.interface.Controller`.

Modules, one concept each:

- ``config``: ControllerConfig, every gain with its bounds, units and reason.
- ``references``: the force profile f_des(t) and its phases.
- ``admittance``: p_dot = A (f_des - f) along the normal, compliance in the plane.
- ``foot_force``: Kajita's foot force difference control.
- ``state_machine``: reach, approach, push, release, rest; transitions as events.
- ``whole_body``: the mink IK closed on the observed robot.
- ``controllers``: the centroidal-QP controller and the fixed-CoM baseline.
- ``factory``: make_controller.
"""
