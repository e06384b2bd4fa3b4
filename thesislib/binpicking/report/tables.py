"""The Markdown tables and the printed lines of notebook 03, from its metrics."""

from __future__ import annotations


import numpy as np

from ..relations.arms import MODEL_KINDS
from ..relations.evaluation import TAGS, typed_share
from ..relations.gap import GAP_STEP_NAMES, UNASSIGNED_KINDS, UNASSIGNED_NAMES


MODEL_NAMES = {"gn": "GN", "baseline": "baseline"}


def _md(header: list[str], rows: list[list]) -> str:
    from ...style import markdown_table

    return markdown_table(header, rows)


def input_name(variant: str) -> str:
    """``"RGB"`` or ``"RGB-D"``."""
    return variant.upper().replace("RGBD", "RGB-D")


def detector_table(detectors: dict, families: list[str], device) -> str:
    """Each detector's scores on each family's test scenes (``metrics["detector"]``)."""
    cell = lambda m, k: f"{m[k]:.3f}" if m.get(k) is not None else "—"
    return _md(["family", "input", f"training time ({device}, both families)", "AP at IoU 0.5 (test)",
                "AP without fragments", "recall (all detections)", "recall (kept boxes)",
                "recall of obstructed objects (kept boxes)", "boxes kept per image", "objects per image"],
               [[f, input_name(v), f"{info['seconds']:.0f} s", cell(m, "ap50"), cell(m, "ap50_without_fragments"),
                 cell(m, "recall_all"), cell(m, "recall_kept"), cell(m, "obstructed_recall"),
                 f"{m['kept_per_image']:.1f}", f"{m['objects_per_image']:.1f}"]
                for f in families for v, info in detectors.items() for m in [info[f]]])


def detector_line(variant: str, info: dict, iterations: int, given: bool) -> str:
    """How a detector was trained and where its score threshold comes from."""
    chosen = info["held_out_box_f1"]
    source = (" (given)" if given else
              f" (box F1 {chosen['f1']:.3f} on {info['held_out_scenes']} held-out training scenes)" if chosen
              else " (no held-out training scene holds an object: 0.5)")
    mean_ap = lambda ap: np.mean([v for v in ap.values() if v is not None and np.isfinite(v)] or [np.nan])
    nms = info.get("nms_ap") and ", ".join(f"{n}: {mean_ap(ap):.3f}" for n, ap in info["nms_ap"].items())
    return (f"{variant} detector: {iterations} iterations, {info['seconds']:.0f} s of training on {info['device']}"
            + (" (read from its cache)" if info["cached"] else "") + f"; NMS at IoU {info.get('nms', 0.5):g}"
            + (f" (mean held-out AP by NMS IoU, {nms})" if nms else " (given)")
            + f"; score threshold {info['score_threshold']:g}" + source)


def fold_line(name: str, info: dict, headline: dict) -> str:
    """A cross-fitting detector beside the headline one: its training scenes and iterations, and
    both detectors' AP on the held-out training scenes (what tells the folds' boxes from the boxes
    the modules meet at test time)."""
    return (f"{name}: {info['training_scenes']} training scenes (the headline detector: {headline['training_scenes']}), "
            f"{info['iterations']} iterations, {info['seconds']:.0f} s" + (" (read from its cache)" if info["cached"] else "")
            + f"; held-out AP {info['held_out_ap']:.3f} (headline {headline['held_out_ap']:.3f}), NMS {info['nms']:g}, "
            f"score threshold {info['score_threshold']:g}")


def runs_table(metrics: dict, families: list[str], fragments: bool, rgbd_runs: int) -> str:
    """Both models' F1 per run (range over runs), with the RGB-D rows and the all-positive predictor."""
    from ...style import span

    rows = []
    for family in families:
        for kind in MODEL_KINDS:
            f = metrics["f1"][family][kind]
            rows.append([family, MODEL_NAMES[kind], span(f["train"]), span(f["test_pred_boxes"]),
                         span(f["test_pred_boxes_no_fragments"]) if fragments else "—", span(f["test_gt_boxes"]),
                         span(f["test_ap_gt_boxes"]), f"{np.mean(metrics['seconds'][family][kind]):.0f} s",
                         f"{metrics['parameters'][kind]:,}"])
        for kind, f in metrics["rgbd"].get(family, {}).items():
            rows.append([family, f"{MODEL_NAMES[kind]}, RGB-D ({rgbd_runs} run(s), exploratory)", "—",
                         span(f["test_pred_boxes"]), "—", span(f["test_gt_boxes"]), "—",
                         f"{np.mean(f['seconds']):.0f} s", f"{metrics['parameters'][kind]:,}"])
        t = metrics["trivial"][family]
        rows.append([family, "all-positive", "—", f"{t['pred']['all_positive']['f1']:.3f}", "—",
                     f"{t['gt']['all_positive']['f1']:.3f}", "—", "—", "—"])
    return _md(["family", "model", "training F1 (0.5)", "test F1 (pred. boxes)", "test F1 (pred. boxes, without "
                "fragments)", "test F1 (GT boxes)", "test AP (GT boxes)", "training time per run", "parameters"], rows)


