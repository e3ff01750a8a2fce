"""pytest configuration shared by the suite: the Hypothesis profiles.

- ``ci`` (selected when the environment has ``CI=true``, as ``.ci/run`` is run): the examples
  are derived from each test's name (``derandomize=True``) and no example database is read or
  written, so every CI run draws the same examples and gives the same result.
- ``dev`` (every other run): Hypothesis's default random exploration, with its local example
  database, so local runs keep finding new cases.

``HYPOTHESIS_PROFILE=ci`` (or ``dev``) selects a profile explicitly. The profile is loaded here,
before the test modules are imported, so the ``settings(...)`` objects they create inherit it.
"""

from __future__ import annotations

import os

from hypothesis import settings

settings.register_profile("ci", derandomize=True, database=None, print_blob=True)
settings.register_profile("dev")

PROFILE = os.environ.get("HYPOTHESIS_PROFILE") or (
    "ci" if os.environ.get("CI", "").lower() == "true" else "dev"
)
settings.load_profile(PROFILE)


def pytest_report_header(config: object) -> str:
    return f"hypothesis profile: {PROFILE} (derandomize={settings.default.derandomize})"
