"""The paper's mathematics, with no simulator inside.

Contacts and their frames (:mod:`.contact`, :mod:`.wrench`), the contact
wrench cone (:mod:`.wrench_cone`), the CoM support area (:mod:`.support_area`:
the paper's construction and the exact projection, :mod:`.projection`,
:mod:`.polygon`), the centroidal QP (:mod:`.centroidal`) and stance files
(:mod:`.stance`). numpy, scipy, proxsuite, daqp and numba: usable on its own
with a real robot. docs/centroidal-qp.md and docs/csa.md derive the maths.
"""