COMPARISON_NAMES = {"f1_pred_boxes": "GN − baseline: F1, detector's boxes",
                    "f1_gt_boxes": "GN − baseline: F1, ground-truth boxes",
                    "ap_gt_boxes": "GN − baseline: AP, ground-truth boxes (interval over seeds only)",
                    "gn_gt_vs_pred_boxes": "GN: F1 with ground-truth boxes − with the detector's",
                    "ceiling_vs_gn_pred_boxes": "perfect module − GN: F1, detector's boxes"}


def detection_table(trained: dict, families: list[str]) -> str:
    """Every arm's F1 (means over runs) and each detection-trained arm against its model's
    ground-truth-trained arm (``metrics["detection_trained"]``)."""
    rows, scales = [], set()
    for family in families:
        arms, comparisons = trained[family]["arms"], trained[family]["comparisons"]
        for arm, a in arms.items():
            kind, training = arm.split("/")
            c = comparisons.get(f"{kind}_{training}_vs_gt")
            scales |= {c.get("scale", "difference")} if c is not None else set()
            rows.append([family, arm, len(a["test_pred_boxes"]), f"{np.mean(a['val_pred_boxes']):.3f}",
                         f"{np.mean(a['test_pred_boxes']):.3f}", f"{np.mean(a['test_gt_boxes']):.3f}",
                         "—" if c is None else f"{c['effect']:+.3f} [{c['low']:+.3f}, {c['high']:+.3f}]: {c['verdict']}"])
    against = ("ln(test F1 / the ground-truth-trained arm's), pred. boxes" if scales == {"log_ratio"} else
               "− ground-truth-trained, test F1 (pred. boxes)")
    return _md(["family", "arm (model/training boxes)", "runs", "validation F1 (pred. boxes)", "test F1 (pred. boxes)",
                "test F1 (GT boxes)", against], rows)


def error_table(errors: dict) -> str:
    """The error types of :func:`error_types` per family and arm, with the perfect module's."""
    rows = []
    for family, arms in errors.items():
        for arm, e in arms.items():
            fn, fp = e["fn"], e["fp"]
            rows.append([family, arm, e["tp"], fn["1"], sum(fn[k] for k in ("2", "3", "4")), fn["3"] + fn["4"],
                         fp["1"], sum(fp[k] for k in ("2", "3", "4"))])
    return _md(["family", "predictor", "TP", "FN, both objects found", "FN, an object missed", "of which the "
                "obstructed one (types 3, 4)", "FP, both boxes assigned", "FP, a box assigned to no object"], rows)


def gap_table(gap: dict, ceilings: dict) -> str:
    """Each family's and arm's :func:`gap_steps`: the step, its mean test F1 (lowest and highest
    run), its share of the ground-truth-box F1 and of the perfect module's ceiling on the detector's
    boxes (``ceilings``, by family; not for the first row, on other boxes), and the F1 it loses
    from the step before, with the interval and verdict."""
    rows = []
    for family, arms in gap.items():
        for arm, g in arms.items():
            gt, ceiling = g["steps"]["gt"]["f1"], ceilings[family]
            for step, s in g["steps"].items():
                c = g["comparisons"].get(step)
                rows.append([family, arm, GAP_STEP_NAMES[step],
                             f"{s['f1']:.3f} ({min(s['f1_runs']):.3f}–{max(s['f1_runs']):.3f})",
                             f"{s['f1'] / gt:.0%}" if gt else "—",
                             f"{s['f1'] / ceiling:.0%}" if ceiling and step != "gt" else "—",
                             "—" if c is None else f"{c['effect']:+.3f} [{c['low']:+.3f}, {c['high']:+.3f}]: {c['verdict']}"])
    return _md(["family", "arm", "boxes", "test F1 (runs' range)", "of the arm's GT-box F1", "of ceiling",
                "F1 lost from the row above (verdict: agrees = a loss)"], rows)


