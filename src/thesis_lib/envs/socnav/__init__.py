"""The social-navigation engine (thesis chapters 2, 5, 6, 7): one simulator, two
registered configurations.

- ``config``  :class:`SocNavConfig`, :data:`LITE` (LiteSocNavGym-v0), :data:`SOCNAV_V1`
- ``checks``  every field's rule and the checks across fields (all problems at once)
- ``core``    :class:`SocNavEnv`, the Gymnasium env
- ``humans``  motion models: linear, social force, ORCA (pyrvo), random mix
- ``rewards`` the reward functions; ``metrics`` the per-episode metrics
- ``render``  RGB frames and GIFs
- ``controllers``  scripted robots: go-to-goal ("joystick"), SFM, ORCA (Fig 5.7 baselines)
- ``recorder``  :class:`EpisodeRecorder`, one DataFrame row per episode
"""

from thesis_lib.envs.socnav.config import LITE, SOCNAV_V1, SocNavConfig
from thesis_lib.envs.socnav.core import SocNavEnv
from thesis_lib.envs.socnav.recorder import EpisodeRecorder
from thesis_lib.envs.socnav.rewards import OUTCOMES

__all__ = ["LITE", "OUTCOMES", "SOCNAV_V1", "EpisodeRecorder", "SocNavConfig", "SocNavEnv"]
