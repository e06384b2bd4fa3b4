"""What more training scenes buy the detector: issue 31's measured point on its detector targets
(AP at IoU 0.5 >= 0.75 and recall of obstructed objects >= 0.65 on both families' test scenes).

It trains notebook 03's headline detector at ``profile`` again on its own training scenes plus
``extra`` more simulated scenes per family (scenes ``n_scenes`` ... ``n_scenes + extra - 1`` of the
same simulator seed, which notebook 03 never uses), for as many more iterations as keep the number
of passes over the training scenes (the epochs) the same, with every other setting the headline's:
the same held-out training scenes choose its NMS and its score threshold, and the same validation
and test scenes score it. It then prints, beside the headline detector (read from notebook 03's
cache, so run notebook 03 at ``profile`` first), each family's held-out AP, test AP and the recall
of all and of obstructed objects by the kept boxes
(:func:`thesislib.binpicking.report.obstructed_recall`), for validation and test scenes, and the
recall of obstructed objects at other score thresholds.

One detector of each size, so the differences are single runs (no interval): an indication of
what scale would reach the targets, not a verdict. Besides the scenes, the larger detector's
anchors (sized on its own training boxes) and its NMS and score threshold (chosen on the held-out
scenes) may differ from the headline's: the script prints them. The thresholds of the printed
grid are for reading, not for choosing: only the held-out scenes choose. At ``book`` with ``extra`` = 144 (twice the
headline's 288 training scenes, 3000 iterations) it simulates 288 scenes and trains for about
13 minutes on two threads here.

Run: ``.venv/bin/python benchmarks/detector_scale.py [profile] [extra]`` (default ``book 144``).
"""

import sys
import time

import torch

from detector_operating_point import SCORES, headline_detector  # this folder's script
from thesislib.binpicking import pipeline
from thesislib.binpicking.detection.detector import average_precision, detect
from thesislib.binpicking.relations.protocol import load_scenes
from thesislib.binpicking.report import obstructed_recall
from thesislib.arguments import integer


def with_extra_scenes(data: dict, extra: dict) -> dict:
    """A family's data set (:func:`~thesislib.binpicking.pipeline.load_family`) with ``extra``'s
    images and labels put before its own, as more training scenes: the training slice grows by
    their number and the held-out training scenes (its last ones), validation and test scenes are
    the same scenes as before."""
    n = len(extra["labels"])
    return {**data, "images": torch.cat([extra["images"], data["images"]]),
            "labels": list(extra["labels"]) + list(data["labels"]),
            "train": slice(0, data["train"].stop + n),
            "val": slice(data["val"].start + n, data["val"].stop + n),
            "test": slice(data["test"].start + n, None)}


def scores(detector, info: dict, data: dict) -> dict:
    """Per family and split: AP at IoU 0.5, the recall of all and of obstructed objects by the
    boxes kept at the detector's own score threshold, and the recall of obstructed objects at each
    score threshold of ``SCORES`` (``by_score``)."""
    out = {}
    for family, d in data.items():
        for split in ("val", "test"):
            found = detect(detector, d["images"][d[split], :3])
            labels = d["labels"][d[split]]
            kept = lambda t: [b[s >= t] for b, s in found]
            out[(family, split)] = {"ap50": average_precision([l["boxes"] for l in labels], found)["ap"],
                                    **obstructed_recall(labels, kept(info["score_threshold"])),
                                    "by_score": [obstructed_recall(labels, kept(t))["obstructed_recall"]
                                                 for t in SCORES]}
    return out


def main(profile: str = "book", extra: str = "144") -> None:
    extra = integer("extra", int(extra) if extra.isdigit() else extra, low=1, unit="(scenes per family)")
    torch.set_num_threads(2)
    params, root, spec, headline_info, headline = headline_detector(profile)
    data = {s["family"]: pipeline.load_family(s) for s in spec["families"]}

    start = time.perf_counter()
    more = {}
    for family, d in data.items():
        images, labels = load_scenes(root, family, params["n_scenes"] + extra, params["image_size"], params["seed"],
                                     params["workers"])
        more[family] = with_extra_scenes(d, {"images": images[params["n_scenes"]:],
                                             "labels": labels[params["n_scenes"]:]})
    simulated = time.perf_counter() - start
    fit, _ = pipeline.detector_slices(data, params["detector_holdout"])
    before = sum(len(r) for r in fit.values())
    after = before + extra * len(data)
    bigger = dict(params, detector_iterations=round(params["detector_iterations"] * after / before))
    fragments = pipeline.fragment_masks(more, params["fragment_pixels"], params["image_size"])
    detector, info = pipeline.chapter_detector(root, more, bigger, 3, fragments, "cpu")
    how = "read from its cache" if info["cached"] else f"trained in {info['seconds']:.0f} s"
    print(f"{extra} more scenes per family simulated or read in {simulated:.0f} s; the larger detector {how}")

    rows = (("headline", headline, headline_info, data, before, params["detector_iterations"]),
            (f"+{extra} scenes per family", detector, info, more, after, bigger["detector_iterations"]))
    for name, _, summary, _, scenes, iterations in rows:
        print(f"{name}: {scenes} training scenes, {iterations} iterations, anchors "
              f"{'/'.join(map(str, summary['anchor_sizes']))} px (sized on its training boxes), held-out AP "
              f"{summary['held_out_ap']:.3f}, NMS {summary['nms']:g} and score threshold "
              f"{summary['score_threshold']:g} chosen on the held-out scenes")
    print(f"{'detector':<24}family split   AP50  recall  obstructed (of n) | obstructed recall at score "
          + " / ".join(f"{t:g}" for t in SCORES))
    for name, model, summary, d, _, _ in rows:
        for (family, split), s in scores(model, summary, d).items():
            print(f"{name:<24}{family:6} {split:5} {s['ap50']:6.3f}  {s['recall_assigned']:6.3f}  "
                  f"{s['obstructed_recall']:6.3f} ({s['obstructed_objects']}) | "
                  + " / ".join(f"{r:.2f}" for r in s["by_score"]), flush=True)


if __name__ == "__main__":
    main(*sys.argv[1:])
