"""A closed loop through the compiled core's ``Run`` alone, for the tests that hand the core raw
dicts past the Python layer's checks."""

from __future__ import annotations

from typing import Any

from numpy.typing import NDArray
from usvcore import _core


def core_simulate(*, reference: NDArray[Any], **settings: Any) -> dict[str, Any]:
    """Run ``_core.Run(settings)`` on ``reference``, an ``(n_stages, 9)`` array of rows
    ``[eta_d, eta_d-dot, eta_d-ddot]`` at the stage times, fed in one chunk; its output dict."""
    run = _core.Run(settings)
    run.advance(reference[:, 0:3], reference[:, 3:6], reference[:, 6:9])
    return run.finish()