def transfer_table(gap: dict, ceilings: dict) -> str:
    """Per family and arm, :func:`transfer_share` (the formula's F1 after the misses and its share of
    the ceiling) beside the measured ones (``ceilings``: the perfect module's F1, by family)."""
    rows = []
    for family, arms in gap.items():
        for arm, g in arms.items():
            t, measured = g["transfer"], g["steps"]["misses_removed"]["f1"]
            rows.append([family, arm, f"{t['precision']:.2f}", f"{t['recall']:.2f}", f"{t['found_share']:.2f}",
                         f"{t['f1']:.3f}", f"{measured:.3f}", f"{t['share_of_ceiling']:.0%}",
                         f"{measured / ceilings[family]:.0%}" if ceilings[family] else "—"])
    return _md(["family", "arm", "P (GT boxes)", "R (GT boxes)", "s (edges whose objects are both found)",
                "F1 after the misses: formula", "measured", "share of the ceiling: formula", "measured"], rows)


def unassigned_table(unassigned: dict) -> str:
    """:func:`unassigned_detections` per family: kept boxes, those assigned to no object, and how
    each of those lies on its nearest object."""
    return _md(["family", "kept boxes (test)", "assigned to no object"] + [UNASSIGNED_NAMES[k] for k in UNASSIGNED_KINDS],
               [[family, u["kept"], u["unassigned"]] + [u[k] for k in UNASSIGNED_KINDS] for family, u in unassigned.items()])


def comparisons_table(comparisons: dict) -> str:
    """Every family's comparisons (``metrics["comparisons"]``): effect, interval, runs, verdict."""
    return _md(["family", "comparison", "effect", "95 % interval", "runs", "verdict"],
               [[family, COMPARISON_NAMES[k], f"{c['effect']:+.3f}", f"[{c['low']:+.3f}, {c['high']:+.3f}]", c["n"],
                 c["verdict"]] for family, cs in comparisons.items() for k, c in cs.items() if c is not None])


def rgbd_table(metrics: dict, families: list[str], rgbd_runs: int) -> str:
    """The RGB-D rows beside the RGB runs of the same seeds, and RGB-D − RGB."""
    rows = [[family, f"{MODEL_NAMES[kind]}, RGB-D", f"{np.mean(m['test_pred_boxes']):.3f}",
             f"{np.mean(metrics['f1'][family][kind]['test_pred_boxes'][:rgbd_runs]):.3f}",
             f"{m['rgbd_minus_rgb']['pred']['effect']:+.3f}", f"{np.mean(m['test_gt_boxes']):.3f}",
             f"{m['rgbd_minus_rgb']['gt']['effect']:+.3f}", f"{np.mean(m['seconds']):.0f} s"]
            for family in families for kind in MODEL_KINDS for m in [metrics["rgbd"][family][kind]]]
    return _md(["family", "model", "F1, pred. boxes (RGB-D)", "same seeds, RGB", "RGB-D − RGB", "F1, GT boxes (RGB-D)",
                "RGB-D − RGB", "training time per run"], rows)


def ablation_tables(rows: dict, effects: dict) -> tuple[str, str]:
    """The ablation's variants sorted by validation F1 (which ranks; the test columns report), and
    its effects with their verdicts read as "helps" or "hurts"."""
    mean = lambda v: float(np.mean(v))
    variants = _md(["variant", "validation F1", "test F1", "test AP", "training time"],
                   [[k, f"{mean(v['val_gt_boxes']):.3f}", f"{mean(v['test_gt_boxes']):.3f}",
                     "—" if None in v["test_ap_gt_boxes"] else f"{mean(v['test_ap_gt_boxes']):.3f}",
                     f"{mean(v['seconds']):.0f} s"]
                    for k, v in sorted(rows.items(), key=lambda kv: -mean(kv[1]["val_gt_boxes"]))])
    reading = {"agrees": "helps", "differs": "hurts"}
    return variants, _md(["factor", "effect on F1", "interval", "seeds", "the factor"],
                         [[name, f"{c['effect']:+.3f}", f"[{c['low']:+.3f}, {c['high']:+.3f}]", c["n"],
                           reading.get(c["verdict"], c["verdict"])] for name, c in effects.items()])


def metric_rows(family: str, kind: str, boxes: str, s: dict) -> list:
    """One row of the table of the thesis's metric beside VMRN's."""
    th, vm = s["thesis"], s["vmrn"]
    return [family, MODEL_NAMES[kind], "detector" if boxes == "pred" else "ground truth", f"{th['precision']:.3f}",
            f"{th['recall']:.3f}", f"{th['f1']:.3f}", f"{typed_share(th['fp']):.2f} / {typed_share(th['fn']):.2f}",
            f"{vm['precision']:.3f}", f"{vm['recall']:.3f}", f"{vm['image_accuracy']:.3f}"]


