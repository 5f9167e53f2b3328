"""Scripted robot controllers: the baselines of Fig 5.7 and the "joystick" of Fig 2.3.

Each maps the env's state to an action in its own action space, so it can drive any
configuration: ``action = controller(env)`` with ``env`` a :class:`SocNavEnv` (unwrapped).

- :func:`go_to_goal` — turn toward the goal, drive when roughly facing it (the scripted
  approach behind Fig 2.3's reward curves).
- :class:`SFMRobot` — the robot as a social-force agent: attracted by its goal, pushed by
  humans, objects and walls.
- :class:`ORCARobot` — the robot as an ORCA agent among the humans (``pyrvo``).

A holonomic velocity becomes a unicycle command by turning toward it (at most ``w_max``)
and driving at its length times the cosine of the heading error (never backwards).
"""

from __future__ import annotations

import math

import numpy as np

from thesis_lib.envs.socnav import humans as hm
from thesis_lib.envs.socnav.core import GRID


def _command(env, vx: float, vy: float):
    """The action closest to moving with world velocity ``(vx, vy)``."""
    c = env.cfg
    speed = math.hypot(vx, vy)
    err = (math.atan2(vy, vx) - env.theta + math.pi) % (2 * math.pi) - math.pi
    w = max(-c.w_max, min(c.w_max, err / c.dt))
    v = max(0.0, min(c.v_max, speed * math.cos(err)))
    a0 = v / c.v_max if c.speed_mapping == "signed" else 2 * v / c.v_max - 1
    a1 = w / c.w_max
    if c.action == "discrete" and c.discrete_set == "grid":  # the nearest grid point
        return int(np.argmin([(g0 - a0) ** 2 + (g1 - a1) ** 2 for g0, g1 in GRID]))
    if c.action == "discrete":  # left, right, forward, stop
        if abs(err) > c.w_max * c.dt / 2:
            return 0 if err > 0 else 1
        return 2 if v > 0.0 else 3
    return np.array([a0, a1], np.float32)


def _keep_out(env) -> np.ndarray:
    """The boxes the robot's disc must stay out of: the objects themselves for real
    contact; under the ``"box"`` rule each object enlarged by ``table_margin`` on every
    side, so that the disc keeps its radius clear of the env's square box."""
    c = env.cfg
    grow = 2 * c.table_margin if c.table_collision == "box" else 0.0
    return env._boxes + np.array([0.0, 0.0, grow, grow])


def go_to_goal(env, speed: float | None = None):
    """Straight for the goal at ``speed`` (default: full speed), ignoring everyone."""
    c = env.cfg
    d = env.goal - env.robot
    n = max(math.hypot(*d), 1e-9)
    s = c.v_max if speed is None else speed
    return _command(env, d[0] / n * s, d[1] / n * s)


class SFMRobot:
    """Social force on the robot: goal attraction at ``v_max``, exponential repulsion from
    humans (range ``B``), objects and walls."""

    def __init__(self, A: float = 2.0, B: float = 0.5, tau: float = 0.5):
        self.A, self.B, self.tau = A, B, tau

    def __call__(self, env):
        c = env.cfg
        p = env.robot
        d = env.goal - p
        e = d / max(math.hypot(*d), 1e-9)
        f = c.v_max * e / self.tau
        if len(env.P):
            diff = p - env.P
            dist = np.maximum(hm.norm(diff), 1e-9)
            gap = dist - c.robot_radius - c.human_radius
            f = f + ((self.A * np.exp(-gap / self.B) / dist)[:, None] * diff).sum(axis=0)
        if len(env._boxes):
            q = p - hm.nearest_on_boxes(p[None], hm.box_bounds(_keep_out(env)))[0]
            dist = np.maximum(hm.norm(q), 1e-9)
            f = f + ((self.A * np.exp(-(dist - c.robot_radius) / self.B) / dist)[:, None]
                     * q).sum(axis=0)
        h = c.half_size - (c.wall_thickness if c.walls else 0.0)  # the walls' inner faces
        walls = np.array([[p[0] + h, 0], [p[0] - h, 0], [0, p[1] + h], [0, p[1] - h]])
        dist = np.maximum(np.abs(walls).sum(axis=1), 1e-9)
        f = f + ((self.A * np.exp(-(dist - c.robot_radius) / (self.B / 2)) / dist)[:, None]
                 * walls).sum(axis=0)
        v = f * self.tau  # the velocity that force would settle to
        n = math.hypot(*v)
        if n > c.v_max:
            v = v / n * c.v_max
        return _command(env, float(v[0]), float(v[1]))


class ORCARobot:
    """ORCA for the robot: each step the humans' positions and velocities are written into
    one ``pyrvo`` simulator, the robot prefers the straight line to its goal, and ORCA's
    collision-free velocity for the robot becomes the action."""

    def __init__(self):
        self._sim = self._for = None

    def _build(self, env) -> None:
        import pyrvo

        c = env.cfg
        self._sim = pyrvo.RVOSimulator(c.dt, 10.0, 10, 5.0, 5.0, c.human_radius, c.v_max)
        self._robot = self._sim.add_agent(tuple(map(float, env.robot)))
        self._sim.set_agent_radius(self._robot, c.robot_radius)
        self._humans = [self._sim.add_agent(tuple(map(float, p))) for p in env.P]
        for cx, cy, w, hh in _keep_out(env):
            self._sim.add_obstacle([(cx - w / 2, cy - hh / 2), (cx + w / 2, cy - hh / 2),
                                    (cx + w / 2, cy + hh / 2), (cx - w / 2, cy + hh / 2)])
        if len(env._boxes):
            self._sim.process_obstacles()
        self._for = (id(env), len(env.P), env._boxes.tobytes())

    def __call__(self, env):
        c = env.cfg
        if self._for != (id(env), len(env.P), env._boxes.tobytes()) or env.t == 0:
            self._build(env)
        s = self._sim
        for i, (p, v) in zip(self._humans, zip(env.P, env.V, strict=True), strict=True):
            s.set_agent_position(i, (float(p[0]), float(p[1])))
            s.set_agent_velocity(i, (float(v[0]), float(v[1])))
            s.set_agent_pref_velocity(i, (float(v[0]), float(v[1])))
        s.set_agent_position(self._robot, (float(env.robot[0]), float(env.robot[1])))
        d = env.goal - env.robot
        n = max(math.hypot(*d), 1e-9)
        pref = d / n * min(c.v_max, n / c.dt)
        s.set_agent_pref_velocity(self._robot, (float(pref[0]), float(pref[1])))
        s.do_step()
        v = s.get_agent_velocity(self._robot)
        return _command(env, v.x, v.y)
