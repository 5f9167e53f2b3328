"""Top-down rasters of social-navigation observations, and the thesis' three-way overlay
(Fig 6.14; Fig 2.5 uses the same palette).

:func:`occupancy` draws one observation (a :class:`~thesis_lib.envs.socnav.SocNavConfig`
layout: ``[cosθ, sinθ, goal(2)]``, after the robot's ``[x, y]`` where the config has
them (``obs_lead``), human slots ``[x, y, cosΔθ, sinΔθ]``, object slots
``[x, y, w, h]``, then masks; or ``observation="author"``'s goal and 7 per human, a slot
present by its radius) as a boolean raster: humans as discs of
``cfg.human_radius``, objects as boxes, the goal as a small disc. Coordinates are read as
the observation gives them: in the robot frame (``cfg.robot_view``) the robot sits at the
centre facing +x (right), +y is up, and the world-axis-aligned boxes appear turned by −θ;
in the world frame the centre is the world's origin. The raster covers
``[-extent, extent]²`` metres.

:func:`overlay` colours three rasters — the current state, the actual future and the
predicted future — after the caption of Fig 6.14:

=======  ======  =========  ===========  ============================================
current  actual  predicted  colour       reading
=======  ======  =========  ===========  ============================================
 yes      no      no        yellow       the current state (caption)
 no       yes     no        light blue   actual future the prediction missed (ours)
 no       no      yes       red          predicted where nothing is (caption)
 yes      yes     no        cyan         actual future ∩ current (caption)
 no       yes     yes       dark blue    accurate: actual ∩ predicted (caption)
 yes      no      yes       red          predicted off the actual future (ours)
 yes      yes     yes       grey         all three (caption)
 no       no      no        white        background
=======  ======  =========  ===========  ============================================

The caption names the actual ∩ predicted region twice ("blue ... accurate prediction
aligned with the actual future", "dark blue ... overlap between the actual and the
predicted state"): both are the dark-blue row. It gives no colour to the actual future
alone, nor to a prediction that only overlaps the current state; the two rows marked
"ours" are our choices (light blue after the sky-blue true positions of Figs 6.3–6.8; red,
because any prediction outside the actual future is a discrepancy). Change
:data:`PALETTE` to read the caption differently.

:func:`iou` scores a prediction from the same rasters, so "more blue" is a number.
"""

from __future__ import annotations

import numpy as np

from thesis_lib.envs.socnav import SocNavConfig

#: (current, actual, predicted) → (colour name, RGB).
PALETTE: dict[tuple[bool, bool, bool], tuple[str, tuple[int, int, int]]] = {
    (False, False, False): ("white", (255, 255, 255)),
    (True, False, False): ("yellow", (245, 200, 0)),
    (False, True, False): ("light blue", (120, 170, 245)),
    (False, False, True): ("red", (220, 30, 30)),
    (True, True, False): ("cyan", (0, 220, 230)),
    (False, True, True): ("dark blue", (10, 30, 150)),
    (True, False, True): ("red", (220, 30, 30)),
    (True, True, True): ("grey", (140, 140, 140)),
}


