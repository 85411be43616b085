"""The whole-body controller: tasks, admittance, foot force control, state machine."""
