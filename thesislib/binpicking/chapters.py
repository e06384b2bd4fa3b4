"""The chapter objects of notebooks 02 (simulated bins), 03 (relationship models) and 09 (picking
order): their parameters, metrics, claims. The typed views of their metrics are the records of
:mod:`thesislib.binpicking.result_types` (importable from here too).

A parameter's ``help`` is one line, what ``papermill --help-notebook`` and the parameters cell
show; where there is more to say, it is said here.

Parameters of notebook 03, in more words:

- ``families``: the thesis trains and compares on two data sets; ours are the simulated families
  ``bin`` and ``table``, either or both, separated by commas.
- ``detector_width``: the channels of the backbone's first stride-4 convolutions; its stride-8 map
  has 4 x width channels before the 256-channel projection.
- ``detector_lr``: the peak learning rate at batch 4 of SGD with warm-up and a cosine schedule,
  from the sweep of ``benchmarks/detector_schedule.py`` on the validation scenes.
- ``detector_precision``: ``fp32`` gives the same numbers on every CPU of a kind; ``bf16`` (mixed
  precision) is faster where the CPU has AVX-512 BF16 or AMX, and gives different numbers;
  ``auto`` takes bf16 where the device computes it natively.
- ``detector_threads``: part of the detector's cache key, since a detector's float32 sums depend
  on how its threads split them. The default is the cores this process may use, at most
  ``workers`` shared out among the detectors that train side by side, and at most the profile's
  own count (1 at smoke, 2 at book, 1 at full), so that a machine with more cores trains the same
  detector; a machine with fewer trains it with fewer threads, and its results file says so.
- ``detector_holdout``: these training scenes give the detector's learning curve and its score
  threshold.
- ``detector_nms``: the IoU of the detector's non-maximum suppression of boxes. None: the best mean
  AP on the held-out training scenes among 0.5, 0.6 and 0.7. torchvision's default is 0.5, which
  can suppress an obstructed object behind its obstructor (``benchmarks/detector_operating_point.py``).
- ``detector_folds``: a detector per fold trains on the detector's training scenes outside the fold
  and finds the boxes that the detection-trained relationship modules learn from on the fold's
  scenes.
- ``fold_iterations``: the headline detector's at every profile (issue 46): each fold detector sees
  only the other folds' scenes, so it may stay weaker than the headline, and notebook 03 shows its
  held-out AP beside the headline's.
- ``detection_runs``: seeds of each relationship model; 0: none; run k pairs with the
  ground-truth-trained run k.
- ``mix_runs``: the primary of ``mix_closes_gap``; exploratory below two seeds.
- ``baseline_detection_runs``: the baseline trained on detections, a secondary arm that no primary
  reads; 0 at ``book``, whose minutes go to the primaries first (issue 46), 5 at ``full``.
- ``fragment_pixels``: objects with fewer visible pixels (at 256 x 256) are ignored regions of the
  detector's loss; 0: none.
- ``ablation_runs``: no primary reads the ablation, so at ``book`` its minutes go to the primaries
  first (issue 46): one seed per variant, whose rows are exploratory (numbers, no verdict); five at
  ``full``.
- ``ablation_iterations``: equal to ``iterations``, so that the full model's runs are reused as the
  ablation's first seeds.
- ``rgbd_runs``: beyond the thesis; 0: no RGB-D rows; fewer than ``runs``: exploratory.
- ``width``: the thesis's modules have 256 channels there.
- ``score_threshold``: the detector score from which a box is an object for the relationship
  modules. None: chosen by ``graph_threshold``.
- ``graph_threshold``: ``end_to_end`` (issue 46): the threshold of a grid (every other value of the
  detector's grid, and the box-F1 one) at which the ground-truth-trained GN's runs reach the best
  mean edge F1 with the detector's boxes on the validation scenes, the quantity the chapter
  reports; ``box_f1``: the best box F1 on the held-out training scenes, the rule of earlier builds.
  Both thresholds are recorded, with the end-to-end F1 and the obstructed recall at each.
- ``workers``: processes that simulate the scenes, and train the detectors and the relationship
  runs side by side, one thread each.

Parameters of notebook 09, in more words:

- ``policies``: names of :data:`thesislib.binpicking.picking.policies.POLICIES`, separated by
  commas (a name outside them is refused, naming them all).
- ``calibration_scenes``: notebook 03's validation scenes of each family, on which the baseline's
  edge threshold is matched to remove as many objects as the GN's; used only when
  ``baseline_matched`` is among the policies played.
- ``targets_per_scene``: up to this many obstructed objects of each scene are targets, each an
  episode of every policy; one on a cycle first where the scene has one (the hard case, rare when
  drawn at random), the others at random, so the episodes over-represent targets on cycles. Every
  interval resamples a scene's episodes whole (``compare_successes(clusters=…)``): a second target
  adds episodes, not independent scenes.
- ``dose_rates``: the dose–response (:mod:`thesislib.binpicking.picking.dose`, no training) injects
  each kind of graph error at each of these rates, per true edge of its region, on the picking
  episodes; one draw per episode, condition and rate.
"""

