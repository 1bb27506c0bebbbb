"""Scenario texts that several test modules run."""

#: A planet on a long orbit: format with ``method`` and ``t_end``.
LONG = """
[simulation]
dimensions = 2
method = "{method}"
dt = 0.01
t_end = {t_end}
rtol = 1e-10
atol = 1e-12
record_every = 3

[[particles]]
name = "sun"
mass = 1.0
position = [0.0, 0.0]

[[particles]]
name = "planet"
mass = 1e-3
position = [0.5, 0.0]
velocity = [0.0, 1.7]

[[forces]]
kind = "newtonian_gravity"
G = 1.0
"""
