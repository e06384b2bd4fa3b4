"""Sphinx extension of the companion book.

- **A cache that never serves old results.** The notebooks' execution cache is keyed by the
  content of every file of ``thesislib`` and by the run profile: changing either selects a new
  cache folder (so every notebook re-executes) and a new config value (so Sphinx re-reads every
  page). Old cache folders are removed.
- **The thesis-vs-reproduction table** (directive ``thesis-comparison``), generated from the
  results files at build time, after every notebook has run: one row per claim, the cells' inline
  Markdown rendered, δ, Δ, the effect with its interval, the verdict and the claim's secondary
  comparisons in one compact column.
- **The forest plot** (directive ``forest-plot``) that leads that page: every comparative claim's
  effect and interval in units of its δ, coloured by verdict (:func:`forest_figure`, a pure
  function of the rows).
- **What scale would decide** (directive ``scale-to-decide``, option ``:chapter:`` or
  ``:notebooks:``): each comparative claim's runs per arm, half-width, δ and the runs per arm that
  would bring the half-width below δ/2.
- **The profile tables** of the notebooks (directive ``profile-table``), from ``thesislib.profiles``.
- **The API reference** (directive ``thesislib-api``): every module of ``thesislib``, by autodoc.
- **The run times** (directive ``run-times``): each notebook's ``elapsed_s`` in this build and in
  its committed full run, from the results files' provenance.
"""

from __future__ import annotations

import math
import re
import shutil
from pathlib import Path

from docutils import nodes
from docutils.parsers.rst import Directive
from sphinx.errors import ExtensionError

COMPARISON_DOC = "book/thesis_vs_reproduction"
REPRODUCE_DOC = "book/reproduce"  # its run-time table reads the results files too
CHAPTER_DOCS = ("book/chapter3", "book/chapter4")  # their scale-to-decide tables read them too
RESULTS_DOCS = (REPRODUCE_DOC, *CHAPTER_DOCS, COMPARISON_DOC)
GENERATED = "_build/generated"  # under the source folder (git-ignored): figures drawn at build time


def code_hash(root: Path, profile: str) -> str:
    """The execution cache's key: every file of ``thesislib`` and the profile."""
    from thesislib.codehash import tree_hash

    return tree_hash(root, f"profile={profile}")


def _profile() -> str:
    from thesislib.profiles import default_profile

    return default_profile()


def on_config_inited(app, config):
    root = Path(app.srcdir)
    key = code_hash(root, _profile())
    config.companion_code_hash = key
    base = Path(config.nb_execution_cache_path or Path(app.outdir).parent / ".jupyter_cache")
    if base.name.startswith("thesislib-"):
        base = base.parent
    if base.is_dir():
        for old in base.glob("thesislib-*"):
            if old.name != f"thesislib-{key}":
                shutil.rmtree(old, ignore_errors=True)
    config.nb_execution_cache_path = str(base / f"thesislib-{key}")


def on_env_get_outdated(app, env, added, changed, removed):
    # The pages that read the results files, which the notebooks rewrite: always re-read them.
    return [doc for doc in RESULTS_DOCS if doc in env.found_docs]


def extra_documents(found, toc) -> list[str]:
    """The documents Sphinx found that the table of contents does not list (each would be read,
    and a notebook among them executed, a second time)."""
    return sorted(set(found) - set(toc))


def on_env_before_read_docs(app, env, docnames):
    # The book reads exactly the documents of _toc.yml, whatever folders a test run, an editor or a
    # user left in the tree.
    site_map = getattr(app.config, "external_site_map", None)
    extra = extra_documents(env.found_docs, site_map) if site_map is not None else []
    if extra:
        raise ExtensionError(f"documents outside _toc.yml would be read: {', '.join(extra)}; add their folder "
                             "to exclude_patterns in _config.yml")
    # Read those pages last, once every notebook of this build has written its results.
    for doc in RESULTS_DOCS:
        if doc in docnames:
            docnames.remove(doc)
            docnames.append(doc)


def _cell(value) -> nodes.entry:
    """A table cell from a string (one paragraph of plain text) or from a list of nodes."""
    if isinstance(value, str):
        return nodes.entry("", nodes.paragraph(text=value))
    return nodes.entry("", *value)