from __future__ import annotations

from ..claims import Claim
from ..declarations import REVISIONS
from ..profiles import SUMMARY, Chapter, Constraint, Field, Option, Param, counts_ok, names_ok, non_empty_path
from ..typed_results import comparisons, mapping
from ..stats import Comparison
from .picking.policies import POLICIES
# what notebook 03's claims read, and their δ
from .relationship_claims import (box_gap_ours, box_gap_verdict, ceiling, ceiling_ours, ceiling_secondary,
                                  detections_ours, gn_ours, gn_primary, gn_secondary, mix_ours, trained_on,
                                  trained_secondary, DETECTORS_NOTE, F1_DELTA, F1_DELTA_REASON, RATIO_DELTA,
                                  RATIO_DELTA_REASON)
# the typed views of their metrics, importable from here too (some only re-exported)
from .result_types import (ArmScores, DetectionTrained, EndToEnd, GapSteps, GraphThreshold, PolicyScores,  # noqa: F401
                           PredictorScores, RunScores, SceneStatistics, StepScore, TransferShare)


FAMILY_NAMES = ("bin", "table")
DATA_DIR = Option("data/binpicking", "where data sets and trained models are cached (relative: from the repository root)",
                  check=non_empty_path)


# --------------------------------------------------------------------------- 02: simulated bins

def _two_cycles_ours(m) -> str:
    st = m.statistics
    return "; ".join(f"{family}: {100 * st[family].scenes_with_two_cycle:.0f} % of {st[family].scenes} scenes "
                     f"have a 2-cycle, {100 * st[family].edges_in_two_cycle:.0f} % of edges lie in one" for family in st)


def _two_cycles_verdict(m) -> str:
    found = any(v.scenes_with_two_cycle > 0 for v in m.statistics.values())
    return ("holds (2-cycles occur and our labels keep them: our interlocking shapes make them)" if found
            else "does not hold (no 2-cycle found)")


BIN_SCENES = Chapter(
    notebook="02_bin_scenes",
    title="Simulated bins and their obstruction labels (Sections 3.2, 3.4)",
    thesis_chapter=3,
    params={
        "n_scenes": Param(int, smoke=16, book=240, full=5000, low=1, high=999_999,
                          help="scenes simulated per family (bin, table); notebook 03 trains on them"),
        "image_size": Param(int, smoke=128, book=256, full=256, low=64, high=1024, help="rendered image side in pixels"),
        "n_physical": Param(int, smoke=2, book=12, full=200, low=0,
                            help="scenes per family also labelled by lifting each object"),
        # one worker's peak memory (MiB), about twice what was measured: a shard of 8 scenes simulated in a
        # forked child peaks at 109 MiB (128 px) and 141 MiB (256 px) resident (os.wait4's ru_maxrss)
        "workers": Param.workers(smoke_mib=300, book_mib=300, full_mib=300,
                                 help="processes simulating scenes (default: the cores this process may use, capped by memory)"),
    },
    options={"data_dir": DATA_DIR},
    metrics={
        "datasets": Field(dict, "per family: the data set's cache folder, its scene count and the seconds it took"),
        "cycle_examples": Field(dict, "per family: a scene with 2-cycles, its 2-cycles and its longest cycle"),
        "smallest_overlap_pixels": Field(dict, "per family: the overlap threshold (pixels) of the occlusion label"),
        "statistics": Field(dict, "per family: objects and edges per scene, class imbalance, cycle shares, difficulty tags",
                            parse=mapping(SceneStatistics.from_dict)),
        "threshold_sweep": Field(dict, "per family: edges and imbalance against the overlap threshold"),
        "physical_agreement": Field(dict, "per family: precision, recall, F1 of the occlusion label against the lift label"),
        "summary": SUMMARY,
    },
    claims=(
        Claim(key="two_cycles_missing", where="§3.2, §3.6",
              statement="Real clutter has 2-cycles, which MetaGraspNetV2's and VMRD's labels lack.",
              thesis="2-cycles absent from the labels", ours=_two_cycles_ours, verdict=_two_cycles_verdict,
              kind="design"),
    ),
    seed_help="base random seed; scene k of a data set uses seed * 1000000 + k",
    device_help="auto | cpu | cuda (the simulator runs on the CPU only)",
    cpu_only=True,
)


