"""Animated GIF of an episode: stations, resupply points, AGVs and a congestion heat map.

The heat map shows, per cell, the mean number of AGVs over the last ``window`` slots (so a
crowd that lingers stays visible), from white (0) to dark orange (``kappa_star``); a cell
holding ``kappa_star`` or more AGVs in the frame's slot gets a red frame. AGVs are dots
(filled blue: carrying a product; white: empty); AGVs sharing a cell are fanned out.

matplotlib draws the static floor once (stations coloured by type with their ids, resupply
points ``R``, blocked cells); Pillow composes the frames on top, which keeps a few hundred
frames to seconds. Needs an episode run with ``record_events=True``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from instances.errors import InputError
from instances.model import Instance
from instances.writers import atomic_path
from sim.episode import EpisodeResult

MAX_FRAMES = 400
CELL = 36  # pixels per cell
TOP = 22  # pixels of the title band
LINE = 14  # pixels per legend line
# (swatch kind, colour, text) of the legend below the floor
LEGEND = (
    ("dot", (255, 255, 255), "AGV, empty"),
    ("dot", (25, 75, 230), "AGV, carrying"),
    ("cell", (240, 120, 20), "AGVs per cell, mean of last slots"),
    ("frame", (220, 0, 0), "congested cell (>= kappa*)"),
    ("text", (0, 128, 0), "resupply point R0, R1, ..."),
    ("cell", (31, 119, 180), "station n, colour = type"),
)


def frame_slots(slots: int, every: int) -> list[int]:
    """The slots drawn: every ``every``-th from 0, and always the last one, so the final
    frame shows the episode's end (every task delivered, if it finished)."""
    out = list(range(0, slots, every))
    if out[-1] != slots - 1:
        out.append(slots - 1)
    return out


def legend_lines(width_px: int, char_px: int = 6) -> list[list[int]]:
    """The LEGEND items (indices) laid out on lines no wider than ``width_px``."""
    lines: list[list[int]] = [[]]
    used = 0
    for i, (_, _, text) in enumerate(LEGEND):
        need = 18 + char_px * len(text) + 10
        if lines[-1] and used + need > width_px:
            lines.append([])
            used = 0
        lines[-1].append(i)
        used += need
    return lines


def carrying_matrix(inst: Instance, res: EpisodeResult, slots: int) -> np.ndarray:
    """``(slots, K)`` bool: AGV k carries a product at slot t."""
    out = np.zeros((slots, inst.n_agents), dtype=bool)
    rec = res.tasks
    for m in range(inst.n_tasks):
        if rec.picked[m] >= 0:
            end = rec.delivered[m] if rec.delivered[m] >= 0 else slots
            out[rec.picked[m] : end, rec.agent[m]] = True
    return out


