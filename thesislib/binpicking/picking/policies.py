"""The names of notebook 09's picking policies, without the simulator: the chapter object and the
summaries read them without importing pybullet or torch."""

LEARNED = ("gn", "baseline")  # the policies that use a trained relationship model
MATCHED = ("baseline_matched",)  # the baseline at the edge threshold that removes as many as the GN (notebook 09)
BUDGET = tuple(f"{k}_budget" for k in LEARNED)  # each model's k likeliest ancestors, k the oracle's (picking.budget)
POLICIES = ("oracle", *LEARNED, *(f"{k}_closed" for k in LEARNED), *BUDGET, *MATCHED, "depth", "random", "direct",
            "everything")
POLICY_NAMES = {"oracle": "oracle (ground-truth graph)", "gn": "GN, open-loop", "baseline": "baseline, open-loop",
                "gn_closed": "GN, closed-loop", "baseline_closed": "baseline, closed-loop",
                "gn_budget": "GN, open-loop, the oracle's budget", "baseline_budget": "baseline, open-loop, the oracle's budget",
                "baseline_matched": "baseline, open-loop, matched removals", "depth": "depth rule",
                "random": "random, as many as the oracle", "direct": "lift at once", "everything": "remove everything"}


def learned_model(policy: str) -> str | None:
    """The model a policy plans with and the threshold it reads: ``"gn"`` or ``"baseline"`` (open- or
    closed-loop at notebook 03's edge threshold, or at the oracle's budget, which reads no threshold),
    ``"baseline_matched"`` (the baseline at the matched threshold), ``None`` for a policy without a
    model."""
    if policy in MATCHED:
        return policy
    kind = policy.removesuffix("_closed").removesuffix("_budget")
    return kind if kind in LEARNED else None
