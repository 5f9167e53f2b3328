"""Environments of the thesis, registered with Gymnasium on import.

- ``FallingBall-v0`` (§6.3): :class:`~thesis_lib.envs.falling_ball.FallingBallEnv`.
- ``LiteSocNavGym-v0`` (chapter 7) and ``SocNavGym-v1`` (chapters 2, 5, 6): one engine,
  :class:`~thesis_lib.envs.socnav.SocNavEnv`, with the configurations
  :data:`~thesis_lib.envs.socnav.LITE` and :data:`~thesis_lib.envs.socnav.SOCNAV_V1`;
  keyword arguments to ``gym.make`` override configuration fields.
"""

import gymnasium as gym

from thesis_lib.envs.falling_ball import FallingBallEnv
from thesis_lib.envs.socnav import LITE, SOCNAV_V1, SocNavConfig, SocNavEnv

_ENVS = {
    "FallingBall-v0": ("thesis_lib.envs.falling_ball:FallingBallEnv", {}),
    "LiteSocNavGym-v0": ("thesis_lib.envs.socnav.core:SocNavEnv", {"config": LITE}),
    "SocNavGym-v1": ("thesis_lib.envs.socnav.core:SocNavEnv", {"config": SOCNAV_V1}),
}
for _id, (_entry, _kwargs) in _ENVS.items():
    if _id not in gym.registry:
        gym.register(_id, entry_point=_entry, kwargs=_kwargs)

__all__ = ["LITE", "SOCNAV_V1", "FallingBallEnv", "SocNavConfig", "SocNavEnv"]
