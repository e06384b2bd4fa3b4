"""Issue 45 on the comparison page: each primary's seeds under its claim's block (a strip of dots on
the δ axis with the values in words, and any failed run in words), the exact sign-flip p over seeds
beside the interval from six paired seeds on, a sentence where the test and the interval disagree,
and the seeds' ticks on the forest plot (``book/_ext/companion/seeds.py``; no Sphinx build)."""

import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from docutils import nodes

from thesislib.stats import compare, sign_flip_p

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "book" / "_ext"))
import companion  # noqa: E402
from companion import seeds  # noqa: E402

STEADY = np.array([0.5, 0.6, 0.55, 0.7, 0.45, 0.65])  # six seeds, every one better: test and interval agree
ONE_LOSS = np.array([1.0, 1.0, 1.0, 1.0, 1.0, -0.1])  # the interval excludes 0, the sign-flip test does not
OUTLIER = np.array([0.1, 0.1, 0.1, 0.1, 0.1, 10.0])  # the test excludes 0, the interval does not


def row(key, c, full=None, delta=0.2):
    return {"key": key, "notebook": "06_vehicle_distances", "chapter": "Chapter 4", "kind": "reproduction",
            "where": "Table 4.2", "claim": "Pixels help", "thesis": "0.24 m", "ours": "0.1 m", "ours_full": "—",
            "verdict": c.verdict, "primary": c, "primary_full": full, "unit": "m", "smallest_effect": delta,
            "smallest_effect_reason": "5 cm", "thesis_effect": None, "thesis_effect_reason": "",
            "runs_to_decide": None, "secondary": {}}


def block_of(r, profile="book"):
    _, *blocks = companion.comparison_blocks([r], "reproduction", profile)
    (block,) = blocks
    return block


def field(block, name):
    (body,) = [f[1] for f in block.findall(nodes.field) if f[0].astext() == name]
    return body


def words(body):
    """A field's text without the SVG strip's markup: what a reader reads."""
    return "".join(n.astext() for n in body.findall(nodes.Text) if not isinstance(n.parent, nodes.raw)).strip()


def test_the_sign_flip_test_stands_beside_the_interval_and_agrees_in_silence():
    c = compare(STEADY, np.zeros(6), smallest_effect=0.2)
    p = sign_flip_p(STEADY)
    assert p == pytest.approx(1 / 64)
    assert seeds.sign_flip_text(c) == f"exact sign-flip test over the 6 seeds: one-sided p = {p:.2g}"
    assert seeds.seeds_disagree_text(c) is None  # both exclude 0
    verdict = field(block_of(row("steady", c)), "Verdict").astext()
    assert verdict.startswith("agrees ") and "95 % interval; exact sign-flip test over the 6 seeds: one-sided p = 0.016" \
        in verdict
    assert "does not support" not in verdict and "disagree" not in verdict
    # neither excludes 0: they agree too
    mixed = np.array([0.4, -0.3, 0.2, -0.1, 0.3, -0.2])
    assert seeds.seeds_disagree_text(compare(mixed, np.zeros(6))) is None
    # five seeds: no distribution-free test can exclude 0 at 2.5 %, so none is shown
    five = compare(STEADY[:5], np.zeros(5), smallest_effect=0.2)
    assert seeds.sign_flip_text(five) is None and seeds.seeds_disagree_text(five) is None
    assert "sign-flip" not in field(block_of(row("five", five)), "Verdict").astext()
    # no stored differences (an older results file), or unpaired runs: nothing to test
    assert seeds.sign_flip_text(replace(c, run_differences=None)) is None
    assert seeds.sign_flip_text(compare(STEADY, np.zeros(6), paired=False)) is None


def test_a_verdict_the_sign_flip_test_does_not_support_says_so():
    c = compare(ONE_LOSS, np.zeros(6), smallest_effect=0.2)
    assert c.low > 0 and c.verdict == "agrees"
    said = seeds.seeds_disagree_text(c)
    assert said.startswith("The sign-flip test over the 6 seeds does not support this verdict")
    assert f"p = {sign_flip_p(ONE_LOSS):.2g}" in said
    verdict = field(block_of(row("one_loss", c)), "Verdict").astext()
    assert "The sign-flip test over the 6 seeds does not support this verdict" in verdict
    # the other way round: the test excludes 0 where one outlying seed keeps the interval wide
    wide = compare(OUTLIER, np.zeros(6), smallest_effect=0.2)
    assert wide.low < 0 < wide.high
    assert "the test excludes 0 (one-sided p = 0.016) where the interval does not" in seeds.seeds_disagree_text(wide)
    # with two readings, the sentence names the one it is about
    both = field(block_of(row("both", compare(STEADY, np.zeros(6), smallest_effect=0.2), full=c)), "Verdict").astext()
    assert "confirmatory (full profile): The sign-flip test over the 6 seeds does not support" in both


def test_each_seeds_difference_and_any_failed_run_are_shown_in_the_block():
    c = compare(ONE_LOSS, np.zeros(6), smallest_effect=0.2,
                validation=(ONE_LOSS, np.r_[0.0, np.nan, 0.0, 0.0, 0.0, 0.0]))
    body = field(block_of(row("seeds", c)), "Each seed")
    text = words(body)
    assert text.startswith("+1, +1, +1, +1, +1, −0.1 m")
    assert "run 1 of the other arm failed: validation score is NaN (kept in the comparison and flagged)" in text
    (strip,) = body.findall(nodes.raw)
    svg = strip.astext()
    assert strip["format"] == "html" and svg.startswith("<svg") and svg.count("<circle") == 6
    assert 'role="img"' in svg and "aria-label=\"each seed's difference: +1, +1, +1, +1, +1, −0.1; 0 and ±δ marked\"" \
        in svg.replace("&#x27;", "'")
    assert "<rect" in svg  # the band ±δ
    assert words(field(block_of(row("steady", compare(STEADY, np.zeros(6), smallest_effect=0.2))),
                       "Each seed")).endswith("m; no run failed")
    # an older results file, and unpaired runs, say why there is no strip
    old = field(block_of(row("old", replace(c, run_differences=None, failed_runs=None))), "Each seed")
    assert old.astext().startswith("not recorded") and not list(old.findall(nodes.raw))
    unpaired = compare(STEADY, np.zeros(6), paired=False, smallest_effect=0.2)
    assert field(block_of(row("unpaired", unpaired)), "Each seed").astext().startswith("the runs are not paired")


def test_the_forest_plot_draws_each_seed_as_a_tick():
    c = compare(STEADY, np.zeros(6), smallest_effect=0.2)
    r = row("ticks", c)
    fig = companion.forest_figure([r])
    (ticks,) = [a for ax in fig.axes for a in ax.get_children() if a.get_gid() == "seeds:ticks"]
    np.testing.assert_allclose(ticks.get_xdata(), STEADY / 0.2)
    assert "each seed's paired difference" in companion.forest_caption([r], "book")
    old = row("old", replace(c, run_differences=None))
    assert "each seed" not in companion.forest_caption([old], "book")
