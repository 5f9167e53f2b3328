"""How a LunarLander test episode ended, read from the simulator, never from the noisy
observation (thesis §7.4.2; spec ``environments.md``, decision revised).

§7.4.2 counts an episode a success when the lander lands inside the designated area without
crashing, and Table 7.3 reports its path length. Gymnasium offers another event: a terminal
+100 when Box2D puts the lander's body to sleep ("comes to rest"). Under the test noise a
trained SAC keeps nudging a side engine after touchdown, which keeps the body awake, so it
lands but rarely rests; and Table 7.3's fixed-horizon row (100 % success at a return of 52)
could not be a resting reading (a resting episode earns far more). So the workbook reads
success as :data:`DEFAULT_READING` and keeps the other beside it:

- ``landed`` (default): both legs on the ground at the episode's end and no crash (nor off
  the screen); its path length is the step of the first two-leg touchdown;
- ``at_rest``: the episode ended with gymnasium's +100 (the body asleep); its path length
  is the episode's length.

:class:`LandingLog` follows one episode and gives its outcome columns (:data:`COLUMNS`);
:func:`with_reading` makes a reading the ``success`` / ``path_length`` the tables use.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import pandas as pd


@dataclass(frozen=True)
class Reading:
    """One reading of "success" in LunarLander: the column that says whether an episode
    succeeded, and the column of its path length."""

    success: str
    path: str
    text: str


READINGS: dict[str, Reading] = {
    "landed": Reading("landed", "touchdown_step",
                      "both legs down at the end and no crash; path length: steps to the "
                      "first two-leg touchdown"),
    "at_rest": Reading("at_rest", "length",
                       "gymnasium's terminal +100 (the lander's body asleep); path length: "
                       "the episode's steps"),
}
DEFAULT_READING = "landed"

#: The outcome columns of a LunarLander test episode (:meth:`LandingLog.outcome`).
COLUMNS = ("landed", "at_rest", "crashed", "touchdown", "touchdown_step", "inside_flags",
           "timed_out")


def is_lunar_lander(env: gym.Env) -> bool:
    """Whether ``env`` (under any wrappers) is gymnasium's LunarLander."""
    return any(c.__name__ == "LunarLander" and c.__module__.startswith("gymnasium.")
               for c in type(env.unwrapped).__mro__)


class LandingLog:
    """The outcome of one LunarLander episode: call :meth:`step` after every env step."""

    def __init__(self, env: gym.Env):
        self.inner = env.unwrapped
        self.touchdown_step: int | None = None
        self.inside_flags = False
        self.legs_down = False
        self.end: tuple[bool, bool] = (False, False)  # terminated, truncated

    def step(self, step: int, terminated: bool, truncated: bool) -> None:
        """Record env step ``step`` (1 for the first) and how it ended."""
        legs = self.inner.legs
        self.legs_down = bool(legs and all(leg.ground_contact for leg in legs))
        if self.legs_down and self.touchdown_step is None:
            self.touchdown_step = step
            x = float(self.inner.lander.position.x)
            self.inside_flags = self.inner.helipad_x1 <= x <= self.inner.helipad_x2
        self.end = (bool(terminated), bool(truncated))

    def outcome(self) -> dict[str, Any]:
        """The episode's :data:`COLUMNS` (``touchdown_step`` NaN without a touchdown)."""
        terminated, truncated = self.end
        at_rest = terminated and not self.inner.lander.awake
        crashed = terminated and not at_rest  # gymnasium's -100: a crash or off the screen
        return {"landed": self.legs_down and not crashed, "at_rest": at_rest,
                "crashed": crashed, "touchdown": self.touchdown_step is not None,
                "touchdown_step": (float(self.touchdown_step) if self.touchdown_step
                                   is not None else float("nan")),
                "inside_flags": self.inside_flags, "timed_out": truncated and not terminated}


def with_reading(episodes: pd.DataFrame, reading: str = DEFAULT_READING) -> pd.DataFrame:
    """``episodes`` (rows of :func:`thesis_lib.agents.evaluation.evaluate`) with ``success``
    and ``path_length`` taken from ``reading``; rows without the LunarLander columns are
    returned as they are."""
    if reading not in READINGS:
        raise ValueError(f"unknown LunarLander reading {reading!r}; valid: "
                         f"{', '.join(READINGS)}")
    if "landed" not in episodes:
        return episodes
    r = READINGS[reading]
    return episodes.assign(success=episodes[r.success].astype(bool),
                           path_length=episodes[r.path].astype(float))
