"""What notebook 09 reports from its episodes: each policy's scores with their intervals, the
comparisons between policies (the questions they answer, through ``compare_policies``), success by
group of episodes, and the tables' rows. The notebook holds the narrative, the calls and the
tables' headers; its figure is :mod:`~thesislib.binpicking.picking.figures`'.

``per_episode(policy, key)`` is the ``(runs, episodes)`` array of one outcome of one policy
(:func:`~.simulation.outcomes`; :meth:`~.episodes.Played.outcomes`), ``info`` the episodes' scenes
(:func:`~.episodes.gather`), ``runs_of[policy]`` a policy's episodes, one list per model run."""

from __future__ import annotations

from typing import Callable, Sequence

import numpy as np

from ...stats import Comparison, family_confidence
from .dose import CONDITION_NAMES, CONDITIONS
from .policies import POLICY_NAMES, learned_model
from .clusters import scene_clusters
from .simulation import OUTCOMES, Episode, compare_policies, mean_interval, outcomes, summarise

# (first, second, outcome, the question): every comparison notebook 09 makes where both policies ran
QUESTIONS = (
    ("gn_budget", "baseline_budget", "success", "GN against the baseline at the oracle's budget, open-loop"),
    ("oracle", "direct", "success", "clearing what the ground truth says, against lifting at once"),
    ("oracle", "random", "success", "the ground truth's choice of objects, against as many at random"),
    ("gn", "baseline_matched", "success", "GN against the baseline at matched removals, open-loop"),
    ("gn", "baseline", "success", "GN against the baseline, open-loop, each at its F1 threshold"),
    ("gn_closed", "baseline_closed", "success", "GN against the baseline, closed-loop"),
    ("gn_closed", "gn", "success", "replanning after each pick (GN)"),
    ("baseline_closed", "baseline", "success", "replanning after each pick (baseline)"),
    ("oracle", "gn", "success", "oracle − GN, both open-loop"),
    ("oracle", "baseline", "success", "oracle − baseline, both open-loop"),
    ("gn", "depth", "success", "GN against the depth rule, both open-loop"),
    ("oracle", "depth", "success", "the ground truth's graph against the depth rule"),
    ("gn", "random", "success", "GN, open-loop, against random removals"),
    ("gn", "baseline", "disturbance_m", "disturbance: baseline − GN (positive: the GN disturbs less)"),
    ("gn", "baseline", "unnecessary", "unnecessary removals: baseline − GN"),
)
# the comparisons also made on the episodes whose target the detector found (``<name>_found``): a missed
# target is the detector's, the same for both models, and leaves nothing to compare
FOUND_ONLY = (("gn_budget", "baseline_budget", "success"),)
LOWER_IS_BETTER = ("disturbance_m", "unnecessary")
INTERVALS = ("success", "removed", "unnecessary", "disturbance_m")  # the policies' means given with an interval
MODEL_NAMES = {"gn": "GN", "baseline": "baseline"}  # the relationship models as the tables name them


def policy_metrics(runs_of: dict, policies: Sequence[str], clusters=None) -> dict:
    """The results file's ``outcomes`` (per policy of ``policies``, every episode's outcome of
    :data:`~.simulation.OUTCOMES`, one list per model run) and ``policies`` (per policy, the means of
    :func:`~.simulation.summarise`, the intervals of :data:`INTERVALS`, the share of episodes whose
    target no detection was and the episodes stopped at ``max_picks``) and ``budget_shortfall``
    (:func:`budget_shortfall`), from each policy's episodes ``runs_of[policy]``; ``clusters``: each
    episode's scene (its targets resampled whole)."""
    per = {p: {k: outcomes(runs_of[p], k) for k in OUTCOMES} for p in policies}
    return {"budget_shortfall": budget_shortfall(per),
            "outcomes": {p: {k: v.tolist() for k, v in per[p].items()} for p in policies},
            "policies": {p: summarise(runs_of[p]) | {f"{k}_interval": mean_interval(per[p][k], clusters)
                                                     for k in INTERVALS}
                         | {"target_missed": float(per[p]["target_missed"].mean()),
                            "stopped_at_max_picks": int(per[p]["stopped_at_max_picks"].sum())}
                         for p in policies}}


