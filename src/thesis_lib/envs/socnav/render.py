"""Drawing a SocNav state as an RGB array (matplotlib, no window) and episodes as GIFs."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np


def draw(env, size: int = 360) -> np.ndarray:
    """Robot (blue, with heading), goal (green), humans (orange, with heading, and their
    goals as crosses), tables and plants (grey boxes), the map edge."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, Rectangle

    c = env.cfg
    fig = plt.figure(figsize=(size / 100, size / 100), dpi=100)
    ax = fig.add_axes((0, 0, 1, 1))
    h = c.half_size
    ax.set(xlim=(-h - 0.3, h + 0.3), ylim=(-h - 0.3, h + 0.3), aspect="equal")
    ax.axis("off")
    ax.add_patch(Rectangle((-h, -h), 2 * h, 2 * h, fill=False, lw=1.5, ec="k"))
    for cx, cy, w, hh in env._boxes:
        ax.add_patch(Rectangle((cx - w / 2, cy - hh / 2), w, hh, color="0.6"))
    ax.add_patch(Circle(env.goal, c.goal_radius, color="tab:green", alpha=0.35))
    for p, th, g in zip(env.P, env.H, env.G, strict=True):
        ax.add_patch(Circle(p, c.human_radius, color="tab:orange"))
        ax.plot(*zip(p, p + 0.5 * np.array([np.cos(th), np.sin(th)]), strict=True), c="k", lw=1)
        ax.plot(*g, marker="x", c="tab:orange", ms=5)
    ax.add_patch(Circle(env.robot, c.robot_radius, color="tab:blue"))
    tip = env.robot + 0.6 * np.array([np.cos(env.theta), np.sin(env.theta)])
    ax.plot(*zip(env.robot, tip, strict=True), c="k", lw=1.5)
    ax.text(-h, h + 0.05, f"t = {env.t}", fontsize=7, va="bottom")
    fig.canvas.draw()
    img = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
    plt.close(fig)
    return img


def save_gif(frames: Sequence[np.ndarray], path: str | Path, fps: int = 10, *,
             captions: Sequence[str] = (), scale: float = 1.0) -> Path:
    """Write rendered frames (H × W × 3) as a looping GIF (Pillow, which matplotlib brings),
    each shrunk by ``scale`` and, where given, with its caption in the top-left corner."""
    from PIL import Image, ImageDraw

    if not frames:
        raise ValueError("no frames to save")
    images = []
    for i, frame in enumerate(frames):
        img = Image.fromarray(np.asarray(frame, dtype=np.uint8))
        if scale != 1:
            img = img.resize((max(1, round(img.width * scale)), max(1, round(img.height * scale))))
        if i < len(captions) and captions[i]:
            ImageDraw.Draw(img).text((4, 4), captions[i], fill=(255, 255, 255))
        images.append(img)
    path = Path(path)
    images[0].save(path, format="GIF", save_all=True, append_images=images[1:],
                   duration=int(1000 / fps), loop=0, optimize=True)
    return path
