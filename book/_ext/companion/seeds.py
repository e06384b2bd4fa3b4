"""A primary comparison's seeds in its claim's block (:mod:`companion.blocks`): each paired seed's
difference as a strip (the signed values in words, and a tiny inline SVG of dots on the δ axis whose
text alternative says the same), the runs that failed by the rule of
:func:`thesislib.stats.failed_runs` in words, and, from :data:`thesislib.stats.SEED_TEST_MIN_RUNS`
paired seeds on, the exact sign-flip p over seeds beside the interval
(:func:`sign_flip_text`), with a sentence where it and the interval disagree
(:func:`seeds_disagree_text`, from :func:`thesislib.stats.seeds_agree`)."""

from __future__ import annotations

import html
import math

from docutils import nodes

from .rows import _num, _with_unit
from .tables import inline_nodes

ARMS = {"expected_better": "the arm expected to be better", "expected_worse": "the other arm"}
STRIP_WIDTH, STRIP_HEIGHT = 160, 16  # px: the SVG strip, a line of text high


def _differences(c) -> tuple[float, ...] | None:
    return getattr(c, "run_differences", None)


def _p(p: float) -> str:
    return f"{p:.2g}"


def _side(c) -> str:
    """The one-sided alternative the page reports: the direction of the effect."""
    return "greater" if c.effect >= 0 else "less"


def _seed_test(c):
    """``(p, seeds)`` of the exact sign-flip test over the stored differences, in the effect's
    direction, where it is shown (paired, at least ``SEED_TEST_MIN_RUNS`` seeds); else ``None``."""
    from thesislib.stats import SEED_TEST_MIN_RUNS, sign_flip_p

    d = _differences(c)
    if d is None or not isinstance(c.n, int) or len(d) != c.n or len(d) < SEED_TEST_MIN_RUNS:
        return None
    return sign_flip_p(d, _side(c)), len(d)


def sign_flip_text(c) -> str | None:
    """``exact sign-flip test over the 6 seeds: one-sided p = 0.016`` (``in the opposite direction``
    where the effect is negative), shown beside the interval; ``None`` with fewer than
    ``SEED_TEST_MIN_RUNS`` paired seeds or none stored."""
    test = _seed_test(c)
    if test is None:
        return None
    p, seeds = test
    return (f"exact sign-flip test over the {seeds} seeds: one-sided p = {_p(p)}"
            + (", in the opposite direction" if _side(c) == "less" else ""))


def seeds_disagree_text(c) -> str | None:
    """Where the sign-flip test over seeds and the interval disagree on excluding 0
    (:func:`thesislib.stats.seeds_agree` is ``False``), the sentence that says so; else ``None``."""
    from thesislib.stats import seeds_agree

    test = _seed_test(c)
    if test is None or seeds_agree(c, _differences(c)) is not False:
        return None
    p, seeds = test
    if c.low > 0 or c.high < 0:
        return (f"The sign-flip test over the {seeds} seeds does not support this verdict: it does not exclude 0 "
                f"(one-sided p = {_p(p)}) where the interval does, so the interval leans on the seeds' spread being "
                "normal; read the verdict with each seed's difference.")
    return (f"The sign-flip test over the {seeds} seeds and the interval disagree: the test excludes 0 (one-sided "
            f"p = {_p(p)}) where the interval does not, as one outlying seed can widen it; read the verdict with "
            "each seed's difference.")


def seed_values_text(c, unit: str | None) -> str:
    """``+0.012, −0.003, +0.02 F1`` (one per seed, as the comparison scored it), or why there are none."""
    d = _differences(c)
    if d is None:
        return ("the runs are not paired by seed" if not isinstance(c.n, int) else
                "not recorded for this comparison (a results file written before they were stored, or a comparison "
                "that does not store them)")
    return _with_unit(", ".join(_num(x) for x in d), unit)


def failed_text(c) -> str | None:
    """The failed runs in words (``run 2 of the other arm failed: validation score is NaN; kept in the
    comparison and flagged``), ``"no run failed"``, or ``None`` where the comparison did not record
    them (the rule: :func:`thesislib.stats.failed_runs`)."""
    failed = getattr(c, "failed_runs", None)
    if failed is None:
        return None
    if not failed:
        return "no run failed"
    said = "; ".join(f"run {run} of {ARMS.get(arm, arm)} failed: {why}" for arm, run, why in failed)
    return f"{said} (kept in the comparison and flagged)"


def seed_strip(c, delta: float | None) -> nodes.raw | None:
    """A tiny inline SVG of each seed's difference as a dot on the δ axis (0 as a line, ±δ shaded),
    its ``<title>`` and ``aria-label`` the values in words; ``None`` without stored differences."""
    d = _differences(c)
    if not d:
        return None
    reach = max([abs(x) for x in d] + ([delta] if delta else []))
    span = 1.15 * reach if reach > 0 else 1.0
    middle, half = STRIP_WIDTH / 2, STRIP_WIDTH / 2 - 4
    x = lambda v: middle + half * max(-1.0, min(1.0, v / span))
    label = html.escape(f"each seed's difference: {', '.join(_num(v) for v in d)}"
                        + ("; 0 and ±δ marked" if delta else "; 0 marked"), quote=True)
    y = STRIP_HEIGHT / 2
    parts = [f'<svg class="companion-seeds-strip" width="{STRIP_WIDTH}" height="{STRIP_HEIGHT}" '
             f'viewBox="0 0 {STRIP_WIDTH} {STRIP_HEIGHT}" role="img" aria-label="{label}"><title>{label}</title>']
    if delta and math.isfinite(delta):
        parts.append(f'<rect x="{x(-delta):.1f}" y="0" width="{x(delta) - x(-delta):.1f}" height="{STRIP_HEIGHT}" '
                     'fill="#000" fill-opacity="0.1"/>')
    parts.append(f'<line x1="{x(0):.1f}" y1="0" x2="{x(0):.1f}" y2="{STRIP_HEIGHT}" stroke="#000" stroke-width="1"/>')
    parts += [f'<circle cx="{x(v):.1f}" cy="{y:.1f}" r="3" fill="#333" fill-opacity="0.7" stroke="#000" '
              'stroke-width="0.5"/>' for v in d]
    parts.append("</svg>")
    return nodes.raw("", "".join(parts), format="html")


def seeds_paragraph(c, unit: str | None, delta: float | None, label: str | None = None) -> nodes.paragraph:
    """One reading's seeds: ``label:`` where there are two readings, the strip, the values in words
    and the failed runs."""
    para = nodes.paragraph("", "", classes=["companion-seeds"])
    if label:
        para += nodes.Text(f"{label}: ")
    strip = seed_strip(c, delta)
    if strip is not None:
        para += strip
        para += nodes.Text(" ")
    para.extend(inline_nodes(seed_values_text(c, unit)))
    failed = failed_text(c)
    if failed:
        para += nodes.Text(f"; {failed}")
    return para
