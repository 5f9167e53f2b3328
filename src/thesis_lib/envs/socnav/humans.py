"""How the humans move: ``linear`` (LiteSocNavGym's rule), ``sfm`` (social force),
``orca`` (RVO2 through ``pyrvo``), or a ``random`` mix of ORCA and SFM per human.

All models share one state — positions ``P [n, 2]``, headings ``theta [n]``, velocities
``V [n, 2]``, goals ``G [n, 2]`` — and step every human at once with numpy, except the
author's order of the linear rule (:func:`linear_step_in_turn`), one human at a time, and
the social force of a few agents (SocNavGym-v1's 3 humans): straight-line Python floats
generated per shape (:func:`sfm_source`), the numpy arithmetic bit for bit at a fraction
of numpy's cost per call. Static objects are axis-aligned boxes ``[k, 4]`` = (centre x,
centre y, width, height); the motion models take their :func:`box_bounds`.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from thesis_lib.envs.socnav.config import SocNavConfig

Bounds = tuple[np.ndarray, np.ndarray]  # the boxes' lower-left and upper-right corners


def box_bounds(boxes: np.ndarray) -> Bounds:
    """Corners ``([k, 2], [k, 2])`` of boxes given as (centre x, centre y, width, height);
    computed once per episode, used every step."""
    return boxes[:, :2] - boxes[:, 2:] / 2, boxes[:, :2] + boxes[:, 2:] / 2


def nearest_on_boxes(p: np.ndarray, bounds: Bounds) -> np.ndarray:
    """The point of each box nearest to each point: ``[n, k, 2]``."""
    lo, hi = bounds
    return np.minimum(np.maximum(p[:, None, :], lo[None]), hi[None])


def inside_boxes(p: np.ndarray, bounds: Bounds, margin: float) -> np.ndarray:
    """Whether each point ``[n, 2]`` lies strictly inside each box enlarged by ``margin``
    on every side (square corners): ``[n, k]``."""
    lo, hi = bounds
    q = p[:, None, :]
    return ((q > lo[None] - margin) & (q < hi[None] + margin)).all(axis=-1)


def norm(v: np.ndarray) -> np.ndarray:
    """Length of 2-D vectors over the last axis (``np.linalg.norm`` costs ~20 µs a call,
    this ~2 µs)."""
    return np.hypot(v[..., 0], v[..., 1])


#: :func:`lengths` takes up to this many vectors in Python floats, more with numpy.
FEW = 8


def lengths(v: np.ndarray) -> list[float]:
    """:func:`norm` of the rows of ``v [n, 2]`` as a list of floats, bit for bit: C's
    ``hypot`` either way, through ``abs(complex(x, y))`` for a few rows (cheaper than a
    numpy call), ``np.hypot`` for more."""
    if len(v) <= FEW:
        return [abs(complex(x, y)) for x, y in v.tolist()]
    return norm(v).tolist()


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2 * np.pi) - np.pi


def _pairwise(p: np.ndarray, others: np.ndarray | None = None
              ) -> tuple[np.ndarray, np.ndarray]:
    """Vectors ``p_i - q_j`` ``[n, m, 2]`` from each of ``p`` to each of ``p`` and then
    ``others``, and their lengths (inf where ``i = j``)."""
    q = p if others is None else np.concatenate([p, others])
    diff = p[:, None, :] - q[None, :, :]
    dist = norm(diff)
    np.fill_diagonal(dist, np.inf)  # [i, i] for i < len(p): each point and itself
    return diff, dist


def linear_step(P, theta, G, bounds: Bounds, cfg: SocNavConfig, others=None):
    """LiteSocNavGym: walk toward the goal at ``human_speed``, pushed away linearly from
    humans within ``human_repulsion`` and tables within ``table_repulsion``, turning at
    most ``human_turn_max``. ``others`` (e.g. the robot) repel like humans."""
    to_goal = G - P
    push = to_goal / np.maximum(norm(to_goal)[:, None], 1e-9)
    diff, dist = _pairwise(P, others)
    r = cfg.human_repulsion
    w = np.maximum(r - dist, 0.0) / (r * np.maximum(dist, 1e-9))  # 0 beyond r (and i = j)
    push = push + (diff * w[..., None]).sum(axis=1)
    if len(bounds[0]):
        q = P[:, None, :] - nearest_on_boxes(P, bounds)
        d = norm(q)
        rt = cfg.table_repulsion
        w = np.maximum(rt - d, 0.0) / (rt * np.maximum(d, 1e-9))
        push = push + (q * w[..., None]).sum(axis=1)
    turn = _wrap(np.arctan2(push[:, 1], push[:, 0]) - theta)
    limit = cfg.human_turn_max * cfg.dt
    theta = _wrap(theta + np.minimum(np.maximum(turn, -limit), limit))
    V = cfg.human_speed * np.stack([np.cos(theta), np.sin(theta)], axis=1)
    return P + V * cfg.dt, theta, V


def linear_step_in_turn(P, theta, G, bounds: Bounds, cfg: SocNavConfig, others=None):
    """The author's order for :func:`linear_step`: one human after the other, each pushed by
    the others where they stand now (those before it have moved). A move that would end
    within ``human_repulsion + human_radius`` of another human's centre, or within
    ``table_repulsion`` of a table, is cancelled: the human turns but stays (velocity 0).
    Plain floats, not numpy: a handful of humans, each with its own state, is faster so."""
    pts = P.tolist()
    near = [] if others is None else np.asarray(others, float).tolist()
    boxes = [(*lo, *hi) for lo, hi in zip(bounds[0].tolist(), bounds[1].tolist(),
                                           strict=True)]
    r, rt = cfg.human_repulsion, cfg.table_repulsion
    stop, limit, step = r + cfg.human_radius, cfg.human_turn_max * cfg.dt, cfg.human_speed
    theta, V = theta.copy(), np.zeros_like(P)
    for i, ((x, y), (gx, gy)) in enumerate(zip(pts, G.tolist(), strict=True)):
        d = max(math.hypot(gx - x, gy - y), 1e-9)
        fx, fy = (gx - x) / d, (gy - y) / d
        rest = pts[:i] + pts[i + 1:]
        for ox, oy in rest + near:
            d = math.hypot(x - ox, y - oy)
            if d < r:
                w = (r - d) / (r * max(d, 1e-9))
                fx, fy = fx + (x - ox) * w, fy + (y - oy) * w
        for x0, y0, x1, y1 in boxes:
            qx, qy = x - min(max(x, x0), x1), y - min(max(y, y0), y1)
            d = math.hypot(qx, qy)
            if d < rt:
                w = (rt - d) / (rt * max(d, 1e-9))
                fx, fy = fx + qx * w, fy + qy * w
        turn = (math.atan2(fy, fx) - theta[i] + math.pi) % (2 * math.pi) - math.pi
        th = (theta[i] + min(max(turn, -limit), limit) + math.pi) % (2 * math.pi) - math.pi
        theta[i] = th
        vx, vy = step * math.cos(th), step * math.sin(th)
        nx, ny = x + vx * cfg.dt, y + vy * cfg.dt
        if any(math.hypot(nx - ox, ny - oy) < stop for ox, oy in rest):
            continue
        if any(math.hypot(nx - min(max(nx, x0), x1), ny - min(max(ny, y0), y1)) < rt
               for x0, y0, x1, y1 in boxes):
            continue
        pts[i], V[i] = [nx, ny], (vx, vy)
    return np.array(pts, float).reshape(-1, 2), theta, V


# Social force (Helbing & Molnár) constants: relaxation, interaction strength and range.
SFM_TAU, SFM_A, SFM_B, SFM_A_WALL, SFM_B_WALL = 0.5, 2.0, 0.3, 5.0, 0.1
#: :func:`sfm_step` moves at most this many agents (humans and ``others``) with Python
#: floats, more with numpy arrays: the pairs grow as the square of the agents, and numpy's
#: cost per call pays off beyond a handful.
SFM_FLOATS_MAX_AGENTS = 10


def sfm_step(P: np.ndarray, V: np.ndarray, G: np.ndarray, bounds: Bounds, cfg: SocNavConfig,
             others: np.ndarray | None = None, substep: float = 0.1
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Social force: ``dv/dt = (v0 e - v)/τ + Σ A exp((r_ij - d_ij)/B) n_ij`` plus the
    same from walls and boxes, integrated in ``substep`` seconds; speed ≤ ``sfm_speed_cap``
    · v0. Returns the new positions, headings and velocities.

    Two implementations of the same arithmetic, bit for bit: :func:`_sfm_floats` for a
    few agents (SocNavGym-v1's 3 humans), :func:`_sfm_arrays` for crowds."""
    n_sub = max(1, math.ceil(cfg.dt / substep - 1e-9))
    n_agents = len(P) + (0 if others is None else len(others))
    step = _sfm_floats if len(P) > 0 and n_agents <= SFM_FLOATS_MAX_AGENTS else _sfm_arrays
    return step(P, V, G, bounds, cfg, others, n_sub)


