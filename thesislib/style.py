"""The one plotting style of the book: opaque backgrounds, readable sizes, one palette."""

from __future__ import annotations

PALETTE = {
    "gt": "#1b7837",       # ground truth
    "pred": "#2166ac",     # prediction
    "error": "#b2182b",    # a mistake
    "muted": "#878787",
    "thesis": "#762a83",   # the thesis's own numbers
    "ours": "#e08214",     # our reproduction
    "no_action": "#000000",  # doing nothing first (notebook 09's direct lift)
}
CYCLE = ["#2166ac", "#e08214", "#1b7837", "#b2182b", "#762a83", "#35978f", "#878787"]


def use() -> None:
    """Apply the book's style to matplotlib (call once at the top of a notebook)."""
    import matplotlib as mpl  # here, so that the tables' helpers load without matplotlib

    mpl.rcParams.update(
        {
            "figure.figsize": (6.4, 4.0),
            "figure.dpi": 110,
            "savefig.dpi": 150,
            "figure.facecolor": "white",
            "axes.facecolor": "white",
            "savefig.facecolor": "white",
            "savefig.transparent": False,
            "axes.grid": True,
            "grid.alpha": 0.3,
            "axes.spines.top": False,
            "axes.spines.right": False,
            "axes.prop_cycle": mpl.cycler(color=CYCLE),
            "font.size": 10,
            "axes.titlesize": 11,
            "legend.frameon": False,
        }
    )


def markdown_table(header, rows) -> str:
    """A Markdown table (for ``IPython.display.Markdown``) from a header and rows of cells."""
    lines = ["| " + " | ".join(map(str, header)) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(map(str, row)) + " |" for row in rows]
    return "\n".join(lines)


def span(values, digits: int = 3) -> str:
    """The range of per-run values for a table: ``"0.412–0.455"``, one value alone, ``"—"`` when a
    run's value is undefined (``None``)."""
    values = list(values)
    if not values or any(v is None for v in values):
        return "—"
    low, high = min(values), max(values)
    return f"{low:.{digits}f}" if len(values) == 1 else f"{low:.{digits}f}–{high:.{digits}f}"


def show(markdown: str) -> None:
    """Display ``markdown`` (a table of :func:`markdown_table`, a paragraph) as a notebook's output."""
    from IPython.display import Markdown, display

    display(Markdown(markdown))
