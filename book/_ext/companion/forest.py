"""The forest plot (directive ``forest-plot``) that leads the comparison page: every comparative
claim's effect and interval in units of its δ, coloured by verdict, this build's reading and the
committed full run's each with its own marker (:func:`forest_figure`, a pure function of the rows),
drawn at build time; its caption names the profiles it plots (:func:`forest_caption`)."""

from __future__ import annotations

import math
from pathlib import Path

from docutils import nodes
from docutils.parsers.rst import Directive

from .rows import (FULL, FULL_LABEL, _build_label, _build_role, _decisive, _delta, _interval, _load_rows, _readings,
                   _role, _size, _thesis_delta)

GENERATED = "_build/generated"  # under the source folder (git-ignored): figures drawn at build time

# Okabe & Ito's colour-blind-safe palette, one colour per verdict (thesislib.stats.VERDICTS); the
# page's coloured verdict words take the same colours (book/_static/companion.css)
VERDICT_COLOURS = {
    "agrees": "#009E73",        # bluish green
    "smaller": "#56B4E9",       # sky blue
    "negligible": "#CC79A7",    # reddish purple
    "differs": "#D55E00",       # vermillion
    "inconclusive": "#7F7F7F",  # grey: no verdict either way
    "exploratory": "#E69F00",   # orange: a descriptive row
}
AXIS_CAP = 10.0  # the axis reaches at most ±10 δ; an interval end beyond it is drawn as an arrow
# Each reading's marker, so that the two read apart without colour: a circle for this build's
# (development, at book), a square for the committed full run's (confirmatory); the thesis's Δ
# keeps its open diamond
MARKERS = {"build": "o", "full": "s"}
GID_SUFFIX = {"build": "", "full": "-full"}  # interval:<key> (this build's), interval-full:<key> (full's)
OFFSET = 0.2  # where a claim has both readings: this build's line above its centre, full's below


def _plot_scale(row) -> tuple[float, str]:
    """What a claim's numbers are divided by, and its name: δ, else Δ, else nothing."""
    if _delta(row):
        return _delta(row), "δ"
    if _thesis_delta(row):
        return _thesis_delta(row), "Δ"
    return 1.0, "unscaled"


def _plotted(row):
    """The comparison a claim's verdict comes from (the full run's where one was committed, as on
    the page), else this build's; ``None`` for a row without either."""
    return _decisive(row)


def _profiles_plotted(rows) -> tuple[bool, bool]:
    """Whether any row has this build's comparison, and whether any has the full run's."""
    return (any(r.get("primary") is not None for r in rows), any(r.get("primary_full") is not None for r in rows))


def _forest_layout(rows):
    """The plotted rows grouped by chapter in first-seen order, as (y, chapter header or row); a
    claim with both readings takes 1.5 lines."""
    groups: dict[str, list] = {}
    for row in rows:
        if _plotted(row) is not None:
            groups.setdefault(row.get("chapter") or "", []).append(row)
    layout, y = [], 0.0
    for chapter, members in groups.items():
        if chapter:
            layout.append((y, chapter))
            y += 1
        for row in members:
            both = len(_readings(row)) == 2
            y += 0.25 if both else 0
            layout.append((y, row))
            y += 1.25 if both else 1
    return layout


def _axis_span(layout) -> float:
    """Half the x range: the largest finite |value| in units of each claim's scale, within [2, cap]."""
    values = [2.0]
    for _, row in layout:
        if isinstance(row, str):
            continue
        scale, thesis = _plot_scale(row)[0], _thesis_delta(row)
        for _, _, c in _readings(row):
            values += [abs(v) / scale for v in (c.effect, c.low, c.high, thesis) if v is not None and math.isfinite(v)]
    return min(max(values) * 1.1, AXIS_CAP)


