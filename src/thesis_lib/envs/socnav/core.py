"""The social-navigation simulator: one engine behind LiteSocNavGym-v0 and SocNavGym-v1.

A unicycle robot drives to a goal among humans and static boxes (tables, plants). Each
step, in this order: the robot moves along its old heading then turns (LiteSocNavGym's
order; ``robot_update="turn_move"`` turns first, as SocNavGym-v1); the humans move by
their model; the outcome is decided; the reward follows from the configuration's reward
function. Everything the thesis measures per episode is accumulated here and returned in
``info["metrics"]`` at the end (:mod:`.metrics`).

Observations (float32) use the LiteSocNavGym layout unless ``observation="author"``
(SocNavGym-v1's agents' 2 + 7 per human, see :class:`SocNavConfig`):
``[cos θ, sin θ, goal_x, goal_y]`` (θ the robot's world heading), then per human slot
``[x, y, cos Δθ, sin Δθ]``, per object ``[x, y, w, h]``, then one mask per human slot
and per object (1 = present). In the robot frame (default) positions are relative to the
robot and rotated into its heading; in the world frame they are absolute, the headings
are world headings, and (``world_position``) the robot's own ``[x, y]`` comes first.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from thesis_lib.envs.socnav import humans as hm
from thesis_lib.envs.socnav.config import LITE, SocNavConfig
from thesis_lib.envs.socnav.metrics import EpisodeMetrics
from thesis_lib.envs.socnav.rewards import reward

#: Discrete actions: (forward speed as a fraction of v_max, turn as a fraction of w_max).
DISCRETE = ((0.0, 1.0), (0.0, -1.0), (1.0, 0.0), (0.0, 0.0))  # left, right, forward, stop
#: The author's discrete actions: continuous actions (a0, a1) on a 5 × 5 grid over
#: [-1, 1]², a0 varying fastest (action 0 is (-1, -1), 4 is (1, -1), 24 is (1, 1)).
GRID = tuple((a0, a1) for a1 in (-1.0, -0.5, 0.0, 0.5, 1.0) for a0 in (-1.0, -0.5, 0.0, 0.5, 1.0))


class SocNavEnv(gym.Env):
    """A social-navigation episode under :class:`SocNavConfig` ``config``.

    Bad actions: a continuous action with NaN or inf is refused (``ValueError``) and one
    outside [-1, 1] is clipped; a discrete action outside the set (0..24 for the grid,
    0..3 for four), NaN or ±inf included, is refused (``ValueError``); so is an action
    that is not real numbers (complex, strings). A misspelt override is a ``ValueError``
    naming the closest fields."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, config: SocNavConfig = LITE, render_mode: str | None = None,
                 **overrides: Any):
        if not isinstance(config, SocNavConfig):
            raise ValueError(f"config must be a SocNavConfig, got {type(config).__name__}")
        if overrides:  # a misspelt one is named by SocNavConfig itself
            config = replace(config, **overrides)
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', not {render_mode!r}")
        self.cfg, self.render_mode = config, render_mode
        n = config.obs_size
        bound = np.float32(2 * np.sqrt(2) * config.half_size + 10)  # any position, any offset
        self.observation_space = spaces.Box(-bound, bound, shape=(n,), dtype=np.float32)
        self.action_space = (spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
                             if config.action == "continuous" else
                             spaces.Discrete(len(GRID if config.discrete_set == "grid"
                                                 else DISCRETE)))
        self._boxes = np.zeros((0, 4))
        self._bounds = hm.box_bounds(self._boxes)
        self._orca: hm.OrcaCrowd | None = None

    # ----- episode ---------------------------------------------------------------------
    def _free_point(self, taken: list[np.ndarray], clearance: float) -> np.ndarray:
        c = self.cfg
        for _ in range(10_000):
            p = self.np_random.uniform(-c.spawn_half, c.spawn_half, size=2)
            if len(self._boxes):
                if c.table_collision == "box":
                    blocked = hm.inside_boxes(p[None], self._bounds, c.table_margin).any()
                else:
                    q = hm.nearest_on_boxes(p[None], self._bounds)[0]
                    blocked = (np.linalg.norm(q - p, axis=1) < clearance + 0.1).any()
                if blocked:
                    continue
            if all(np.linalg.norm(p - t) >= 2 * clearance + 0.1 for t in taken):
                return p
        raise RuntimeError("could not place everything in the map: make the config less "
                           "crowded (fewer humans or objects, or a larger spawn area)")

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        c, rng = self.cfg, self.np_random
        boxes = []
        for k in range(c.n_objects):
            w, h = c.table_size if k < c.n_tables else c.plant_size
            if c.object_spawn == "inside":
                lim = np.array([c.spawn_half - w / 2, c.spawn_half - h / 2])
            else:
                lim = c.spawn_half - max(w, h)
            boxes.append([*rng.uniform(-lim, lim, size=2), w, h])
        self._boxes = np.asarray(boxes, float).reshape(-1, 4)
        self._bounds = hm.box_bounds(self._boxes)
        r = max(c.robot_radius, c.human_radius)
        self.robot = self._free_point([], r)
        for _ in range(1000):
            self.goal = self._free_point([self.robot], r)
            if np.linalg.norm(self.goal - self.robot) >= c.min_start_goal:
                break
        self.theta = float(rng.uniform(-np.pi, np.pi))
        n = int(rng.integers(c.n_humans[0], c.n_humans[1] + 1))
        pts: list[np.ndarray] = []
        for _ in range(n):
            p = self._free_point([self.robot, self.goal, *pts], r)
            pts.append(p)
        self.P = np.asarray(pts, float).reshape(-1, 2)
        self.G = np.array([self._free_point([], c.human_radius) for _ in range(n)]
                          ).reshape(-1, 2)
        self.H = rng.uniform(-np.pi, np.pi, size=n)
        self.V = np.zeros((n, 2))
        if c.human_initial_speed == "uniform":
            self.V = (rng.uniform(0.0, c.human_speed, size=n)[:, None]
                      * np.stack([np.cos(self.H), np.sin(self.H)], axis=1))
        if c.human_model == "random":
            self.models = np.where(rng.random(n) < 0.5, "orca", "sfm")
        else:
            self.models = np.full(n, c.human_model)
        kinds = sorted(set(self.models.tolist()))
        self._single = kinds[0] if len(kinds) == 1 else None
        # each model's humans, for the mixed step: (mask, indices)
        self._groups = {k: (self.models == k, np.flatnonzero(self.models == k))
                        for k in kinds}
        self._orca = None
        if (self.models == "orca").any():
            self._orca = hm.OrcaCrowd(self.P, self._boxes, c,
                                      self.robot if c.humans_see_robot else None)
        self.t = 0
        self.metrics = EpisodeMetrics(c)
        self.outcome: str | None = None
        self._template = self._obs_template()
        self._v = self._w = 0.0  # the robot's last command, for the author's observation
        return self._obs(), {"outcome": None, "n_humans": n}

    def place(self, *, robot=None, theta: float | None = None, goal=None, humans=None,
              headings=None, human_goals=None, objects=None) -> np.ndarray:
        """Move what is given — the robot ``(x, y)`` and heading, its goal, the humans
        ``[n, 2]``, their headings ``[n]`` and goals ``[n, 2]``, the objects ``[k, 4]`` —
        keeping the counts that reset drew (for tests and side-by-side checks; an ORCA
        crowd keeps the obstacles of reset). Returns the observation there."""
        given = {"robot": ("robot", robot), "goal": ("goal", goal), "humans": ("P", humans),
                 "headings": ("H", headings), "human_goals": ("G", human_goals),
                 "objects": ("_boxes", objects)}
        for label, (name, value) in given.items():
            if value is None:
                continue
            value, shape = np.array(value, float), getattr(self, name).shape
            if value.shape != shape:
                raise ValueError(f"{label} must have shape {shape}, got {value.shape}")
            setattr(self, name, value)
        if theta is not None:
            self.theta = float(theta)
        self._bounds = hm.box_bounds(self._boxes)
        self._template = self._obs_template()
        return self._obs()

    def _robot_command(self, action) -> tuple[float, float]:
        c = self.cfg
        if (c.action == "discrete" and c.discrete_set == "four"
                and (type(action) is int or isinstance(action, np.integer))
                and 0 <= action < len(DISCRETE)):  # the common case, checked below too
            f, w = DISCRETE[int(action)]
            return f * c.v_max, w * c.w_max
        # real numbers only (bool, int, float): a complex action or a string is refused,
        # not silently cast (numpy drops an imaginary part; float() parses "0.5")
        try:
            kind = np.asarray(action).dtype.kind
        except (TypeError, ValueError, OverflowError):  # ragged, or not numbers
            kind = "O"
        if c.action == "discrete":
            grid = c.discrete_set == "grid"
            n = len(GRID if grid else DISCRETE)
            if not (kind in "biuf" and np.ndim(action) == 0 and np.isfinite(action)
                    and int(action) == action and 0 <= int(action) < n):
                what = "a 5 × 5 grid of speed and turn" if grid else "left, right, forward, stop"
                raise ValueError(f"discrete SocNav actions are 0..{n - 1} ({what}), "
                                 f"got {action!r}")
            if not grid:
                f, w = DISCRETE[int(action)]
                return f * c.v_max, w * c.w_max
            return self._continuous(*GRID[int(action)])
        if kind not in "biuf":
            raise ValueError(f"continuous SocNav actions are 2 real numbers, got {action!r}")
        try:
            a0, a1 = (float(v) for v in np.ravel(action))
        except (TypeError, ValueError):
            raise ValueError(f"continuous SocNav actions have shape (2,), got "
                             f"{np.shape(action)}") from None
        if not (math.isfinite(a0) and math.isfinite(a1)):
            raise ValueError(f"action {action} is not finite: the policy produced NaN/inf")
        return self._continuous(min(max(a0, -1.0), 1.0), min(max(a1, -1.0), 1.0))

    def _continuous(self, a0: float, a1: float) -> tuple[float, float]:
        """(v, ω) of a continuous action in [-1, 1]², by ``speed_mapping``."""
        c = self.cfg
        v = a0 * c.v_max if c.speed_mapping == "signed" else (a0 + 1) / 2 * c.v_max
        return v, a1 * c.w_max

    def step(self, action):
        if self.outcome is not None:
            raise RuntimeError("the episode has ended: call reset() first")
        c = self.cfg
        v, w = self._robot_command(action)
        self._v, self._w = v, w
        old = self.robot  # replaced below, never changed in place
        ox, oy = old.tolist()
        turned = (self.theta + w * c.dt + math.pi) % (2 * math.pi) - math.pi
        heading = turned if c.robot_update == "turn_move" else self.theta
        x, y = ox + v * c.dt * math.cos(heading), oy + v * c.dt * math.sin(heading)
        self.robot = np.array([x, y])
        self.theta = turned
        self._move_humans(v)
        self.t += 1
        d_h = self._human_distances()
        outcome = self._outcome(d_h)
        gx, gy = self.goal.tolist()
        progress = math.hypot(gx - ox, gy - oy) - math.hypot(gx - x, gy - y)
        d_r = self._swept_distances(v, w) if c.discomfort_measure == "swept" else d_h
        r = reward(c, outcome, d_r, progress)
        self.metrics.update(old, self.robot, d_h, r, stopped=v == 0.0 and w == 0.0)
        info: dict[str, Any] = {"outcome": outcome}
        if outcome is not None:
            self.outcome = outcome
            info["metrics"] = self.metrics.finish(outcome, self.t)
        return self._obs(), float(r), outcome not in (None, "timeout"), outcome == "timeout", info

    def _move_humans(self, robot_speed: float) -> None:
        c = self.cfg
        if not len(self.P):
            return
        others = self.robot[None] if c.humans_see_robot else None
        before = self.P
        if self._single == "linear":  # one model for everyone: no masks to apply
            step = hm.linear_step_in_turn if c.human_update == "sequential" else hm.linear_step
            self.P, self.H, self.V = step(self.P, self.H, self.G, self._bounds, c, others)
        elif self._single == "sfm":
            self.P, self.H, self.V = self._sfm(self.P, self.V, self.G, others)
        else:
            self._move_mixed(robot_speed, others)
        if c.human_speed_threshold > 0:  # too slow a step is dropped: the human stays
            slow = [s < c.human_speed_threshold for s in hm.lengths(self.V)]
            if any(slow):
                slow = np.array(slow)
                self.P[slow], self.V[slow] = before[slow], 0.0
        arrived = [i for i, d in enumerate(hm.lengths(self.G - self.P))
                   if d < c.human_goal_radius]
        for i in arrived:
            self.G[i] = self._free_point([], c.human_radius)

    def _move_mixed(self, robot_speed: float, others) -> None:
        c = self.cfg
        P, H, V = self.P.copy(), self.H.copy(), self.V.copy()
        groups = self._groups  # the humans of each model, fixed at reset
        if "linear" in groups:
            lin = groups["linear"][1]
            P[lin], H[lin], V[lin] = hm.linear_step(self.P[lin], self.H[lin], self.G[lin],
                                                   self._bounds, c, others)
        if "sfm" in groups:
            sfm = groups["sfm"][1]
            P[sfm], H[sfm], V[sfm] = self._sfm(self.P[sfm], self.V[sfm], self.G[sfm], others)
        if "orca" in groups:
            mask, orca = groups["orca"]
            rv = (robot_speed * np.cos(self.theta), robot_speed * np.sin(self.theta))
            # the author's fresh simulator sees every human where it was; ours sees the
            # other models' humans where they have just moved
            seen = self.P if c.orca_rebuild else np.where(mask[:, None], self.P, P)
            rows_p, rows_v = self._orca.advance(seen, self.G, orca, self.robot, rv)
            P[orca], V[orca] = rows_p, rows_v
            # a human at rest keeps its heading (|v| by C's hypot, as hm.norm)
            vx, vy = zip(*rows_v, strict=True)
            heading = np.arctan2(vy, vx).tolist()
            H[orca] = [t if abs(complex(x, y)) > 1e-9 else old
                       for t, x, y, old in zip(heading, vx, vy, self.H[orca].tolist(),
                                               strict=True)]
        self.P, self.H, self.V = P, H, V

    def _sfm(self, P, V, G, others):
        """:func:`~.humans.sfm_step` for these humans; with ``sfm_avoid_robot`` (and humans
        that do not see the robot), each avoids the robot this step with that probability."""
        c = self.cfg
        out = hm.sfm_step(P, V, G, self._bounds, c, others)
        if others is None and c.sfm_avoid_robot > 0:
            draws = self.np_random.random(len(P))
            if len(P) and min(draws.tolist()) < c.sfm_avoid_robot:  # 1 − 0.95³ of v1's steps
                avoid = draws < c.sfm_avoid_robot
                seen = hm.sfm_step(P, V, G, self._bounds, c, self.robot[None])
                out = tuple(np.where(avoid.reshape(-1, *[1] * (a.ndim - 1)), b, a)
                            for a, b in zip(out, seen, strict=True))
        return out

    def _human_distances(self) -> np.ndarray:
        """Surface distances robot–human (centre distance minus both radii)."""
        c = self.cfg
        rr, rh = c.robot_radius, c.human_radius
        if len(self.P) > hm.FEW:
            return hm.norm(self.P - self.robot) - rr - rh
        rx, ry = self.robot.tolist()  # abs(complex(x, y)) is np.hypot's C hypot
        return np.array([abs(complex(x - rx, y - ry)) - rr - rh for x, y in self.P.tolist()],
                        dtype=float)

    def _swept_distances(self, v: float, w: float) -> np.ndarray:
        """Surface distances robot–human to the segment each human sweeps, relative to
        the robot, in the next ``dt``: the human at its velocity, the robot at ``v`` along
        its heading turned by ``w · dt`` (the author's SocNavGym-v1 reward)."""
        c = self.cfg
        heading = self.theta + w * c.dt
        ux, uy = v * math.cos(heading), v * math.sin(heading)
        rx, ry = self.robot.tolist()
        dt = c.dt
        # in floats, human by human, as the arrays' p = P − robot, d = (V − u) dt,
        # t = clip(−p·d / max(d·d, 1e-12), 0, 1) (a sum of two is the same either way)
        rr, rh = c.robot_radius, c.human_radius
        out = []
        for (x, y), (vx, vy) in zip(self.P.tolist(), self.V.tolist(), strict=True):
            px, py = x - rx, y - ry
            dx, dy = (vx - ux) * dt, (vy - uy) * dt
            dd = dx * dx + dy * dy
            t = min(max(-(px * dx + py * dy) / (1e-12 if dd < 1e-12 else dd), 0.0), 1.0)
            out.append(abs(complex(px + t * dx, py + t * dy)) - rr - rh)  # C's hypot
        return np.array(out, dtype=float)

    @property
    def wall_clearance(self) -> float:
        """How far from the centre, on either axis, the robot's centre may go before its
        disc touches a wall (with ``walls``)."""
        c = self.cfg
        return c.half_size - c.wall_thickness - c.robot_radius

    def _hits_object(self) -> bool:
        """Whether the robot collides with a wall or an object, by ``table_collision``."""
        c = self.cfg
        if c.walls:
            x, y = self.robot.tolist()
            if max(abs(x), abs(y)) >= self.wall_clearance:
                return True
        if not len(self._boxes):
            return False
        if c.table_collision == "box":
            return bool(hm.inside_boxes(self.robot[None], self._bounds, c.table_margin).any())
        q = hm.nearest_on_boxes(self.robot[None], self._bounds)[0]
        return bool((hm.norm(q - self.robot) < c.robot_radius).any())

    def _outcome(self, d_h: np.ndarray) -> str | None:
        """First match wins, in LiteSocNavGym's order."""
        c = self.cfg
        x, y = self.robot.tolist()
        if abs(x) > c.half_size or abs(y) > c.half_size:
            return "out_of_map"
        gx, gy = self.goal.tolist()
        if math.hypot(gx - x, gy - y) < c.goal_radius:
            return "success"
        if (d_h < 0).any():
            return "human_collision"
        if self._hits_object():
            return "object_collision"
        if self.t >= c.max_steps:
            return "timeout"
        return None

    # ----- observation and drawing -----------------------------------------------------
    def _obs_template(self) -> np.ndarray:
        """What stays fixed for an episode: masks, object sizes (and, in the world frame,
        object positions). ``_obs`` copies it and fills in the rest."""
        c = self.cfg
        if c.observation == "author":
            return np.zeros(c.obs_size, np.float32)
        n, k, m, lead = len(self.P), len(self._boxes), c.max_humans, c.obs_lead
        out = np.zeros(c.obs_size, np.float32)
        obj = out[lead + 4 * m:lead + 4 * (m + c.n_objects)].reshape(c.n_objects, 4)
        obj[:k] = self._boxes
        masks = out[lead + 4 * (m + c.n_objects):]
        masks[:n] = 1
        masks[m:m + k] = 1
        return out

    def _obs(self) -> np.ndarray:
        c = self.cfg
        if c.observation == "author":
            return self._author_obs()
        n, k, m, lead = len(self.P), len(self._boxes), c.max_humans, c.obs_lead
        out = self._template.copy()
        cos, sin = math.cos(self.theta), math.sin(self.theta)
        if lead > 4:  # the world frame, the robot's position first
            out[0:2] = self.robot
        out[lead - 4], out[lead - 3] = cos, sin
        if c.robot_view:  # world -> robot frame: (p - r) @ rot
            pts = np.concatenate([self.goal[None], self.P, self._boxes[:, :2]])
            pts = (pts - self.robot) @ np.array([[cos, -sin], [sin, cos]])
            dth = self.H - self.theta
        else:  # the objects' world positions are in the template already
            pts, dth = np.concatenate([self.goal[None], self.P]), self.H
        out[lead - 2:lead] = pts[0]
        hum = out[lead:lead + 4 * m].reshape(m, 4)
        hum[:n, :2], hum[:n, 2], hum[:n, 3] = pts[1:1 + n], np.cos(dth), np.sin(dth)
        if c.robot_view and k:
            out[lead + 4 * m:lead + 4 * m + 4 * k].reshape(k, 4)[:, :2] = pts[1 + n:]
        return out

    def _author_obs(self) -> np.ndarray:
        """The SocNavGym-v1 agents' observation: the goal in the robot frame, then per
        human its position in the robot frame, (sin, cos) of its heading relative to the
        robot's, its radius, the length of its velocity relative to the robot's (the last
        command along the robot's heading) and the negated last turn rate."""
        c, n = self.cfg, len(self.P)
        out = self._template.copy()
        cos, sin = math.cos(self.theta), math.sin(self.theta)
        pts = np.concatenate([self.goal[None], self.P]) - self.robot
        pts = (pts @ np.array([[cos, -sin], [sin, cos]])).tolist()  # numpy's matmul kept
        dth = self.H - self.theta
        ux, uy, r, w = self._v * cos, self._v * sin, c.human_radius, -self._w
        values = pts[0]  # then 7 per human, cast to float32 on the way in as before
        for (x, y), s, co, (vx, vy) in zip(pts[1:], np.sin(dth).tolist(), np.cos(dth).tolist(),
                                          self.V.tolist(), strict=True):
            values += (x, y, s, co, r, abs(complex(vx - ux, vy - uy)), w)  # C's hypot
        out[:2 + 7 * n] = values
        return out

    def render(self) -> np.ndarray | None:
        if self.render_mode != "rgb_array":
            return None
        from thesis_lib.envs.socnav.render import draw

        return draw(self)
