"""The checks of :class:`~thesis_lib.envs.socnav.config.SocNavConfig`: the rule of every
field (from its type hint and the tables below), the checks across fields, and the message
for a misspelt field. Every problem is listed at once; a value a valid config can take is
never refused (a test holds both).
"""

from __future__ import annotations

import difflib
import functools
import math
import numbers
import typing
from collections.abc import Iterable
from dataclasses import fields
from typing import Any

import numpy as np

HUMAN_MODELS = ("linear", "sfm", "orca", "random")
REWARDS = ("lite", "ch5", "simple", "discomfort")
ACTIONS = ("continuous", "discrete")

#: The allowed values of every str field.
CHOICES: dict[str, tuple[str, ...]] = {
    "human_model": HUMAN_MODELS, "reward": REWARDS, "action": ACTIONS,
    "discrete_set": ("grid", "four"), "object_spawn": ("inside", "inset"),
    "table_collision": ("box", "contact"), "human_update": ("sequential", "simultaneous"),
    "metric_variant": ("thesis", "author"), "human_initial_speed": ("zero", "uniform"),
    "discomfort_measure": ("current", "swept"), "speed_mapping": ("forward", "signed"),
    "robot_update": ("move_turn", "turn_move"), "observation": ("workbook", "author"),
    "orca_parameters": ("crowdnav", "author"),
}
#: Float fields that must be > 0: the map and spawn square (a zero square cannot hold the
#: robot and its goal apart), the time step, radii, speeds and turn rates (the robot's
#: and the linear humans' ω, the SFM cap), and the linear model's push-away ranges
#: (``linear_step`` divides by them: 0 gives 0/0).
POSITIVE = frozenset({
    "half_size", "dt", "spawn_half", "robot_radius", "goal_radius", "v_max", "w_max",
    "human_radius", "human_speed", "human_goal_radius", "sfm_speed_cap", "human_turn_max",
    "human_repulsion", "table_repulsion",
})
#: Float fields that may be 0 (and not below): distances and thresholds where 0 means
#: "none" — no minimum start–goal distance, no box margin, no discomfort zone (but see
#: ``reward="discomfort"``), a personal space of 0, never idle, no dropped slow steps;
#: ``wall_thickness`` is unused without walls (> 0 with them).
NON_NEGATIVE = frozenset({
    "wall_thickness", "min_start_goal", "table_margin", "discomfort_distance",
    "human_speed_threshold", "personal_space", "idle_speed",
})
#: Probabilities, in [0, 1].
PROBABILITIES = frozenset({"sfm_avoid_robot"})
#: Reward coefficients: any finite value, of either sign.
ANY_SIGN = frozenset({
    "discomfort_factor", "alive_reward", "goal_reward", "collision_reward",
    "out_of_map_reward", "timeout_reward", "progress_factor",
})
#: The smallest value of each int field (0 where not listed).
INT_MINIMUM = {"max_steps": 1}

FLOAT, INT, BOOL, STR, INT_PAIR, SIZE_PAIR, DICT = (
    "float", "int", "bool", "str", "int pair", "size pair", "dict")
_KIND_OF_HINT = {float: FLOAT, int: INT, bool: BOOL, str: STR,
                 tuple[int, int]: INT_PAIR, tuple[float, float]: SIZE_PAIR,
                 dict[str, Any]: DICT}


@functools.cache
def field_kinds(cls: type) -> dict[str, str]:
    """Each field's kind, from the dataclass' type hints; a field of a type without a
    rule here is an error (:func:`check_rules`, at import), so a new field cannot go
    unchecked."""
    hints = typing.get_type_hints(cls)
    kinds = {}
    for f in fields(cls):
        if hints[f.name] not in _KIND_OF_HINT:
            raise TypeError(f"SocNavConfig.{f.name}: no validation rule for {hints[f.name]}")
        kinds[f.name] = _KIND_OF_HINT[hints[f.name]]
    return kinds


@functools.cache
def field_names(cls: type) -> frozenset[str]:
    return frozenset(f.name for f in fields(cls))


def unknown_fields_message(cls: type, names: Iterable[str]) -> str:
    """The error for misspelt field names, each with its closest valid spellings
    (``difflib``): ``unknown SocNavConfig fields: 'n_humanz' (did you mean 'n_humans'
    or 'max_humans'?)``."""
    valid = sorted(field_names(cls))
    parts = []
    for name in sorted(map(str, names)):
        close = difflib.get_close_matches(name, valid, n=3)
        hint = ("did you mean " + " or ".join(map(repr, close)) + "?" if close else
                "no field is close; see SocNavConfig's docstring for the fields")
        parts.append(f"{name!r} ({hint})")
    return "unknown SocNavConfig fields: " + "; ".join(parts)


def _is_real(v: Any) -> bool:
    """A finite real number: int, float or numpy scalar, not bool (nor NaN, ±inf)."""
    return (isinstance(v, numbers.Real) and not isinstance(v, bool)
            and math.isfinite(v))


def _is_int(v: Any) -> bool:
    return isinstance(v, numbers.Integral) and not isinstance(v, bool)