def _sfm_arrays(P, V, G, bounds: Bounds, cfg: SocNavConfig, others, n_sub: int):
    """:func:`sfm_step` with every human at once in numpy arrays."""
    h = cfg.dt / n_sub
    v0, r = cfg.human_speed, cfg.human_radius
    half = cfg.half_size
    for _ in range(n_sub):
        to_goal = G - P
        e = to_goal / np.maximum(norm(to_goal)[:, None], 1e-9)
        f = (v0 * e - V) / SFM_TAU
        diff, dist = _pairwise(P, others)
        mag = SFM_A * np.exp((2 * r - dist) / SFM_B) / np.maximum(dist, 1e-9)  # 0 at i = j
        f = f + (diff * mag[..., None]).sum(axis=1)
        # The four walls push along their normals: |force| = A exp((r - d) / B), d the
        # distance to the wall (left/bottom: half + p; right/top: half - p).
        f = f + SFM_A_WALL * (np.exp((r - half - P) / SFM_B_WALL)
                              - np.exp((r - half + P) / SFM_B_WALL))
        if len(bounds[0]):
            q = P[:, None, :] - nearest_on_boxes(P, bounds)
            d = np.maximum(norm(q), 1e-9)
            f = f + (q * (SFM_A_WALL * np.exp((r - d) / SFM_B_WALL) / d)[..., None]).sum(1)
        V = V + f * h
        speed = norm(V)[:, None]
        V = V * np.minimum(1.0, cfg.sfm_speed_cap * v0 / np.maximum(speed, 1e-9))
        P = P + V * h
    return P, np.arctan2(V[:, 1], V[:, 0]), V


