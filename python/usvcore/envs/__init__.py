"""Gymnasium 1.x environments of usvcore (they need gymnasium: ``pip install gymnasium``, or
the ``gym`` extra, ``pip install '.[gym]'`` from a checkout of usvcore).

Importing this package registers ``"usvcore/PathTracking-v0"`` and
``"usvcore/PathFollowing-v0"`` (:mod:`usvcore.envs.path_following`, its vector env in
:mod:`usvcore.envs.vector_following`):

>>> import gymnasium as gym
>>> import usvcore.envs
>>> env = gym.make("usvcore/PathTracking-v0", trajectory="SET1")  # doctest: +SKIP
>>> venv = gym.make_vec("usvcore/PathTracking-v0", num_envs=256,
...                     vectorization_mode="vector_entry_point")  # doctest: +SKIP

The scalar environment is :class:`PathTrackingEnv`; the vector one,
:class:`PathTrackingVectorEnv`, steps all its vessels in one core call. The task (observation,
reward, termination, options) is documented in the API reference ("Plant stepping, Gymnasium")
and in :class:`TaskOptions` and :class:`FollowingOptions`. A ``step`` before ``reset`` or after
the end of an episode raises :class:`EpisodeError`.
"""

from __future__ import annotations

try:
    import gymnasium
except ImportError as exc:  # pragma: no cover - depends on the installation
    raise ImportError(
        "usvcore.envs needs gymnasium 1.x: pip install 'gymnasium>=1.1,<2' "
        "(the gym extra: pip install '.[gym]' from a checkout of usvcore)"
    ) from exc

from ._following import FollowingOptions
from ._options import EpisodeError, TaskOptions
from .path_following import PathFollowingEnv
from .path_tracking import PathTrackingEnv
from .vector import PathTrackingVectorEnv
from .vector_following import PathFollowingVectorEnv

# Shown as usvcore.envs.EpisodeError in tracebacks, where users import it from.
EpisodeError.__module__ = __name__

ENV_ID = "usvcore/PathTracking-v0"
FOLLOWING_ENV_ID = "usvcore/PathFollowing-v0"

if ENV_ID not in gymnasium.registry:
    gymnasium.register(
        id=ENV_ID,
        entry_point="usvcore.envs.path_tracking:PathTrackingEnv",
        vector_entry_point="usvcore.envs.vector:PathTrackingVectorEnv",
    )

if FOLLOWING_ENV_ID not in gymnasium.registry:
    gymnasium.register(
        id=FOLLOWING_ENV_ID,
        entry_point="usvcore.envs.path_following:PathFollowingEnv",
        vector_entry_point="usvcore.envs.vector_following:PathFollowingVectorEnv",
    )

__all__ = [
    "ENV_ID",
    "FOLLOWING_ENV_ID",
    "EpisodeError",
    "FollowingOptions",
    "PathFollowingEnv",
    "PathFollowingVectorEnv",
    "PathTrackingEnv",
    "PathTrackingVectorEnv",
    "TaskOptions",
]
