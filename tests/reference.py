"""Published robot data shared by the tests, and small reference helpers written from definitions.

The numbers are from /work/shared/reference/README.md (Lynch & Park, *Modern Robotics*, 2017,
Examples 4.5 and 4.7, Exercises 6.12 and 6.13; Corke's DH table of the PUMA 560). Units are
metres and radians, twists are (ω, v), screws are rows. The arrays are read-only: copy one to
change it. Nothing here imports robokin, so that tests of the model files stay independent of it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from robokin import Chain


def _frozen(rows: object) -> np.ndarray:
    array = np.array(rows, dtype=float)
    array.setflags(write=False)
    return array


# ----------------------------------------------------------------------------- UR5 (MR Example 4.5)

W1, W2, L1, L2, H1, H2 = 0.109, 0.082, 0.425, 0.392, 0.089, 0.095
UR5_HOME = _frozen([[-1, 0, 0, L1 + L2], [0, 0, 1, W1 + W2], [0, 1, 0, H1 - H2], [0, 0, 0, 1]])
UR5_SPACE = _frozen(
    [
        (0, 0, 1, 0, 0, 0),
        (0, 1, 0, -H1, 0, 0),
        (0, 1, 0, -H1, 0, L1),
        (0, 1, 0, -H1, 0, L1 + L2),
        (0, 0, -1, -W1, L1 + L2, 0),
        (0, 1, 0, H2 - H1, 0, L1 + L2),
    ]
)
UR5_BODY = _frozen(
    [
        (0, 1, 0, W1 + W2, 0, L1 + L2),
        (0, 0, 1, H2, -L1 - L2, 0),
        (0, 0, 1, H2, -L2, 0),
        (0, 0, 1, H2, 0, 0),
        (0, -1, 0, -W2, 0, 0),
        (0, 0, 1, 0, 0, 0),
    ]
)
#: The book's configuration of Example 4.5 and the pose there.
UR5_Q = _frozen([0, -np.pi / 2, 0, 0, np.pi / 2, 0])
UR5_POSE = _frozen([[0, -1, 0, 0.095], [1, 0, 0, 0.109], [0, 0, 1, 0.988], [0, 0, 0, 1]])
#: Exercise 6.12's target T_sd (start θ0 = 0.1 for every joint).
UR5_TARGET = _frozen([[0, 1, 0, -0.5], [0, 0, -1, 0.1], [-1, 0, 0, 0.1], [0, 0, 0, 1]])

# ----------------------------------------------------------------------------- Barrett WAM (MR Example 4.7)

WL1, WL2, WL3, WW1 = 0.550, 0.300, 0.060, 0.045
WAM_HOME = _frozen([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, WL1 + WL2 + WL3], [0, 0, 0, 1]])
WAM_BODY = _frozen(
    [
        (0, 0, 1, 0, 0, 0),
        (0, 1, 0, WL1 + WL2 + WL3, 0, 0),
        (0, 0, 1, 0, 0, 0),
        (0, 1, 0, WL2 + WL3, 0, WW1),
        (0, 0, 1, 0, 0, 0),
        (0, 1, 0, WL3, 0, 0),
        (0, 0, 1, 0, 0, 0),
    ]
)
#: The book's configuration of Example 4.7 and the pose there (6 printed decimals).
WAM_Q = _frozen([0, np.pi / 4, 0, -np.pi / 4, 0, -np.pi / 2, 0])
WAM_POSE = _frozen([[0, 0, -1, 0.315729], [0, 1, 0, 0], [1, 0, 0, 0.657089], [0, 0, 0, 1]])
#: Exercise 6.13's target T_sd (start θ0 = 0.1 for every joint).
WAM_TARGET = _frozen([[1, 0, 0, 0.5], [0, 1, 0, 0], [0, 0, 1, 0.4], [0, 0, 0, 1]])

# ----------------------------------------------------------------------------- PUMA 560 (Corke)

#: Standard DH rows (d, a, α); θ_i = q_i.
PUMA_DH = (
    (0.6718, 0.0, np.pi / 2),
    (0.0, 0.4318, 0.0),
    (0.15005, 0.0203, -np.pi / 2),
    (0.4318, 0.0, np.pi / 2),
    (0.0, 0.0, -np.pi / 2),
    (0.0, 0.0, 0.0),
)
#: Joint limits (lower, upper) [deg].
PUMA_LIMITS_DEG = ((-160, 160), (-45, 225), (-225, 45), (-110, 170), (-100, 100), (-266, 266))

# ----------------------------------------------------------------------------- helpers


def vee(m: np.ndarray) -> np.ndarray:
    """The twist (ω, v) of a 4×4 matrix [V] (its se(3) part; MR eq. 3.70)."""
    return np.array([m[2, 1], m[0, 2], m[1, 0], m[0, 3], m[1, 3], m[2, 3]])


def fd_jacobians(
    chain: Chain, q: np.ndarray, link: str | None = None, h: float = 1e-6
) -> tuple[np.ndarray, np.ndarray]:
    """Central differences: [V_s] = Ṫ T⁻¹ and [V_b] = T⁻¹ Ṫ per joint (MR §5.1).

    Returns:
        ``(6, n)`` space and body Jacobians of ``chain.fk(q, link)``.
    """
    t_inv = np.linalg.inv(chain.fk(q, link))
    js, jb = np.zeros((6, chain.dof)), np.zeros((6, chain.dof))
    for i in range(chain.dof):
        dq = np.zeros(chain.dof)
        dq[i] = h
        dt = (chain.fk(q + dq, link) - chain.fk(q - dq, link)) / (2 * h)
        js[:, i] = vee(dt @ t_inv)
        jb[:, i] = vee(t_inv @ dt)
    return js, jb
