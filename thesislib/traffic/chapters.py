"""The chapter objects of notebooks 06 (vehicle distances), 07 (spherical distances) and 08 (close
calls).

A parameter's ``help`` is one line, what ``papermill --help-notebook`` and the parameters cell
show; where there is more to say, it is said here.

Parameters of notebook 06, in more words:

- ``runs_pixels``: each D_d run is started from a no-pixel run (the thesis: 3 runs), and the
  control arm has as many runs.
- ``extra_runs``: paired with the first no-pixel runs.

Parameters of notebook 07, in more words:

- ``pool_frames``: run k draws its ``n_train_frames`` from the pool with seed + k.
- ``n_val_frames``: drawn from the validation pool of its poses with seed + k; they choose the
  run's best epoch (and the learning-rate pilot's).
- ``n_test_frames``: the five pose sets show the same scenes through other cameras.
- ``runs``: run k of every arm shares seed k, its frames, batches and noise.
- ``whole_frame_runs``: the whole-frame arms put the frame on the sphere once, beside their planar
  comparator; 0: not run.
- ``lr_grid``: each arm's pilot (seed + 1000, seen poses) tries these rates; the one with the lowest
  validation error is then fixed.
- ``spherical_map``: ``isometric``: the grid's polar angle is the true angle from the box's ray;
  ``stretched``: the normalised view's cap over the whole grid (the earlier reading).
- ``spherical_readout``: the spherical branch's features: ``identity``: at the rotations nearest
  the identity; ``roll``: pooled over the turn about the ray; ``integral``: over all of SO(3).

Parameters of notebook 08, in more words:

- ``n_train_sequences``: their frames train the distance module.
- ``n_test_sequences``: 44 sequences of 60 s hold about 100 true close calls.
- ``n_val_sequences``: from another seed; they choose the module's best epoch, the homography's
  offset, each estimator's TTC threshold, and they fit the learned predictor (30 sequences hold
  about 60 true close calls).
- ``noise_draws``: a run's counts and onset candidates pool its draws.
"""

from __future__ import annotations

import math

from ..arguments import number_list
from ..claims import Claim
from ..declarations import REVISIONS
from ..profiles import SUMMARY, Chapter, Constraint, Field, Option, Param, non_empty_path
from ..typed_results import comparisons, mapping, number, numbers
from ..stats import Comparison
from ..style import span
from .result_types import EventScores, OnsetScores


# The thesis's Table 4.2, quoted here once: per run, (validation distance error in metres, best epoch,
# total epochs) of D_d^no-pixel and of D_d.
TABLE_4_2 = {
    "no_pixel": ((1.176, 120, 212), (1.182, 116, 150), (1.146, 115, 150), (1.149, 117, 150), (1.171, 117, 150),
                 (1.191, 120, 150)),
    "pixels": ((0.960, 107, 131), (0.944, 114, 135), (0.873, 121, 140)),
}


def table_4_2_span(arm: str) -> str:
    """``"0.873–0.960"``: the range of the thesis's errors of ``arm``."""
    errors = [e for e, _, _ in TABLE_4_2[arm]]
    return f"{min(errors):.3f}–{max(errors):.3f}"


def _by_level(table: dict) -> dict:
    """``{arm: {"0.20": x}}`` (JSON) → ``{arm: {0.2: x}}``."""
    return {arm: {float(k): v for k, v in levels.items()} for arm, levels in table.items()}


def _pixels_ours(m) -> str:
    t = m.test_mae_m
    return (f"test: D_d {span(t['pixels'])} m, control arm {span(t['control'])} m, no-pixel {span(t['no_pixel'])} m "
            f"({len(t['pixels'])}, {len(t['control'])} and {len(t['no_pixel'])} runs)")


# δ of every distance claim, declared on 2026-12-16 with a reason that cites no result (claims.DECLARED_WHEN)
DISTANCE_DELTA = 0.05
DISTANCE_DELTA_REASON = ("5 cm: a tenth of the 0.5 m steps in which gaps between vehicles are judged; a smaller gain "
                         "would change no close-call decision")