def trivial_table(trivial: dict, coverage: dict, margin: float) -> str:
    """The trivial predictors, the perfect module on the detector's boxes and the B∩m coverage."""
    rows = []
    for family, t in trivial.items():
        o = t["pred"]["oracle"]
        rows.append([family, f"{t['gt']['all_positive']['f1']:.3f}", f"{t['pred']['all_positive']['f1']:.3f}",
                     f"{t['gt']['all_negative']['f1']:.3f}",
                     f"{o['f1']:.3f} ({o['recall']:.2f} / {o['precision']:.2f})", f"{coverage[family]:.3f}"])
    return _md(["family", "all-positive F1 (GT boxes, test)", "all-positive F1 (detector's boxes, test)",
                "all-negative F1", "perfect module on the detector's boxes: F1 (recall / precision)",
                f"share of edges with a defined B∩m (ε_m = {margin:g} px)"], rows)


TAG_NAMES = {"cycles": "in a 2-cycle", "occluded_boundary": "occluded boundary", "small_overlap": "small overlap",
             "related": "all related pairs"}


def difficulty_table(by_difficulty: dict) -> str:
    """F1 (recall / precision) per tag, family and predictor (``metrics["by_difficulty"]``)."""
    cell = lambda s: ("undefined (no tagged edge)" if s["f1"] is None
                      else f"{s['f1']:.3f} ({s['recall']:.2f} / {s['precision']:.2f})")
    families = list(next(iter(by_difficulty.values())))
    rows = [[family, TAG_NAMES[t], by_difficulty[t][family]["gn"]["tagged_edges"]]
            + [cell(by_difficulty[t][family][k]) for k in ("gn", "baseline", "all_positive")]
            for family in families for t in TAGS]
    return _md(["family", "tag", "tagged edges", "GN", "baseline", "all-positive"], rows)


def physical_table(physical: dict) -> str:
    """Both models against the occlusion and the lift label (``metrics["physical"]``)."""
    return _md(["family", "model", "scenes", "F1 against the occlusion label", "F1 against the lift label"],
               [[family, MODEL_NAMES[kind], p["scenes"], f"{p[f'{kind}_occlusion']['f1']:.3f}",
                 f"{p[f'{kind}_physical']['f1']:.3f}"] for family, p in physical.items() for kind in MODEL_KINDS])


def timing_table(timing: dict) -> str:
    """Pairs scored and time of one forward pass per object count (``metrics["inference_time_vs_n"]``)."""
    return _md(["visible objects", "GN: pairs scored / time", "baseline: pairs scored / time"],
               [[n] + [f"{timing['pairs'][k][i]} / {1e3 * timing['seconds'][k][i]:.1f} ms" for k in ("gn", "baseline")]
                for i, n in enumerate(timing["objects"])])


def bin_centres(edges: np.ndarray, image_size: int) -> np.ndarray:
    """Where to draw each visible-pixel bin on a log axis: the geometric middle of its edges (the
    first from 15 pixels at 256 x 256, the last at most four times its lower edge)."""
    return np.sqrt(np.maximum(edges[:-1], 15 * (image_size / 256) ** 2)
                   * np.minimum(edges[1:], 4 * np.maximum(edges[:-1], 1)))


def data_table(data: dict) -> str:
    """Each family's splits, objects and edges per scene (``metrics["data"]``)."""
    return _md(["family", "training scenes", "validation scenes", "test scenes", "objects per scene",
                "edges per scene", "share of ordered pairs that are edges"],
               [[f, d["train_scenes"], d["val_scenes"], d["test_scenes"], f"{d['objects_per_scene']:.1f}",
                 f"{d['edges_per_scene']:.1f}", f"{d['edge_density']:.3f}"] for f, d in data.items()])


def metric_table(comparison: dict) -> str:
    """The thesis's metric beside VMRN's, per family, model and kind of box (``metrics["metric_comparison"]``)."""
    return _md(["family", "model", "boxes", "precision (thesis)", "recall (thesis)", "F1 (thesis)",
                "share of FP / FN of types 2–4", "triplet precision (VMRN)", "triplet recall (VMRN)",
                "image accuracy (VMRN)"],
               [metric_rows(family, *key.split("_"), s) for family, m in comparison.items() for key, s in m.items()])
