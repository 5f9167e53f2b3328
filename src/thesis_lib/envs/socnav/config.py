"""What a social-navigation world is: one dataclass, so a variant is data, not code.

Two configurations are registered (``thesis_lib.envs``): :data:`LITE` — the author's
LiteSocNavGym of chapter 7 — and :data:`SOCNAV_V1` — the SocNavGym-v1 set-up of chapters
2, 5 and 6. ``dataclasses.replace(LITE, n_humans=(4, 4), max_humans=4)`` makes a crowded
one; :meth:`SocNavConfig.from_yaml` reads the same fields from a file.
"""

from __future__ import annotations

import inspect
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from thesis_lib.envs.socnav import checks
from thesis_lib.envs.socnav.checks import (  # noqa: F401  (the rules, read by the tests)
    ACTIONS,
    ANY_SIGN,
    CHOICES,
    HUMAN_MODELS,
    INT_MINIMUM,
    NON_NEGATIVE,
    POSITIVE,
    PROBABILITIES,
    REWARDS,
)


@dataclass(frozen=True)
class SocNavConfig:
    """One social-navigation world. The defaults are the author's LiteSocNavGym
    (``socnav_env.py`` of github:goodluckoguzie/LiteSocNavGym). Where we first read that
    env differently, our reading stays available as another value of the same field:

    =================  ==================================  ===============================
    field              default (the author's)              option (our first reading)
    =================  ==================================  ===============================
    robot_radius,      0.15 m each: a collision under      0.3 m each
    human_radius       0.3 m, discomfort under 0.8 m
                       between centres
    max_steps          251: timeout after tick 251         250
    table_collision    "box": the table enlarged by        "contact": real contact
                       table_margin (0.65 m) on each
                       side, square corners
    human_update       "sequential": one at a time, a      "simultaneous": all at once,
                       move too close is cancelled         never cancelled
    world_position     True: the world-frame observation   False: without it
                       starts with the robot's (x, y)
    object_spawn       "inside": the table's centre in     "inset": ±2.5 m on both axes
                       ±3.0 × ±3.2 m
    min_start_goal     0: no minimum start–goal distance   2.0 m
    discrete_set       "grid": 25 actions, 5 × 5 (v, ω)    "four": SocNavGym's left,
                                                           right, forward, stop
    =================  ==================================  ===============================

    The author's code has at most 3 humans (24-D observations), the default here;
    ``n_humans=(1, 4), max_humans=4`` gives the thesis' 1–4 (§7.4.2).

    Every field is checked on construction (and so by ``dataclasses.replace``), all
    problems in one ``ValueError``: floats finite and in their range (:data:`POSITIVE`,
    :data:`NON_NEGATIVE`, :data:`PROBABILITIES`, :data:`ANY_SIGN`), ints (not bools or
    floats) at least :data:`INT_MINIMUM`, bools real bools, strings one of
    :data:`CHOICES`, the pairs two ints / two positive sizes (a list is kept as a tuple),
    then the checks across fields; a misspelt field is named with its closest spellings.
    """

    # world
    half_size: float = 4.0  # the map is [-half, half]²; beyond it is "out of map"
    #: four walls on the map's edge, wall_thickness thick, inside [-half, half]²: the
    #: robot collides with one ("object_collision") once its disc touches it, at |x| or
    #: |y| = half_size − wall_thickness − robot_radius (the author's SocNavGym-v1: 4.5 m);
    #: False: no walls, only "out of map" beyond half_size (ours)
    walls: bool = False
    wall_thickness: float = 0.2
    dt: float = 0.1
    #: the episode times out at the end of this step: 251, as the author's ``ticks >
    #: max_ticks`` with max_ticks 250 (250 was our earlier reading)
    max_steps: int = 251
    spawn_half: float = 3.5  # robot, humans and goals spawn in [-spawn, spawn]²
    #: the smallest start–goal distance: none (0) in the author's env, the default; ours
    #: was 2.0 m; SocNavGym-v1's author has 0.8 m (the goal's disc clear of the robot's)
    min_start_goal: float = 0.0
    #: where an object's centre is drawn: "inside" (the author's) keeps the whole box in
    #: the spawn square, ±(spawn_half − w/2) × ±(spawn_half − h/2), ±3.0 × ±3.2 m for
    #: the table; "inset" draws ±(spawn_half − max(w, h)) on both axes (ours, ±2.5 m)
    object_spawn: str = "inside"
    # robot
    robot_radius: float = 0.15  # the author's (ours was 0.3)
    goal_radius: float = 0.65  # success when the centre is this close to the goal
    action: str = "continuous"
    #: action="discrete": "grid" (the author's), 25 actions, a 5 × 5 grid of (a0, a1) in
    #: [-1, 1]² taken as continuous actions; "four": left, right, forward, stop (SocNavGym's)
    discrete_set: str = "grid"
    v_max: float = 1.4  # m/s
    w_max: float = math.pi / 2  # rad/s; continuous: ω = a1 · w_max
    #: continuous (and grid) actions: "forward", v = (a0 + 1) / 2 · v_max, never backwards
    #: (ours, the author's LiteSocNavGym); "signed", v = a0 · v_max, a0 < 0 reverses (the
    #: author's SocNavGym-v1)
    speed_mapping: str = "forward"
    #: the robot's step: "move_turn" moves along the old heading, then turns (the author's
    #: LiteSocNavGym); "turn_move" turns, then moves along the new heading (SocNavGym-v1)
    robot_update: str = "move_turn"
    #: the observation's layout: "workbook" (ours, :mod:`.core`), or "author", the
    #: SocNavGym-v1 agents' 2 + 7 per human slot (23-D with 3): the goal's (x, y) in the
    #: robot frame, then per human (x, y, sin Δθ, cos Δθ, radius, relative speed,
    #: relative angular speed), empty slots zero; robot frame only, no objects
    observation: str = "workbook"
    robot_view: bool = True  # observations in the robot's frame (False: world frame)
    #: world frame only: the observation starts with the robot's own (x, y), as the
    #: author's (26-D with 3 human slots); False leaves it out (ours, 24-D)
    world_position: bool = True
    # humans
    #: humans per episode, drawn uniformly (inclusive): 1–3 as the author's code defaults;
    #: the thesis says 1–4 (§7.4.2): n_humans=(1, 4) with max_humans=4 (29-D observations)
    n_humans: tuple[int, int] = (1, 3)
    max_humans: int = 3  # observation slots (masked when empty): the author's default 3
    #: with robot_radius, a collision under 0.3 m between centres, and discomfort (surface
    #: distance under discomfort_distance 0.5) under 0.8 m
    human_radius: float = 0.15
    human_speed: float = 0.3
    human_model: str = "linear"
    humans_see_robot: bool = False
    #: SFM humans that do not see the robot avoid it anyway, each with this probability per
    #: step: 0 (ours); the author's SocNavGym-v1 has 0.05
    sfm_avoid_robot: float = 0.0
    #: ORCA's neighbourhood: "crowdnav" (ours: neighbour distance 10 m, 10 neighbours,
    #: time horizons 5 and 5) or "author", SocNavGym-v1's (neighbour distance twice the
    #: human's diameter, as many neighbours as human slots, time horizons 5 and 5; with
    #: ``walls`` the walls are ORCA obstacles)
    orca_parameters: str = "crowdnav"
    #: ORCA's memory: False (ours), one simulator per episode, each agent starting from
    #: its last velocity; True (the author's SocNavGym-v1), a fresh simulator every step,
    #: every agent at rest and preferring full speed towards its goal
    orca_rebuild: bool = False
    human_goal_radius: float = 0.5  # a human gets a new goal once this close
    #: SFM: the fastest a human walks, as a multiple of human_speed: 1.3 (ours); the
    #: author's SocNavGym-v1 caps every human at human_speed (1.0)
    sfm_speed_cap: float = 1.3
    #: m/s below which a human's step is dropped (it stays put, velocity 0): 0, never
    #: (ours); the author's SocNavGym-v1 has 0.05
    human_speed_threshold: float = 0.0
    #: the humans' velocity at reset: "zero" (ours) or "uniform", a speed drawn from
    #: U(0, human_speed) along each human's heading (the author's SocNavGym-v1)
    human_initial_speed: str = "zero"
    human_repulsion: float = 0.4  # linear model: push-away range from other humans
    table_repulsion: float = 0.65  # linear model: push-away range from tables
    human_turn_max: float = math.pi / 2  # rad/s, linear model
    #: linear model: "sequential" (the author's) moves one human after the other and
    #: cancels a move that would end within human_repulsion + human_radius (0.55 m) of
    #: another human or within table_repulsion (0.65 m) of a table: the human turns but
    #: stays; "simultaneous" moves everyone at once and never cancels (ours)
    human_update: str = "sequential"
    # static objects: axis-aligned (width, height) boxes; plants and laptops are boxes too
    n_tables: int = 1
    table_size: tuple[float, float] = (1.0, 0.6)
    n_plants: int = 0
    plant_size: tuple[float, float] = (0.4, 0.4)
    # reward: "lite" (chapter 7), "ch5" (chapter 5), "simple" (±1, §2.5), "discomfort"
    reward: str = "lite"
    #: "box" (the author's): the robot collides with an object when its centre is inside
    #: the object's box enlarged by table_margin on each side (square corners), and
    #: nothing spawns there (the robot, its goal, the humans and their goals);
    #: "contact": when robot and box touch, and spawns keep clear of contact (ours)
    table_collision: str = "box"
    table_margin: float = 0.65  # "box": the author's robot radius 0.15 + margin 0.5
    discomfort_distance: float = 0.5
    #: how far a human is for the reward's discomfort term: "current", its surface
    #: distance now (ours); "swept" (the author's SocNavGym-v1), the surface distance to
    #: the segment it sweeps, relative to the robot, over the next step under the
    #: commanded (v, ω)
    discomfort_measure: str = "current"
    #: "lite"/"ch5" rewards: True gives alive_reward only on steps with a human inside
    #: discomfort_distance and 0 on the others (the author's SocNavGym-v1); False, on
    #: every step (ours)
    alive_in_discomfort_only: bool = False
    discomfort_factor: float = 0.005
    alive_reward: float = -0.003
    goal_reward: float = 1.0
    collision_reward: float = -0.5
    out_of_map_reward: float = -0.5
    timeout_reward: float = -0.3
    progress_factor: float = 0.1  # "discomfort" reward only: per metre of progress
    # metrics (thesis §5.3.2 by default; the author's scripts' readings by parameter)
    personal_space: float = 0.5  # surface distance, m
    idle_speed: float = 0.05  # m per step below which the robot counts as idle
    #: "thesis" (§5.3.2) or "author": the chapter-5 scripts' readings — personal space as
    #: a 2.02 m *centre* distance, idle time as the steps the robot was told to stop
    metric_variant: str = "thesis"
    extra: dict[str, Any] = field(default_factory=dict)

    def __new__(cls, *args: Any, **kwargs: Any) -> SocNavConfig:
        # Before the generated __init__ sees them, so that a misspelt field — passed to
        # SocNavConfig(...), dataclasses.replace, SocNavEnv(**overrides) or gym.make —
        # is named with its closest valid spellings instead of a bare TypeError.
        unknown = set(kwargs) - checks.field_names(cls)
        if unknown:
            raise ValueError(checks.unknown_fields_message(cls, unknown))
        return super().__new__(cls)

    def __post_init__(self) -> None:
        # YAML and JSON give lists where the fields are pairs: keep them as tuples
        for name, kind in checks.field_kinds(type(self)).items():
            value = getattr(self, name)
            if kind in (checks.INT_PAIR, checks.SIZE_PAIR) and isinstance(value, list):
                object.__setattr__(self, name, tuple(value))
        errors = checks.validate(self)
        if errors:
            raise ValueError("invalid SocNavConfig: " + "; ".join(errors))

    @property
    def n_objects(self) -> int:
        return self.n_tables + self.n_plants

    @property
    def obs_lead(self) -> int:
        """Values before the first human slot: the goal (2) with ``observation="author"``;
        otherwise heading and goal (4), after the robot's position in the world frame with
        ``world_position`` (6)."""
        if self.observation == "author":
            return 2
        return 4 if self.robot_view or not self.world_position else 6

    @property
    def human_slot(self) -> int:
        """Values per human slot: 7 with ``observation="author"``, else 4."""
        return 7 if self.observation == "author" else 4

    @property
    def obs_size(self) -> int:
        """obs_lead + human_slot per human slot; the workbook layout adds 4 per object and
        one mask per slot."""
        if self.observation == "author":
            return self.obs_lead + self.human_slot * self.max_humans
        return (self.obs_lead + 4 * self.max_humans + 4 * self.n_objects + self.max_humans
                + self.n_objects)

    @classmethod
    def from_yaml(cls, path: str | Path) -> SocNavConfig:
        import yaml

        raw = yaml.safe_load(Path(path).read_text()) or {}
        if not isinstance(raw, dict):
            raise ValueError(f"{path}: a SocNavConfig file is a mapping of field: value, "
                             f"got a {type(raw).__name__}")
        unknown = set(raw) - checks.field_names(cls)
        if unknown:
            raise ValueError(f"{path}: {checks.unknown_fields_message(cls, unknown)}")
        return cls(**raw)  # lists for the pairs become tuples in __post_init__

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