def _plot_reading(ax, y, key, which, c, scale, span):
    """One reading's interval (an arrow where it leaves the axis) and effect, in its verdict's colour
    and its profile's marker, and each seed's paired difference as a short black tick on the line
    (where the comparison stored them)."""
    colour = VERDICT_COLOURS.get(c.verdict, "#000000")
    gid = GID_SUFFIX[which]
    clip = lambda v: max(-span, min(span, v / scale))
    low, high = clip(c.low), clip(c.high)
    ax.plot([low, high], [y, y], color=colour, lw=2.6, solid_capstyle="butt", gid=f"interval{gid}:{key}", zorder=3)
    for end, value, marker in ((low, c.low, "<"), (high, c.high, ">")):
        if abs(value / scale) > span:  # unbounded or beyond the axis
            ax.plot([end], [y], marker=marker, color=colour, ms=9, clip_on=False, gid=f"arrow{gid}:{key}", zorder=4)
    ax.plot([clip(c.effect)], [y], MARKERS[which], color=colour, ms=7, mec="black", mew=0.6,
            gid=f"effect{gid}:{key}", zorder=5)
    seeds = getattr(c, "run_differences", None)
    if seeds:
        ax.plot([clip(d) for d in seeds], [y] * len(seeds), ls="none", marker="|", color="black", ms=6, mew=1.0,
                alpha=0.8, gid=f"seeds{gid}:{key}", zorder=4)


def _reading_role(which: str, profile: str | None) -> str:
    return _role(FULL) if which == "full" else _build_role(profile)


def _plot_claim(ax, text_ax, y, row, span, profile=None, labelled=False):
    """One claim: each reading's line (two, offset, where both exist), Δ, and the text beside them;
    ``labelled``: each reading's line of text names its role (the figure plots both profiles)."""
    from thesislib.claims import verdict_words

    scale, scale_name = _plot_scale(row)
    key, unit = row.get("key", ""), row.get("unit")
    readings = _readings(row, profile)
    offsets = (-OFFSET, OFFSET) if len(readings) == 2 else (0.0,)
    for (which, _, c), dy in zip(readings, offsets):
        _plot_reading(ax, y + dy, key, which, c, scale, span)
    thesis = _thesis_delta(row)
    if thesis is not None:
        ax.plot([max(-span, min(span, thesis / scale))], [y], "D", mfc="none", mec="black", mew=1.4, ms=7,
                clip_on=False, gid=f"thesis:{key}", zorder=6)
    sizes = [f"δ {_size(_delta(row))}", *([f"Δ {_size(thesis)}"] if thesis is not None else []),
             *([f"plotted ÷ {scale_name}"] if scale_name != "δ" else [])]
    if labelled or len(readings) == 2:
        text = "\n".join(f"{_reading_role(which, profile)}: {verdict_words(c, short=True)}, {_interval(c, unit)}"
                         for which, _, c in readings) + f"\n{', '.join(sizes)}"
    else:
        c = readings[0][2]
        text = f"{verdict_words(c, short=True)}\n{_interval(c, unit)}; {', '.join(sizes)}"
    text_ax.text(0.0, y, text, va="center", ha="left", fontsize=8.5, linespacing=1.3, gid=f"verdict:{key}")