# Δ of Section 4.5: Table 4.2's mean error of the no-pixel runs minus that of the D_d runs (one error per run)
THESIS_PIXEL_GAIN = (sum(e for e, _, _ in TABLE_4_2["no_pixel"]) / len(TABLE_4_2["no_pixel"])
                     - sum(e for e, _, _ in TABLE_4_2["pixels"]) / len(TABLE_4_2["pixels"]))


def _pixels_primary(m) -> Comparison:
    return m.comparisons["pixels_vs_no_pixel"]


def _control_primary(m) -> Comparison:
    return m.comparisons["pixels_vs_control"]


def _pixels_secondary(m) -> dict:
    return {"control − no-pixel (what more training adds)": m.comparisons["control_vs_no_pixel"]}


def _noise_ours(m) -> str:
    s = m.noise_sweep
    first, last = min(s["pixels"]), max(s["pixels"])
    return (f"test, D_d vs control: k = {first:.2f}: {s['pixels'][first]:.2f} vs {s['control'][first]:.2f} m, "
            f"k = {last:.2f}: {s['pixels'][last]:.2f} vs {s['control'][last]:.2f} m")


def _noise_primary(m) -> Comparison:
    return m.comparisons["pixels_vs_control_over_noise"]


def _noise_secondary(m) -> dict:
    return {f"k = {k}": c for k, c in m.comparisons["pixels_vs_control_by_noise"].items()}


_ARMS = "per arm (no_pixel, pixels, control): "

