"""The balance core on its own: a hand pushing a wall, no simulator.

Builds the push-wall stance (two flat feet, the right palm pressing a wall in
front of the robot), computes its CoM support area with the paper's
construction and with the exact projection, then solves the centroidal QP for
the CoM and the contact wrenches, and shows how the CoM must move forward as
the hand force grows (statics: h F / (m g)).

Run: .venv/bin/python examples/balance_core.py
"""

import numpy as np

from balance_sim.balance.centroidal import CentroidalQP
from balance_sim.balance.contact import Contact, ContactMode
from balance_sim.balance.support_area import support_area

MASS = 39.0  # kg
G = 9.81  # m/s^2
HAND_HEIGHT = 1.1  # m

feet = [
    Contact.from_normal(name, [0.0, y, 0.0], [0, 0, 1], [1, 0, 0], 0.12, 0.069, 0.5)
    for name, y in (("right_foot", -0.0785), ("left_foot", 0.0785))
]


def hand(force: float) -> Contact:
    """The right palm on a wall at x = 0.5 m, pressing with ``force`` newtons."""
    return Contact.from_normal(
        "right_hand",
        [0.5, -0.2, HAND_HEIGHT],
        normal=[-1, 0, 0],  # into the robot
        x_axis=[0, 0, 1],
        half_length=0.04,
        half_width=0.03,
        friction=0.5,
        mode=ContactMode.PRESCRIBED,
        normal_force=force,
    )


qp = CentroidalQP(MASS, gravity=G, com_height=0.78)
print(" force   CSA x-range (paper)     CSA area exact   QP CoM x   statics h F/(m g)")
for force in (0.0, 20.0, 40.0, 60.0):
    contacts = [*feet, hand(force)]
    paper = support_area(contacts, MASS, G, method="paper")
    exact = support_area(contacts, MASS, G, method="exact")
    result = qp.solve_contacts(contacts)  # desired CoM: the CSA's centroid
    assert result.ok, result.status
    xs = paper.vertices[:, 0]
    print(
        f"{force:5.0f} N  [{xs.min():+.3f}, {xs.max():+.3f}] m   "
        f"{exact.area:.4f} m^2      {result.com[0]:+.4f} m   "
        f"{HAND_HEIGHT * force / (MASS * G):+.4f} m"
    )

result = qp.solve_contacts([*feet, hand(60.0)])
print("\nwrenches at 60 N (world frame, N and N m about each contact point):")
for name, w in result.wrenches.items():
    print(f"  {name:11s} f = {np.round(w.force, 2)}  tau = {np.round(w.torque, 3)}")
