"""The whole-body controller: the soles on the floor, a palm on the wall, the CoM placed.

Entry point: :func:`balance_sim.control.factory.make_controller` builds the
controller of a :class:`~balance_sim.control.spec.ControllerSpec` (the
scenario file composes one: :func:`balance_sim.scenario.build_controller`);
it implements :class:`balance_sim.control.interface.Controller`.

Modules, one concept each:

- ``spec``: the controller's inputs (contacts, force profile, wipe, wall).
- ``config``: ControllerConfig, every gain with its bounds, units and reason.
- ``controller``: the tick, composed of the parts below.
- ``com_strategy``: where the CoM goes (centroidal QP, or fixed CoM).
- ``force_limit``: the largest hand force the robot balances.
- ``contact_set``: the balance layer's contacts from the observed robot.
- ``hand``: one hand's state machine, force target and palm command.
- ``state_machine``, ``references``, ``admittance``, ``wipe_path``,
  ``sliding``: the hand's parts.
- ``sensor_monitor``, ``hand_sensor``, ``sensor_check``: the sensor checks,
  the palm's, and their detectors.
- ``foot_force``: Kajita's foot force difference control.
- ``filters``: the CoM target's smoothing, the min-jerk ramp.
- ``whole_body``, ``ik``, ``tasks``: the mink IK closed on the observed robot,
  its QP (built apart from its solve), the frame task.
- ``stance``: initial configurations with the feet apart.
- ``rotations``, ``finite``: small helpers.
- ``factory``: make_controller.
"""
