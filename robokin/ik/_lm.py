"""The seeded restart generator of the damped least-squares (Levenberg–Marquardt) IK solver.

The iteration itself is compiled, in :mod:`robokin._kernels._lm`; pose and rotation errors of the
results live in :mod:`._pose`, the chain's length scale in :mod:`._joints`, the thresholds in
:mod:`._tolerances`.
"""

from __future__ import annotations

import numpy as np

__all__ = ["restart_generator"]

# Mixed into the ``seed`` of the restart generator.
_RESTART_SALT = 0x6B696E


def restart_generator(seed: int) -> np.random.Generator:
    """The restart generator of ``seed``, salted.

    The salt keeps it from replaying the stream of a user's own ``np.random.default_rng(seed)``
    (targets drawn from that stream would otherwise be hit exactly by a restart).
    """
    return np.random.default_rng((_RESTART_SALT, seed))
