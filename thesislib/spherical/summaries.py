"""The closing summary of notebook 05, computed from its metrics alone, worded from the verdicts
(:func:`thesislib.claims.in_words`); ``tests/test_summaries.py`` feeds it inconclusive comparisons."""

from __future__ import annotations

from ..claims import in_words
from ..stats import VERDICTS, Comparison


def lower_at_budget(by_c: dict) -> dict:
    """For how many values of c the spherical network's error is lower (interval above 0) or higher
    (interval below 0) at the budget, from the comparisons ``{c: Comparison.as_dict()}``."""
    comparisons = [Comparison.from_dict(x) for x in by_c.values()]
    return {"wins": sum(c.low > 0 for c in comparisons), "losses": sum(c.high < 0 for c in comparisons),
            "of": len(comparisons)}


def spherical_disks(metrics: dict, params: dict) -> list[str]:
    """Notebook 05: the best c of each network at the budget and after equal epochs, then each c."""
    cmp = metrics["comparisons"]
    chosen = cmp["best_c"]
    budget, epochs = f"{params['budget_s']:g} s", f"{params['epochs']} epochs"
    fmt = lambda v: "—" if v is None else f"{v:.1f} %"
    p20 = metrics["p20_error_at_budget"]
    lines = [f"- Best of each, chosen on validation: spherical c = {chosen['spherical']}, planar c = {chosen['planar']}. "
             f"At {budget} (the claim's primary comparison): "
             f"{in_words(Comparison.from_dict(cmp['best_at_budget']), 'the spherical network', 'the planar one', 'points')}; "
             f"after {epochs}: "
             f"{in_words(Comparison.from_dict(cmp['best_at_epochs']), 'the spherical network', 'the planar one', 'points')}."]
    if "best_p20_at_budget" in cmp:
        p20c = f"spherical c = {chosen.get('spherical_p20')}, planar c = {chosen.get('planar_p20')}"
        lines.append(f"- Read as Figure 4.8 reads it, each model's c of the lowest 20th-percentile validation error "
                     f"({p20c}) and their 20th percentiles over runs on the test caps at {budget}: "
                     f"{in_words(Comparison.from_dict(cmp['best_p20_at_budget']), 'the spherical network', 'the planar one', 'points')}"
                     " (a bootstrap interval, too narrow at a few runs, and a low percentile of a few runs is mostly "
                     "the best run's: a descriptive row, no verdict).")
    for c in cmp["by_c_at_budget"]:
        b, e = (Comparison.from_dict(cmp[f"by_c_{p}"][c]) for p in ("at_budget", "at_epochs"))
        lines.append(f"- c = {c}: 20th percentile {fmt(p20['spherical'][c])} spherical vs {fmt(p20['planar'][c])} planar "
                     f"at {budget}; planar minus spherical mean error {b.effect:+.2f} points at the budget "
                     f"({b.verdict}) and {e.effect:+.2f} after {epochs} ({e.verdict}); Bonferroni over the claim's "
                     "secondary comparisons.")
    verdicts = [Comparison.from_dict(x).verdict for x in cmp["by_c_at_budget"].values()]
    lines.append(f"- At the budget, over the {len(verdicts)} values of c: "
                 + ", ".join(f"{verdicts.count(v)} {v}" for v in VERDICTS if v in verdicts) + ".")
    return lines