VEHICLE_DISTANCES = Chapter(
    notebook="06_vehicle_distances",
    title="Distances between vehicles from boxes and pixels (Section 4.5)",
    thesis_chapter=4,
    params={
        "n_train_frames": Param(int, smoke=16, book=240, full=1200, low=1, high=99_999,
                                help="simulated frames for training (every pair of detected vehicles in them)"),
        "n_val_frames": Param(int, smoke=8, book=64, full=300, low=1, high=99_999,
                              help="simulated frames for validation (best epoch), from another seed"),
        "n_test_frames": Param(int, smoke=8, book=64, full=300, low=1, high=99_999,
                               help="simulated frames for the reported errors, "
                               "from a third seed; nothing selects on them"),
        "runs_no_pixel": Param(int, smoke=2, book=5, full=6, low=1, high=50,
                               help="training runs of D_d^no-pixel (the thesis: 6)"),
        "runs_pixels": Param(int, smoke=2, book=5, full=5, low=1, high=50,
                             help="training runs of D_d (the thesis: 3), each from a no-pixel run, and of its "
                             "control arm"),
        "epochs_no_pixel": Param(int, smoke=3, book=120, full=150, low=1,
                                 help="epochs of each no-pixel run (the thesis: 150-212)"),
        "epochs_pixels": Param(int, smoke=2, book=20, full=135, low=1,
                               help="epochs of each D_d run (the thesis: 131-140)"),
        "cosine_periods": Param(int, smoke=1, book=3, full=3, low=1,
                                help="periods of the cosine learning rate (warm restarts) per run"),
        "extra_runs": Param(int, smoke=1, book=3, full=5, low=1, high=50,
                            help="no-pixel runs per extra experiment (closest distance, mask boxes)"),
        "k_noise": Param(float, smoke=0.2, book=0.2, full=0.2, low=0.0, high=1.0,
                         help="box noise for training and validation (the thesis: 0.2)"),
        "noise_draws": Param(str, smoke="independent", book="independent", full="independent",
                             choices=("independent", "shared"),
                             help="noise per box corner, or one draw for both corners (a translation)"),
        "crop_size": Param(int, smoke=32, book=32, full=32, low=8, high=128,
                           help="side of the roi_align crop fed to D_pixels"),
        # peak MiB per worker: a shard of 8 frames, 148 MiB in a forked child (ru_maxrss); runs train in the notebook
        "workers": Param.workers(smoke_mib=300, book_mib=300, full_mib=300),
    },
    constraints=(
        Constraint(lambda p: p["runs_pixels"] <= p["runs_no_pixel"],
         "runs_pixels must be at most runs_no_pixel (each D_d run starts from a no-pixel run's box layers)", ('runs_pixels', 'runs_no_pixel')),
        Constraint(lambda p: p["extra_runs"] <= p["runs_no_pixel"],
         "extra_runs must be at most runs_no_pixel (each extra run is paired with the no-pixel run of its seed)", ('extra_runs', 'runs_no_pixel')),
        Constraint(lambda p: p["cosine_periods"] <= min(p["epochs_no_pixel"], p["epochs_pixels"]),
         "cosine_periods must be at most epochs_no_pixel and epochs_pixels (a period lasts at least one epoch)", ('cosine_periods', 'epochs_no_pixel', 'epochs_pixels')),
    ),
    metrics={
        "data": Field(dict, "per split: frames, vehicles, pairs and pairs closer than 2 m"),
        "param_counts": Field(dict, "trainable parameters of D_d^no-pixel and D_d"),
        "curves": Field(dict, _ARMS + "each run's learning rate, training and validation errors by epoch"),
        "test_mae_m": Field(dict, _ARMS + "each run's test distance error in metres at its best validation epoch", parse=mapping(numbers)),
        "best_val_mae_m": Field(dict, _ARMS + "each run's best validation error"),
        "runs": Field(dict, _ARMS + "each run's best epoch, total epochs and seconds"),
        "test_per_frame": Field(dict, "the pairs of every test frame, and every run's error on each frame"),
        "comparisons": Field(dict, "D_d against its control arm and against no-pixel, overall and at each noise level "
                                   "(thesislib.stats)", parse=comparisons),
        "noise_sweep": Field(dict, _ARMS + "the mean test error at each box-noise level", parse=_by_level),
        "noise_sweep_range": Field(dict, _ARMS + "the runs' lowest and highest test error at each level"),
        "extras": Field(dict, "beyond the thesis: the closest distance as target, mask boxes, error by off-axis angle"),
        "summary": SUMMARY,
    },
    claims=(
        Claim(key="pixels_help_distance", where="§4.5, Table 4.2", statement="Pixels lower the distance error: D_d "
              "against the boxes only, D_d^no-pixel (ours: on test frames, each D_d run against the no-pixel run it "
              "started from, as Table 4.2 compares them).", thesis=f"{table_4_2_span('pixels')} m vs "
              f"{table_4_2_span('no_pixel')} m", ours=_pixels_ours, short="D_d − no-pixel, distance error",
              primary=_pixels_primary, primary_label="D_d − no-pixel, the thesis's contrast", secondary=_pixels_secondary,
              unit="m", smallest_effect=DISTANCE_DELTA, smallest_effect_reason=DISTANCE_DELTA_REASON,
              thesis_effect=round(THESIS_PIXEL_GAIN, 4), revisions=REVISIONS["pixels_help_distance"],
              thesis_effect_reason="Table 4.2: the six no-pixel runs' mean error minus the three D_d runs' (validation "
              "errors, one per run), the same contrast as ours; it includes D_d's further training, which the claim "
              "pixels_beyond_training holds equal"),
        Claim(key="pixels_beyond_training", where="§4.5, Table 4.2: training held equal", statement="The pixels' own "
              "share of that gain: D_d against a control arm given the same further training from the same no-pixel "
              "run without pixels (ours: on test frames); Table 4.2 does not measure it, its D_d trained longer.",
              thesis="not tested (Table 4.2 compares D_d with D_d^no-pixel)", ours=_pixels_ours, kind="beyond",
              short="D_d − control, distance error", primary=_control_primary, primary_label="D_d − its control arm",
              unit="m", smallest_effect=DISTANCE_DELTA, smallest_effect_reason=DISTANCE_DELTA_REASON,
              revisions=REVISIONS["pixels_beyond_training"]),
        Claim(key="pixels_help_under_noise", where="§4.5, Fig 4.12", statement="With pixels the error stays lower "
              "across box-noise levels k_noise in [0, 0.4] (ours: against the control arm, the error averaged over the "
              "levels; each level is secondary).", thesis="lower at every k_noise", ours=_noise_ours,
              short="D_d vs control, over box noise", primary=_noise_primary,
              primary_label="averaged over the noise levels", secondary=_noise_secondary, unit="m",
              smallest_effect=DISTANCE_DELTA, smallest_effect_reason=DISTANCE_DELTA_REASON,
              revisions=REVISIONS["pixels_help_under_noise"]),
    ),
    references={"table_4_2": TABLE_4_2},
    seed_help="base random seed; run k uses seed + k, closest-distance runs seed + 100 + k, data sets 3 * seed + j (j < 3)",
    device_help="auto | cpu | cuda: where the modules train",
    options={"data_dir": Option("data", "where the frames (<data_dir>/traffic) and the runs' job folders "
                                "(<data_dir>/jobs) are cached (relative: from the repository root)",
                                check=non_empty_path)},
    jobs=True,  # every training run is a job of thesislib.jobs
)