def _table(header, rows, widths, given: bool = False):
    """A docutils table; each cell a string or a list of body nodes. ``given``: the HTML writer
    honours the relative ``widths`` (else the browser sizes the columns)."""
    table = nodes.table(classes=["colwidths-given"] if given else [])
    group = nodes.tgroup(cols=len(header))
    table += group
    for w in widths:
        group += nodes.colspec(colwidth=w)
    head = nodes.thead()
    group += head
    row = nodes.row()
    for cell in header:
        row += _cell(cell)
    head += row
    body = nodes.tbody()
    group += body
    for values in rows:
        row = nodes.row()
        for cell in values:
            row += _cell(cell)
        body += row
    return table


# --------------------------------------------------------------------------- rows and numbers

def _load_rows(env, kind: str | None = None):
    """This build's rows of :func:`thesislib.claims.comparison_rows` (of ``kind``, or all), with the
    profile and the two sets of results files they came from."""
    from thesislib.claims import comparison_rows
    from thesislib.results import build_results, load_results

    root = Path(env.srcdir)
    profile = _profile()
    full = load_results(root / "results", "full")
    _, current = build_results(root / "results", profile)  # at full: its own, unpublished runs
    return comparison_rows(current, full, kind), profile, current, full


def _num(x) -> str:
    """A signed number of three significant digits; an unbounded end as −∞ or +∞."""
    if x is None:
        return "—"
    if math.isinf(x):
        return "+∞" if x > 0 else "−∞"
    return f"{x:+.3g}".replace("-", "−")


def _size(x) -> str:
    """An unsigned size (δ, Δ, a half-width) of three significant digits."""
    return "—" if x is None else ("∞" if math.isinf(x) else f"{x:.3g}")


def _runs(c) -> str:
    """Runs per arm of a comparison: ``5``, or ``5 and 3`` for unpaired arms."""
    return str(c.n) if isinstance(c.n, int) else f"{c.n[0]} and {c.n[1]}"


def _fewest_runs(c) -> int:
    return c.n if isinstance(c.n, int) else min(c.n)


def _with_unit(text: str, unit: str | None) -> str:
    return f"{text} {unit}" if unit else text


def _interval(c, unit: str | None = None) -> str:
    """``effect [low, high] unit`` of a comparison."""
    return _with_unit(f"{_num(c.effect)} [{_num(c.low)}, {_num(c.high)}]", unit)


def _delta(row) -> float | None:
    """The row's δ (smallest effect that matters), else its primary comparison's."""
    if row.get("smallest_effect") is not None:
        return row["smallest_effect"]
    c = row.get("primary") or row.get("primary_full")
    return None if c is None else c.smallest_effect


def _thesis_delta(row) -> float | None:
    """The row's Δ (the thesis's own effect), else its primary comparison's."""
    if row.get("thesis_effect") is not None:
        return row["thesis_effect"]
    c = row.get("primary") or row.get("primary_full")
    return None if c is None else c.thesis_effect


def _is_comparative(row) -> bool:
    """A row of a comparison of two arms: it has a primary comparison (here or at full) or a δ."""
    return any(row.get(k) is not None for k in ("primary", "primary_full", "smallest_effect"))


_INLINE = re.compile(r"`([^`]+)`|\*\*(.+?)\*\*")


def inline_nodes(text: str) -> list[nodes.Node]:
    """The inline Markdown of a cell as docutils nodes: ```code``` as literals, ``**bold**`` as
    strong; everything else as plain text."""
    out, at = [], 0
    for m in _INLINE.finditer(text or ""):
        if m.start() > at:
            out.append(nodes.Text(text[at:m.start()]))
        out.append(nodes.literal(m.group(1), m.group(1)) if m.group(1) is not None
                   else nodes.strong(m.group(2), m.group(2)))
        at = m.end()
    if at < len(text or ""):
        out.append(nodes.Text(text[at:]))
    return out


def _para(text: str, classes=()) -> nodes.paragraph:
    return nodes.paragraph("", "", *inline_nodes(text), classes=list(classes))


def _has_full(row) -> bool:
    """Whether a row has full-profile results."""
    return row.get("primary_full") is not None or row.get("ours_full") not in (None, "", "—")


# --------------------------------------------------------------------------- the comparison table

def _claim_cell(row) -> list[nodes.Node]:
    """The claim, then where in the thesis and which notebook, in small type."""
    where = " · ".join(x for x in (row.get("where"), row.get("notebook")) if x)
    return [_para(row.get("claim", "")), *([_para(where, ["companion-where"])] if where else [])]


