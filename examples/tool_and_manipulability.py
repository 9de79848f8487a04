"""A tool frame on the UR5, the world-aligned Jacobian, manipulability and its ellipsoids (MR §5.4).

Run: ``python examples/tool_and_manipulability.py [--html OUT.html]``

``with_tool`` adds a 12 cm tool centre point below the flange without losing the URDF's names,
limits, visuals or the closed-form solver. ``jacobian(q, "world")`` gives the tool point's
velocity and the angular velocity in base axes, rows (ω, v): roboticstoolbox's ``jacob0`` and
pinocchio's ``LOCAL_WORLD_ALIGNED`` Jacobian with the two row blocks swapped. As the elbow
stretches out the Jacobian loses a direction: the smallest singular value and the Yoshikawa
measure √det(J Jᵀ) drop to zero and the condition number blows up. With ``--html`` the linear
velocity ellipsoids (radii in m/s per rad/s of joint speed, drawn as metres) of the stretched and
the bent arm are drawn with ``Viewer.show_ellipsoid`` into a self-contained HTML file.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import robokin as rk

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--html", type=Path, help="also draw the velocity ellipsoids into this HTML file")
args = parser.parse_args()

ur5 = rk.robots.load("ur5")
T_flange_tcp = np.eye(4)
T_flange_tcp[:3, 3] = [0.0, 0.0, 0.12]  # 12 cm along the flange's z axis
tool = ur5.with_tool(T_flange_tcp, name="tcp")
print(tool, "| analytic solver kept:", tool.analytic_solver)

q = np.array([0.3, -1.2, 1.4, -1.6, -1.5, 0.2])
gap = np.abs(tool.fk(q) - ur5.fk(q) @ T_flange_tcp).max()
print(f"|fk_tool(q) - fk(q) T_flange_tcp| = {gap:.1e}")

# The world Jacobian predicts the tool point's velocity: compare with a finite difference.
J = tool.jacobian(q, "world")
q_dot = np.array([0.1, -0.2, 0.3, 0.1, 0.2, -0.1])
h = 1e-6
p_dot = (tool.fk(q + h * q_dot)[:3, 3] - tool.fk(q - h * q_dot)[:3, 3]) / (2 * h)
print(f"tool point velocity: J_world q_dot = {np.round(J[3:] @ q_dot, 6)} m/s")
print(f"|J_world[3:] q_dot - dp/dt (finite difference)| = {np.abs(J[3:] @ q_dot - p_dot).max():.1e}")
J_rtb = np.vstack((J[3:], J[:3]))  # rows (v, ω), as roboticstoolbox's jacob0 and pinocchio's
print(f"rows (v, ω) for rtb / pinocchio: first row {np.round(J_rtb[0], 4)}")

# Stretch the elbow (joint 3 → 0): the arm loses a direction of motion.
print("elbow [rad]  yoshikawa  condition  sigma_min  linear radii [m/s per rad/s]")
for elbow in (1.4, 0.7, 0.2, 0.0):
    qe = q.copy()
    qe[2] = elbow
    w = float(tool.manipulability(qe))
    c = float(tool.manipulability(qe, "condition"))
    s = float(tool.manipulability(qe, "min_singular_value"))
    radii = tool.ellipsoids(qe).linear.radii
    print(f"{elbow:11.2f}  {w:9.5f}  {c:9.3g}  {s:9.2e}  {np.round(radii, 4)}")

ellipsoids = tool.ellipsoids(q)
force = tool.ellipsoids(q, "force")
print(f"velocity ellipsoid at q: centre {np.round(ellipsoids.linear.center, 4)} m")
print(f"  axes (columns):\n{np.round(ellipsoids.linear.axes, 4)}")
print(f"  radii {np.round(ellipsoids.linear.radii, 4)}, force radii {np.round(force.linear.radii, 4)}")

if args.html is not None:
    from robokin.viz import Viewer

    with Viewer(tool, q, serve=False) as viewer:  # serve=False: record the scene, serve nothing
        for name, elbow, rgba in (
            ("bent", 1.4, (0.2, 0.5, 1.0, 0.35)),
            ("stretched", 0.05, (1.0, 0.4, 0.1, 0.35)),
        ):
            qe = q.copy()
            qe[2] = elbow
            e = tool.ellipsoids(qe).linear
            viewer.show_ellipsoid(name, e.center, e.axes, 0.2 * e.radii, rgba=rgba)  # 0.2 s of motion
        print(f"wrote {viewer.save_html(args.html)}")
