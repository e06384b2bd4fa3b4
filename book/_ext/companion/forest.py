"""The forest plot (directive ``forest-plot``) that leads the comparison page: every comparative
claim's effect and interval in units of its δ, coloured by verdict (:func:`forest_figure`, a pure
function of the rows), drawn at build time."""

from __future__ import annotations

import math
from pathlib import Path

from docutils import nodes
from docutils.parsers.rst import Directive

from .rows import _delta, _interval, _load_rows, _size, _thesis_delta

GENERATED = "_build/generated"  # under the source folder (git-ignored): figures drawn at build time

# Okabe & Ito's colour-blind-safe palette, one colour per verdict (thesislib.stats.VERDICTS)
VERDICT_COLOURS = {
    "agrees": "#009E73",        # bluish green
    "smaller": "#56B4E9",       # sky blue
    "negligible": "#CC79A7",    # reddish purple
    "differs": "#D55E00",       # vermillion
    "inconclusive": "#7F7F7F",  # grey: no verdict either way
    "exploratory": "#E69F00",   # orange: a descriptive row
}
AXIS_CAP = 10.0  # the axis reaches at most ±10 δ; an interval end beyond it is drawn as an arrow


def _plot_scale(row) -> tuple[float, str]:
    """What a claim's numbers are divided by, and its name: δ, else Δ, else nothing."""
    if _delta(row):
        return _delta(row), "δ"
    if _thesis_delta(row):
        return _thesis_delta(row), "Δ"
    return 1.0, "unscaled"


def _plotted(row):
    """The comparison a claim's line shows: the one its verdict comes from (the full run's where one
    was committed, as in the table), else this build's."""
    return row.get("primary_full") or row.get("primary")


def _forest_layout(rows):
    """The plotted rows grouped by chapter in first-seen order, as (y, chapter header or row)."""
    groups: dict[str, list] = {}
    for row in rows:
        if _plotted(row) is not None:
            groups.setdefault(row.get("chapter") or "", []).append(row)
    layout, y = [], 0
    for chapter, members in groups.items():
        if chapter:
            layout.append((y, chapter))
            y += 1
        for row in members:
            layout.append((y, row))
            y += 1
    return layout


def _axis_span(layout) -> float:
    """Half the x range: the largest finite |value| in units of each claim's scale, within [2, cap]."""
    values = [2.0]
    for _, row in layout:
        if isinstance(row, str):
            continue
        c, (scale, _) = _plotted(row), _plot_scale(row)
        thesis = _thesis_delta(row)
        values += [abs(v) / scale for v in (c.effect, c.low, c.high, thesis) if v is not None and math.isfinite(v)]
    return min(max(values) * 1.1, AXIS_CAP)


def _plot_claim(ax, text_ax, y, row, span):
    """One claim's line: the interval (an arrow where it leaves the axis), the effect, Δ, the text."""
    c = _plotted(row)
    scale, scale_name = _plot_scale(row)
    colour = VERDICT_COLOURS.get(c.verdict, "#000000")
    key = row.get("key", "")
    clip = lambda v: max(-span, min(span, v / scale))
    low, high = clip(c.low), clip(c.high)
    ax.plot([low, high], [y, y], color=colour, lw=2.6, solid_capstyle="butt", gid=f"interval:{key}", zorder=3)
    for end, value, marker in ((low, c.low, "<"), (high, c.high, ">")):
        if abs(value / scale) > span:  # unbounded or beyond the axis
            ax.plot([end], [y], marker=marker, color=colour, ms=9, clip_on=False, gid=f"arrow:{key}", zorder=4)
    ax.plot([clip(c.effect)], [y], "o", color=colour, ms=7, mec="black", mew=0.6, gid=f"effect:{key}", zorder=5)
    thesis = _thesis_delta(row)
    if thesis is not None:
        ax.plot([clip(thesis)], [y], "D", mfc="none", mec="black", mew=1.4, ms=7, clip_on=False,
                gid=f"thesis:{key}", zorder=6)
    from thesislib.claims import verdict_words

    sizes = [f"δ {_size(_delta(row))}", *([f"Δ {_size(thesis)}"] if thesis is not None else []),
             *([f"plotted ÷ {scale_name}"] if scale_name != "δ" else [])]
    text_ax.text(0.0, y, f"{verdict_words(c, short=True)}\n{_interval(c, row.get('unit'))}; {', '.join(sizes)}",
                 va="center", ha="left",
                 fontsize=8.5, linespacing=1.3, gid=f"verdict:{key}")