def _check_float(name: str, v: Any) -> str | None:
    if not _is_real(v):
        return f"{name} must be a finite real number, got {v!r}"
    if name in POSITIVE and not v > 0:
        return f"{name} must be positive, got {v!r}"
    if name in NON_NEGATIVE and not v >= 0:
        return f"{name} must be >= 0, got {v!r}"
    if name in PROBABILITIES and not 0 <= v <= 1:
        return f"{name} is a probability, in [0, 1], got {v!r}"
    return None


def _check_field(name: str, kind: str, v: Any) -> str | None:
    """The problem with field ``name``'s value ``v`` on its own, or None."""
    if kind == FLOAT:
        return _check_float(name, v)
    if kind == INT:
        low = INT_MINIMUM.get(name, 0)
        if not _is_int(v) or v < low:
            return f"{name} must be an int >= {low}, got {v!r}"
    elif kind == BOOL:
        if not isinstance(v, bool | np.bool_):
            return f"{name} must be True or False, got {v!r}"
    elif kind == STR:
        if not isinstance(v, str) or v not in CHOICES[name]:
            return f"{name} must be one of {CHOICES[name]}, got {v!r}"
    elif kind == INT_PAIR:
        if not (isinstance(v, tuple) and len(v) == 2 and all(_is_int(x) for x in v)):
            return f"{name} must be a pair of ints (low, high), got {v!r}"
    elif kind == SIZE_PAIR:
        if not (isinstance(v, tuple) and len(v) == 2
                and all(_is_real(x) and x > 0 for x in v)):
            return f"{name} must be a pair of positive finite numbers (w, h), got {v!r}"
    elif kind == DICT and not isinstance(v, dict):
        return f"{name} must be a dict, got {v!r}"
    return None


def validate(c: Any) -> list[str]:
    """Every problem with ``c``: each field on its own, then the checks across fields
    whose fields are each valid (so one bad value gives one message, not a crash)."""
    errors, bad = [], set()
    for name, kind in field_kinds(type(c)).items():
        problem = _check_field(name, kind, getattr(c, name))
        if problem:
            errors.append(problem)
            bad.add(name)

    def ok(*names: str) -> bool:
        return not bad.intersection(names)

    if ok("n_humans", "max_humans"):
        lo, hi = c.n_humans
        if not 0 <= lo <= hi <= c.max_humans:
            errors.append(f"n_humans {c.n_humans} must satisfy 0 <= low <= high <= "
                          f"max_humans ({c.max_humans})")
    if ok("spawn_half", "half_size") and c.spawn_half >= c.half_size:
        errors.append("spawn_half must be inside the map (below half_size)")
    if ok("max_humans", "spawn_half", "n_tables", "table_size", "robot_radius",
          "human_radius"):
        agents = 2 + c.max_humans  # the robot and its goal, the humans
        free = (2 * c.spawn_half) ** 2 - c.n_tables * math.prod(c.table_size) * 4
        if agents * (2 * max(c.robot_radius, c.human_radius)) ** 2 * 4 > free:
            errors.append(f"{c.max_humans} humans do not fit in a "
                          f"{2 * c.spawn_half:g} m spawn square with the tables")
    for count, size in (("n_tables", "table_size"), ("n_plants", "plant_size")):
        if ok(count, size, "spawn_half", "object_spawn") and getattr(c, count) > 0:
            w, h = getattr(c, size)
            room = (max(w, h) if c.object_spawn == "inset" else max(w, h) / 2)
            if room > c.spawn_half:
                errors.append(f"{size} {getattr(c, size)} does not fit in the "
                              f"{2 * c.spawn_half:g} m spawn square "
                              f"(object_spawn={c.object_spawn!r})")
    if ok("walls", "wall_thickness", "half_size", "robot_radius") and c.walls:
        if not c.wall_thickness > 0:
            errors.append(f"wall_thickness must be positive with walls=True, got "
                          f"{c.wall_thickness!r}")
        elif not c.half_size - c.wall_thickness - c.robot_radius > 0:
            errors.append("the walls leave the robot no room: half_size - wall_thickness "
                          "- robot_radius must be positive")
    if (ok("reward", "discomfort_distance") and c.reward == "discomfort"
            and not c.discomfort_distance > 0):
        errors.append('discomfort_distance must be positive with reward="discomfort" '
                      "(the cost is divided by it)")
    if (ok("observation", "robot_view", "n_tables", "n_plants") and c.observation == "author"
            and (not c.robot_view or c.n_objects)):
        errors.append('observation="author" is in the robot frame and has no object '
                      'slots: needs robot_view=True, n_tables=0 and n_plants=0')
    return errors


def check_rules(cls: type) -> None:
    """Every float field has exactly one range rule and every str field its choices."""
    kinds = field_kinds(cls)
    floats = {n for n, k in kinds.items() if k == FLOAT}
    groups = (POSITIVE, NON_NEGATIVE, PROBABILITIES, ANY_SIGN)
    listed = [n for g in groups for n in g]
    if set(listed) != floats or len(listed) != len(floats):
        raise TypeError("SocNavConfig: each float field needs exactly one range rule; "
                        f"unruled {sorted(floats - set(listed))}, "
                        f"not floats or twice {sorted(set(listed) - floats)}")
    strs = {n for n, k in kinds.items() if k == STR}
    if strs != set(CHOICES) or set(INT_MINIMUM) - {n for n, k in kinds.items() if k == INT}:
        raise TypeError("SocNavConfig: CHOICES must cover exactly the str fields and "
                        "INT_MINIMUM only int fields")