def _events_ours(m) -> str:
    e = m.events
    return ", ".join(f"{name.replace('_', ' ')} F1 {e[name].f1:.2f}" for name in e)


def _events_primary(m) -> Comparison:
    return m.comparisons["module_vs_homography"]


def _events_secondary(m) -> dict:
    return {name.replace("_vs_", " − ").replace("_", " "): c
            for name, c in m.comparisons.items() if name != "module_vs_homography"}


def _ahead_ours(m) -> str:
    a = m.anticipation
    return (", ".join(f"{p.replace('_', ' ')} AP {v['1'].ap:.3f}" for p, v in a.items())
            + f" at 1 s; base rate {m.anticipation_base_rate['1']:.4f}")


def _ahead_primary(m) -> Comparison:
    return m.anticipation_comparisons["learned_vs_ttc_then_distance_1"]


def _ahead_secondary(m) -> dict:
    return {k.replace("_", " "): c for k, c in m.anticipation_comparisons.items()
            if k != "learned_vs_ttc_then_distance_1"}


CLOSE_CALLS = Chapter(
    notebook="08_close_calls",
    title="Beyond the thesis: close calls from the distance module",
    thesis_chapter=4,
    params={
        "n_train_sequences": Param(int, smoke=2, book=10, full=40, low=1, high=999,
                                   help="simulated sequences that train the distance module"),
        "n_val_sequences": Param(int, smoke=1, book=30, full=60, low=1, high=999, help="validation sequences (another seed): epoch, offset,"
                                 " thresholds, learned predictor"),
        "n_test_sequences": Param(int, smoke=2, book=44, full=100, low=1, high=999,
                                  help="sequences from a third seed: every reported count, map and AP"),
        "seconds": Param(float, smoke=15.0, book=60.0, full=120.0, low=5.0, high=3600.0,
                         help="simulated seconds per sequence (10 frames a second, after 30 s of warm-up)"),
        "runs": Param(int, smoke=2, book=5, full=10, low=1, high=50,
                      help="runs: distance-module seeds, each with its own box-noise draws, shared by every estimator"),
        "noise_draws": Param(int, smoke=1, book=2, full=4, low=1, high=20,
                             help="box-noise draws per run and sequence, each tracked on its own"),
        "epochs": Param(int, smoke=2, book=40, full=150, low=1, high=10_000,
                        help="epochs of each distance module (the no-pixel schedule of notebook 06)"),
        "train_stride": Param(int, smoke=5, book=5, full=3, low=1, high=100,
                              help="every train_stride-th frame of the training sequences trains the module"),
        "k_noise": Param(float, smoke=0.2, book=0.2, full=0.2, low=0.0, high=1.0,
                         help="the thesis's box noise, on every box of every frame"),
        "ttc_s": Param(float, smoke=1.5, book=1.5, full=1.5, low=0.1, high=10.0,
                       help="a true close call: time to collision below this (SSAM's default: 1.5 s)"),
        "flow_per_lane_h": Param(float, smoke=300.0, book=300.0, full=300.0, low=10.0, high=1500.0,
                                 help="vehicles per hour per lane of the main road (the side road: 0.6 of it)"),
        "risky_rate": Param(float, smoke=0.3, book=0.3, full=0.3, low=0.0, high=1.0,
                            help="share of drivers who accept short gaps and headways"),
        # peak MiB per worker: a 60 s sequence, 132 MiB in a forked child (ru_maxrss); a module's job (a split): not measured
        "workers": Param.workers(smoke_mib=1000, book_mib=1000, full_mib=1500),
    },
    metrics={
        "device": Field(str, "where the distance modules trained and predicted"),
        "data": Field(dict, "per split: sequences, true close calls and simulated hours"),
        "module": Field(dict, "the distance modules: training pairs, validation errors, best epochs, seconds"),
        "homography": Field(dict, "the homography estimator's offset (m) fitted on the validation boxes, and the "
                                  "largest true gap (m) of the pairs it was fitted on"),
        "thresholds_s": Field(dict, "per estimator: the TTC threshold chosen on the validation sequences"),
        "thresholds_at_grid_end": Field(list, "the estimators whose threshold lies at an end of the grid"),
        "events": Field(dict, "per estimator: precision and recall of the close calls on test, with intervals", parse=mapping(EventScores.from_dict)),
        "comparisons": Field(dict, "the estimators' comparisons (thesislib.stats)", parse=comparisons),
        "location": Field(dict, "per estimator: where the close calls are, against the simulator's"),
        "anticipation": Field(dict, "per predictor (the estimators' TTC rules and the learned one) and lead (s): AP and "
                                    "AUC of the onsets within the lead, with intervals", parse=mapping(mapping(OnsetScores.from_dict))),
        "anticipation_base_rate": Field(dict, "per lead: the share of onsets among the candidates (AP's floor)", parse=mapping(number)),
        "anticipation_no_ttc": Field(dict, "per estimator and lead: the share of candidates without a finite TTC"),
        "anticipation_comparisons": Field(dict, "the learned predictor against each TTC rule, ln of the AP ratio "
                                                "(thesislib.stats)", parse=comparisons),
        "warnings": Field(dict, "per predictor at 1 s: false warnings per hour of test traffic at a fixed recall of "
                                "the onsets, with its interval"),
        "anticipation_first_declared": Field(dict, "the primary comparison on the scale first declared (AP points, "
                                                   "δ = 0.05), before the δ was revised"),
        "summary": SUMMARY,
    },
    claims=(
        Claim(key="module_counts_close_calls", where="§4.5, §5, beyond", statement="The distance module's estimates "
              "from the boxes of a wide-angle camera (D_d^no-pixel: no pixels) count close calls between vehicles "
              "better than a ground-plane homography of the same boxes calibrated to the same closest gap (ours: "
              "event F1 on test sequences; thresholds and the homography's offset chosen on validation).",
              thesis="not tested (the thesis stops at distances)", ours=_events_ours,
              short="module − homography, close calls", primary=_events_primary,
              primary_label="distance module − homography", secondary=_events_secondary, unit="F1",
              smallest_effect=0.05, smallest_effect_reason="5 F1 points: one close call in twenty found or missed, "
              "the smallest change a traffic-safety count would report", kind="beyond",
              revisions=REVISIONS["module_counts_close_calls"]),
        Claim(key="learned_anticipates_onsets", where="§5, beyond", statement="Learned from the recent history of the "
              "distance module's estimates, a predictor warns of a close call's onset a second ahead better than the "
              "module's TTC rule with its ties broken by distance (ours: average precision over the onset candidates "
              "of the test sequences, the predictor fitted on the validation sequences).",
              thesis="not tested (the thesis names anticipation as future work)", ours=_ahead_ours,
              short="learned / TTC then distance, onsets at 1 s", primary=_ahead_primary,
              primary_label="learned / the module's TTC then distance, ln AP ratio at 1 s", secondary=_ahead_secondary,
              unit="ln AP ratio", smallest_effect=round(math.log(1.25), 4),
              smallest_effect_reason="ln 1.25: a quarter more average precision (precision averaged over recall). "
              "Onsets are rare (about one candidate in a thousand), so every AP is a few times its floor, the base "
              "rate, and a fixed difference in AP points calls a several-fold gain negligible", kind="beyond",
              revisions=REVISIONS["learned_anticipates_onsets"]),
    ),
    seed_help="base random seed; run k uses seed + k, the sequences seeds 3 * seed, 3 * seed + 1, 3 * seed + 2",
    device_help="auto | cpu | cuda: where the distance modules train and predict",
    options={"data_dir": Option("data", "where the sequences (<data_dir>/traffic) and the module runs' job folders "
                                "(<data_dir>/jobs) are cached (relative: from the repository root)",
                                check=non_empty_path)},
    jobs=True,  # the module seeds are jobs of thesislib.jobs
)