# --------------------------------------------------------------------------- 03: relationship models

def _prepare_source(params: dict) -> dict:
    from .sources import prepare_run  # the chapter object stays light: no torch at import

    return prepare_run(params)


RELATIONSHIP_MODELS = Chapter(
    notebook="03_relationship_models",
    title="The VMRN-like baseline against the graph network (Sections 3.4-3.6)",
    thesis_chapter=3,
    params={
        "n_scenes": Param(int, smoke=16, book=300, full=5000, low=8, high=999_999,
                          help="scenes per family (the data sets of notebook 02); the last n_val + n_test are held out"),
        "image_size": Param(int, smoke=128, book=256, full=256, low=64, high=1024, help="rendered image side in pixels"),
        "n_val": Param(int, smoke=3, book=40, full=500, low=1, high=999_999,
                       help="validation scenes per family (before the test scenes): curves and decision thresholds"),
        "n_test": Param(int, smoke=3, book=100, full=500, low=1, high=999_999,
                        help="test scenes per family (the last ones): every reported score; nothing is chosen on them"),
        "families": Param(str, smoke="bin,table", book="bin,table", full="bin,table",
                          help="families trained and compared, bin and/or table, separated by commas (the thesis: two)"),
        "ablation_family": Param(str, smoke="bin", book="bin", full="bin", choices=FAMILY_NAMES,
                                 help="family of the 2^3 ablation (one of families)"),
        "detector_iterations": Param(int, smoke=4, book=1500, full=20000, low=1,
                                     help="training batches (4 images) of the one detector, on both families"),
        "detector_width": Param(int, smoke=16, book=48, full=64, low=4, high=256,
                                help="width of the detector's backbone: channels of its first stride-4 convolutions"),
        "detector_lr": Param(float, smoke=0.04, book=0.04, full=0.04, low=1e-5, high=1.0,
                             help="the detector's peak learning rate at batch 4 (SGD, warm-up, cosine)"),
        "detector_precision": Param(str, smoke="fp32", book="fp32", full="fp32", choices=("auto", "bf16", "fp32"),
                                    help="arithmetic of the detector's training: fp32 | bf16 (mixed precision) | auto"),
        "detector_threads": Param.threads(jobs=lambda p: 1 + (p["rgbd_runs"] > 0),  # the detectors trained
                                          smoke=1, book=2, full=1, help="torch threads of each detector (default: "
                                          "cores, ≤ workers / detectors, ≤ the profile's)"),
        "detector_holdout": Param(int, smoke=2, book=16, full=200, low=1, high=999_999,
                                  help="training scenes per family held out from "
                                  "the detector: its curve and score threshold"),
        "detector_nms": Param(float, smoke=None, book=None, full=None, low=0.1, high=0.95, optional=True,
                              help="IoU of the detector's box NMS (None: the best held-out AP of 0.5, 0.6, 0.7)"),
        "detector_folds": Param(int, smoke=2, book=2, full=2, low=2, high=10,
                                help="cross-fitting folds: a detector per fold finds the boxes of the fold's scenes"),
        "fold_iterations": Param(int, smoke=4, book=1500, full=20000, low=1,
                                 help="training batches of each fold detector (the headline detector's)"),
        "detection_runs": Param(int, smoke=1, book=5, full=5, low=0, high=50,
                                help="seeds of each model trained on the cross-fitted detections, per family (0: none)"),
        "mix_runs": Param(int, smoke=1, book=5, full=5, low=0, high=50, help="seeds of the GN trained on ground-truth "
                          "and detected boxes together, per family (0: none)"),
        "baseline_detection_runs": Param(int, smoke=1, book=0, full=5, low=0, high=50,
                                         help="seeds of the baseline trained on the cross-fitted detections (0: none)"),
        "fragment_pixels": Param(int, smoke=100, book=100, full=100, low=0, high=65_536,
                                 help="objects under this many visible pixels (256 "
                                 "x 256): ignored in the detector loss (0: none)"),
        "iterations": Param(int, smoke=6, book=400, full=100000, low=1,
                            help="training batches (4 scenes) of each relationship model (the thesis: about 10^5)"),
        "ablation_iterations": Param(int, smoke=4, book=150, full=100000, low=1, help="training batches of each "
                                     "ablation variant (equal to iterations: runs reused)"),
        "runs": Param(int, smoke=1, book=5, full=5, low=1, high=50,
                      help="seeds of each relationship model per family (the thesis: 3 and 2)"),
        "ablation_runs": Param(int, smoke=2, book=1, full=5, low=1, high=50,
                               help="seeds of each of the 2^3 ablation variants (one seed: exploratory rows)"),
        "rgbd_runs": Param(int, smoke=1, book=0, full=5, low=0, high=50, help="seeds of each model on the RGB-D "
                           "detector's maps, beyond the thesis (0: no RGB-D rows)"),
        "checkpoints": Param(int, smoke=2, book=5, full=20, low=1, high=1000,
                             help="evaluations along each training curve, after iteration 0"),
        "width": Param(int, smoke=8, book=16, full=64, low=2, high=256,
                       help="channels of the relationship modules' maps after the first 1x1 convolution (thesis: 256)"),
        "margin": Param(float, smoke=2.0, book=4.0, full=4.0, low=0.0, high=64.0,
                        help="the margin ε_m of B∩m, in pixels"),
        "imbalance": Param(str, smoke="ratio", book="ratio", full="ratio", choices=("ratio", "sqrt", "none"),
                           help="loss weight of positive pairs: the negative/positive ratio, its square root, or 1"),
        "score_threshold": Param(float, smoke=None, book=None, full=None, low=0.0, high=1.0, optional=True,
                                 help="detector score from which a box is an object (None: chosen by graph_threshold)"),
        "graph_threshold": Param(str, smoke="end_to_end", book="end_to_end", full="end_to_end",
                                 choices=("end_to_end", "box_f1"), help="rule of the detector's score threshold: "
                                 "end_to_end (validation edge F1) | box_f1"),
        "timing_objects": Param(str, smoke="2,4", book="2,4,8,12,16,20,25,30", full="2,4,8,12,16,20,25,30",
                                help="object counts of the prediction-time scenes, "
                                "integers in [2, 60] separated by commas"),
        "n_physical": Param(int, smoke=1, book=8, full=100, low=0, high=10_000,
                            help="held-out scenes per family also labelled by lifting each object"),
        # one worker's peak memory (MiB): the detector's training step at book (256 px, width 48, batch 4,
        # one thread) peaks at 652 MiB in a forked child (os.wait4's ru_maxrss), a scene shard at 141 MiB;
        # declared above it for the scenes a job holds (book: about 0.4 GB of images a family; full: 20 x)
        "workers": Param.workers(smoke_mib=1000, book_mib=1500, full_mib=4000,
                                 help="processes side by side (default: the cores this process may use, capped by memory)"),
    },
    constraints=(
        Constraint(lambda p: p["n_val"] + p["n_test"] + p["detector_holdout"] <= p["n_scenes"] - 4,
         "n_val, n_test and detector_holdout must leave the detector at least 4 training scenes "
         "(n_val + n_test + detector_holdout <= n_scenes - 4)", ('n_val', 'n_test', 'detector_holdout', 'n_scenes')),
        Constraint(lambda p: names_ok(p["families"], FAMILY_NAMES), "families must be distinct values of bin, table separated by commas", ('families',)),
        Constraint(lambda p: p["ablation_family"] in p["families"].split(","), "ablation_family must be one of families", ('ablation_family', 'families')),
        Constraint(lambda p: p["checkpoints"] <= p["iterations"], "checkpoints must be at most iterations", ('checkpoints', 'iterations')),
        Constraint(lambda p: counts_ok(p["timing_objects"], 2, 60), "timing_objects must be integers in [2, 60] separated by commas", ('timing_objects',)),
        Constraint(lambda p: p["detector_threads"] * min(1 + (p["rgbd_runs"] > 0), p["workers"]) <= p["workers"],
         "detector_threads times the detectors trained side by side (2 with rgbd_runs > 0, else 1; at most workers) "
         "may not exceed workers: two torch processes that share cores slow each other many times over",
         ('detector_threads', 'rgbd_runs', 'workers')),
        Constraint(lambda p: max(p["detection_runs"], p["mix_runs"], p["baseline_detection_runs"]) <= p["runs"],
                   "detection_runs, mix_runs and baseline_detection_runs must be at most runs (each is paired with "
                   "the ground-truth-trained run of its seed)", ('detection_runs', 'mix_runs', 'baseline_detection_runs', 'runs')),
        Constraint(lambda p: p["rgbd_runs"] <= p["runs"], "rgbd_runs must be at most runs (each RGB-D run is paired with the RGB run of its seed)", ('rgbd_runs', 'runs')),
    ),
    options={
        "data_dir": DATA_DIR,
        "data_source": Option("simulated", "simulated | vmrd | coco: our simulated bins, a VMRD folder, or a COCO-style "
                              "file (Reproduce page)", choices=("simulated", "vmrd", "coco")),
        "data_root": Option(None, "the VMRD folder or the COCO-style JSON file; unused for simulated", "Optional[str]",
                            check=non_empty_path),
    },
    metrics={
        "data": Field(dict, "per family: scenes in each split, objects and edges per scene, skipped images"),
        "detector": Field(dict, "the RGB (and RGB-D) detector: cache key, learning curve, AP on test, score threshold"),
        "trivial": Field(dict, "per family: the scores of the all-negative and all-positive predictors",
                         parse=mapping(mapping(mapping(PredictorScores.from_dict)))),
        "edge_box_coverage": Field(dict, "per family: the share of true edges whose B∩m box is not empty"),
        "f1": Field(dict, "per family and model: F1 (and AP) of every run on train, validation and test, both box kinds",
                    parse=mapping(mapping(RunScores.from_dict))),
        "curves": Field(dict, "per family and model: each run's F1 along training"),
        "seconds": Field(dict, "training seconds of the detectors and of every run"),
        "read_from_cache": Field(dict, "per family and model: which runs were read from the relationship cache"),
        "metric_comparison": Field(dict, "the thesis's typed counts against VMRN's triplet metric on the same predictions"),
        "test_counts": Field(dict, "per family, model and run: the (tp, fp, fn) of every test scene"),
        "comparisons": Field(dict, "per family: GN against the baseline and GT against predicted boxes (thesislib.stats)",
                             parse=comparisons),
        "detector_recall_by_visible_pixels": Field(dict, "detector recall by the objects' visible pixel counts"),
        "rgbd": Field(dict, "the models on the RGB-D detector's maps, and their differences from RGB"),
        "parameters": Field(dict, "trainable parameters of each model"),
        "ablation": Field(dict, "the 2^3 ablation's variants: F1 and AP of every run"),
        "ablation_effects": Field(dict, "the ablation's main effects, with intervals"),
        "by_difficulty": Field(dict, "F1 on the edges of each difficulty tag, per family and model"),
        "physical": Field(dict, "per family: the models' scores against the lift label"),
        "inference_time_vs_n": Field(dict, "prediction time against the object count, and its power-law fit"),
        "graph_threshold": Field(dict, "per family: the detector score threshold the relationship modules receive boxes "
                                 "from (the GT-trained GN's best validation edge F1, the best held-out box F1, or "
                                 "given), and at each rule's threshold the GN's end-to-end F1 on validation and test, "
                                 "the box F1, the obstructed recall and the boxes kept", parse=mapping(GraphThreshold.from_dict)),
        "detections_first_declared": Field((dict, type(None)), "the GN trained on detections − on ground truth as "
                                           "first declared (F1 difference, `bin`; None: not run)"),
        "fold_detectors": Field(dict, "the cross-fitting detectors: training scenes, iterations, seconds, held-out AP, "
                                "NMS and score threshold"),
        "detection_trained": Field(dict, "per family and arm (model/training boxes): test F1 of every run with both "
                                   "box kinds, and the comparisons against the ground-truth-trained runs", parse=mapping(DetectionTrained.from_dict)),
        "error_types": Field(dict, "per family and arm: the test scenes' true positives and false positives and "
                             "negatives of each type (which endpoints the detector found), first run"),
        "end_to_end": Field(dict, "per family: the best arm (chosen on validation), its test F1 with the detector's "
                            "boxes, the GT-box F1, the ceiling, the detector's obstructed recall and AP", parse=mapping(EndToEnd.from_dict)),
        "gap_steps": Field(dict, "per family and GN arm (ground-truth- and detection-trained): test F1 on box sets "
                           "from the ground truth's to the detector's, one change at a time, each against the one before",
                           parse=mapping(mapping(GapSteps.from_dict))),
        "unassigned_detections": Field(dict, "per family: the kept test boxes assigned to no object, by how they lie on "
                                       "their nearest object"),
    },
    claims=(
        Claim(key="pred_boxes_lower_f1", where="§3.6, Figs 3.9–3.10", statement="F1 with predicted boxes lies far "
              "below F1 with ground-truth boxes (ours: the graph network on the test scenes, both kinds of boxes). The "
              "metric counts the detector's misses as edge errors, so this holds by construction (notebook 01).",
              thesis="large gap between GT-box and predicted-box F1", ours=box_gap_ours, verdict=box_gap_verdict,
              kind="design"),
        Claim(key="gap_not_only_detector", where="§3.6, the gap's causes", statement="The gap is not the detector's "
              "alone: on the same detector boxes the graph network trained on ground-truth boxes stays below a perfect "
              "relationship module (the thesis names this train/test mismatch as one cause of the gap; ours: `bin` "
              "primary, `table` secondary). No module beats a perfect one, so the direction holds by construction and "
              "the size alone is judged: agrees only when the whole interval lies above δ; negligible would mean the "
              "GN reaches the ceiling within δ.",
              thesis="one cause among several", ours=ceiling_ours, short="perfect module − GN, detector's boxes",
              primary=ceiling("bin"), primary_label="perfect module − GN, `bin`", secondary=ceiling_secondary,
              unit="F1", smallest_effect=F1_DELTA, smallest_effect_reason=F1_DELTA_REASON,
              direction_by_construction=True, revisions=REVISIONS["gap_not_only_detector"]),
        Claim(key="detections_close_gap", where="§3.6, the gap's causes: training boxes",
              statement="Training the relationship modules on the boxes the detector finds on the training scenes "
              "(cross-fitted: by a detector that never saw them) instead of ground-truth boxes raises the GN's F1 with "
              "the detector's boxes on the test scenes, since the thesis names the mismatch between training and test "
              "boxes as one cause of the gap (ours: ln of the ratio of the two F1s, `bin` primary; `table` and, where "
              "baseline_detection_runs > 0, the baseline secondary). " + DETECTORS_NOTE,
              thesis="named as a cause, not tested", ours=detections_ours, kind="beyond",
              short="GN, detection- / GT-trained, detector's boxes", primary=trained_on("gn_detections_vs_gt", "bin"),
              primary_label="ln(F1 of the GN trained on detections / on ground truth), `bin`",
              secondary=trained_secondary("gn_detections_vs_gt"), unit="ln F1 ratio", smallest_effect=RATIO_DELTA,
              smallest_effect_reason=RATIO_DELTA_REASON, revisions=REVISIONS["detections_close_gap"]),
        Claim(key="mix_closes_gap", where="§3.6, the gap's causes: training boxes (mix)",
              statement="Training the GN on the ground-truth boxes and the cross-fitted detections of the training "
              "scenes together raises its F1 with the detector's boxes on the test scenes over training on "
              "ground-truth boxes alone: the same question as training on detections only, without removing the "
              "positive labels of the pairs the detector misses (ours: ln of the ratio of the two F1s, `bin` "
              "primary, `table` secondary). " + DETECTORS_NOTE,
              thesis="named as a cause, not tested", ours=mix_ours, kind="beyond",
              short="GN, mix- / GT-trained, detector's boxes", primary=trained_on("gn_mix_vs_gt", "bin"),
              primary_label="ln(F1 of the GN trained on ground truth and detections / on ground truth), `bin`",
              secondary=trained_secondary("gn_mix_vs_gt"), unit="ln F1 ratio", smallest_effect=RATIO_DELTA,
              smallest_effect_reason=RATIO_DELTA_REASON),
        Claim(key="gn_beats_baseline_bin", where="§3.6, Fig 3.9", statement="The graph network beats the VMRN-like "
              "baseline in F1 with predicted boxes on synthetic bins (ours: on test scenes, thresholds chosen on "
              "validation).", thesis="GN above baseline over 10^5 iterations", ours=gn_ours("bin"),
              short="GN − baseline (bin)", primary=gn_primary("bin"), primary_label="predicted boxes",
              secondary=gn_secondary("bin"), unit="F1", smallest_effect=F1_DELTA,
              smallest_effect_reason=F1_DELTA_REASON, revisions=REVISIONS["gn_beats_baseline_bin"]),
        Claim(key="gn_beats_baseline_table", where="§3.6, Fig 3.10", statement="On the second data set (VMRD) the "
              "graph network is at least modestly better (our stand-in: the table family).",
              thesis="modest improvement", ours=gn_ours("table"), short="GN − baseline (table)",
              primary=gn_primary("table"), primary_label="predicted boxes", secondary=gn_secondary("table"),
              unit="F1", smallest_effect=F1_DELTA, smallest_effect_reason=F1_DELTA_REASON,
              revisions=REVISIONS["gn_beats_baseline_table"]),
        Claim(key="gn_beats_baseline_vmrd", where="§3.6, Fig 3.10 (VMRD)", statement="On VMRD itself (a researcher's "
              "run of notebook 03 with data_source = vmrd) the graph network is at least modestly better.",
              thesis="modest improvement", notebook="03_relationship_models-vmrd", ours=gn_ours("vmrd"),
              short="GN − baseline (VMRD)", primary=gn_primary("vmrd"), primary_label="predicted boxes",
              secondary=gn_secondary("vmrd"), unit="F1", smallest_effect=F1_DELTA,
              smallest_effect_reason=F1_DELTA_REASON, revisions=REVISIONS["gn_beats_baseline_vmrd"], optional=True),
    ),
    jobs=True,  # the detectors and every relationship run are jobs of thesislib.jobs
    prepare=_prepare_source,
    seed_help="base random seed; run k of a model uses seed + k, the detectors seed, the held-out lift scenes data seed "
              "seed + 1, the timing scenes seed * 1000000 + 900000 + n",
    device_help="auto | cpu | cuda: where the detector and the relationship modules train and predict",
)