def _effect_line(label: str, c, unit: str | None, with_verdict: bool) -> nodes.paragraph:
    """``effect [low, high] unit, n runs per arm, 95 % interval`` (and the verdict)."""
    return _para(f"{label}{_interval(c, unit)}, {_runs(c)} runs per arm, {100 * c.confidence:.3g} % interval"
                 + (f": {c.verdict}" if with_verdict else ""), ["companion-effect"])


def _secondary_list(secondary: dict, unit: str | None) -> list[nodes.Node]:
    """``secondary (Bonferroni, m = …)`` and one item per comparison: name: effect [interval] verdict."""
    if not secondary:
        return []
    items = nodes.bullet_list(classes=["companion-secondary"])
    for name, c in secondary.items():
        items += nodes.list_item("", _para(f"{name}: {_interval(c, unit)} at {100 * c.confidence:.3g} %, {c.verdict}"))
    return [_para(f"secondary (one family, Bonferroni: m = {len(secondary)}, each at 1 − 0.05/m):",
                  ["companion-secondary"]), items]


def _verdict_cell(row) -> list[nodes.Node]:
    """The verdict in bold; for a comparative claim also the effect with its interval (this build
    and full), δ and Δ with their reasons, and the secondary comparisons."""
    cell = [nodes.paragraph("", "", nodes.strong("", "", *inline_nodes(row.get("verdict", ""))))]
    if not _is_comparative(row):
        return cell
    unit = row.get("unit")
    both = row.get("primary") is not None and row.get("primary_full") is not None  # then say whose verdict is whose
    if row.get("primary") is not None:
        cell.append(_effect_line("this build: " if both else "", row["primary"], unit, both))
    if row.get("primary_full") is not None:
        cell.append(_effect_line("full: ", row["primary_full"], unit, both))
    delta, thesis = _delta(row), _thesis_delta(row)
    reason = lambda key: f": {row[key]}" if row.get(key) else ""
    cell.append(_para(_with_unit(f"δ = {_size(delta)}", unit if delta is not None else None)
                      + reason("smallest_effect_reason"), ["companion-note"]))
    cell.append(_para((_with_unit(f"Δ = {_size(thesis)}", unit) if thesis is not None else "Δ: not stated")
                      + reason("thesis_effect_reason"), ["companion-note"]))
    return cell + _secondary_list(row.get("secondary") or {}, unit)


def comparison_table(rows, kind: str | None, profile: str) -> nodes.table:
    """The table of ``rows`` (:func:`thesislib.claims.comparison_rows`): claim (with where and the
    notebook), the thesis's figure, ours at this build's profile, ours at full (only when some row
    has full results) and the verdict with its numbers."""
    full = any(_has_full(r) for r in rows)
    header = ["Claim", "Thesis's figure", f"Ours ({profile} profile)", *(["Ours (full profile)"] if full else []),
              "Verdict" if kind != "design" else "Check"]
    widths = [28, 18, 22, 16, 26] if full else [30, 20, 24, 26]
    values = [[_claim_cell(r), [_para(r.get("thesis", ""))], [_para(r.get("ours", ""))],
               *([[_para(r.get("ours_full", ""))]] if full else []), _verdict_cell(r)] for r in rows]
    return _table(header, values, widths, given=True)


class ThesisComparison(Directive):
    """The rows of the chapters' claims (:func:`thesislib.claims.all_claims`) with this build's and the committed full results."""

    has_content = False
    option_spec = {"kind": lambda text: text.strip()}

    def run(self):
        from thesislib.claims import KINDS
        from thesislib.results import build_results

        kind = self.options.get("kind")
        if kind is not None and kind not in KINDS:
            raise self.error(f"kind must be one of {', '.join(KINDS)}; got {kind!r}")
        rows, profile, current, full = _load_rows(self.state.document.settings.env, kind)
        where = build_results(Path("results"), profile)[0].as_posix()
        note = nodes.paragraph(text=(f"Built at the {profile} profile from {len(current)} results file(s) under "
                                     f"{where}/ and {len(full)} under results/full/."))
        if not rows:
            return [note, nodes.paragraph(text="No claim of this kind.")]
        return [note, comparison_table(rows, kind, profile)]