# --------------------------------------------------------------------------- 07: spherical distances

def _views_ours(m) -> str:
    mean = lambda v: sum(v) / len(v)
    seen, every = m.mae_m, m.mae_m_all_poses
    parts = [f"{test}: " + ", ".join(f"{arm} {mean(seen[arm][test]):.2f} m (all poses: {mean(every[arm][test]):.2f})"
                                     for arm in ("planar", "spherical") if arm in every)
             for test in ("unseen", "extrapolated")]
    return "; ".join(parts) + f"; rays only {mean(seen['rays_only']['extrapolated']):.2f} m extrapolated"


def _views_primary(m) -> Comparison:
    return m.comparisons["gap_spherical_vs_planar_extrapolated"]


def _views_secondary(m) -> dict:
    return {view_comparison_label(name): c
            for name, c in m.comparisons.items() if name != "gap_spherical_vs_planar_extrapolated"}


# notebook 07's arms (views.modules.ARMS' names) and how the page names them
VIEW_LABELS = {"rays_only": "rays only (no pixels)", "planar": "planar", "normalised": "normalised",
               "spherical": "spherical", "planar_pixel_coords": "planar (pixel coordinates)",
               "whole_frame": "whole frame on the sphere", "whole_frame_planar": "whole frame, planar"}
