"""The chapter object of notebook 01 (directed obstruction graphs and their metrics)."""

from __future__ import annotations

from dataclasses import dataclass

from ..claims import Claim
from ..profiles import SUMMARY, Chapter, Field, Param
from ..typed_results import Record, field, mapping, numbers


@dataclass(frozen=True)
class LabellingCounts(Record):
    """``metrics["labelling_counts"]``: per object count n, log10 of the c4 and c3 labellings, and
    whether brute-force enumeration agrees with them."""

    n: list
    log10_c4: list = field(numbers)
    log10_c3: list = field(numbers)
    enumeration_agrees: bool


@dataclass(frozen=True)
class Scores(Record):
    precision: list = field(numbers)
    recall: list = field(numbers)
    f1: list = field(numbers)


@dataclass(frozen=True)
class VmrnScores(Record):
    recall: list = field(numbers)
    precision: list = field(numbers)
    image_accuracy: list = field(numbers)


@dataclass(frozen=True)
class DetectorSweep(Record):
    """A sweep of the simulated detector's error rate (``metrics["sweep_miss"]``): at each rate, the
    thesis's scores, VMRN's, and the counts of each type of false positive and negative."""

    rates: list = field(numbers)
    thesis: Scores = field(Scores.from_dict)
    fp_types: dict = field(mapping(numbers))
    fn_types: dict = field(mapping(numbers))
    vmrn: VmrnScores = field(VmrnScores.from_dict)


def _counts_ours(m) -> str:
    lc = m.labelling_counts
    n = lc.n.index(5)
    return (f"n = 5: 10^{lc.log10_c4[n]:.2f} c4 vs 10^{lc.log10_c3[n]:.2f} c3 labellings; "
            f"enumeration for n ≤ 4 {'agrees' if lc.enumeration_agrees else 'DISAGREES'}")


def _counts_verdict(m) -> str:
    return ("holds (the encodings' counts match brute-force enumeration for n ≤ 4)" if m.labelling_counts.enumeration_agrees
            else "does not hold (enumeration disagrees with the encodings' counts)")


def _detector_gap_ours(m) -> str:
    s, f = m.sweep_miss, m.sweep_hallucination
    return (f"perfect classifier: F1 {s.thesis.f1[0]:.2f} → {s.thesis.f1[-1]:.2f} as the miss rate goes "
            f"0 → {s.rates[-1]:.2f}; → {f.thesis.f1[-1]:.2f} at hallucination rate {f.rates[-1]:.2f}")


def _detector_gap_verdict(m) -> str:
    s, f = m.sweep_miss.thesis.f1, m.sweep_hallucination.thesis.f1
    return ("holds (detector errors alone lower F1: a property of the metric)" if s[-1] < s[0] and f[-1] < f[0]
            else "does not hold")


GRAPH_METRICS = Chapter(
    notebook="01_graph_metrics",
    title="Directed obstruction graphs and their metrics (Sections 3.1, 3.3, 3.5)",
    thesis_chapter=3,
    params={
        "n_scenes": Param(int, smoke=20, book=400, full=5000, low=1, help="random scenes scored per rate"),
        "n_objects": Param(int, smoke=8, book=10, full=10, low=0, high=200, help="objects per random scene"),
        "n_rates": Param(int, smoke=3, book=11, full=21, low=2, high=101,
                         help="points on each sweep of a detector's error rate"),
        "max_rate": Param(float, smoke=0.5, book=0.5, full=0.5, low=0.0, high=1.0,
                          help="largest miss / hallucination rate swept"),
        "edge_error": Param(float, smoke=0.0, book=0.0, full=0.0, low=0.0, high=1.0,
                            help="probability that the simulated classifier flips an ordered pair"),
    },
    metrics={
        "labelling_counts": Field(dict, "log10 of the numbers of c2, c3 and c4 labellings by object count n, and "
                                        "whether brute-force enumeration agrees for small n",
                                  parse=LabellingCounts.from_dict),
        "worked_example": Field(dict, "the typed counts and P/R/F1 of the hand-made example of Section 3.5"),
        "sweep_miss": Field(dict, "P/R/F1 of the thesis's and VMRN's metrics against the simulated detector's miss rate",
                            parse=DetectorSweep.from_dict),
        "sweep_hallucination": Field(dict, "the same against the hallucination rate", parse=DetectorSweep.from_dict),
        "summary": SUMMARY,
    },
    claims=(
        Claim(key="c3_loses_information", where="§3.3", statement="Ternary pair labels (VMRN's c3) cannot encode every "
              "scene; four-class pair labels (c4) are equivalent to directed binary labels (c2). The count 3^k < 4^k "
              "holds for every k by arithmetic, so this row checks our encodings against brute-force enumeration.",
              thesis="|C3| = 3^(n(n-1)/2) < |C4| = 4^(n(n-1)/2)", ours=_counts_ours, verdict=_counts_verdict,
              kind="design"),
        Claim(key="detector_errors_lower_f1", where="§3.5, Figs 3.9–3.10", statement="The thesis's F1 counts the "
              "detector's misses and inventions, so detector errors alone lower it (a perfect relationship classifier "
              "on a simulated detector).", thesis="part of the gap is the detector's", ours=_detector_gap_ours,
              verdict=_detector_gap_verdict, kind="design"),
    ),
    seed_help="base random seed: the miss sweep's scenes draw from seed, the hallucination sweep's from seed + 1",
    device_help="auto | cpu | cuda (this notebook computes on the CPU only)",
    cpu_only=True,
)
