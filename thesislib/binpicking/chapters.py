"""The chapter objects of notebooks 02 (simulated bins), 03 (relationship models) and 09 (picking
order): their parameters, metrics, claims."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from ..claims import Claim, stated
from ..profiles import SUMMARY, Chapter, Constraint, Field, Option, Param, counts_ok, names_ok, non_empty_path
from ..typed_results import Record, comparisons, field, mapping, number, numbers
from ..stats import Comparison
from ..style import span
from .picking.policies import POLICIES


def _optional(parse: Callable) -> Callable:
    return lambda value: None if value is None else parse(value)


# --------------------------------------------------------------------------- the typed views of their metrics

@dataclass(frozen=True)
class SceneStatistics(Record):
    """Notebook 02's label statistics of one family (``metrics["statistics"][family]``)."""

    scenes: int
    objects_per_scene: dict
    edges_per_scene: dict
    class_imbalance: dict
    scenes_with_two_cycle: float
    scenes_with_longer_cycle: float
    edges_in_two_cycle: float
    edges_with_occluded_boundary: float
    edges_with_boundary_over_half_covered: float
    edges_thesis_occluded_pattern: float
    edges_small_overlap: float


@dataclass(frozen=True)
class RunScores(Record):
    """One model's runs on one family (``metrics["f1"][family][kind]``): per run, the final curve
    values, test F1 and thresholds with both kinds of box, test AP with ground-truth boxes, and test
    F1 with the fragments left out (``None`` where fragments are not known)."""

    train: list = field(numbers)
    val_pred_boxes: list = field(numbers)
    val_gt_boxes: list = field(numbers)
    test_pred_boxes: list = field(numbers)
    test_gt_boxes: list = field(numbers)
    threshold_pred_boxes: list = field(numbers)
    threshold_gt_boxes: list = field(numbers)
    test_ap_gt_boxes: list = field(numbers)
    test_pred_boxes_no_fragments: list | None = field(_optional(numbers))


@dataclass(frozen=True)
class PredictorScores(Record):
    """A trivial or perfect predictor's typed counts and scores (``metrics["trivial"][family][boxes][name]``)."""

    tp: int
    fp: dict
    fn: dict
    tn: dict
    images: int
    precision: float = field(number)
    recall: float = field(number)
    f1: float = field(number)


@dataclass(frozen=True)
class ArmScores(Record):
    """One arm's runs (model and training boxes): validation and test F1 with the detector's boxes,
    test F1 with ground-truth boxes, the per-scene test counts ``(runs, scenes, 3)``."""

    val_pred_boxes: list = field(numbers)
    test_pred_boxes: list = field(numbers)
    test_gt_boxes: list = field(numbers)
    counts_pred: list


@dataclass(frozen=True)
class DetectionTrained(Record):
    """A family's arms (``metrics["detection_trained"][family]``) and each detection-trained arm
    against its model's ground-truth-trained one."""

    arms: dict = field(mapping(ArmScores.from_dict))
    comparisons: dict = field(comparisons)


@dataclass(frozen=True)
class EndToEnd(Record):
    """A family's end-to-end headline (``metrics["end_to_end"][family]``, issue 31's keys)."""

    best_arm: str
    pred_box_f1: float = field(number)
    pred_box_f1_runs: list = field(numbers)
    gt_box_f1: float = field(number)
    ceiling: float = field(number)
    obstructed_recall: float = field(number)
    ap50: float = field(number)
    share_of_gt_box_f1: float | None = field(number)
    share_of_ceiling: float | None = field(number)


@dataclass(frozen=True)
class StepScore(Record):
    f1: float = field(number)
    f1_runs: list = field(numbers)


@dataclass(frozen=True)
class TransferShare(Record):
    """What a module that transferred perfectly to the detector's boxes would keep
    (``report.transfer_share``): its precision and recall with ground-truth boxes, the share of true
    edges whose objects are both found, the F1 after the misses and its share of the ceiling."""

    precision: float = field(number)
    recall: float = field(number)
    found_share: float = field(number)
    f1: float = field(number)
    share_of_ceiling: float = field(number)


@dataclass(frozen=True)
class GapSteps(Record):
    """One arm of a family from ground-truth to detector boxes (``metrics["gap_steps"][family][arm]``):
    each step's F1, each step against the one before, and the formula's perfect transfer."""

    steps: dict = field(mapping(StepScore.from_dict))
    comparisons: dict = field(comparisons)
    transfer: TransferShare = field(TransferShare.from_dict)