def _sfm_floats(P, V, G, bounds: Bounds, cfg: SocNavConfig, others, n_sub: int):
    """:func:`sfm_step` in Python floats, by the straight-line code of
    :func:`sfm_source` for this many humans, others and boxes (compiled once)."""
    n = len(P)
    n_others = 0 if others is None else len(others)
    lo, hi = bounds
    step = _sfm_compiled(n, n_others, len(lo),
                         (SFM_TAU, SFM_A, SFM_B, SFM_A_WALL, SFM_B_WALL))
    v0, r = cfg.human_speed, cfg.human_radius
    boxes = np.concatenate([lo, hi], axis=1).ravel().tolist() if len(lo) else []
    p, v = step(P.ravel().tolist(), V.ravel().tolist(), G.ravel().tolist(),
                [] if others is None else others.ravel().tolist(), boxes, n_sub,
                cfg.dt / n_sub, v0, r, 2 * r, r - cfg.half_size, cfg.sfm_speed_cap * v0,
                np.exp)
    P, V = np.array(p).reshape(n, 2), np.array(v).reshape(n, 2)
    return P, np.arctan2(V[:, 1], V[:, 0]), V


@functools.cache
def _sfm_compiled(n: int, n_others: int, n_boxes: int, constants: tuple[float, ...]
                  ) -> Callable[..., tuple[list[float], list[float]]]:
    """:func:`sfm_source` compiled, once per shape (and per value of the SFM constants,
    which the source holds as literals)."""
    namespace: dict[str, Any] = {}
    name = f"<sfm_source({n}, {n_others}, {n_boxes})>"
    exec(compile(sfm_source(n, n_others, n_boxes), name, "exec"), namespace)
    return namespace["sfm_substeps"]