VIEW_ARMS = tuple(VIEW_LABELS)


def view_comparison_label(name: str) -> str:
    """What a comparison of notebook 07 compares, in the direction of its effect:
    ``gap_spherical_vs_planar_extrapolated`` → "planar's gap − spherical's gap, extrapolated poses";
    ``spherical_vs_rays_only_seen`` → "spherical against rays only (no pixels), seen poses" (the
    effect: how much lower the first arm's error is)."""
    what, test = name.rsplit("_", 1)
    if what.startswith("gap_"):
        arm, base = what[len("gap_"):].split("_vs_")
        return f"{VIEW_LABELS[base]}'s gap − {VIEW_LABELS[arm]}'s gap, {test} poses"
    a, b = what.split("_vs_")
    return f"{VIEW_LABELS[a]} against {VIEW_LABELS[b]}, {test} poses"


def _check_grid(text: str) -> bool:
    try:
        number_list("lr_grid", text, 0.0, 1.0)
    except ValueError:
        return False
    return True


SPHERICAL_DISTANCES = Chapter(
    notebook="07_spherical_distances",
    title="Beyond the thesis: distance modules that see the image as a sphere, under unseen cameras",
    thesis_chapter=4,
    params={
        "n_train_frames": Param(int, smoke=8, book=96, full=600, low=1, high=99_999,
                                help="training frames of each run, drawn from its pose set's pool"),
        "pool_frames": Param(int, smoke=12, book=128, full=6000, low=1, high=99_999,
                             help="frames of each training pool (seen poses; all poses), from which runs draw"),
        "n_val_frames": Param(int, smoke=8, book=24, full=120, low=1, high=99_999,
                              help="validation frames of each run, from its poses' validation pool: its best epoch"),
        "val_pool_frames": Param(int, smoke=12, book=32, full=1200, low=1, high=99_999,
                                 help="frames of each validation pool (seen poses; all poses, another seed)"),
        "n_test_frames": Param(int, smoke=8, book=48, full=1000, low=1, high=99_999,
                               help="test frames of each pose set (seen, unseen, extrapolated, steeper, taller)"),
        # full's runs and test frames: chosen from the sizing cell of notebook 07 at book (metrics["full_sizing"])
        "runs": Param(int, smoke=2, book=5, full=60, low=1, high=500,
                      help="seeds of the primary arms (rays only, planar, spherical) and the all-poses references"),
        "secondary_runs": Param(int, smoke=2, book=3, full=10, low=1, high=50,
                                help="seeds of the normalised and pixel-coordinate arms (the first runs)"),
        "whole_frame_runs": Param(int, smoke=1, book=1, full=10, low=0, high=50,
                                  help="seeds of the whole-frame arms, on the sphere and planar (0: not run)"),
        "reference_arms": Param(str, smoke="rays_only,planar,spherical,normalised,whole_frame,whole_frame_planar",
                                book="rays_only,planar,spherical",
                                full="rays_only,planar,spherical,normalised,whole_frame,whole_frame_planar",
                                help="arms also trained on all pose bands (their "
                                "gaps; planar's is every gap's baseline)"),
        "epochs": Param(int, smoke=2, book=36, full=60, low=1, high=10_000,
                        help="the most epochs of every run (the same for every arm)"),
        "patience": Param(int, smoke=2, book=12, full=15, low=0, high=10_000,
                          help="early stopping: epochs without a lower validation error before a run stops"),
        "lr_grid": Param(str, smoke="0.002,0.004", book="0.002,0.004,0.008", full="0.002,0.004,0.008",
                         help="learning rates each arm's pilot tries, separated by commas; the best is then fixed"),
        "pilot_epochs": Param(int, smoke=1, book=12, full=60, low=1, high=10_000,
                              help="epochs of each pilot run (its own cosine period)"),
        "pilot_seeds": Param(int, smoke=1, book=2, full=3, low=1, high=10,
                             help="seeds of the pilot at each rate (their mean validation error decides)"),
        "k_noise": Param(float, smoke=0.2, book=0.2, full=0.2, low=0.0, high=1.0,
                         help="box noise for training, validation and test (the thesis: 0.2)"),
        "crop_size": Param(int, smoke=16, book=16, full=32, low=8, high=64,
                           help="side of every view (the spherical grid: bandwidth crop_size / 2)"),
        "margin": Param(float, smoke=1.25, book=1.25, full=1.25, low=1.0, high=4.0,
                        help="the views cover the box (planar) or its farthest corner ray (normalised) times this"),
        "spherical_map": Param(str, smoke="isometric", book="isometric", full="isometric",
                               choices=("isometric", "stretched"),
                               help="isometric (polar angle: the true angle from the box's ray) | stretched "
                               "(cap over the grid)"),
        "spherical_readout": Param(str, smoke="identity", book="identity", full="identity",
                                   choices=("identity", "roll", "integral"), help="spherical features: identity "
                                   "(nearest rotations) | roll (about the ray) | integral (SO(3))"),
        # peak MiB per worker: 8 posed frames, 148 MiB in a forked child (ru_maxrss); runs train in the notebook
        "workers": Param.workers(smoke_mib=300, book_mib=300, full_mib=300),
    },
    constraints=(
        Constraint(lambda p: p["crop_size"] % 8 == 0, "crop_size must be a multiple of 8 (the spherical grid's bandwidth, halved "
                                            "twice, stays an integer)", ('crop_size',)),
        Constraint(lambda p: p["pool_frames"] >= p["n_train_frames"], "pool_frames must be at least n_train_frames "
                   "(each run draws its training frames from the pool)", ("pool_frames", "n_train_frames")),
        Constraint(lambda p: p["val_pool_frames"] >= p["n_val_frames"], "val_pool_frames must be at least "
                   "n_val_frames (each run draws its validation frames from the pool)", ("val_pool_frames", "n_val_frames")),
        Constraint(lambda p: p["secondary_runs"] <= p["runs"], "secondary_runs must be at most runs",
                   ("secondary_runs", "runs")),
        Constraint(lambda p: p["whole_frame_runs"] <= p["runs"], "whole_frame_runs must be at most runs",
                   ("whole_frame_runs", "runs")),
        Constraint(lambda p: len(set(a := p["reference_arms"].split(","))) == len(a) and set(a) <= set(VIEW_ARMS),
                   f"reference_arms must be distinct arms of {', '.join(VIEW_ARMS)}, separated by commas",
                   ("reference_arms",)),
        Constraint(lambda p: _check_grid(p["lr_grid"]), "lr_grid must be distinct learning rates in (0, 1) separated "
                   "by commas", ("lr_grid",)),
    ),
    metrics={
        "device": Field(str, "where the modules trained and predicted"),
        "data": Field(dict, "per data set: poses, frames, pairs, and the pose bands it was drawn from"),
        "param_counts": Field(dict, "per arm: trainable parameters of the whole module and of its pixel branch"),
        "learning_rates": Field(dict, "per arm: the chosen learning rate and the pilot's validation error at each rate"),
        "mae_m": Field(dict, "per arm trained on seen poses and test pose set (seen, unseen, extrapolated): each "
                       "run's test distance error in metres", parse=mapping(mapping(numbers))),
        "mae_m_all_poses": Field(dict, "per reference arm trained on all pose bands and test pose set: each run's "
                                 "test distance error in metres", parse=mapping(mapping(numbers))),
        "position_mae_m": Field(dict, "per arm trained on seen poses and test pose set: each run's position error"),
        "convergence": Field(dict, "per arm and poses trained on: each run's best validation error, best epoch, epochs "
                             "run, and whether the best epoch fell in the last 10 % of the most epochs"),
        "off_axis": Field(dict, "per arm and pose set: bin edges in degrees and the distance error in each bin"),
        "comparisons": Field(dict, "the gaps, the views against rays only and against planar (thesislib.stats): "
                             "effect, interval, verdict", parse=comparisons),
        "gates": Field(dict, "per view whose gap is compared: its gate (against rays only, seen poses), verdict, "
                       "whether it passed"),
        "cost": Field(dict, "per arm: seconds per training epoch and milliseconds of prediction per pair"),
        "full_sizing": Field(dict, "what the full profile's runs would give the primary comparison if this build's "
                             "spread held: runs, power at the smallest effect that matters, runs to decide"),
        "summary": SUMMARY,
    },
    claims=(
        Claim(key="views_under_unseen_cameras", where="§4.3–4.5, beyond", statement="If planar convolutions suffer "
              "from the rectilinear image's distortion (Section 4.3), a pixel branch that sees each vehicle on the "
              "sphere should lose less than planar crops when the cameras move beyond the poses it was trained on: its "
              "generalisation gap (trained on seen poses against trained on every pose band, on the same test frames) "
              "smaller than planar's on extrapolated poses (ours: the same D_d, the same box inputs, only the pixel "
              "branch's view differs; tested only where both views beat the rays-only control on seen poses, the "
              "gate).", thesis="not tested (the thesis trains D_d on one camera)", ours=_views_ours,
              short="planar's gap − spherical's, extrapolated", primary=_views_primary,
              primary_label="planar's generalisation gap minus the spherical view's, extrapolated poses",
              secondary=_views_secondary, unit="m", smallest_effect=DISTANCE_DELTA,
              smallest_effect_reason=DISTANCE_DELTA_REASON, kind="beyond", revisions=REVISIONS["views_under_unseen_cameras"]),
    ),
    seed_help="base random seed; run k uses seed + k, pilots seed + 1000 + i, pools 4 * seed, validation 4 * seed + 1, tests 4 * seed + 2",
    device_help="auto | cpu | cuda: where the modules train and predict",
    options={"data_dir": Option("data", "where the frames (<data_dir>/traffic) and the runs' job folders "
                                "(<data_dir>/jobs) are cached (relative: from the repository root)",
                                check=non_empty_path)},
    jobs=True,  # every run of every arm is a job of thesislib.jobs
)
