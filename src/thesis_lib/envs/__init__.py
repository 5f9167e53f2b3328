"""Environments of the thesis, registered with Gymnasium on import.

- ``FallingBall-v0`` (§6.3): :class:`~thesis_lib.envs.falling_ball.FallingBallEnv`.
"""

import gymnasium as gym

from thesis_lib.envs.falling_ball import FallingBallEnv

if "FallingBall-v0" not in gym.registry:
    gym.register("FallingBall-v0", entry_point="thesis_lib.envs.falling_ball:FallingBallEnv")

__all__ = ["FallingBallEnv"]
