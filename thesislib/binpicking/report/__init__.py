"""What notebook 03 reports, computed from its jobs' outputs (:mod:`thesislib.binpicking.pipeline`),
one module per idea:

- :mod:`~thesislib.binpicking.report.scores` -- the data, the detector's scores, each run's metrics
  and the comparisons of the ground-truth-trained models (no model is run);
- :mod:`~thesislib.binpicking.report.arms` -- the arms of
  :data:`~thesislib.binpicking.relations.arms.ARMS` compared, and the end-to-end headline;
- :mod:`~thesislib.binpicking.report.graph_threshold` -- the detector score threshold chosen for the
  graph (end-to-end F1 on validation) and both thresholds' numbers;
- :mod:`~thesislib.binpicking.report.tables` and :mod:`~thesislib.binpicking.report.figures` -- what
  the notebook shows.

The functions that run trained models (:mod:`thesislib.binpicking.relations.evaluation`), the gap
analysis (:mod:`thesislib.binpicking.relations.gap`) and the ablation's
(:mod:`thesislib.binpicking.relations.ablation`) live beside the models; their public names are
re-exported here so that the notebook reads ``report.<name>`` for everything it reports.
"""

from ..relations.ablation import (ABLATION_VARIANTS, ablation_name, ablation_metrics, ablation_effects)
from ..relations.evaluation import (TAGS, arm_error_types, difficulty_by_tag, lift_label_scores, metric_comparisons,
                                    timed_predictions, error_types, metric_comparison, typed_share, difficulty,
                                    physical_scores, prediction_times)
from ..relations.gap import (gap_analysis, GAP_STEPS, GAP_STEP_NAMES, gap_records, misses_removed, transfer_share,
                             gap_steps, UNASSIGNED_KINDS, UNASSIGNED_NAMES, unassigned_detections)
from .scores import (Detected, ablation_results, detector_results, fold_metrics, main_run_metrics, parameter_counts,
                     rgbd_results, trivial_and_coverage, visibility_recall, BOX_KINDS, data_summary, detector_scores, obstructed_recall, visibility_bins,
                     recall_by_visibility, run_metrics, family_comparisons, rgbd_metrics)
from .arms import (PRIMARY_ARM, PRIMARY_ARMS, SCALES, comparison_key, arm_scores, family_arms, exploratory_arms,
                   detection_comparisons, compare_f1_log_ratio, end_to_end, end_to_end_metrics,
                   first_declared_detections)
from .graph_threshold import (GRAPH_RULES, GRAPH_ARM, ChosenThreshold, graph_thresholds, threshold_entry,
                              graph_threshold_table, graph_threshold_lines)
from .tables import (MODEL_NAMES, input_name, detector_table, detector_line, fold_line, runs_table,
                     COMPARISON_NAMES, detection_table, error_table, gap_table, transfer_table,
                     unassigned_table, comparisons_table, rgbd_table, ablation_tables, metric_rows,
                     trivial_table, TAG_NAMES, difficulty_table, physical_table, timing_table, bin_centres,
                     data_table, metric_table)
from .figures import (FAMILY_COLOURS, MODEL_COLOURS, detector_figure, detections_figure, curves_figure,
                      timing_figure)