def occupancy(obs: np.ndarray, cfg: SocNavConfig, size: int = 96,
              extent: float | None = None, goal_radius: float = 0.2,
              mask_threshold: float = 0.5) -> np.ndarray:
    """A ``size × size`` boolean raster of ``obs`` over ``[-extent, extent]²`` metres
    (default ``2 · cfg.half_size``: the whole room from anywhere in it). Row 0 is the top
    (+y). Slots whose mask is below ``mask_threshold`` are not drawn (a predicted mask is
    a number, not a flag)."""
    obs = np.asarray(obs, float)
    if obs.shape != (cfg.obs_size,):
        raise ValueError(f"expected one observation of {cfg.obs_size} values for this "
                         f"config, got shape {obs.shape}")
    extent = 2 * cfg.half_size if extent is None else extent
    centres = (np.arange(size) + 0.5) / size * 2 * extent - extent
    px, py = np.meshgrid(centres, centres[::-1])
    m, k, lead, slot = cfg.max_humans, cfg.n_objects, cfg.obs_lead, cfg.human_slot
    if cfg.observation == "author":  # no masks: a slot is present by its radius
        masks = obs[lead + 4:lead + slot * m:slot] / cfg.human_radius
    else:
        masks = obs[lead + 4 * m + 4 * k:]
    out = (px - obs[lead - 2]) ** 2 + (py - obs[lead - 1]) ** 2 <= goal_radius ** 2
    for i in range(m):
        if masks[i] >= mask_threshold:
            x, y = obs[lead + slot * i:lead + 2 + slot * i]
            out |= (px - x) ** 2 + (py - y) ** 2 <= cfg.human_radius ** 2
    c, s = (obs[lead - 4], obs[lead - 3]) if cfg.robot_view and k else (1.0, 0.0)
    for j in range(k):
        if masks[m + j] >= mask_threshold:
            x, y, w, h = obs[lead + 4 * m + 4 * j:lead + 4 + 4 * m + 4 * j]
            dx, dy = px - x, py - y  # back to the world's axes: rotate by +θ
            out |= (np.abs(c * dx - s * dy) <= w / 2) & (np.abs(s * dx + c * dy) <= h / 2)
    return out


def overlay(current: np.ndarray, actual: np.ndarray, predicted: np.ndarray) -> np.ndarray:
    """Three boolean rasters of one shape → an ``H × W × 3`` uint8 image in
    :data:`PALETTE`'s colours."""
    current, actual, predicted = (np.asarray(a, bool) for a in (current, actual, predicted))
    if not current.shape == actual.shape == predicted.shape:
        raise ValueError(f"rasters differ in shape: {current.shape}, {actual.shape}, "
                         f"{predicted.shape}")
    code = current * 4 + actual * 2 + predicted * 1
    lut = np.zeros((8, 3), np.uint8)
    for (c, a, p), (_, rgb) in PALETTE.items():
        lut[c * 4 + a * 2 + p] = rgb
    return lut[code]


def iou(predicted: np.ndarray, actual: np.ndarray) -> float:
    """Intersection over union of two rasters: the dark-blue share of everything blue or
    red in the overlay (1 when both are empty)."""
    predicted, actual = np.asarray(predicted, bool), np.asarray(actual, bool)
    union = (predicted | actual).sum()
    return 1.0 if union == 0 else float((predicted & actual).sum() / union)


def legend_handles(names: tuple[str, ...] | None = None) -> list:
    """Matplotlib patches for the overlay's colours (each name once), for ``fig.legend``."""
    from matplotlib.patches import Patch

    seen: dict[str, tuple[int, int, int]] = {}
    labels = {"yellow": "current", "light blue": "actual only", "red": "predicted, wrong",
              "cyan": "actual ∩ current", "dark blue": "actual ∩ predicted",
              "grey": "all three"}
    for name, rgb in PALETTE.values():
        if name in labels and (names is None or name in names):
            seen.setdefault(name, rgb)
    return [Patch(color=np.array(rgb) / 255, label=f"{name}: {labels[name]}")
            for name, rgb in seen.items()]


def draw_overlay(ax, current_obs: np.ndarray, actual_obs: np.ndarray,
                 predicted_obs: np.ndarray, cfg: SocNavConfig, title: str = "",
                 size: int = 160, extent: float | None = None) -> np.ndarray:
    """Draw the overlay of three observations on ``ax`` (metres on the axes, the robot
    marked at the centre when the frame is the robot's); return the image."""
    extent = 2 * cfg.half_size if extent is None else extent
    rasters = [occupancy(o, cfg, size, extent) for o in (current_obs, actual_obs,
                                                         predicted_obs)]
    img = overlay(*rasters)
    ax.imshow(img, extent=(-extent, extent, -extent, extent), interpolation="nearest")
    if cfg.robot_view:
        ax.plot([0], [0], marker=">", color="black", markersize=5)
    ax.set_title(title, fontsize=9)
    ax.set_xticks([])
    ax.set_yticks([])
    return img
