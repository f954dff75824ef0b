"""Point labels that never overlap (a greedy adjustText-style placement), and the check the tests run on every
figure: no two visible texts of a figure share pixels."""
from __future__ import annotations

from typing import Sequence

from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.text import Text

# offsets (points) tried around a point, nearest first; each with the alignment that keeps the text off the marker
_DIRECTIONS = ((1, 1, "left", "bottom"), (1, -1, "left", "top"), (-1, 1, "right", "bottom"),
               (-1, -1, "right", "top"), (0, 1, "center", "bottom"), (0, -1, "center", "top"))
_RINGS = (4, 10, 18, 28, 40, 54)


def place_labels(ax: Axes, points: Sequence[tuple[float, float]], texts: Sequence[str], fontsize: float = 7) -> None:
    """Annotate each point with its text at the nearest offset whose box overlaps no text placed so far, no other
    text of the figure and stays inside the axes; a label that fits nowhere goes to the last offset tried, with a
    leader line. Call it after the figure's layout (tight_layout) and axis limits are final."""
    fig = ax.figure
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    frame = ax.get_window_extent(renderer)
    taken = [t.get_window_extent(renderer) for t in visible_texts(fig)]
    for (x, y), text in zip(points, texts):
        for ring in _RINGS:
            for sx, sy, ha, va in _DIRECTIONS:
                ann = ax.annotate(text, (x, y), xytext=(sx * ring, sy * ring), textcoords="offset points",
                                  fontsize=fontsize, ha=ha, va=va)
                box = ann.get_window_extent(renderer)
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
                              fontsize=fontsize, arrowprops={"arrowstyle": "-", "lw": 0.5, "color": "0.4"})
            taken.append(ann.get_window_extent(renderer))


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
    boxes = [(t.get_text(), t.get_window_extent(renderer)) for t in texts]
    out = [(a, b) for i, (a, ba) in enumerate(boxes) for b, bb in boxes[i + 1:] if _overlap(ba, bb)]
    for ax in fig.axes:
        for image in ax.get_images():
            area = image.get_window_extent(renderer)
            out += [(t.get_text(), f"image of {ax.get_title()!r}") for t, (_, box) in zip(texts, boxes)
                    if t.axes is not ax and _overlap(box, area)]
    return out


def _overlap(a, b) -> bool:
    return min(a.x1, b.x1) - max(a.x0, b.x0) > 1 and min(a.y1, b.y1) - max(a.y0, b.y0) > 1