def budget_shortfall(per: dict) -> dict[str, dict]:
    """Per budget policy that ran beside the oracle (``per[policy][outcome]``: ``(runs, episodes)``):
    on the episodes whose target it found, the share in which it removed fewer objects than the
    oracle, and those episodes. A model falls short when fewer of its detections have a chain to
    the target than the oracle's budget; the GN scores only pairs whose boxes meet, the baseline
    every pair, so the shortfall is where the budget treats them differently."""
    if "oracle" not in per:
        return {}
    k = per["oracle"]["removed"][0]
    out = {}
    for p in (p for p in per if p.endswith("_budget")):
        found = per[p]["target_missed"] == 0
        short = (per[p]["removed"] < k) & found
        out[p] = {"share": float(short.sum() / found.sum()) if found.any() else None, "found": int(found.sum())}
    return out


def stopped_at_max_picks(policies: dict) -> dict[str, int]:
    """Per policy of ``metrics["policies"]`` that stopped any episode at ``max_picks``, how many."""
    return {p: m["stopped_at_max_picks"] for p, m in policies.items() if m["stopped_at_max_picks"]}


def model_rows(models: dict) -> list[list]:
    """The rows of the models' table from ``models[family][kind]`` (one entry per run, the results
    file's ``models``): family, model, run, whether its weights were read from notebook 03's job or
    trained here, notebook 03's test F1 with the detector's boxes, and its edge threshold; the GN's
    runs first."""
    kinds = sorted(dict.fromkeys(kind for by_kind in models.values() for kind in by_kind),
                   key=lambda kind: kind != "gn")
    return [[family, MODEL_NAMES.get(kind, kind), k, "read from notebook 03's job" if m["cached"] else "trained here",
             f"{m['test_f1_pred_boxes']:.3f}", f"{m['edge_threshold']:g}"]
            for kind in kinds for family, by_kind in models.items() for k, m in enumerate(by_kind.get(kind, []))]


def matching_rows(matching: dict) -> list[list]:
    """The rows of the matching's table (``matching``: ``metrics["matching"]``): per family, its
    validation episodes and, for the GN, the baseline and the matched baseline, each run's edge
    threshold and mean planned removals."""
    return [[f, m["episodes"]] + [", ".join(f"{t:g}: {r:.2f}" for t, r in zip(m[f"{a}_threshold"], m[f"{a}_removals"]))
                                  for a in ("gn", "baseline", "matched")]
            for f, m in matching.items()]


def is_learned(policy: str) -> bool:
    """Whether ``policy`` acts on a learned relationship model's graph."""
    return learned_model(policy) is not None


def interval_text(i: dict, digits: int = 2, low: float = -np.inf, high: float = np.inf) -> str:
    """``value [low, high]`` of a :func:`~.simulation.mean_interval`, clipped to ``[low, high]``
    (a rate's interval to [0, 1]); ``(no spread)`` where it is unbounded."""
    if not np.isfinite(i["low"]):
        return f"{i['value']:.{digits}f} (no spread)"
    return f"{i['value']:.{digits}f} [{max(low, i['low']):.{digits}f}, {min(high, i['high']):.{digits}f}]"


def policy_rows(policies: dict, names: dict[str, str] = POLICY_NAMES) -> list[list]:
    """The rows of the policies' table (``policies``: ``metrics["policies"]``)."""
    return [[names[p], m["runs"], interval_text(m["success_interval"], 2, 0, 1),
             interval_text(m["removed_interval"], 2, 0), interval_text(m["unnecessary_interval"], 2, 0),
             interval_text(m["disturbance_m_interval"], 3, 0), f"{m['failed_picks']:.2f}",
             f"{m['target_missed']:.0%}" if is_learned(p) else "—"] for p, m in policies.items()]


