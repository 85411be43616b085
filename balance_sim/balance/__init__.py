"""The paper's mathematics, with no simulator inside.

Contacts and their frames, the contact wrench cone, the CoM support area (the
paper's construction and the exact projection) and the centroidal QP. Pure
numpy + proxsuite: usable on its own with a real robot.
"""