@dataclass(frozen=True)
class PolicyScores(Record):
    """One picking policy's episodes (``metrics["policies"][policy]``): means, and the intervals of
    four of them."""

    success: float = field(number)
    removed: float = field(number)
    unnecessary: float = field(number)
    disturbance_m: float = field(number)
    failed_picks: float = field(number)
    episodes: int
    runs: int
    success_interval: dict
    removed_interval: dict
    unnecessary_interval: dict
    disturbance_m_interval: dict
    target_missed: float = field(number)
    stopped_at_max_picks: int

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
    params={
        "n_scenes": Param("int", 16, 240, 5000, "scenes simulated per family (bin, table); notebook 03 trains on them",
                          low=1, high=999_999),
        "image_size": Param("int", 128, 256, 256, "rendered image side in pixels", low=64, high=1024),
        "n_physical": Param("int", 2, 12, 200, "scenes per family also labelled by lifting each object", low=0),
        "workers": Param("int", 2, 2, 2, "processes simulating scenes in parallel", low=1, high=64),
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
        Claim("two_cycles_missing", "§3.2, §3.6", "Real clutter has 2-cycles, which MetaGraspNetV2's and VMRD's "
              "labels lack.", "2-cycles absent from the labels", "02_bin_scenes", _two_cycles_ours, _two_cycles_verdict,
              kind="design"),
    ),
    seed_help="base random seed; scene k of a data set uses seed * 1000000 + k",
    device_help="auto | cpu | cuda (the simulator runs on the CPU only)",
    cpu_only=True,
)


# --------------------------------------------------------------------------- 03: relationship models

def _mean(values) -> float:
    return sum(values) / len(values)


def _box_gap_ours(m) -> str:
    f = m.f1
    return "; ".join(f"`{family}`: GN {_mean(f[family]['gn'].test_gt_boxes):.3f} with GT boxes vs "
                     f"{_mean(f[family]['gn'].test_pred_boxes):.3f} with predicted boxes" for family in f)


def _box_gap_verdict(m) -> str:
    return "; ".join(f"`{family}`: " + stated(c["gn_gt_vs_pred_boxes"], "F1")
                     for family, c in m.comparisons.items())


def _gn_ours(family: str) -> Callable:
    def ours(m) -> str:
        gn, baseline, c = m.f1[family]["gn"], m.f1[family]["baseline"], m.comparisons[family]
        return (f"`{family}`, test F1 with predicted boxes: GN {span(gn.test_pred_boxes)} vs baseline "
                f"{span(baseline.test_pred_boxes)}; with GT boxes {span(gn.test_gt_boxes)} vs "
                f"{span(baseline.test_gt_boxes)}, {stated(c['f1_gt_boxes'], 'F1')}; "
                f"AP (GT boxes) {span(gn.test_ap_gt_boxes)} vs {span(baseline.test_ap_gt_boxes)}")
    return ours


def _gn_primary(family: str) -> Callable:
    # run k of both models shares seed k and the test scenes: paired by run and by scene
    return lambda m: m.comparisons[family]["f1_pred_boxes"]


def _gn_secondary(family: str) -> Callable:
    return lambda m: {"GN − baseline, ground-truth boxes": m.comparisons[family]["f1_gt_boxes"]}


def _ceiling_ours(m) -> str:
    f = m.f1
    return "; ".join(f"`{family}`: GN {_mean(f[family]['gn'].test_pred_boxes):.3f} against a perfect module's "
                     f"{m.trivial[family]['pred']['oracle'].f1:.3f} on the same detector boxes" for family in f)


def _ceiling(family: str) -> Callable:
    return lambda m: m.comparisons[family]["ceiling_vs_gn_pred_boxes"]


def _ceiling_secondary(m) -> dict:
    return {f"`{family}`": c["ceiling_vs_gn_pred_boxes"] for family, c in m.comparisons.items() if family != "bin"}


def _detections_ours(m) -> str:
    def arm(family: str, name: str) -> str:
        return f"{_mean(m.detection_trained[family].arms[name].test_pred_boxes):.3f}"
    return "; ".join(f"`{family}`: GN {arm(family, 'gn/detections')} trained on detections vs "
                     f"{arm(family, 'gn/gt')} on ground truth, both with the detector's boxes"
                     for family in m.detection_trained)


