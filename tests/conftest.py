"""Shared test configuration: hypothesis profiles and tiny shared fixtures."""

import os

from hypothesis import HealthCheck, settings

# "ci" is the default: enough examples that the property tests mean something, no
# deadline (the CI machine is shared and noisy; speed lives in benchmarks/), and
# derandomized so that a run is reproducible: the same examples on every machine.
# "explore" draws fresh random examples, more of them: run it locally to search
# for new counterexamples (HYPOTHESIS_PROFILE=explore python -m pytest -q).
settings.register_profile(
    "ci",
    max_examples=300,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
    derandomize=True,
)
settings.register_profile(
    "explore",
    max_examples=1000,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile("dev", max_examples=40, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
