"""Notebook 08's experiment, step by step: the sequences of its three splits and their true close
calls (:func:`simulate_splits`), the distance module of each run (:func:`distance_modules`), and
every estimator's series on every run and split (:func:`split_series`). What it reports from them is
:mod:`~thesislib.traffic.close_calls.report`'s.

The splits come from three seeds: ``train`` (frames for the distance module), ``validation`` (the
module's best epoch, the homography's offset, every estimator's threshold and the learned
predictor's fit) and ``test`` (everything reported); sequence ``k`` of the list ``SPLITS`` has seed ``3 * seed + k``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial
from pathlib import Path

from ...parallel import run_jobs
from .pipeline import ESTIMATORS, calibrate_homography, module_of, noisy_series, planned_seeds, training_pairs

SPLITS = ("train", "validation", "test")
TRUTH_CHUNK = 8  # sequences whose true close calls one process cuts


@dataclass(frozen=True)
class Splits:
    """The sequences of notebook 08's three splits: ``sequences[split]`` the ``(traffic, detections)``
    of each sequence, ``folders[split]`` where they are cached, ``truths[split][i]`` the true close
    calls of sequence ``i`` (:func:`~thesislib.traffic.sim.sequences.true_events`) and
    ``hours[split]`` the simulated hours of the split."""

    sequences: dict[str, list]
    folders: dict[str, Path]
    truths: dict[str, list[list[dict]]]
    hours: dict[str, float]


def sequence_count(params: dict, split: str) -> int:
    """The number of sequences of ``split`` in notebook 08's resolved ``params``."""
    return params[f"n_{'val' if split == 'validation' else split}_sequences"]


def _true_calls(sequences: list, camera, ttc_s: float) -> list[list[dict]]:
    from ..sim.sequences import pair_truth, true_events

    return [true_events(traffic, pair_truth(traffic), camera, ttc_s=ttc_s) for traffic, _ in sequences]


def simulate_splits(params: dict, camera, root) -> Splits:
    """The three splits of notebook 08's resolved ``params``, simulated into ``root`` (or read from
    there, :func:`~thesislib.traffic.sim.sequences.generate_sequences`) with its traffic settings,
    and their true close calls below ``params["ttc_s"]``, :data:`TRUTH_CHUNK` sequences a job, the
    jobs side by side in ``params["workers"]`` processes (:func:`thesislib.parallel.run_jobs`)."""
    from ..sim.sequences import generate_sequences, load_sequence

    traffic = {"flow_per_lane_h": params["flow_per_lane_h"], "risky_rate": params["risky_rate"]}
    sequences, folders = {}, {}
    for k, name in enumerate(SPLITS):
        n = sequence_count(params, name)
        folders[name] = generate_sequences(n, seed=3 * params["seed"] + k, seconds=params["seconds"], root=root,
                                           workers=params["workers"], camera=camera, progress=False, **traffic)
        sequences[name] = [load_sequence(folders[name], i) for i in range(n)]
    chunks = [(name, i) for name in sequences for i in range(0, len(sequences[name]), TRUTH_CHUNK)]
    cut = run_jobs([partial(_true_calls, sequences[name][i:i + TRUTH_CHUNK], camera, params["ttc_s"])
                    for name, i in chunks], params["workers"])
    truths = {name: [events for (n, _), part in zip(chunks, cut) if n == name for events in part]
              for name in sequences}
    hours = {name: len(seqs) * params["seconds"] / 3600 for name, seqs in sequences.items()}
    return Splits(sequences, folders, truths, hours)


@dataclass(frozen=True)
class DistanceModules:
    """The distance module of each run (``trained[r]``: seed ``seed + r``), their training
    ``histories``, and the training pairs and frames that each job made from the training split."""

    trained: list
    histories: list[dict]
    train_pairs: int
    train_frames: int

    def metrics(self) -> dict:
        """The results file's ``module``: training pairs, each run's validation error of the closest
        distance, best epoch and seconds."""
        return {"train_pairs": self.train_pairs, "val_mae_m": [h["best_val_mae_m"] for h in self.histories],
                "best_epoch": [h["best_epoch"] for h in self.histories],
                "seconds": [h["seconds"] for h in self.histories]}

    def summary(self) -> str:
        """One line: the training pairs and frames, and each run's validation error."""
        return (f"{self.train_pairs:,} training pairs in {self.train_frames} frames; validation error of the closest "
                "distance per run: " + ", ".join(f"{h['best_val_mae_m']:.2f} m" for h in self.histories))


def distance_modules(params: dict, splits: Splits, image_size, nb) -> DistanceModules:
    """The distance module of every run of notebook 08's resolved ``params``: one job of
    :mod:`thesislib.jobs` per seed (:func:`~.pipeline.planned_seeds`), run on the notebook ``nb``'s
    executor under its job folder ``nb.jobs``, or read back when finished, each module on
    ``nb.device``. The training pairs are counted here as each job makes them
    (:func:`~.pipeline.training_pairs`)."""
    from ...jobs import run

    pairs = training_pairs(splits.sequences["train"], params["train_stride"], image_size)
    seeds = planned_seeds(params, *((splits.folders[name], len(splits.sequences[name]))
                                    for name in ("train", "validation")), image_size)
    done = run(seeds, nb.jobs, nb.executor, nb.device)
    return DistanceModules([module_of(d, image_size, nb.device) for d in done], [d["history"] for d in done],
                           len(pairs), pairs.n_frames)


def _series_of(splits: Splits, name: str, run: int, estimators, modules, homography, params: dict) -> dict:
    return noisy_series(splits.sequences[name], estimators, modules[run], homography, params["k_noise"],
                        params["noise_draws"], params["seed"], run, len(name))


def calibrated_homography(splits: Splits, camera):
    """The homography estimator of notebook 08: the ground-plane homography of ``camera``
    (:func:`thesislib.traffic.safety.ground_homography`) with its offset fitted on the validation
    split's boxes without noise (:func:`~.pipeline.calibrate_homography`)."""
    from ..safety import ground_homography

    return calibrate_homography(ground_homography(camera), splits.sequences["validation"])


def split_series(splits: Splits, modules, homography, params: dict, device=None) -> dict:
    """``series[split][estimator][run]``: run ``r``'s noisy draws of every sequence of the split
    through the estimator (:func:`~.pipeline.noisy_series`, with ``modules[r]``, the
    :class:`~.pipeline.GapHomography` ``homography`` (:func:`calibrated_homography`) and the noise
    of ``params``; ``len(split)`` tells the splits' noise apart) for the test and validation splits
    (the train split only trains the modules: the thresholds and the learned predictor are fitted on
    validation); every run of every split is a process of :func:`thesislib.parallel.run_jobs` (here
    in turn on a CUDA ``device``)."""
    runs = params["runs"]
    passes = [(name, r, ESTIMATORS) for name in ("test", "validation") for r in range(runs)]
    done = run_jobs([partial(_series_of, splits, name, r, estimators, modules, homography, params)
                     for name, r, estimators in passes], params["workers"], device)
    series = {name: {est: [None] * runs for est in ESTIMATORS} for name in ("validation", "test")}
    for (name, r, estimators), out in zip(passes, done):
        for est in estimators:
            series[name][est][r] = out[est]
    return series