def _detections(family: str) -> Callable:
    return lambda m: m.detection_trained[family].comparisons["gn_detections_vs_gt"]


def _detections_secondary(m) -> dict:
    return {f"`{family}`" + ("" if name.startswith("gn_detections") else f", {name.split('_')[0]}, "
                             f"{name.split('_')[1]}"): c
            for family, t in m.detection_trained.items() for name, c in t.comparisons.items()
            if (family, name) != ("bin", "gn_detections_vs_gt") and c.verdict != "exploratory"}


def _prepare_source(params: dict) -> dict:
    from .sources import prepare_run  # the chapter object stays light: no torch at import

    return prepare_run(params)


# δ of every F1 claim of notebook 03, declared before any run
F1_DELTA = 0.03
F1_DELTA_REASON = ("3 F1 points: about one edge decision in thirty, the smallest gain that would change the "
                   "picking order of a typical cluttered scene of 10-20 edges")


RELATIONSHIP_MODELS = Chapter(
    notebook="03_relationship_models",
    title="The VMRN-like baseline against the graph network (Sections 3.4-3.6)",
    params={
        "n_scenes": Param("int", 16, 240, 5000, "scenes per family (the data sets of notebook 02); the last n_val + "
                          "n_test are held out", low=8, high=999_999),
        "image_size": Param("int", 128, 256, 256, "rendered image side in pixels", low=64, high=1024),
        "n_val": Param("int", 3, 40, 500, "validation scenes per family (before the test scenes): curves and decision "
                       "thresholds", low=1, high=999_999),
        "n_test": Param("int", 3, 40, 500, "test scenes per family (the last ones): every reported score; nothing is "
                        "chosen on them", low=1, high=999_999),
        "families": Param("str", "bin,table", "bin,table", "bin,table", "families trained and compared, from bin, "
                          "table, separated by commas (the thesis: two data sets)"),
        "ablation_family": Param("str", "bin", "bin", "bin", "family of the 2^3 ablation (one of families)",
                                 choices=FAMILY_NAMES),
        "detector_iterations": Param("int", 4, 1500, 20000, "training batches (4 images) of the one detector, on both "
                                     "families", low=1),
        "detector_width": Param("int", 16, 48, 64, "the detector backbone's width (channels of its first stride-4 "
                                "convolutions; its stride-8 map has 4 x width before the 256-channel projection)",
                                low=4, high=256),
        "detector_lr": Param("float", 0.04, 0.04, 0.04, "the detector's peak learning rate at batch 4 (SGD, warm-up, "
                             "cosine; from the sweep of benchmarks/detector_schedule.py on the validation scenes)",
                             low=1e-5, high=1.0),
        "detector_precision": Param("str", "fp32", "fp32", "fp32", "arithmetic of the detector's training: fp32 (the "
                                    "same numbers on every CPU of a kind), bf16 (mixed precision: faster where the CPU "
                                    "has AVX-512 BF16 or AMX, different numbers), or auto (bf16 where the device "
                                    "computes it natively)", choices=("auto", "bf16", "fp32")),
        "detector_threads": Param("int", 1, 2, 1, "torch threads of each detector's training (a fixed number, part "
                                  "of its cache key: a run's numbers do not depend on the machine; the detectors train "
                                  "side by side, so this times the detectors trained may not exceed workers)",
                                  low=1, high=64),
        "detector_holdout": Param("int", 2, 16, 200, "training scenes per family held out from the detector: its "
                                  "learning curve and its score threshold", low=1, high=999_999),
        "detector_nms": Param("float", None, None, None, "IoU of the detector's non-maximum suppression of boxes (None: "
                              "the best mean AP on the held-out training scenes among 0.5, 0.6, 0.7; torchvision's "
                              "default is 0.5, which can suppress an obstructed object behind its obstructor: "
                              "benchmarks/detector_operating_point.py)",
                              low=0.1, high=0.95, optional=True),
        "detector_folds": Param("int", 2, 2, 2, "cross-fitting folds: a detector per fold trains on the detector's "
                                "training scenes outside it and finds the boxes that the detection-trained "
                                "relationship modules learn from on the fold's scenes", low=2, high=10),
        "fold_iterations": Param("int", 4, 750, 20000, "training batches of each fold detector (book: half the "
                                 "headline's, the same epochs over half the scenes with two folds; full: the "
                                 "headline's)", low=1),
        "detection_runs": Param("int", 1, 5, 5, "seeds of each relationship model trained on the cross-fitted "
                                "detections, per family (0: none; run k pairs with the ground-truth-trained run k)",
                                low=0, high=50),
        "mix_runs": Param("int", 1, 1, 5, "seeds of the GN trained on ground-truth and detected boxes together, per "
                          "family (exploratory below detection_runs' count)", low=0, high=50),
        "fragment_pixels": Param("int", 100, 100, 100, "objects with fewer visible pixels (at 256 x 256) are ignored "
                                 "regions of the detector's loss (0: none)", low=0, high=65_536),
        "iterations": Param("int", 6, 400, 100000, "training batches (4 scenes) of each relationship model (the "
                            "thesis: about 10^5)", low=1),
        "ablation_iterations": Param("int", 4, 150, 100000, "training batches of each ablation variant (equal to "
                                     "iterations: the full model's runs are reused as its first seeds)", low=1),
        "runs": Param("int", 1, 5, 5, "seeds of each relationship model per family (the thesis: 3 and 2)", low=1, high=50),
        "ablation_runs": Param("int", 2, 5, 5, "seeds of each of the 2^3 ablation variants", low=1, high=50),
        "rgbd_runs": Param("int", 1, 0, 5, "seeds of each relationship model on the RGB-D detector's maps, beyond the "
                           "thesis (0: no RGB-D rows; fewer than runs: exploratory)", low=0, high=50),
        "checkpoints": Param("int", 2, 5, 20, "evaluations along each training curve, after iteration 0", low=1, high=1000),
        "width": Param("int", 8, 16, 64, "channels of the relationship modules' maps after the first 1x1 convolution "
                       "(the thesis: 256)", low=2, high=256),
        "margin": Param("float", 2.0, 4.0, 4.0, "the margin ε_m of B∩m, in pixels", low=0.0, high=64.0),
        "imbalance": Param("str", "ratio", "ratio", "ratio", "loss weight of positive pairs: the negative/positive "
                           "ratio, its square root, or 1", choices=("ratio", "sqrt", "none")),
        "score_threshold": Param("float", None, None, None, "detector score from which a box is an object for the "
                                 "relationship modules (None: the best box F1 on the held-out training scenes)",
                                 low=0.0, high=1.0, optional=True),
        "timing_objects": Param("str", "2,4", "2,4,8,12,16,20,25,30", "2,4,8,12,16,20,25,30", "object counts of the "
                                "prediction-time scenes, integers in [2, 60] separated by commas"),
        "n_physical": Param("int", 1, 8, 100, "held-out scenes per family also labelled by lifting each object",
                            low=0, high=10_000),
        "workers": Param("int", 2, 2, 2, "processes simulating scenes, and training the detectors and the "
                         "relationship runs side by side (one thread each)", low=1, high=64),
    },
    constraints=(
        Constraint(lambda p: p["n_val"] + p["n_test"] + p["detector_holdout"] <= p["n_scenes"] - 4,
         "n_val, n_test and detector_holdout must leave the detector at least 4 training scenes "
         "(n_val + n_test + detector_holdout <= n_scenes - 4)", ('n_val', 'n_test', 'detector_holdout', 'n_scenes')),
        Constraint(lambda p: names_ok(p["families"], FAMILY_NAMES), "families must be distinct values of bin, table separated by commas", ('families',)),
        Constraint(lambda p: p["ablation_family"] in p["families"].split(","), "ablation_family must be one of families", ('ablation_family', 'families')),
        Constraint(lambda p: p["checkpoints"] <= p["iterations"], "checkpoints must be at most iterations", ('checkpoints', 'iterations')),
        Constraint(lambda p: counts_ok(p["timing_objects"], 2, 60), "timing_objects must be integers in [2, 60] separated by commas", ('timing_objects',)),
        Constraint(lambda p: p["detector_threads"] * (1 + (p["rgbd_runs"] > 0)) <= p["workers"],
         "detector_threads times the detectors trained (2 with rgbd_runs > 0, else 1) may not exceed workers: two "
         "torch processes that share cores slow each other many times over", ('detector_threads', 'rgbd_runs', 'workers')),
        Constraint(lambda p: max(p["detection_runs"], p["mix_runs"]) <= p["runs"], "detection_runs and mix_runs must be "
                   "at most runs (each is paired with the ground-truth-trained run of its seed)",
                   ('detection_runs', 'mix_runs', 'runs')),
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
        Claim("pred_boxes_lower_f1", "§3.6, Figs 3.9–3.10", "F1 with predicted boxes lies far below F1 with "
              "ground-truth boxes (ours: the graph network on the test scenes, both kinds of boxes). The metric "
              "counts the detector's misses as edge errors, so this holds by construction (notebook 01).",
              "large gap between GT-box and predicted-box F1", "03_relationship_models", _box_gap_ours, _box_gap_verdict,
              kind="design"),
        Claim("gap_not_only_detector", "§3.6, the gap's causes", "The gap is not the detector's alone: on the same "
              "detector boxes the graph network trained on ground-truth boxes stays below a perfect relationship "
              "module (the thesis names this train/test mismatch as one cause of the gap; ours: `bin` primary, "
              "`table` secondary). No module beats a perfect one, so the direction holds by construction; what "
              "can fail is the size: negligible would mean the GN reaches the ceiling within δ.",
              "one cause among several", "03_relationship_models", _ceiling_ours,
              short="perfect module − GN, detector's boxes", primary=_ceiling("bin"),
              primary_label="perfect module − GN, `bin`", secondary=_ceiling_secondary,
              unit="F1", smallest_effect=F1_DELTA, smallest_effect_reason=F1_DELTA_REASON),
        Claim("detections_close_gap", "§3.6, the gap's causes: training boxes", "Training the relationship modules on the boxes "
              "the detector finds on the training scenes (cross-fitted: by a detector that never saw them) instead of "
              "ground-truth boxes raises the GN's F1 with the detector's boxes on the test scenes, since the thesis "
              "names the mismatch between training and test boxes as one cause of the gap (ours: `bin` primary; "
              "`table` and the baseline secondary).", "named as a cause, not tested", "03_relationship_models",
              _detections_ours, kind="beyond", short="GN, detection- − GT-trained, detector's boxes",
              primary=_detections("bin"), primary_label="GN trained on detections − on ground truth, `bin`",
              secondary=_detections_secondary, unit="F1", smallest_effect=F1_DELTA,
              smallest_effect_reason=F1_DELTA_REASON),
        Claim("gn_beats_baseline_bin", "§3.6, Fig 3.9", "The graph network beats the VMRN-like baseline in "
              "F1 with predicted boxes on synthetic bins (ours: on test scenes, thresholds chosen on validation).",
              "GN above baseline over 10^5 iterations", "03_relationship_models", _gn_ours("bin"),
              short="GN − baseline (bin)", primary=_gn_primary("bin"), primary_label="predicted boxes",
              secondary=_gn_secondary("bin"), unit="F1",
              smallest_effect=F1_DELTA, smallest_effect_reason=F1_DELTA_REASON),
        Claim("gn_beats_baseline_table", "§3.6, Fig 3.10", "On the second data set (VMRD) the graph network is "
              "at least modestly better (our stand-in: the table family).", "modest improvement",
              "03_relationship_models", _gn_ours("table"), short="GN − baseline (table)", primary=_gn_primary("table"),
              primary_label="predicted boxes",
              secondary=_gn_secondary("table"), unit="F1", smallest_effect=F1_DELTA,
              smallest_effect_reason=F1_DELTA_REASON),
        Claim("gn_beats_baseline_vmrd", "§3.6, Fig 3.10 (VMRD)", "On VMRD itself (a researcher's run of notebook 03 "
              "with data_source = vmrd) the graph network is at least modestly better.", "modest improvement",
              "03_relationship_models-vmrd", _gn_ours("vmrd"), short="GN − baseline (VMRD)", primary=_gn_primary("vmrd"),
              primary_label="predicted boxes", secondary=_gn_secondary("vmrd"), unit="F1", smallest_effect=F1_DELTA,
              smallest_effect_reason=F1_DELTA_REASON, optional=True),
    ),
    jobs=True,  # the detectors and every relationship run are jobs of thesislib.jobs
    prepare=_prepare_source,
    seed_help="base random seed; run k of a model uses seed + k, the held-out lift scenes data seed seed + 1",
    device_help="auto | cpu | cuda: where the detector and the relationship modules train and predict",
)


