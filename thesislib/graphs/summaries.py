"""The closing summary of notebook 01, computed from its two detector sweeps alone."""

from __future__ import annotations


def _moved(values) -> bool:
    return max(values) - min(values) > 1e-9


def graph_metrics(sweep_miss: dict, sweep_hallucination: dict, edge_error: float) -> list[str]:
    """Notebook 01: how the thesis's precision and recall, and VMRN's image accuracy, move from no
    detector error to the sweeps' largest rate of missed and of invented objects, and the share of
    the typed errors (types 2-4) at that rate. A score said to stay put is one that does not move;
    when it moves, the simulated edge classifier's error (``edge_error``) is named as the cause."""
    lines = []
    for name, sw, falls, stays, kinds in (("missing", sweep_miss, "recall", "precision", "fn_types"),
                                          ("inventing", sweep_hallucination, "precision", "recall", "fp_types")):
        t, v, last = sw["thesis"], sw["vmrn"], len(sw["rates"]) - 1
        typed = sum(sw[kinds][str(k)][last] for k in (2, 3, 4))
        total = sum(sw[kinds][str(k)][last] for k in (1, 2, 3, 4))
        lines.append(
            f"- {name.capitalize()} a share {sw['rates'][last]:.2f} of the objects: "
            f"{falls} {t[falls][0]:.3f} → {t[falls][last]:.3f}, {stays} {t[stays][0]:.3f} → {t[stays][last]:.3f}"
            + (f" ({stays} moves too: the simulated classifier flips pairs, edge_error = {edge_error:g})"
               if _moved(t[stays]) else f" (unchanged: {name} objects lowers only the {falls})")
            + f"; F1 {t['f1'][0]:.3f} → {t['f1'][last]:.3f}. Types 2–4 are {typed / max(1, total):.0%} of the "
            + ("false negatives" if kinds == "fn_types" else "false positives")
            + f" at that rate. VMRN's image accuracy {v['image_accuracy'][0]:.3f} → {v['image_accuracy'][last]:.3f}.")
    return lines
