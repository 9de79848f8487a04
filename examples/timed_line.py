"""A straight tool motion with a quintic time scaling, retimed to the UR5's joint speed limits.

Run: ``python examples/timed_line.py``

``robokin.paths.line`` samples a decoupled straight line (MR §9.1) at the path parameters of a
quintic time scaling (MR §9.2, zero velocity and acceleration at both ends); ``solve_path``
solves it continuously and, with ``retime=True``, stretches the times by the smallest factor
that keeps every joint within its URDF velocity limit.
"""

from __future__ import annotations

import numpy as np

import robokin as rk
from robokin import paths
from robokin.ik import solve_path

ur5 = rk.robots.load("ur5")
q0 = np.array([0.3, -1.2, 1.4, -1.6, -1.5, 0.2])
start = ur5.fk(q0)
end = start.copy()
end[:3, 3] += [0.0, 0.35, -0.10]  # 36 cm sideways and down, same orientation

timing = paths.quintic(0.3, 40)  # asked: 0.3 s, far too fast for the arm
path = paths.line(start, end, timing, kind="decoupled")
straight = np.abs(np.cross(path.poses[:, :3, 3] - start[:3, 3], end[:3, 3] - start[:3, 3])).max()
print(f"{len(path)} poses; largest distance of the tool origin from the line: {straight:.1e} m")

asked = solve_path(ur5, path, q0)
speed = np.abs(asked.joint_velocity) / ur5.velocity_limits
print(f"as asked: all reached: {asked.all_succeeded}, duration {asked.times[-1]:.2f} s, ", end="")
print(f"peak joint speed {speed.max():.2f} x its limit")

retimed = solve_path(ur5, path, q0, retime=True)
speed = np.abs(retimed.joint_velocity) / ur5.velocity_limits
print(f"retimed: time_scale {retimed.time_scale:.3f}, duration {retimed.times[-1]:.3f} s, ", end="")
print(f"peak joint speed {speed.max():.6f} x its limit")
same = np.array_equal(asked.q, retimed.q)
print(f"largest tip error {retimed.position_error.max():.1e} m; same joint path: {same}")