def floor_image(inst: Instance) -> np.ndarray:
    """RGB image of the static floor, ``(H*CELL, W*CELL, 3)``, drawn by matplotlib."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    w, h = inst.width, inst.height
    dpi = 100
    fig = plt.figure(figsize=(w * CELL / dpi, h * CELL / dpi), dpi=dpi)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_xlim(-0.5, w - 0.5)
    ax.set_ylim(h - 0.5, -0.5)
    ax.axis("off")
    for x in range(w + 1):
        ax.axvline(x - 0.5, color="0.85", linewidth=0.6)
    for y in range(h + 1):
        ax.axhline(y - 0.5, color="0.85", linewidth=0.6)
    for x, y in inst.blocked:
        ax.add_patch(Rectangle((x - 0.5, y - 0.5), 1, 1, color="black"))
    for s in inst.stations:
        x, y = s.cell
        ax.add_patch(Rectangle((x - 0.42, y - 0.42), 0.84, 0.84, color=f"C{s.type}"))
        ax.text(x, y, str(s.id), ha="center", va="center", fontsize=8, color="white")
    for i, (x, y) in enumerate(inst.resupply):
        ax.text(
            x, y, f"R{i}", ha="center", va="center", fontsize=8, color="green", fontweight="bold"
        )
    fig.canvas.draw()
    img = np.asarray(fig.canvas.buffer_rgba())[:, :, :3].copy()  # type: ignore[attr-defined]
    plt.close(fig)
    return img


def animate_episode(
    inst: Instance,
    res: EpisodeResult,
    path: Path | str,
    every: int = 1,
    kappa_star: int = 3,
    window: int = 5,
    fps: int = 8,
) -> int:
    """Write the GIF; returns the number of frames. ``every``: one frame per that many slots
    (raised automatically to keep at most MAX_FRAMES frames)."""
    from PIL import Image, ImageDraw

    if res.positions is None:
        raise InputError("the episode was run without record_events", field="animate")
    pos = res.positions
    slots, k_n = pos.shape
    w, h = inst.width, inst.height
    every = max(every, -(-slots // MAX_FRAMES))
    occ = np.zeros((slots, w * h), dtype=np.int32)
    np.add.at(occ, (np.repeat(np.arange(slots), k_n), pos.ravel()), 1)
    csum = np.cumsum(np.vstack([np.zeros((1, w * h), dtype=np.int64), occ]), axis=0)
    carry = carrying_matrix(inst, res, slots)
    bg = floor_image(inst)
    free = [inst.flat(c) for c in _free_cells(inst)]
    delivered = sorted(d for d in res.tasks.delivered if d >= 0)
    key = _legend(w * CELL)
    frames = []
    for t in frame_slots(slots, every):
        lo = max(0, t + 1 - window)
        heat = (csum[t + 1] - csum[lo]) / (t + 1 - lo)
        img = Image.new("RGB", (w * CELL, h * CELL + TOP + key.height), "white")
        img.paste(Image.fromarray(bg), (0, TOP))
        img.paste(key, (0, TOP + h * CELL))
        draw = ImageDraw.Draw(img, "RGBA")
        for c in free:
            if heat[c] > 0:
                a = int(200 * min(1.0, heat[c] / kappa_star))
                x, y = (c % w) * CELL, (c // w) * CELL + TOP
                draw.rectangle((x + 1, y + 1, x + CELL - 2, y + CELL - 2), fill=(240, 120, 20, a))
        seen: dict[int, int] = {}
        for k, c in enumerate(pos[t].tolist()):
            i = seen.get(c, 0)
            seen[c] = i + 1
            dx, dy = _FAN[i % len(_FAN)]
            cx = (c % w + 0.5 + dx) * CELL
            cy = (c // w + 0.5 + dy) * CELL + TOP
            r = CELL * 0.16
            fill = (25, 75, 230) if carry[t, k] else (255, 255, 255)
            draw.ellipse((cx - r, cy - r, cx + r, cy + r), fill=fill, outline=(10, 20, 90))
        for c, n in seen.items():
            if n >= kappa_star:
                x, y = (c % w) * CELL, (c // w) * CELL + TOP
                draw.rectangle((x, y, x + CELL - 1, y + CELL - 1), outline=(220, 0, 0), width=3)
        done = int(np.searchsorted(delivered, t, side="right"))
        draw.text((4, 4), f"slot {t}  delivered {done}/{inst.n_tasks}  K={k_n}", fill=(0, 0, 0))
        frames.append(img.convert("P", palette=Image.Palette.ADAPTIVE, colors=64))

    with atomic_path(path) as tmp:
        frames[0].save(
            str(tmp),
            format="GIF",
            save_all=True,
            append_images=frames[1:],
            duration=int(1000 / fps),
            loop=0,
            optimize=False,
        )
    return len(frames)


def _legend(width_px: int) -> Any:
    """The legend band (a PIL image) drawn once: a swatch and a label per LEGEND item."""
    from PIL import Image, ImageDraw

    lines = legend_lines(width_px)
    band = Image.new("RGB", (width_px, LINE * len(lines) + 6), "white")
    draw = ImageDraw.Draw(band)
    for row, items in enumerate(lines):
        x, y = 4, 3 + row * LINE
        for i in items:
            kind, colour, text = LEGEND[i]
            box = (x, y + 1, x + 10, y + 11)
            if kind == "dot":
                draw.ellipse(box, fill=colour, outline=(10, 20, 90))
            elif kind == "cell":
                draw.rectangle(box, fill=colour)
            elif kind == "frame":
                draw.rectangle(box, outline=colour, width=2)
            else:
                draw.text((x, y), "R", fill=colour)
            draw.text((x + 14, y), text, fill=(0, 0, 0))
            x += 18 + 6 * len(text) + 10
    return band


def _free_cells(inst: Instance) -> list[tuple[int, int]]:
    return [(x, y) for y in range(inst.height) for x in range(inst.width) if inst.is_free((x, y))]


_FAN = [
    (0.0, 0.0),
    (-0.22, -0.22),
    (0.22, 0.22),
    (-0.22, 0.22),
    (0.22, -0.22),
    (0.0, -0.3),
    (0.0, 0.3),
    (-0.3, 0.0),
    (0.3, 0.0),
]
