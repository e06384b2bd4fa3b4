"""The detector's operating point: what its box head's NMS IoU and its score threshold buy in the
recall of obstructed objects, and what they cost in AP, behind notebook 03's remarks on issue 31's
detector targets (obstructed recall >= 0.65, AP >= 0.75).

It reads notebook 03's headline detector at ``profile`` (its detector job must be done: run
notebook 03 at that profile first; nothing is trained here) and scores it on the validation
scenes (which choose) and the test scenes (which report) of both families, for each NMS IoU of
``NMS`` and each score threshold of ``SCORES``: AP at IoU 0.5, and the recall of all objects and of
obstructed objects (the heads of true edges) by the kept boxes, one-to-one at IoU 0.5
(:func:`thesislib.binpicking.report.obstructed_recall`). Prediction only, a minute or two.

Run: ``.venv/bin/python benchmarks/detector_operating_point.py [profile]`` (default ``book``).
"""

import sys

import torch

from thesislib import jobs
from thesislib.binpicking import pipeline
from thesislib.binpicking.detection.detector import average_precision, detect
from thesislib.binpicking.report import obstructed_recall
from thesislib.profiles import resolve_notebook
from thesislib.results import from_repo_root

NMS = (0.5, 0.6, 0.7)
SCORES = (0.05, 0.2, 0.3, 0.4, 0.5)


def headline_detector(profile: str) -> tuple[dict, object, dict, dict, torch.nn.Module]:
    """Notebook 03's parameters at ``profile`` (its default data folder and seed), the cache root,
    its headline detector job's spec and summary (``info``), and the detector itself, read from
    the job's folder; exits with a message when notebook 03 has not run at ``profile``."""
    params = resolve_notebook("03_relationship_models", profile)
    params.update(data_dir="data/binpicking", device="auto", executor="local", workers=2)  # the profile's seed
    root = from_repo_root(params["data_dir"])
    spec = pipeline.detector_spec(params, 3, root)
    folder = jobs.Job(pipeline.detector_job, spec).folder(root / "jobs")
    if not jobs.complete(folder):
        raise SystemExit(f"notebook 03's detector job at {profile} is not done ({folder}): run notebook 03 first")
    info = jobs.read_output(folder)["info"]
    return params, root, spec, info, pipeline.trained_detector(spec, info, "cpu")


def main(profile: str = "book") -> None:
    torch.set_num_threads(2)
    _, _, spec, info, detector = headline_detector(profile)
    data = {s["family"]: pipeline.load_family(s) for s in spec["families"]}
    print(f"notebook 03's detector at {profile} (chosen NMS {info.get('nms', 0.5)}, score threshold "
          f"{info['score_threshold']}); per cell: recall of all / of obstructed objects")
    for split in ("val", "test"):
        for nms in NMS:
            pipeline.set_nms(detector, nms)
            for family, d in data.items():
                found = detect(detector, d["images"][d[split], :3])
                labels = d["labels"][d[split]]
                ap = average_precision([l["boxes"] for l in labels], found)["ap"]
                cells = []
                for t in SCORES:
                    r = obstructed_recall(labels, [b[s >= t] for b, s in found])
                    cells.append(f"{t:g}: {r['recall_assigned']:.2f}/{r['obstructed_recall']:.2f}")
                print(f"{split:4} NMS {nms:g} {family:5} AP {ap:.3f}  " + "  ".join(cells), flush=True)


if __name__ == "__main__":
    main(*sys.argv[1:])
