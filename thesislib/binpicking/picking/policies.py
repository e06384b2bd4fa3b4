"""The names of notebook 09's picking policies, without the simulator: the chapter object and the
summaries read them without importing pybullet or torch."""

LEARNED = ("gn", "baseline")  # the policies that use a trained relationship model
POLICIES = ("oracle", *LEARNED, *(f"{k}_closed" for k in LEARNED), "depth", "random", "direct", "everything")
POLICY_NAMES = {"oracle": "oracle (ground-truth graph)", "gn": "GN, open-loop", "baseline": "baseline, open-loop",
                "gn_closed": "GN, closed-loop", "baseline_closed": "baseline, closed-loop", "depth": "depth rule",
                "random": "random, as many as the oracle", "direct": "lift at once", "everything": "remove everything"}