def _legend_handles(exploratory: bool, shapes: list[tuple[str, str]] = ()):
    """The five verdicts (and exploratory, when a line is), each reading's marker (``shapes``: its
    marker and label, where the figure plots both profiles), the thesis's Δ and the band ±δ."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles = [Line2D([], [], color=colour, lw=2.6, marker="o", mec="black", mew=0.6, label=verdict)
               for verdict, colour in VERDICT_COLOURS.items() if verdict != "exploratory" or exploratory]
    handles += [Line2D([], [], ls="none", marker=marker, mfc="white", mec="black", mew=1.0, ms=7, label=label)
                for marker, label in shapes]
    handles.append(Line2D([], [], ls="none", marker="D", mfc="none", mec="black", mew=1.4, label="the thesis's Δ"))
    handles.append(Patch(color="black", alpha=0.1, label="±δ: no effect of practical size"))
    return handles


def forest_figure(rows, profile: str | None = None):
    """A forest plot of the rows that have a primary comparison, this build's (``primary``, at
    ``profile``) or the committed full run's (``primary_full``), as a matplotlib ``Figure`` drawn
    without pyplot; ``None`` when there is none. One line per reading, grouped by chapter: our effect
    (marker: a circle for this build's reading, a square for the full run's; both, offset, where a
    claim has both) and its interval (bar; an end that is unbounded or beyond ±10 δ is an arrow at
    the axis edge), the thesis's Δ (open diamond) where given, the band ±δ shaded; every claim on
    its own scale, divided by its δ (so ±δ is ±1 everywhere); coloured by verdict, which is also
    written beside each line with the effect and interval in the claim's unit (each reading named
    by its role where the figure plots both profiles). Each plotted artist has a ``gid``
    (``interval:<key>``, ``effect:<key>``, ``arrow:<key>`` for this build's reading,
    ``interval-full:<key>``, ``effect-full:<key>``, ``arrow-full:<key>`` for the full run's,
    ``seeds:<key>`` and ``seeds-full:<key>`` for each seed's paired difference (a tick on the line),
    ``thesis:<key>``, ``verdict:<key>``, ``delta-band``) so that a test can find it."""
    import matplotlib as mpl
    from matplotlib.figure import Figure

    from thesislib import style

    layout = _forest_layout(rows)
    claims = [(y, r) for y, r in layout if not isinstance(r, str)]
    if not claims:
        return None
    span = _axis_span(layout)
    has_build, has_full = _profiles_plotted([r for _, r in claims])
    labelled = has_build and has_full
    bottom = max(y + (0.5 + OFFSET if not isinstance(r, str) and len(_readings(r)) == 2 else 0.5) for y, r in layout)
    with mpl.rc_context():
        style.use()
        fig = Figure(figsize=(9, 2.2 + 0.5 * bottom), layout="constrained", facecolor="white")
        ax, text_ax = fig.subplots(1, 2, sharey=True, gridspec_kw={"width_ratios": [3, 2], "wspace": 0.01})
        ax.axvspan(-1, 1, color="black", alpha=0.1, lw=0, gid="delta-band", zorder=1)
        ax.axvline(0, color="black", lw=0.8, zorder=2)
        for y, row in claims:
            _plot_claim(ax, text_ax, y, row, span, profile, labelled)
        ax.set_yticks([y for y, _ in layout])
        labels = ax.set_yticklabels([r if isinstance(r, str) else f"{r.get('short') or r.get('key', '')} "
                                     f"({r.get('unit') or 'no unit'})"
                                     f"\n{r.get('where', '')}" for _, r in layout], fontsize=8.5)
        for (_, r), label in zip(layout, labels):
            if isinstance(r, str):
                label.set_fontweight("bold")
                label.set_fontsize(10)
        ax.tick_params(axis="y", length=0)
        ax.set_ylim(bottom, -0.5)
        ax.set_xlim(-1.04 * span, 1.04 * span)
        ax.grid(axis="y", visible=False)
        ax.set_xlabel("effect ÷ δ: each claim on its own scale, its effect, interval and Δ\n"
                      "divided by its smallest effect that matters δ (so ±δ is ±1);\n"
                      "positive: the direction the thesis claims")
        text_ax.axis("off")
        text_ax.set_title("verdict; effect [interval] in the claim's unit", fontsize=9, loc="left")
        exploratory = any(c.verdict == "exploratory" for _, r in claims for _, _, c in _readings(r))
        shapes = [(MARKERS["build"], f"{_build_label(profile)}, this build"),
                  (MARKERS["full"], f"{FULL_LABEL}, committed")] if labelled else []
        fig.legend(handles=_legend_handles(exploratory, shapes), loc="outside lower center", ncol=4, fontsize=8.5)
    return fig


def verdict_counts(rows) -> dict[str, int]:
    """How many plotted claims have each verdict, from the comparison that gives it (the full run's
    where there is one): a count of "wins" is the count of *agrees*, never of intervals with L > 0
    (a claim judged on its size alone, or with Δ, can have L > 0 and another verdict)."""
    counts: dict[str, int] = {}
    for _, row in _forest_layout(rows):
        if not isinstance(row, str):
            v = _plotted(row).verdict
            counts[v] = counts.get(v, 0) + 1
    order = list(VERDICT_COLOURS)
    return dict(sorted(counts.items(), key=lambda kv: order.index(kv[0]) if kv[0] in order else len(order)))


def _counts_text(rows) -> str:
    counts = verdict_counts(rows)
    full = _profiles_plotted([r for _, r in _forest_layout(rows) if not isinstance(r, str)])[1]
    return (f"Of the {sum(counts.values())} claims plotted, " + ", ".join(f"{n} {v}" for v, n in counts.items())
            + (" (each claim's verdict: the confirmatory run's where there is one)." if full else "."))


def forest_caption(rows, profile: str | None) -> str:
    """The figure's caption, naming the profiles it plots: this build's (with its role), the
    committed full run's (confirmatory), or both (each with its marker)."""
    has_build, has_full = _profiles_plotted([r for _, r in _forest_layout(rows) if not isinstance(r, str)])
    build = (f"the {profile} profile of this build ({_build_role(profile)})" if profile else "this build")
    full = "the full profile (confirmatory: the runs committed under results/full/)"
    if has_build and has_full:
        which = f"{build}, circles, and at {full}, squares, both drawn where a claim has both"
        marker = "marker"
    else:
        which, marker = (build if has_build else full), ("dot" if has_build else "square")
    return (f"Every comparative claim at {which}: our effect ({marker}) and its 95 % interval (bar; an arrow "
            "where it is unbounded or leaves the axis) in units of the claim's smallest effect that matters δ "
            "(shaded: ±δ), the thesis's own effect Δ (open diamond) where it states one, coloured by verdict; "
            "the verdict and the numbers in the claim's unit are written beside each line. "
            + ("Short black ticks on a line: each seed's paired difference. " if _has_seeds(rows) else "")
            + _counts_text(rows))