# --------------------------------------------------------------------------- 09: picking order

def _picking_ours(m) -> str:
    pol = m.policies
    return ", ".join(f"{p.replace('_', ' ')} {v.success:.0%}" for p, v in pol.items()) + " success"


PICKING_PRIMARY = "gn_budget_vs_baseline_budget_success_found"  # the claim's primary comparison (issue 49)


def _picking_primary(m) -> Comparison:
    return m.comparisons[PICKING_PRIMARY]


def _picking_secondary(m) -> dict:
    return {m.comparisons.extra(k, "question", k): c for k, c in m.comparisons.items() if k != PICKING_PRIMARY}


def _rates_ok(text: str) -> bool:
    from .picking.dose import parse_rates

    try:
        parse_rates(text)
    except ValueError:
        return False
    return True


def _notebook_03(profile: str, name: str):
    return RELATIONSHIP_MODELS.params[name].default(profile)


# the policies notebook 09 plays at every profile
# every policy at smoke (each code path runs); at book the ones the claim's comparisons read; full adds closed loop
POLICIES_PLAYED = "oracle,gn_budget,baseline_budget,gn,baseline,gn_closed,baseline_closed,baseline_matched,depth,random,direct"
POLICIES_BOOK = "oracle,gn_budget,baseline_budget,gn,baseline,depth,random,direct"
POLICIES_FULL = "oracle,gn_budget,baseline_budget,gn,baseline,gn_closed,baseline_closed,depth,random,direct"