def _legend_handles(exploratory: bool):
    """The five verdicts (and exploratory, when a line is), the thesis's Δ and the band ±δ."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles = [Line2D([], [], color=colour, lw=2.6, marker="o", mec="black", mew=0.6, label=verdict)
               for verdict, colour in VERDICT_COLOURS.items() if verdict != "exploratory" or exploratory]
    handles.append(Line2D([], [], ls="none", marker="D", mfc="none", mec="black", mew=1.4, label="the thesis's Δ"))
    handles.append(Patch(color="black", alpha=0.1, label="±δ: no effect of practical size"))
    return handles


def forest_figure(rows):
    """A forest plot of the rows that have a ``primary`` comparison (a matplotlib ``Figure``, drawn
    without pyplot), or ``None`` when there is none. One line per claim, grouped by chapter: our
    effect (dot) and its interval (bar; an end that is unbounded or beyond ±10 δ is an arrow at the
    axis edge), the thesis's Δ (open diamond) where given, the band ±δ shaded; every claim on its
    own scale, divided by its δ (so ±δ is ±1 everywhere); coloured by verdict, which is also written
    beside each line with the effect and interval in the claim's unit. Each plotted artist has a
    ``gid`` (``interval:<key>``, ``effect:<key>``, ``thesis:<key>``, ``arrow:<key>``,
    ``verdict:<key>``, ``delta-band``) so that a test can find it."""
    import matplotlib as mpl
    from matplotlib.figure import Figure

    from thesislib import style

    layout = _forest_layout(rows)
    claims = [(y, r) for y, r in layout if not isinstance(r, str)]
    if not claims:
        return None
    span = _axis_span(layout)
    with mpl.rc_context():
        style.use()
        fig = Figure(figsize=(9, 2.0 + 0.5 * len(claims) + 0.3 * (len(layout) - len(claims))),
                     layout="constrained", facecolor="white")
        ax, text_ax = fig.subplots(1, 2, sharey=True, gridspec_kw={"width_ratios": [3, 2], "wspace": 0.01})
        ax.axvspan(-1, 1, color="black", alpha=0.1, lw=0, gid="delta-band", zorder=1)
        ax.axvline(0, color="black", lw=0.8, zorder=2)
        for y, row in claims:
            _plot_claim(ax, text_ax, y, row, span)
        ax.set_yticks([y for y, _ in layout])
        labels = ax.set_yticklabels([r if isinstance(r, str) else f"{r.get('short') or r.get('key', '')} "
                                     f"({r.get('unit') or 'no unit'})"
                                     f"\n{r.get('where', '')}" for _, r in layout], fontsize=8.5)
        for (_, r), label in zip(layout, labels):
            if isinstance(r, str):
                label.set_fontweight("bold")
                label.set_fontsize(10)
        ax.tick_params(axis="y", length=0)
        ax.set_ylim(len(layout) - 0.5, -0.5)
        ax.set_xlim(-1.04 * span, 1.04 * span)
        ax.grid(axis="y", visible=False)
        ax.set_xlabel("effect ÷ δ: each claim on its own scale, its effect, interval and Δ\n"
                      "divided by its smallest effect that matters δ (so ±δ is ±1);\n"
                      "positive: the direction the thesis claims")
        text_ax.axis("off")
        text_ax.set_title("verdict; effect [interval] in the claim's unit", fontsize=9, loc="left")
        exploratory = any(r["primary"].verdict == "exploratory" for _, r in claims)
        fig.legend(handles=_legend_handles(exploratory), loc="outside lower center", ncol=4, fontsize=8.5)
    return fig


def forest_alt_text(rows) -> str:
    """The forest plot in words: each claim's verdict, grouped by chapter."""
    from thesislib.claims import verdict_words

    parts = []
    for _, row in _forest_layout(rows):
        if isinstance(row, str):
            parts.append(f"{row}:")
        else:
            c = _plotted(row)
            parts.append(f"{row.get('key', '')} {verdict_words(c)} ({_interval(c, row.get('unit'))});")
    return "Forest plot of the comparative claims, effects in units of each claim's δ. " + " ".join(parts)


def _write_png(fig, path: Path) -> None:
    """Save ``fig`` to ``path`` atomically (:func:`thesislib.results.atomic_write_bytes`)."""
    import io

    from thesislib.results import atomic_write_bytes

    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=150, facecolor="white", bbox_inches="tight", pad_inches=0.1)
    atomic_write_bytes(path, buffer.getvalue())


class ForestPlot(Directive):
    """The forest plot of every comparative claim (:func:`forest_figure`), drawn at build time into
    ``_build/generated/`` of the source folder, from where Sphinx copies it into the build."""

    has_content = False
    option_spec = {"name": lambda text: text.strip()}

    def run(self):
        env = self.state.document.settings.env
        rows, profile, _, _ = _load_rows(env)
        fig = forest_figure(rows)
        if fig is None:
            return [nodes.paragraph(text=f"No comparative claim has results in this build (the {profile} "
                                         "profile), so there is no forest plot yet.")]
        name = "forest-plot.png"
        _write_png(fig, Path(env.srcdir) / GENERATED / name)
        figure = nodes.figure()
        figure += nodes.image(uri=f"/{GENERATED}/{name}", alt=forest_alt_text(rows))
        figure += nodes.caption(text=(
            f"Every comparative claim at the {profile} profile of this build: our effect (dot) and its "
            "95 % interval (bar; an arrow where it is unbounded or leaves the axis) in units of the "
            "claim's smallest effect that matters δ (shaded: ±δ), the thesis's own effect Δ (open "
            "diamond) where it states one, coloured by verdict; the verdict and the numbers in the "
            "claim's unit are written beside each line."))
        label = self.options.get("name", "fig-forest-plot")
        figure["names"].append(label)
        self.state.document.note_explicit_target(figure)
        return [figure]