def _has_seeds(rows) -> bool:
    """Whether any plotted reading carries its seeds' differences."""
    return any(getattr(c, "run_differences", None) for _, r in _forest_layout(rows) if not isinstance(r, str)
               for _, _, c in _readings(r))


def forest_alt_text(rows, profile: str | None = None) -> str:
    """The forest plot in words: each claim's verdict (each reading's, named by its role, where a
    claim has two), grouped by chapter, and the count of each verdict."""
    from thesislib.claims import verdict_words

    parts = []
    for _, row in _forest_layout(rows):
        if isinstance(row, str):
            parts.append(f"{row}:")
            continue
        readings = _readings(row, profile)
        said = [f"{verdict_words(c)} ({_interval(c, row.get('unit'))})" if len(readings) == 1 else
                f"{_reading_role(which, profile)} {verdict_words(c)} ({_interval(c, row.get('unit'))})"
                for which, _, c in readings]
        parts.append(f"{row.get('key', '')} {', '.join(said)};")
    return ("Forest plot of the comparative claims, effects in units of each claim's δ. " + " ".join(parts) + " "
            + _counts_text(rows))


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
        fig = forest_figure(rows, profile)
        if fig is None:
            return [nodes.paragraph(text=f"No comparative claim has results in this build (the {profile} "
                                         "profile) or in a committed full run, so there is no forest plot yet.")]
        name = "forest-plot.png"
        _write_png(fig, Path(env.srcdir) / GENERATED / name)
        figure = nodes.figure()
        figure += nodes.image(uri=f"/{GENERATED}/{name}", alt=forest_alt_text(rows, profile))
        figure += nodes.caption(text=forest_caption(rows, profile))
        label = self.options.get("name", "fig-forest-plot")
        figure["names"].append(label)
        self.state.document.note_explicit_target(figure)
        return [figure]
