"""Finding the link pairs a checker can skip, as MoveIt's setup assistant does.

Over random configurations within the joint limits (uniform; unlimited revolute joints over
[−π, π], unlimited prismatic ones over [−1, 1] m), every pair of links that are not adjacent is
checked. A pair is reported

* ``"Adjacent"`` when its links are on the same rigid body or one moving joint apart,
* ``"Default"`` when it collides at the home configuration (q = 0, clipped into the limits),
* ``"Always"`` when it collides in at least ``always_fraction`` of the samples,
* ``"Never"`` when it collides in none of them.

Pairs that collide only sometimes are kept (they are the ones worth checking). "Never" is a
statistical finding: with ``samples`` draws, a pair that collides in a fraction f of the
configuration space is missed with probability (1 − f)^samples.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence

import numpy as np

from .._chain import Chain, JointType
from .._geometry import Visual
from ..errors import InputError
from ._checker import CollisionChecker
from ._errors import CollisionWarning
from ._shapes import MeshMode
from ._srdf import DisabledPair

__all__ = ["never_colliding_pairs"]

#: Default number of random configurations (MoveIt setup assistant's default).
SAMPLES = 10_000
#: Default fraction of samples above which a pair is "always" in collision (MoveIt's 95 %).
ALWAYS_FRACTION = 0.95
# Configurations checked per vectorised batch (bounds the memory of one pass).
_CHUNK = 2_000


def never_colliding_pairs(
    chain: Chain,
    samples: int = SAMPLES,
    seed: int = 0,
    *,
    geometry: Sequence[Visual] | None = None,
    always_fraction: float = ALWAYS_FRACTION,
    padding: float = 0.0,
    meshes: MeshMode = "triangles",
) -> tuple[DisabledPair, ...]:
    """Link pairs that need no collision check: adjacent, colliding at home, always or never.

    Args:
        chain: The chain (its collision geometry, or ``geometry``).
        samples: Random configurations checked, ≥ 1.
        seed: Seed of the random configurations (equal calls give equal answers).
        geometry: Link geometry to use instead of ``chain.collisions``.
        always_fraction: Fraction of samples in (0, 1] from which a pair counts as always colliding.
        padding: Safety margin [m] used for the checks.
        meshes: ``"triangles"`` or ``"convex"``, as for :class:`CollisionChecker`.

    Returns:
        The pairs, in the order Adjacent, Default, Always, Never; pass them as
        ``CollisionChecker(chain, srdf=pairs)`` or save them with
        :func:`~robokin.collision.write_srdf`.
    """
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 1:
        raise InputError(f"samples must be an integer ≥ 1; got {samples!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"seed must be an integer ≥ 0; got {seed!r}")
    if not (isinstance(always_fraction, (int, float)) and 0.0 < always_fraction <= 1.0):
        raise InputError(f"always_fraction must be a number in (0, 1]; got {always_fraction!r}")
    with warnings.catch_warnings():
        # A chain whose links are all adjacent has nothing to sample: that is an answer here.
        warnings.filterwarnings("ignore", "this CollisionChecker checks no pair", CollisionWarning)
        checker = CollisionChecker(chain, padding=padding, geometry=geometry, meshes=meshes)
    adjacent = [p for p in checker.disabled_pairs if p.reason == "Adjacent"]
    pairs = checker.pairs
    home = np.clip(np.zeros(chain.dof), chain.lower, chain.upper)
    default = set(checker.colliding_pairs(home))
    prismatic = np.array([t is JointType.PRISMATIC for t in chain.joint_types])
    span = np.where(prismatic, 1.0, np.pi)
    lower = np.where(np.isfinite(chain.lower), chain.lower, -span)
    upper = np.where(np.isfinite(chain.upper), chain.upper, span)
    rng = np.random.default_rng(int(seed))
    counts = dict.fromkeys(pairs, 0)
    done = 0
    while done < samples:
        size = min(_CHUNK, samples - done)
        q = rng.uniform(lower, upper, (size, chain.dof))
        for found in checker.colliding_pairs(q):
            for pair in found:
                counts[pair] += 1
        done += size
    out = list(adjacent)
    out += [DisabledPair(a, b, "Default") for a, b in pairs if (a, b) in default]
    out += [
        DisabledPair(a, b, "Always")
        for a, b in pairs
        if (a, b) not in default and counts[(a, b)] >= always_fraction * samples
    ]
    out += [DisabledPair(a, b, "Never") for a, b in pairs if (a, b) not in default and counts[(a, b)] == 0]
    return tuple(out)