def sfm_source(n: int, n_others: int = 0, n_boxes: int = 0) -> str:
    """The Python source of :func:`sfm_step`'s sub-steps for ``n`` humans, ``n_others``
    other agents and ``n_boxes`` boxes, unrolled: one local float per coordinate, the
    operations of :func:`_sfm_arrays` one by one, in its order, on the same operands — so
    each float comes out bit for bit the same. Where numpy's arrays broadcast, the code
    names each human, pair and box; where they sum over the agents (in order, from the
    first), it writes the sum out, with the 0.0 a human adds where it meets itself (its
    distance is inf there, its force 0). Two identities keep it short, both exact: the
    offset of j from i is the negation of i's from j, and so is the force
    (``hypot(-x, -y) = hypot(x, y)``); and C's ``hypot``, behind ``np.hypot``, is also
    behind Python's ``abs(complex(x, y))``. ``np.exp`` has no twin in Python
    (numpy's is its own, vectorised, code): one call a sub-step takes every exponent.

    The function it defines, ``sfm_substeps(p, v, g, o, boxes, n_sub, h, v0, r, two_r,
    r_wall, cap, exp)``, takes flat lists (``[x0, y0, x1, y1, ...]``; the boxes as
    ``x0, y0, x1, y1`` corners) and returns the positions and velocities."""
    fl = repr  # a float as Python source, exactly
    hum = range(n)
    pairs = [(i, j) for i in hum for j in range(i + 1, n)]
    out: list[str] = []

    def line(text: str, depth: int = 2) -> None:
        out.append("    " * depth + text)

    def flat(names: list[str]) -> str:
        return "".join(f"{x}, " for x in names)

    line("def sfm_substeps(p, v, g, o, boxes, n_sub, h, v0, r, two_r, r_wall, cap, exp,", 0)
    line("abs=abs, complex=complex, min=min, max=max):  # builtins as locals: faster", 4)
    line(f"{flat([f'x{i}, y{i}' for i in hum])}= p", 1)
    line(f"{flat([f'u{i}, w{i}' for i in hum])}= v", 1)
    line(f"{flat([f'gx{i}, gy{i}' for i in hum])}= g", 1)
    if n_others:
        line(f"{flat([f'ox{k}, oy{k}' for k in range(n_others)])}= o", 1)
    if n_boxes:
        line(f"{flat([f'lx{b}, ly{b}, hx{b}, hy{b}' for b in range(n_boxes)])}= boxes", 1)
    line("for _ in range(n_sub):", 1)
    # offsets and distances: human pairs (i from j), human from other, human from box
    exps, args = [], []
    for i, j in pairs:
        line(f"dx{i}_{j} = x{i} - x{j}")
        line(f"dy{i}_{j} = y{i} - y{j}")
        line(f"d{i}_{j} = abs(complex(dx{i}_{j}, dy{i}_{j}))")
        exps.append(f"e{i}_{j}")
        args.append(f"(two_r - d{i}_{j}) / {fl(SFM_B)}")
    for i in hum:
        for k in range(n_others):
            line(f"dx{i}_o{k} = x{i} - ox{k}")
            line(f"dy{i}_o{k} = y{i} - oy{k}")
            line(f"d{i}_o{k} = abs(complex(dx{i}_o{k}, dy{i}_o{k}))")
            exps.append(f"e{i}_o{k}")
            args.append(f"(two_r - d{i}_o{k}) / {fl(SFM_B)}")
    for i in hum:  # the walls: left, right, bottom, top
        exps += [f"wl{i}", f"wr{i}", f"wb{i}", f"wt{i}"]
        args += [f"(r_wall - x{i}) / {fl(SFM_B_WALL)}", f"(r_wall + x{i}) / {fl(SFM_B_WALL)}",
                 f"(r_wall - y{i}) / {fl(SFM_B_WALL)}", f"(r_wall + y{i}) / {fl(SFM_B_WALL)}"]
    for i in hum:
        for b in range(n_boxes):
            line(f"cx{i}_b{b} = x{i} - min(max(x{i}, lx{b}), hx{b})")
            line(f"cy{i}_b{b} = y{i} - min(max(y{i}, ly{b}), hy{b})")
            line(f"c{i}_b{b} = abs(complex(cx{i}_b{b}, cy{i}_b{b}))")
            line(f"if c{i}_b{b} < 1e-9:")
            line(f"c{i}_b{b} = 1e-9", 3)
            exps.append(f"eb{i}_{b}")
            args.append(f"(r - c{i}_b{b}) / {fl(SFM_B_WALL)}")
    line(f"{flat(exps)}= exp([{', '.join(args)}]).tolist()")
    # the agents' forces, A exp(...) / max(d, 1e-9) along the offset
    for a in [f"{i}_{j}" for i, j in pairs] + [f"{i}_o{k}" for i in hum
                                                  for k in range(n_others)]:
        line(f"m = {fl(SFM_A)} * e{a} / (1e-9 if d{a} < 1e-9 else d{a})")
        line(f"tx{a} = dx{a} * m")
        line(f"ty{a} = dy{a} * m")
    for i in hum:
        line(f"# human {i}")
        line(f"ax = gx{i} - x{i}")
        line(f"ay = gy{i} - y{i}")
        line("d = abs(complex(ax, ay))")
        line("if d < 1e-9:")
        line("d = 1e-9", 3)
        # the sum over the agents j in order: j < i the pair (j, i) negated, j = i 0.0
        terms = [f"-t?{j}_{i}" for j in range(i)] + ["0.0"]
        terms += [f"t?{i}_{j}" for j in range(i + 1, n)]
        terms += [f"t?{i}_o{k}" for k in range(n_others)]
        for c, vel, wall in (("x", "u", "wl{i} - wr{i}"), ("y", "w", "wb{i} - wt{i}")):
            total = terms[0].replace("?", c)
            for t in terms[1:]:
                total = (f"({total} - {t[1:]})" if t.startswith("-") else f"({total} + {t})"
                         ).replace("?", c)
            line(f"f{c} = (v0 * (a{c} / d) - {vel}{i}) / {fl(SFM_TAU)}")
            line(f"f{c} = f{c} + {total} + {fl(SFM_A_WALL)} * ({wall.format(i=i)})")
        if n_boxes:
            for b in range(n_boxes):
                line(f"m = {fl(SFM_A_WALL)} * eb{i}_{b} / c{i}_b{b}")
                line(f"bx{b} = cx{i}_b{b} * m")
                line(f"by{b} = cy{i}_b{b} * m")
            for c in "xy":
                total = f"b{c}0"
                for b in range(1, n_boxes):
                    total = f"({total} + b{c}{b})"
                line(f"f{c} = f{c} + {total}")
        line(f"u{i} = u{i} + fx * h")
        line(f"w{i} = w{i} + fy * h")
        line(f"s = abs(complex(u{i}, w{i}))")
        line("s = cap / (1e-9 if s < 1e-9 else s)")
        line("if not s >= 1.0:  # np.minimum(1.0, s): s, NaN included, below 1")
        line(f"u{i} = u{i} * s", 3)
        line(f"w{i} = w{i} * s", 3)
    for i in hum:
        line(f"x{i} = x{i} + u{i} * h")
        line(f"y{i} = y{i} + w{i} * h")
    line(f"return [{flat([f'x{i}, y{i}' for i in hum])}], [{flat([f'u{i}, w{i}' for i in hum])}]",
         1)
    return "\n".join(out) + "\n"