def found_episodes(per_episode: Callable, *policies: str) -> np.ndarray:
    """The episodes whose target every run of each of ``policies`` detected (``target_missed`` 0)."""
    return np.flatnonzero(np.all([~per_episode(p, "target_missed").astype(bool).any(0) for p in policies], axis=0))


def policy_comparisons(per_episode: Callable, policies: Sequence[str], primary: str,
                       smallest_effect: float, clusters=None) -> tuple[dict, list[list], float]:
    """Every comparison of :data:`QUESTIONS` whose two policies ran, keyed ``<a>_vs_<b>_<outcome>``
    with its question, and those of :data:`FOUND_ONLY` again on the episodes whose target was found
    (:func:`found_episodes`), keyed ``<name>_found`` with their ``episodes``: ``primary`` at 95 %,
    the others one Bonferroni family; ``smallest_effect`` (the claim's δ) for the success rates;
    ``clusters``: each episode's scene, kept whole. Returns the comparisons, the table's rows and
    the family's confidence."""
    asked = [(a, b, key, question, None) for a, b, key, question in QUESTIONS if a in policies and b in policies]
    for a, b, key in FOUND_ONLY:
        if a in policies and b in policies:
            asked.insert(0, (a, b, key, next(q for x, y, k, q in QUESTIONS if (x, y, k) == (a, b, key))
                             + ", target found", found_episodes(per_episode, a, b)))
    name_of = lambda a, b, key, found: f"{a}_vs_{b}_{key}" + ("_found" if found is not None else "")
    family = family_confidence(max(1, sum(name_of(a, b, key, f) != primary for a, b, key, _, f in asked)))
    comparisons, rows = {}, []
    for a, b, key, question, found in asked:
        name = name_of(a, b, key, found)
        pick = (lambda x: x) if found is None else (lambda x: x[:, found])
        whole = None if clusters is None else np.asarray(clusters)[found if found is not None else slice(None)]
        confidence = 0.95 if name == primary else family
        delta = smallest_effect if key == "success" else None
        if found is not None and not len(found):  # no episode's target was found: nothing decides
            c = no_episodes(len(per_episode(a, key)), confidence, delta)
        else:
            c = compare_policies(pick(per_episode(a, key)), pick(per_episode(b, key)),
                                 lower_is_better=key in LOWER_IS_BETTER, learned=is_learned(a) or is_learned(b),
                                 confidence=confidence, smallest_effect=delta, clusters=whole)
        comparisons[name] = c | {"question": question} | ({} if found is None else {"episodes": int(len(found))})
        shown = f"[{c['low']:+.3f}, {c['high']:+.3f}]" if np.isfinite(c["low"]) else "no spread"
        rows.append([question, f"{c['effect']:+.3f}", shown, c["interval_over"], c["verdict"]])
    return comparisons, rows, family


def no_episodes(runs: int, confidence: float, smallest_effect: float | None) -> dict:
    """A comparison on no episodes (no target found, so the found-only rows have nothing to read):
    no effect, an unbounded interval, ``inconclusive``, so that the claim still reads its row."""
    c = Comparison(effect=float("nan"), low=-np.inf, high=np.inf, n=int(runs), items=0, verdict="inconclusive",
                   method="no episodes", confidence=confidence, smallest_effect=smallest_effect)
    return c.as_dict() | {"interval_over": "no episodes: the detector found no target"}