# --------------------------------------------------------------------------- 09: picking order

def _picking_ours(m) -> str:
    pol = m.policies
    return ", ".join(f"{p.replace('_', ' ')} {v.success:.0%}" for p, v in pol.items()) + " success"


def _picking_primary(m) -> Comparison:
    return m.comparisons["gn_vs_baseline_matched_success"]


def _picking_secondary(m) -> dict:
    return {m.comparisons.extra(k, "question", k): c for k, c in m.comparisons.items()
            if k != "gn_vs_baseline_matched_success"}


def _notebook_03(profile: str, name: str):
    return RELATIONSHIP_MODELS.params[name].default(profile)


PICKING_ORDER = Chapter(
    notebook="09_picking_order",
    title="Beyond the thesis: does a better graph pick better?",
    params={
        "n_scenes": Param("int", 2, 16, 300, "picking scenes per family: the first of notebook 03's test scenes (one "
                          "target each)", low=1, high=999_999),
        "model_runs": Param("int", 1, 5, 5, "seeds of each learned model (notebook 03's runs 0, 1, ...), each a run of "
                            "its policies", low=1, high=50),
        "policies": Param("str", *(("oracle,gn,baseline,gn_closed,baseline_closed,baseline_matched,depth,random,direct",) * 3),
                          "policies compared, from " + ", ".join(POLICIES) + ", separated by commas"),
        "calibration_scenes": Param("int", 2, 12, 200, "validation scenes per family (notebook 03's) on which the "
                                    "baseline's edge threshold is matched to remove as many objects as the GN's",
                                    low=1, high=999_999),
        "settle_steps": Param("int", 120, 240, 240, "simulation steps (240 a second) the scene settles after each removal",
                              low=0, high=10_000),
        "max_picks": Param("int", 30, 30, 30, "removals before the target is lifted, at most", low=0, high=1000),
        "workers": Param("int", 2, 2, 2, "episode jobs played side by side, one thread each", low=1, high=64),
    },
    constraints=(
        Constraint(lambda p: p["n_scenes"] <= _notebook_03(p["profile"], "n_test"),
         "n_scenes must be at most notebook 03's n_test at this profile (the picking scenes are its test scenes)", ('n_scenes', 'profile')),
        Constraint(lambda p: p["calibration_scenes"] <= _notebook_03(p["profile"], "n_val"),
         "calibration_scenes must be at most notebook 03's n_val at this profile (they are its validation scenes)",
         ('calibration_scenes', 'profile')),
        Constraint(lambda p: p["model_runs"] <= _notebook_03(p["profile"], "runs"),
         "model_runs must be at most notebook 03's runs at this profile (the learned policies use its trained models)", ('model_runs', 'profile')),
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
        "outcomes": Field(dict, "per policy: every episode's outcome"),
        "seconds": Field(dict, "seconds spent on the models (reading or training) and on the episodes"),
        "summary": SUMMARY,
    },
    claims=(
        Claim("better_graph_picks_better", "§3.6, §5, beyond", "A relationship model with a better F1 should also "
              "pick better: the graph network's predicted graph, cleared before lifting the target, succeeds more "
              "often than the baseline's when both remove as many objects (ours: open-loop, the same simulated "
              "episodes and seeds, the baseline's edge threshold matched to the GN's removals on validation scenes).",
              "not tested (the thesis scores graphs, not picks)", "09_picking_order", _picking_ours,
              short="GN − baseline, picking success", primary=_picking_primary,
              primary_label="GN − baseline, open-loop success at matched removals", secondary=_picking_secondary,
              unit="success rate", smallest_effect=0.05, smallest_effect_reason="one episode in twenty picked or "
              "failed: the smallest change in success a bin-picking cell would notice over a shift", kind="beyond"),
    ),
    jobs=True,  # its episodes, and notebook 03's runs it reads, are jobs of thesislib.jobs
    seed_help="notebook 03's base seed (its models' seeds, its data sets); the targets are drawn from it too",
    device_help="auto | cpu | cuda: where the detector and the relationship models predict (and train, if not cached)",
)