#: RVO2's largest leaf of its agent k-d tree (``RVO_MAX_LEAF_SIZE`` in KdTree.cc).
RVO_MAX_LEAF_SIZE = 10


class OrcaCrowd:
    """ORCA for one episode through ``pyrvo``. Parameters by ``cfg.orca_parameters``:
    CrowdNav's defaults (neighbour distance 10, 10 neighbours, time horizons 5 and 5) or
    SocNavGym-v1's (see :class:`SocNavConfig`).

    ``cfg.orca_rebuild`` False (ours): one simulator, built at reset and stepped after, so
    ORCA works from each agent's last velocity, and a human near its goal slows to reach
    it. True (the author's SocNavGym-v1, ``compute_orca_velocities``): a fresh simulator
    every step, every agent starting at rest and preferring full speed towards its goal;
    what a human does then depends on the positions alone, not on how it got there. That
    fresh simulator is the last step's one with its agents moved and stopped (obstacles
    processed once), which is the same to RVO2 up to ``RVO_MAX_LEAF_SIZE`` agents."""

    def __init__(self, P: np.ndarray, boxes: np.ndarray, cfg: SocNavConfig,
                 robot: np.ndarray | None = None):
        self.cfg, self.n = cfg, len(P)
        author = cfg.orca_parameters == "author"
        self._reach, self._neighbours = ((4 * cfg.human_radius, cfg.max_humans) if author
                                         else (10.0, 10))
        if author and cfg.walls:  # the four walls, wall_thickness thick, on the map's edge
            a, t = cfg.half_size, cfg.half_size - cfg.wall_thickness
            walls = [(-a, t, a, a), (-a, -a, a, -t), (-a, -a, -t, a), (t, -a, a, a)]
            boxes = np.concatenate([boxes.reshape(-1, 4), [[(x0 + x1) / 2, (y0 + y1) / 2,
                                                           x1 - x0, y1 - y0]
                                                          for x0, y0, x1, y1 in walls]])
        self._obstacles = [[(float(cx - w / 2), float(cy - h / 2)),
                            (float(cx + w / 2), float(cy - h / 2)),
                            (float(cx + w / 2), float(cy + h / 2)),
                            (float(cx - w / 2), float(cy + h / 2))]
                           for cx, cy, w, h in boxes.reshape(-1, 4)]
        self.robot_id = self.n if robot is not None else None
        self.sim = self._build(P, robot)

    def _build(self, P: np.ndarray, robot: np.ndarray | None):
        import pyrvo

        c = self.cfg
        sim = pyrvo.RVOSimulator(c.dt, self._reach, self._neighbours, 5.0, 5.0,
                                 c.human_radius, c.human_speed)
        for p in P:
            sim.add_agent((float(p[0]), float(p[1])))
        if robot is not None:
            sim.add_agent((float(robot[0]), float(robot[1])))
            sim.set_agent_radius(self.robot_id, c.robot_radius)
            sim.set_agent_max_speed(self.robot_id, max(c.v_max, 1e-6))
        for corners in self._obstacles:
            sim.add_obstacle(corners)
        if self._obstacles:
            sim.process_obstacles()
        return sim

    def step(self, P, G, idx: np.ndarray, robot_pos=None, robot_vel=None):
        """Advance the humans in ``idx`` by ORCA; the others' (and the robot's) positions
        are written into the simulator first, so ORCA humans avoid them. Returns all
        positions (the others' as given) and velocities (the others' 0)."""
        idx = np.asarray(idx, dtype=int)
        rows_p, rows_v = self.advance(P, G, idx, robot_pos, robot_vel)
        P, V = P.copy(), np.zeros_like(P)
        if len(idx):
            P[idx], V[idx] = rows_p, rows_v
        return P, V

    def advance(self, P, G, idx: np.ndarray, robot_pos=None, robot_vel=None
                ) -> tuple[list[tuple[float, float]], list[tuple[float, float]]]:
        """:meth:`step`, returning only the new positions and velocities of the humans in
        ``idx``, as ``(x, y)`` pairs. With ``orca_rebuild`` the simulator of the last step
        is reset instead of built anew where that is the same (:meth:`_fresh`)."""
        c = self.cfg
        px, py = P[:, 0].tolist(), P[:, 1].tolist()
        tx = [g - x for g, x in zip(G[:, 0].tolist(), px, strict=True)]
        ty = [g - y for g, y in zip(G[:, 1].tolist(), py, strict=True)]
        # np.maximum(norm(G - P), 1e-9); abs(complex(x, y)) is np.hypot's C hypot
        dist = [max(abs(complex(x, y)), 1e-9) for x, y in zip(tx, ty, strict=True)]
        v, dt = c.human_speed, c.dt
        speed = [v] * self.n if c.orca_rebuild else [min(v, d / dt) for d in dist]
        robot = robot_pos if self.robot_id is not None else None
        if c.orca_rebuild and not self._fresh(px, py, robot):
            self.sim = self._build(P, robot)
        sim = self.sim
        for i in range(self.n):
            if not c.orca_rebuild:
                sim.set_agent_position(i, (px[i], py[i]))
            d, s = dist[i], speed[i]
            sim.set_agent_pref_velocity(i, (tx[i] / d * s, ty[i] / d * s))
        if self.robot_id is not None and robot_pos is not None:
            sim.set_agent_position(self.robot_id, tuple(map(float, robot_pos)))
            sim.set_agent_pref_velocity(self.robot_id, tuple(map(float, robot_vel)))
        sim.do_step()
        rows_p, rows_v = [], []
        for i in np.asarray(idx).tolist():
            p, u = sim.get_agent_position(i), sim.get_agent_velocity(i)
            rows_p.append((p.x, p.y))
            rows_v.append((u.x, u.y))
        return rows_p, rows_v

    def _fresh(self, px: list[float], py: list[float], robot) -> bool:
        """Make the simulator of the last step what :meth:`_build` would build now —
        every agent where given and at rest — and say whether it could. RVO2 keeps
        nothing else from a step to the next that ORCA reads but the order of its
        agent k-d tree, which only a tree of more than one leaf (``MAX_LEAF_SIZE`` = 10
        agents) shuffles (and ties in distance would show). With more agents, or a
        robot in one simulator and not the other, it says no: build anew."""
        sim, robot_in = self.sim, self.robot_id is not None
        n = self.n + (robot is not None)
        if n > RVO_MAX_LEAF_SIZE or sim.get_num_agents() != n:
            return False
        rest = (0.0, 0.0)
        for i in range(self.n):
            sim.set_agent_position(i, (px[i], py[i]))
            sim.set_agent_velocity(i, rest)
        if robot_in and robot is not None:
            sim.set_agent_position(self.robot_id, tuple(map(float, robot)))
            sim.set_agent_velocity(self.robot_id, rest)
        return True