# --------------------------------------------------------------------------- the forest plot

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
    sizes = [f"δ {_size(_delta(row))}", *([f"Δ {_size(thesis)}"] if thesis is not None else []),
             *([f"plotted ÷ {scale_name}"] if scale_name != "δ" else [])]
    text_ax.text(0.0, y, f"{c.verdict}\n{_interval(c, row.get('unit'))}; {', '.join(sizes)}", va="center", ha="left",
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
    parts = []
    for _, row in _forest_layout(rows):
        if isinstance(row, str):
            parts.append(f"{row}:")
        else:
            c = _plotted(row)
            parts.append(f"{row.get('key', '')} {c.verdict} ({_interval(c, row.get('unit'))});")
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


# --------------------------------------------------------------------------- what scale would decide

def _decide_cell(row, c) -> str:
    """Runs per arm at which the half-width would fall below δ/2, or why that cannot be said."""
    from thesislib.stats import runs_to_decide

    if _fewest_runs(c) < 2:
        return "cannot be said: one run"
    if not (math.isfinite(c.low) and math.isfinite(c.high)):
        return "cannot be said: unbounded"
    delta = _delta(row)
    if delta is None:
        return "cannot be said: no δ"
    runs = row.get("runs_to_decide")
    if runs is None:
        runs = runs_to_decide(c, delta)
    if runs is None:
        return "cannot be said"
    if runs >= 10_000:
        return "10 000 or more"
    return f"{runs} (this scale suffices)" if runs <= _fewest_runs(c) else str(runs)


def scale_rows(rows) -> list[list[str]]:
    """One line per row with a primary comparison, the one that gives its verdict (the committed
    full run's where there is one, marked "full"; else this build's): the claim, its runs per arm,
    the half-width of its interval, δ, and the runs per arm that would bring the half-width below δ/2
    (the row's ``runs_to_decide``, which is computed from that same comparison)."""
    out = []
    for row in rows:
        c = row.get("primary_full") or row.get("primary")
        if c is None:
            continue
        unit = row.get("unit")
        half = (c.high - c.low) / 2
        runs = _runs(c) + (" (full)" if row.get("primary_full") is not None else "")
        out.append([f"{row.get('key', '')} ({row.get('where', '')})", runs,
                    _with_unit(_size(half), unit) if math.isfinite(half) else "unbounded",
                    _with_unit(_size(_delta(row)), unit) if _delta(row) is not None else "—", _decide_cell(row, c)])
    return out


def _chapter_of(text: str) -> str:
    text = text.strip()
    return text if text.lower().startswith("chapter") else f"Chapter {text}"


class ScaleToDecide(Directive):
    """For each comparative claim of a chapter (``:chapter: 3``) or of some notebooks
    (``:notebooks: 06_vehicle_distances, 07_spherical_distances``): the runs per arm of this
    build, the half-width of the primary interval, δ and :func:`thesislib.stats.runs_to_decide`."""

    has_content = False
    option_spec = {"chapter": _chapter_of, "notebooks": lambda text: [n for n in re.split(r"[,\s]+", text) if n]}

    def run(self):
        chapter, notebooks = self.options.get("chapter"), self.options.get("notebooks")
        if (chapter is None) == (notebooks is None):
            raise self.error("give exactly one of :chapter: and :notebooks:")
        rows, profile, _, _ = _load_rows(self.state.document.settings.env)
        rows = [r for r in rows if (r.get("chapter") == chapter if chapter else r.get("notebook") in notebooks)]
        scope = chapter or ", ".join(notebooks)
        lines = scale_rows(rows)
        if not lines:
            return [nodes.paragraph(text=f"No comparative claim of {scope} has results in this build "
                                         f"(the {profile} profile).")]
        note = nodes.paragraph(text=(
            f"Each comparative claim of {scope}, from the comparison that gives its verdict (the committed "
            f"full run's, marked, where there is one; else this build's at the {profile} profile): the runs "
            "per arm, the half-width of its primary interval, δ, and the runs per arm at which the half-width would "
            "fall below δ/2 (where every outcome gets a verdict) if the spread seen here held and the interval narrowed as t/√n "
            "(thesislib.stats.runs_to_decide: the run part of the variance shrinks with the runs, the test items' part "
            "does not, so where the items' part alone keeps the half-width above δ/2 it says 10 000, and only more "
            "test items would decide)."))
        header = ["claim", "runs per arm", "half-width", "δ", "runs per arm to bring it below δ/2"]
        return [note, _table(header, lines, [34, 12, 16, 14, 24], given=True)]


class ProfileTable(Directive):
    """The profile values of one notebook's parameters, from its chapter object."""

    required_arguments = 1

    def run(self):
        from thesislib.profiles import PROFILES, chapters

        name = self.arguments[0]
        if name not in chapters():
            raise self.error(f"unknown notebook {name!r}; known: {', '.join(chapters())}")
        params = chapters()[name].params
        rows = [[key, p.help, *(str(p.default(profile)) for profile in PROFILES)] for key, p in params.items()]
        return [_table(["parameter", "meaning", *PROFILES], rows, [14, 40, 10, 10, 10])]


def _duration(seconds: float) -> str:
    seconds = round(seconds)
    return f"{seconds} s" if seconds < 60 else f"{seconds // 60} min {seconds % 60:02d} s"


def _run_cell(record) -> str:
    if record is None:
        return "not in this build"
    prov = record["provenance"]
    kernels = (prov.get("cpu") or {}).get("kernels")  # the instruction set of torch's CPU kernels, when recorded
    where = prov["device"] + (f", {kernels} kernels" if kernels and prov["device"] == "cpu" else "")
    return f"{_duration(prov['elapsed_s'])} ({where}, {prov['started'][:10]})"


class RunTimes(Directive):
    """Each notebook's wall-clock time in this build and in its committed full run, read from the
    results files' provenance (``elapsed_s``, the device, the date): no time is typed by hand."""

    has_content = False

    def run(self):
        from thesislib.profiles import chapters
        from thesislib.results import build_results, load_results

        root = Path(self.state.document.settings.env.srcdir)
        profile = _profile()
        folder, current = build_results(root / "results", profile)
        full = load_results(root / "results", "full")
        rows = [[name, _run_cell(current.get(name)),
                 _run_cell(full[name]) if name in full else "not committed"] for name in chapters()]
        total = sum(r["provenance"]["elapsed_s"] for n, r in current.items() if n in chapters())
        note = nodes.paragraph(text=(f"Wall-clock time of each notebook (kernel start excluded) in the build of this page, "
                                     f"at the {profile} profile: {_duration(total)} in all, from the results files under "
                                     f"{folder.relative_to(root).as_posix()}/; and in the committed full-profile runs under "
                                     "results/full/."))
        return [note, _table(["notebook", f"this build ({profile})", "committed full run"], rows, [20, 20, 20])]


class RunTime(Directive):
    """One notebook's run time, for its opening cell: in this build (its results file, written when
    it ran) and in the committed full run, read from their provenance."""

    required_arguments = 1

    def run(self):
        from thesislib.profiles import chapters
        from thesislib.results import build_results, load_results

        name = self.arguments[0]
        if name not in chapters():
            raise self.error(f"unknown notebook {name!r}; known: {', '.join(chapters())}")
        root = Path(self.state.document.settings.env.srcdir)
        profile = _profile()
        current = build_results(root / "results", profile)[1].get(name)
        full = load_results(root / "results", "full").get(name) if profile != "full" else None
        parts = [f"{_run_cell(current) if current else 'not run yet'} at the {profile} profile in this build"]
        if profile != "full":
            parts.append(f"{_run_cell(full)} at full (committed)" if full else "the full profile not committed")
        return [nodes.paragraph(text="Time to run: " + "; ".join(parts) + " (wall clock, from the results files).")]


class ThesislibApi(Directive):
    """Every module of ``thesislib``, found by walking the package, each as a section with its
    ``automodule`` documentation: a new module is on the page without editing it."""

    has_content = False

    def run(self):
        import pkgutil

        from docutils.statemachine import StringList
        from sphinx.util.nodes import nested_parse_with_titles

        import thesislib

        names = ["thesislib", *sorted(m.name for m in pkgutil.walk_packages(thesislib.__path__, "thesislib."))]
        lines = []
        for name in names:
            lines += [f"``{name}``", "-" * (len(name) + 4), "", f".. automodule:: {name}", "   :members:", ""]
        holder = nodes.section()
        holder.document = self.state.document
        nested_parse_with_titles(self.state, StringList(lines, source="thesislib-api"), holder)
        return holder.children


def setup(app):
    app.add_config_value("companion_code_hash", "", "env")
    app.connect("config-inited", on_config_inited, priority=900)
    app.connect("env-get-outdated", on_env_get_outdated)
    app.connect("env-before-read-docs", on_env_before_read_docs)
    app.add_directive("thesis-comparison", ThesisComparison)
    app.add_directive("forest-plot", ForestPlot)
    app.add_directive("scale-to-decide", ScaleToDecide)
    app.add_directive("profile-table", ProfileTable)
    app.add_directive("thesislib-api", ThesislibApi)
    app.add_directive("run-times", RunTimes)
    app.add_directive("run-time", RunTime)
    return {"version": "0.1", "parallel_read_safe": False, "parallel_write_safe": True}
