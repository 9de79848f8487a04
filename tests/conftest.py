"""Shared test configuration: hypothesis profiles.

``ci`` (the default, locally and in CI) is bounded so that the whole suite finishes in a few
minutes on a 2-core machine; ``thorough`` (opt-in: HYPOTHESIS_PROFILE=thorough) explores more
examples; ``fuzz`` (HYPOTHESIS_PROFILE=fuzz) is for long hunting sessions. All are derandomised
so that every run tries the same examples. Tests that set their own ``max_examples`` scale it with
``tests.strategies.scaled`` so that the profiles keep their proportions.
"""

from __future__ import annotations

import importlib.util
import os

import pytest
from hypothesis import HealthCheck, settings

settings.register_profile(
    "ci", max_examples=40, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile(
    "thorough",
    max_examples=300,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile(
    "fuzz",
    max_examples=3000,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Tests marked ``viz`` skip, with the reason, when the viewer extra is not installed."""
    if importlib.util.find_spec("meshcat") is not None:
        return
    reason = 'needs the viz extra (pip install "robokin[viz]"): meshcat is not installed'
    skip = pytest.mark.skip(reason=reason)
    for item in items:
        if item.get_closest_marker("viz") is not None:
            item.add_marker(skip)
