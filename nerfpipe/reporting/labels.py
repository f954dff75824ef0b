"""Point labels that never overlap (a greedy adjustText-style placement), and the checks the tests run on every
figure: no two visible texts of a figure share pixels, and no label covers a marker or an error bar."""
from __future__ import annotations

from typing import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.text import Annotation, Text
from matplotlib.transforms import Bbox

# offsets (points) tried around a point, nearest first; each with the alignment that keeps the text off the marker
_DIRECTIONS = ((1, 1, "left", "bottom"), (1, -1, "left", "top"), (-1, 1, "right", "bottom"),
               (-1, -1, "right", "top"), (0, 1, "center", "bottom"), (0, -1, "center", "top"))
_RINGS = (4, 10, 18, 28, 40, 54)
LEADER_RING = 18


def place_labels(ax: Axes, points: Sequence[tuple[float, float]], texts: Sequence[str], fontsize: float = 7) -> None:
    """Annotate each point with its text at the nearest offset whose box overlaps no text placed so far, no other
    text of the figure, no marker or error bar of the axes (:func:`data_boxes`) and stays inside the axes; a label
    that fits nowhere goes to the last offset tried, with a leader line. Call it after the figure's layout
    (tight_layout) and axis limits are final."""
    fig = ax.figure
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    frame = ax.get_window_extent(renderer)
    taken = [_text_box(t, renderer) for t in visible_texts(fig)] + data_boxes(ax)
    leader = {"arrowstyle": "-", "lw": 0.5, "color": "0.4"}
    for (x, y), text in zip(points, texts):
        for ring in _RINGS:
            for sx, sy, ha, va in _DIRECTIONS:
                # far from its marker, a label gets a leader line that says whose it is (not part of its box)
                ann = ax.annotate(text, (x, y), xytext=(sx * ring, sy * ring), textcoords="offset points",
                                  fontsize=fontsize, ha=ha, va=va, arrowprops=leader if ring >= LEADER_RING else None)
                box = _text_box(ann, renderer)
                inside = (box.x0 >= frame.x0 and box.x1 <= frame.x1 and box.y0 >= frame.y0 and box.y1 <= frame.y1)
                if inside and not any(box.overlaps(b) for b in taken):
                    taken.append(box)
                    break
                ann.remove()
            else:
                continue
            break
        else:   # crowded: the outermost ring, pointed at its marker
            ann = ax.annotate(text, (x, y), xytext=(_RINGS[-1], _RINGS[-1]), textcoords="offset points",
                              fontsize=fontsize, arrowprops=leader)
            taken.append(_text_box(ann, renderer))


def _text_box(text: Text, renderer) -> Bbox:
    """The box of a text's glyphs (an annotation's leader line left out: a line is not a text)."""
    if isinstance(text, Annotation):
        text.update_positions(renderer)           # where its offset puts it, as Annotation.get_window_extent does
    return Text.get_window_extent(text, renderer)


def data_boxes(ax: Axes) -> list[Bbox]:
    """Display-space boxes of what an axes draws for its data points: each marker (caps included) and each error
    bar, a pixel wider on every side. Lines without markers (a Pareto front, a diagonal) are not obstacles."""
    px_per_pt = ax.figure.dpi / 72
    boxes = []
    for line in ax.get_lines():
        if not line.get_visible() or line.get_marker() in (None, "None", "none", "", " "):
            continue
        radius = line.get_markersize() * px_per_pt / 2 + 1
        xy = ax.transData.transform(np.asarray(line.get_xydata(), float))
        boxes += [Bbox([[x - radius, y - radius], [x + radius, y + radius]]) for x, y in xy[np.isfinite(xy).all(1)]]
    for coll in ax.collections:
        if isinstance(coll, LineCollection) and coll.get_visible():
            for seg in coll.get_segments():
                p = ax.transData.transform(np.asarray(seg, float))
                if len(p) and np.isfinite(p).all():
                    boxes.append(Bbox([p.min(0) - 1, p.max(0) + 1]))
    return boxes


def texts_on_data(fig: Figure) -> list[str]:
    """The annotations (point labels) that cover a marker or an error bar of their axes."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    out = []
    for ax in fig.axes:
        obstacles = data_boxes(ax)
        out += [t.get_text() for t in ax.texts if t.get_visible() and t.get_text().strip()
                and any(_overlap(_text_box(t, renderer), b) for b in obstacles)]
    return out


def visible_texts(fig: Figure) -> list[Text]:
    """Every text a figure draws: its own (suptitle), and per shown axes the titles, annotations, legend, and,
    where the axis lines are on, the axis labels and the tick labels inside the view limits."""
    texts = list(fig.texts)
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        texts += [ax.title, ax._left_title, ax._right_title, *ax.texts]
        legend = ax.get_legend()
        if legend is not None:
            texts += [*legend.get_texts(), legend.get_title()]
        if ax.axison:
            texts += [ax.xaxis.label, ax.yaxis.label]
            for axis, (lo, hi) in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
                lo, hi = min(lo, hi), max(lo, hi)
                for ticks in (axis.get_major_ticks(), axis.get_minor_ticks()):
                    texts += [tick.label1 for tick in ticks if tick.label1.get_visible() and lo <= tick.get_loc() <= hi]
    return [t for t in texts if t.get_visible() and t.get_text().strip()]


def overlapping_texts(fig: Figure) -> list[tuple[str, str]]:
    """Pairs of visible texts whose boxes overlap (by more than a pixel, so touching is allowed), and texts that
    lie on another axes' image (``(text, "image of <that axes' title>")``)."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    texts = visible_texts(fig)
    boxes = [(t.get_text(), _text_box(t, renderer)) for t in texts]
    out = [(a, b) for i, (a, ba) in enumerate(boxes) for b, bb in boxes[i + 1:] if _overlap(ba, bb)]
    for ax in fig.axes:
        for image in ax.get_images():
            area = image.get_window_extent(renderer)
            out += [(t.get_text(), f"image of {ax.get_title()!r}") for t, (_, box) in zip(texts, boxes)
                    if t.axes is not ax and _overlap(box, area)]
    return out


def _overlap(a, b) -> bool:
    return min(a.x1, b.x1) - max(a.x0, b.x0) > 1 and min(a.y1, b.y1) - max(a.y0, b.y0) > 1
