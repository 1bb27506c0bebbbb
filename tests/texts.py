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

#: Two rods head-on (masses 1 and 3, radius 0.1, +-5 m/s, a gap of 1.83 m), e = 0.5.
HEAD_ON = """
[simulation]
dimensions = 1
dt = "0.3 s"
t_end = "3 s"

[[particles]]
name = "a"
mass = "1 kg"
radius = "10 cm"
position = ["0 m"]
velocity = ["5 m/s"]

[[particles]]
name = "b"
mass = "3 kg"
radius = "100 mm"
position = ["2.03 m"]
velocity = ["-5 m/s"]

[collisions]
restitution = 0.5
"""

#: A ball between two walls in 1-D, with room for more settings (`extra`), its
#: speed (`v`) and forces (`forces`).
BOX_1D = """
[simulation]
dimensions = 1
method = "verlet"
dt = 0.01
t_end = 10
{extra}
[[particles]]
name = "ball"
mass = 1
position = [1.0]
velocity = [{v}]
{forces}
[boundary]
min = [0.0]
max = [2.0]
"""