def episode_groups(families: Sequence[str]) -> dict[str, Callable[[dict], bool]]:
    """The groups of episodes that success is split by: each difficulty tag, none of them, whether
    an object that moves when the target is lifted at once lies outside the visual graph, and
    each family."""
    groups = {"cycle": lambda e: e["cycle"], "occluded boundary": lambda e: e["occluded_boundary"],
              "small overlap": lambda e: e["small_overlap"],
              "none of these": lambda e: not (e["cycle"] or e["occluded_boundary"] or e["small_overlap"]),
              "a mover outside the visual graph": lambda e: e["movers_outside_graph"] > 0,
              "every mover in the visual graph": lambda e: e["movers_outside_graph"] == 0}
    return groups | {f"family {f}": (lambda f: lambda e: e["family"] == f)(f) for f in families}


def by_group(info: list[dict], per_episode: Callable, policies: Sequence[str], families: Sequence[str]
             ) -> tuple[dict, list[list]]:
    """Per group of :func:`episode_groups`: its episodes and each policy's success, removals and
    disturbance with intervals (``None`` for an empty group; each episode's scene kept whole,
    :func:`~.simulation.scene_clusters`); and the table's rows (success)."""
    out, rows = {}, []
    for name, member in episode_groups(families).items():
        chosen = [k for k, e in enumerate(info) if member(e)]
        out[name] = {"episodes": len(chosen)}
        for p in policies:
            out[name][p] = {k: mean_interval(per_episode(p, k)[:, chosen], scene_clusters([info[j] for j in chosen]))
                            if chosen else None
                            for k in ("success", "removed", "disturbance_m")}
        rows.append([name, len(chosen)] + [interval_text(out[name][p]["success"], 2, 0, 1) if chosen else "—"
                                           for p in policies])
    return out, rows


def dose_metrics(scenes: list[dict], rates: Sequence[float], smallest_effect: float) -> tuple[dict, list[list]]:
    """The results file's ``dose_response`` from :func:`~.episodes.play_doses`'s episodes (each
    scene's targets kept whole in every interval): the oracle's success, and per condition of
    :data:`~.dose.CONDITIONS` (``<region>_<error>``) and rate, the episodes, the perturbed graph's mean F1, the share of plans changed, success,
    removals and unnecessary removals with intervals, and success against the oracle's on the same
    episodes (:func:`~.simulation.compare_policies`, δ ``smallest_effect``, the near rows one
    Bonferroni family; a far row changes no plan by construction, and its table row says so).
    Returns it and the table's rows."""
    oracle = [Episode(**s["oracle"]) for s in scenes]
    clusters = scene_clusters(scenes)
    out = {"episodes": len(scenes), "scenes": len(set(clusters)), "rates": [float(r) for r in rates],
           "oracle": {"success": mean_interval(outcomes([oracle], "success")[0], clusters)}}
    rows, confidence = [], family_confidence(sum(region == "near" for region, _ in CONDITIONS) * len(rates))
    out["confidence"] = confidence
    for region, error in CONDITIONS:
        per_rate = []
        for rate in rates:
            hits = [next(d for d in s["doses"] if d[:3] == [region, error, rate]) for s in scenes]
            played = [Episode(**h[5]) for h in hits]
            success = outcomes([played], "success")[0]
            c = compare_policies(success, outcomes([oracle], "success")[0], confidence=confidence,
                                 smallest_effect=smallest_effect, clusters=clusters)
            row = {"rate": float(rate), "f1": float(np.mean([h[3] for h in hits])),
                   "plan_changed": float(np.mean([h[4] for h in hits])),
                   **{k: mean_interval(outcomes([played], k)[0], clusters) for k in ("success", "removed",
                                                                                        "unnecessary")},
                   "vs_oracle": c}
            per_rate.append(row)
            said = "unchanged, by construction" if region == "far" and not row["plan_changed"] else c["verdict"]
            rows.append([CONDITION_NAMES[(region, error)], f"{rate:g}", f"{row['f1']:.2f}", f"{row['plan_changed']:.0%}",
                         interval_text(row["success"], 2, 0, 1), interval_text(row["removed"], 2, 0),
                         f"{c['effect']:+.3f}", said])
        out[f"{region}_{error}"] = per_rate
    return out, rows