PICKING_ORDER = Chapter(
    notebook="09_picking_order",
    title="Beyond the thesis: does a better graph pick better?",
    thesis_chapter=3,
    params={
        "n_scenes": Param(int, smoke=2, book=12, full=300, low=1, high=999_999,
                          help="picking scenes per family: the first of notebook 03's test scenes"),
        "targets_per_scene": Param(int, smoke=2, book=2, full=2, low=1, high=20,
                                   help="obstructed objects per scene, each an episode (one on a cycle first)"),
        "model_runs": Param(int, smoke=1, book=5, full=5, low=1, high=50, help="seeds of each learned model (notebook "
                            "03's runs 0, 1, ...), each a run of its policies"),
        "policies": Param(str, smoke=POLICIES_PLAYED, book=POLICIES_BOOK, full=POLICIES_FULL,
                          help="policies compared, separated by commas (names of picking.policies.POLICIES)"),
        "calibration_scenes": Param(int, smoke=2, book=12, full=200, low=1, high=999_999,
                                    help="validation scenes per family that match the baseline's threshold to the GN's"),
        "dose_rates": Param(str, smoke="1", book="0.25,0.5,1", full="0.1,0.25,0.5,0.75,1",
                            help="rates of injected graph errors, per true edge, separated by commas, in (0, 1]"),
        "settle_steps": Param(int, smoke=120, book=240, full=240, low=0, high=10_000,
                              help="simulation steps (240 a second) the scene settles after each removal"),
        "max_picks": Param(int, smoke=30, book=30, full=30, low=0, high=1000,
                           help="removals before the target is lifted, at most"),
        # one worker's peak memory (MiB), not measured as a whole episode job: a job holds notebook 03's
        # detector and models (its training step peaks at 652 MiB) and one scene's simulation (141 MiB)
        "workers": Param.workers(smoke_mib=1000, book_mib=1500, full_mib=1500,
                                 help="episode jobs side by side (default: the cores this process may use, capped by memory)"),
    },
    constraints=(
        Constraint(lambda p: p["n_scenes"] <= _notebook_03(p["profile"], "n_test"),
         "n_scenes must be at most notebook 03's n_test at this profile (the picking scenes are its test scenes)", ('n_scenes', 'profile')),
        Constraint(lambda p: p["calibration_scenes"] <= _notebook_03(p["profile"], "n_val"),
         "calibration_scenes must be at most notebook 03's n_val at this profile (they are its validation scenes)",
         ('calibration_scenes', 'profile')),
        Constraint(lambda p: p["model_runs"] <= _notebook_03(p["profile"], "runs"),
         "model_runs must be at most notebook 03's runs at this profile (the learned policies use its trained models)", ('model_runs', 'profile')),
        Constraint(lambda p: _rates_ok(p["dose_rates"]), "dose_rates must be distinct numbers in (0, 1] separated by "
                   "commas", ("dose_rates",)),
        Constraint(lambda p: names_ok(p["policies"], POLICIES),
         "policies must be distinct values of " + ", ".join(POLICIES) + " separated by commas", ('policies',)),
    ),
    options={"data_dir": Option("data/binpicking", "notebook 03's cache of data sets, detectors and relationship models",
                                check=non_empty_path)},
    metrics={
        "device": Field(str, "where the models predicted"),
        "upstream": Field(dict, "notebook 03's parameters at this profile that the picking scenes and models come from"),
        "detector": Field(dict, "the detector read from notebook 03's cache, and its score threshold"),
        "models": Field(dict, "the relationship models read from (or trained into) notebook 03's cache"),
        "episodes": Field(list, "every episode's scene: family, seed, target, object count, objects to clear first, "
                                "difficulty tags"),
        "matching": Field(dict, "per family: each seed's edge thresholds and mean planned removals on the validation "
                                "scenes, the GN's, the baseline's and the matched baseline's"),
        "policies": Field(dict, "per policy: success, removals, unnecessary removals, disturbance, with intervals",
                          parse=mapping(PolicyScores.from_dict)),
        "comparisons": Field(dict, "the policies' comparisons (thesislib.stats): effect, interval, verdict",
                             parse=comparisons),
        "by_group": Field(dict, "success per policy by difficulty tag and by family"),
        "budget_shortfall": Field(dict, "per budget policy: the share of its found-target episodes in which it removed "
                                        "fewer objects than the oracle (too few candidates)"),
        "dose_response": Field(dict, "the oracle's plan on the true graph with errors injected near and far from the "
                                     "target at each rate: F1, success, removals, success against the oracle's"),
        "outcomes": Field(dict, "per policy: every episode's outcome"),
        "seconds": Field(dict, "seconds spent on the models (reading or training) and on the episodes"),
        "summary": SUMMARY,
    },
    claims=(
        Claim(key="better_graph_picks_better", where="§3.6, §5, beyond", statement="A relationship model with a better "
              "F1 should also pick better: cleared by the graph network's predicted graph before lifting the target, "
              "the target is picked more often than by the baseline's when both remove as many objects (ours: "
              "open-loop, the same simulated episodes and seeds, each model's k likeliest ancestors of the target with "
              "k the oracle's removals in that episode, on the episodes whose target the shared detector found).",
              thesis="not tested (the thesis scores graphs, not picks)", ours=_picking_ours,
              short="GN − baseline, picking success", primary=_picking_primary,
              primary_label="GN − baseline, open-loop success at the oracle's budget, target found",
              secondary=_picking_secondary,
              unit="success rate", smallest_effect=0.05, smallest_effect_reason="one episode in twenty picked or "
              "failed: the smallest change in success a bin-picking cell would notice over a shift", kind="beyond",
              revisions=REVISIONS["better_graph_picks_better"]),
    ),
    jobs=True,  # its episodes, and notebook 03's runs it reads, are jobs of thesislib.jobs
    seed_help="notebook 03's base seed (its models' seeds, its data sets); the targets are drawn from it too",
    device_help="auto | cpu | cuda: where the detector and the relationship models predict (and train, if not cached)",
)
