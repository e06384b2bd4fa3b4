"""Notebook 03's experiment as jobs (:mod:`thesislib.jobs`), shared with notebook 09, which picks
with the very models notebook 03 trained and reports on.

Kinds of job, each a module-level function of a small JSON spec whose content key names its
output folder under ``<data_dir>/jobs/`` (so a later build, notebook 09, or a cluster node reads a
finished job instead of running it again):

- :func:`~.detector_jobs.detector_job` -- the one detector of all families for ``channels`` 3 (RGB)
  or 4 (RGB-D), trained (or read from its own cache, :func:`~.detector_jobs.chapter_detector`) with
  its score threshold, and what the relationship modules see of every scene of every family: the
  backbone's half-precision maps, the detector's boxes on the validation and test scenes, and the
  labels;
- :func:`~.detector_jobs.fold_detector_job` -- a cross-fitting detector, trained outside its fold of
  the detector's training scenes, and its boxes on the fold (what the arms that learn from
  detections train on);
- :func:`~.relation_jobs.relation_job` -- one seed of one relationship model variant
  (:class:`~.relation_jobs.RelationSettings`: the baseline or the GN with the ablation's switches)
  on one family of a detector job's records, trained on the boxes its arm names, its decision
  thresholds chosen on the validation scenes, scored on the test scenes with both kinds of box
  (the detector's kept from the spec's ``score_threshold``, or the detector job's own);
- :func:`~.relation_jobs.threshold_sweep_job` and :func:`~.relation_jobs.rescore_job` -- a finished
  run read back: its validation F1 with the detector's boxes at each detector score threshold of a
  grid (what the graph's threshold is chosen from), and its held-out scores again at another
  threshold (the ground-truth-trained runs at the chosen one, :meth:`~.relation_jobs.ArmRuns.at_threshold`).

Its modules: :mod:`~.data` (the splits and the specs of a family's data), :mod:`~.detector_jobs`
and :mod:`~.relation_jobs` (the jobs, their specs from the notebooks' resolved parameters, and the
readers of their outputs: :func:`~.detector_jobs.records_of`, :func:`~.relation_jobs.model_of`,
:func:`~.relation_jobs.run_scores`, :class:`~.relation_jobs.ArmRuns`). Every job trains on a fixed
number of threads (one here, the CPUs of its allocation on SLURM), so its numbers do not depend on
what runs beside it; they do depend on that number and on the device, which its ``done.json``
records.
"""

from .data import (data_summary, load_families, split_family, fragment_masks, detector_slices, fold_scenes, cross_fits, family_spec,
                   load_family)
from .detector_jobs import (plan_detectors, plan_fold_detectors, NMS_CHOICES, set_nms, detector_precision, chapter_detector, DETECTOR_PARAMS,
                            detector_spec, fold_detector_specs, detector_of, trained_detector, detector_job,
                            fold_detector_job, records_of, records_at, detected_training_records, fragments_in_test)
from ..relations.arms import TRAINING_BOXES  # noqa: F401 (its name here before the arms had a module)
from .relation_jobs import (ArmRuns, RelationSettings, arm_runs, relation_job, rescore_job, threshold_sweep_job, model_of,
                            run_scores, relation_spec, main_settings, main_runs, detection_runs, ablation_runs, job_work)
