"""Benchmarks of the balance core, run by ``balance-sim bench``.

Each module measures one piece against the alternatives in the same run, on
the same inputs, and returns a JSON-ready dict of figures (medians, us).
Nothing here is imported by the package itself.
"""