# __new__ takes (*args, **kwargs): show the fields' signature (inspect, help, IDEs)
_init = inspect.signature(SocNavConfig.__init__)
SocNavConfig.__signature__ = _init.replace(  # type: ignore[attr-defined]
    parameters=list(_init.parameters.values())[1:])  # without self
checks.check_rules(SocNavConfig)

#: LiteSocNavGym (chapter 7), as the author's env: 8 × 8 m, dt 0.1 s, a timeout after
#: step 251, 1–3 humans walking at 0.3 m/s with linear repulsion, one at a time, one
#: 1.0 × 0.6 m table with a 0.65 m box around it, robot and humans 0.15 m in radius, 24-D
#: observations (26-D in the world frame), 25 discrete actions in its discrete variant.
LITE = SocNavConfig()

#: SocNavGym-v1 (chapters 2, 5, 6), as the env the author's chapter-5 code ran
#: (github:robocomp/gsoc22-socnavenv at 4d2cdb5 with ``env_timestep_1.yaml``): a 10 × 10 m
#: room, dt 1 s, 3 humans, four discrete actions (left, right, forward, stop) with 0.14 m
#: advance and 0.387596899 rad turns, the chapter-5 reward (goal +1; collision, out of
#: map, timeout −1; alive −0.0005; discomfort within 0.9999 m, factor 0.01). Where we
#: first read that env differently, the old reading is another value of the same field
#: (the author's → our first):
#:
#: - ``goal_radius`` 0.8, the robot's radius 0.3 + the goal's 0.5 → 0.5;
#: - ``max_steps`` 201, the timeout after step 201 (``ticks > 200``) → 200;
#: - ``min_start_goal`` 0.8, the goal's disc (0.5) clear of the robot's (0.3) → 2.0;
#: - ``human_radius`` 0.36 (diameter 0.72; a collision under 0.66 m between centres) → 0.3;
#: - ``human_speed`` 0.14 with ``sfm_speed_cap`` 1.0, at most 0.14 m per step → 0.3 and 1.3;
#: - ``human_speed_threshold`` 0.05, a slower step is dropped → 0;
#: - ``human_initial_speed`` "uniform", U(0, 0.14) along the heading → "zero";
#: - ``human_goal_radius`` 0.61, the human's radius + its goal's 0.25 → 0.5;
#: - ``discomfort_distance`` 0.9999 → 1.0; ``discomfort_measure`` "swept", to the segment
#:   the human sweeps over the next step → "current";
#: - ``alive_in_discomfort_only`` True, −0.0005 only with a human inside the discomfort
#:   distance, else 0 → False, on every step;
#: - ``walls`` True, a collision at |x| or |y| = 4.5 m → False, out of map at 5.0 m;
#: - ``w_max`` 0.387596899 → 0.3876; ``speed_mapping`` "signed", v = a0 · 0.14 with
#:   reverse → "forward", (a0 + 1) / 2 · 0.14; ``robot_update`` "turn_move" → "move_turn";
#: - ``observation`` "author", 23-D: the goal and 7 per human → "workbook", 19-D.
#: - ``orca_parameters`` "author", neighbour distance 1.44 m, 3 neighbours, the walls as
#:   obstacles → "crowdnav"; ``orca_rebuild`` True, a fresh ORCA simulator every step
#:   → False, one per episode; ``sfm_avoid_robot`` 0.05 → 0.
#:
#: Fields that offer the LiteSocNavGym reading or ours (see :class:`SocNavConfig`) keep
#: ours here.
SOCNAV_V1 = SocNavConfig(
    half_size=5.0, walls=True, dt=1.0, max_steps=201, spawn_half=4.5, min_start_goal=0.8,
    object_spawn="inset", robot_radius=0.3, goal_radius=0.8, action="discrete",
    observation="author", discrete_set="four", v_max=0.14, w_max=0.387596899,
    speed_mapping="signed", robot_update="turn_move", world_position=False, n_humans=(3, 3),
    max_humans=3, human_radius=0.36, human_speed=0.14, sfm_speed_cap=1.0,
    human_speed_threshold=0.05, human_initial_speed="uniform", human_goal_radius=0.61,
    human_model="random", human_update="simultaneous", orca_parameters="author",
    orca_rebuild=True, sfm_avoid_robot=0.05, n_tables=0, reward="ch5",
    table_collision="contact", discomfort_distance=0.9999, discomfort_measure="swept",
    alive_in_discomfort_only=True, discomfort_factor=0.01, alive_reward=-0.0005,
    goal_reward=1.0, collision_reward=-1.0, out_of_map_reward=-1.0, timeout_reward=-1.0,
)
