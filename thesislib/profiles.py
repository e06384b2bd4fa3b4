"""Run profiles and parameter validation.

Every notebook runs at one of three profiles (see CONTRIBUTING): ``smoke`` exercises every
code path in seconds, ``book`` is what the built book shows, ``full`` is the thesis's scale.
A profile is a table of defaults for a notebook's sizes; explicit parameters override it.

:func:`resolve` turns a notebook's parameters cell into validated, resolved parameters and
raises :class:`ValueError` naming the parameter and what is allowed *before* any work starts.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any, Callable, Mapping

from .checks import integer

PROFILES = ("smoke", "book", "full")
DEVICES = ("auto", "cpu", "cuda")
PROFILE_ENV = "THESISLIB_PROFILE"


@dataclass(frozen=True)
class Spec:
    """What one profile-dependent parameter may be.

    ``kind`` is ``"int"``, ``"float"`` or ``"str"``; ``low``/``high`` bound numbers
    (inclusive); ``choices`` restricts strings; ``optional`` lets a profile's default be ``None``
    (its meaning in ``help``), which an explicit value overrides.
    """

    kind: str
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] | None = None
    help: str = ""
    optional: bool = False

    def check(self, name: str, value: Any) -> Any:
        if value is None and self.optional:
            return None
        if self.kind == "int":
            if isinstance(value, bool) or not isinstance(value, int):
                raise ValueError(f"{name} must be an integer{self._range()}, got {value!r}")
        elif self.kind == "float":
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f"{name} must be a number{self._range()}, got {value!r}")
            value = float(value)
            if not math.isfinite(value):
                raise ValueError(f"{name} must be a finite number{self._range()}, got {value!r}")
        elif self.kind == "str":
            if not isinstance(value, str):
                raise ValueError(f"{name} must be a string, got {value!r}")
            if self.choices is not None and value not in self.choices:
                raise ValueError(f"{name} must be one of {', '.join(self.choices)}; got {value!r}")
            return value
        else:  # pragma: no cover - a programming error in a spec table
            raise TypeError(f"unknown spec kind {self.kind!r}")
        if (self.low is not None and value < self.low) or (self.high is not None and value > self.high):
            raise ValueError(f"{name} must be{self._range()}, got {value!r}")
        return value

    def _range(self) -> str:
        if self.low is not None and self.high is not None:
            return f" in [{self.low:g}, {self.high:g}]"
        if self.low is not None:
            return f" >= {self.low:g}"
        if self.high is not None:
            return f" <= {self.high:g}"
        return ""


def default_profile() -> str:
    """The profile named by ``THESISLIB_PROFILE``, else ``book``."""
    return os.environ.get(PROFILE_ENV, "book")


def check_profile(profile: Any) -> str:
    if profile not in PROFILES:
        raise ValueError(f"profile must be one of {', '.join(PROFILES)}; got {profile!r}")
    return profile


def check_device(device: Any) -> str:
    if device not in DEVICES:
        raise ValueError(f"device must be one of {', '.join(DEVICES)}; got {device!r}")
    return device


def resolve(
    profile: str,
    table: Mapping[str, Mapping[str, Any]],
    specs: Mapping[str, Spec],
    *,
    seed: int = 0,
    device: str = "auto",
    results_dir: str = "results",
    **overrides: Any,
) -> dict[str, Any]:
    """Resolve a notebook's parameters against its profile table and validate them.

    ``table[profile]`` holds the profile's defaults for every name in ``specs``; an override
    of ``None`` means "the profile's default". Returns a plain dict of every parameter
    (``profile``, ``seed``, ``device``, ``results_dir`` and the sized ones).
    """
    check_profile(profile)
    integer("seed", seed, low=0)
    check_device(device)
    if not isinstance(results_dir, (str, os.PathLike)) or not str(results_dir):
        raise ValueError(f"results_dir must be a non-empty path, got {results_dir!r}")
    unknown = set(overrides) - set(specs)
    if unknown:
        raise ValueError(
            f"unknown parameter(s) {', '.join(sorted(unknown))}; allowed: {', '.join(sorted(specs))}"
        )
    resolved: dict[str, Any] = {
        "profile": profile,
        "seed": seed,
        "device": device,
        "results_dir": str(results_dir),
    }
    defaults = table[profile]
    for name, spec in specs.items():
        value = overrides.get(name)
        if value is None:
            value = defaults[name]
        resolved[name] = spec.check(name, value)
    return resolved


def describe(table: Mapping[str, Mapping[str, Any]], specs: Mapping[str, Spec]) -> str:
    """A Markdown table of a notebook's profile defaults (for the book and the README)."""
    lines = ["| parameter | meaning | " + " | ".join(PROFILES) + " |", "|---|---|" + "---|" * len(PROFILES)]
    for name, spec in specs.items():
        cells = " | ".join(f"`{table[p][name]}`" for p in PROFILES)
        lines.append(f"| `{name}` | {spec.help} | {cells} |")
    return "\n".join(lines)


# --------------------------------------------------------------------------- notebook tables
# Each notebook's profile-dependent parameters: what they may be, and each profile's defaults.

NOTEBOOKS: dict[str, tuple[dict[str, dict[str, Any]], dict[str, Spec]]] = {
    "01_graph_metrics": (
        {
            "smoke": {"n_scenes": 20, "n_objects": 8, "n_rates": 3, "max_rate": 0.5, "edge_error": 0.0},
            "book": {"n_scenes": 400, "n_objects": 10, "n_rates": 11, "max_rate": 0.5, "edge_error": 0.0},
            "full": {"n_scenes": 5000, "n_objects": 10, "n_rates": 21, "max_rate": 0.5, "edge_error": 0.0},
        },
        {
            "n_scenes": Spec("int", low=1, help="random scenes scored per rate"),
            "n_objects": Spec("int", low=0, high=200, help="objects per random scene"),
            "n_rates": Spec("int", low=2, high=101, help="points on each sweep of a detector's error rate"),
            "max_rate": Spec("float", low=0.0, high=1.0, help="largest miss / hallucination rate swept"),
            "edge_error": Spec("float", low=0.0, high=1.0, help="probability that the simulated classifier flips an ordered pair"),
        },
    ),
    "02_bin_scenes": (
        {
            "smoke": {"n_scenes": 16, "image_size": 128, "n_physical": 2, "workers": 2},
            "book": {"n_scenes": 240, "image_size": 256, "n_physical": 12, "workers": 2},
            "full": {"n_scenes": 5000, "image_size": 256, "n_physical": 200, "workers": 2},
        },
        {
            "n_scenes": Spec("int", low=1, high=999_999, help="scenes simulated per family (bin, table); notebook 03 trains on them"),
            "image_size": Spec("int", low=64, high=1024, help="rendered image side in pixels"),
            "n_physical": Spec("int", low=0, help="scenes per family also labelled by lifting each object"),
            "workers": Spec("int", low=1, high=64, help="processes simulating scenes in parallel"),
        },
    ),
    "03_relationship_models": (
        {
            "smoke": {"n_scenes": 16, "image_size": 128, "n_val": 3, "n_test": 3, "families": "bin,table",
                      "ablation_family": "bin", "detector_iterations": 4, "detector_width": 16, "detector_lr": 0.04, "detector_holdout": 2,
                      "fragment_pixels": 100, "iterations": 6, "ablation_iterations": 4,
                      "runs": 1, "ablation_runs": 2, "rgbd_runs": 1, "checkpoints": 2, "width": 8, "margin": 2.0,
                      "imbalance": "ratio", "score_threshold": None, "timing_objects": "2,4", "n_physical": 1, "workers": 2},
            "book": {"n_scenes": 240, "image_size": 256, "n_val": 40, "n_test": 40, "families": "bin,table",
                     "ablation_family": "bin", "detector_iterations": 1500, "detector_width": 48, "detector_lr": 0.04, "detector_holdout": 16,
                     "fragment_pixels": 100, "iterations": 400, "ablation_iterations": 150,
                     "runs": 3, "ablation_runs": 3, "rgbd_runs": 1, "checkpoints": 5, "width": 16, "margin": 4.0,
                     "imbalance": "ratio", "score_threshold": None, "timing_objects": "2,4,8,12,16,20,25,30", "n_physical": 8,
                     "workers": 2},
            "full": {"n_scenes": 5000, "image_size": 256, "n_val": 500, "n_test": 500, "families": "bin,table",
                     "ablation_family": "bin", "detector_iterations": 20000, "detector_width": 64, "detector_lr": 0.04, "detector_holdout": 200,
                     "fragment_pixels": 100, "iterations": 100000,
                     "ablation_iterations": 100000, "runs": 5, "ablation_runs": 3, "rgbd_runs": 5, "checkpoints": 20, "width": 64,
                     "margin": 4.0, "imbalance": "ratio", "score_threshold": None,
                     "timing_objects": "2,4,8,12,16,20,25,30", "n_physical": 100, "workers": 2},
        },
        {
            "n_scenes": Spec("int", low=8, high=999_999, help="scenes per family (the data sets of notebook 02); the last n_val + n_test are held out"),
            "image_size": Spec("int", low=64, high=1024, help="rendered image side in pixels"),
            "n_val": Spec("int", low=1, high=999_999, help="validation scenes per family (before the test scenes): curves and decision thresholds"),
            "n_test": Spec("int", low=1, high=999_999, help="test scenes per family (the last ones): every reported score; nothing is chosen on them"),
            "families": Spec("str", help="families trained and compared, from bin, table, separated by commas (the thesis: two data sets)"),
            "ablation_family": Spec("str", choices=("bin", "table"), help="family of the 2^3 ablation (one of families)"),
            "detector_iterations": Spec("int", low=1, help="training batches (4 images) of the one detector, on both families"),
            "detector_width": Spec("int", low=4, high=256, help="the detector backbone's width (channels of its first stride-4 convolutions; its stride-8 map has 4 x width before the 256-channel projection)"),
            "detector_lr": Spec("float", low=1e-5, high=1.0, help="the detector's peak learning rate at batch 4 (SGD, warm-up, cosine; from the sweep of benchmarks/detector_schedule.py on the validation scenes)"),
            "detector_holdout": Spec("int", low=1, high=999_999, help="training scenes per family held out from the detector: its learning curve and its score threshold"),
            "fragment_pixels": Spec("int", low=0, high=65_536, help="objects with fewer visible pixels (at 256 x 256) are ignored regions of the detector's loss (0: none)"),
            "iterations": Spec("int", low=1, help="training batches (4 scenes) of each relationship model (the thesis: about 10^5)"),
            "ablation_iterations": Spec("int", low=1, help="training batches of each ablation variant (equal to iterations: the full model's runs are reused as its first seeds)"),
            "runs": Spec("int", low=1, high=50, help="seeds of each relationship model per family (the thesis: 3 and 2)"),
            "ablation_runs": Spec("int", low=1, high=50, help="seeds of each of the 2^3 ablation variants"),
            "rgbd_runs": Spec("int", low=0, high=50, help="seeds of each relationship model on the RGB-D detector's maps, beyond the thesis (0: no RGB-D rows; fewer than runs: exploratory)"),
            "checkpoints": Spec("int", low=1, high=1000, help="evaluations along each training curve, after iteration 0"),
            "width": Spec("int", low=2, high=256, help="channels of the relationship modules' maps after the first 1x1 convolution (the thesis: 256)"),
            "margin": Spec("float", low=0.0, high=64.0, help="the margin ε_m of B∩m, in pixels"),
            "imbalance": Spec("str", choices=("ratio", "sqrt", "none"), help="loss weight of positive pairs: the negative/positive ratio, its square root, or 1"),
            "score_threshold": Spec("float", low=0.0, high=1.0, optional=True, help="detector score from which a box is an object for the relationship modules (None: the best box F1 on the held-out training scenes)"),
            "timing_objects": Spec("str", help="object counts of the prediction-time scenes, integers in [2, 60] separated by commas"),
            "n_physical": Spec("int", low=0, high=10_000, help="held-out scenes per family also labelled by lifting each object"),
            "workers": Spec("int", low=1, high=64, help="processes simulating scenes in parallel"),
        },
    ),
    "04_projection_invariance": (
        {
            "smoke": {"n_transforms": 40, "n_pairs": 50, "n_configs": 300},
            "book": {"n_transforms": 2000, "n_pairs": 200, "n_configs": 5000},
            "full": {"n_transforms": 20000, "n_pairs": 500, "n_configs": 100000},
        },
        {
            "n_transforms": Spec("int", low=1, help="random rigid motions tried per kind of the decomposition (4.15)"),
            "n_pairs": Spec("int", low=1, help="random point pairs each motion is applied to"),
            "n_configs": Spec("int", low=1, help="random configurations for Propositions 4.2 and 4.3"),
        },
    ),
    "05_spherical_disks": (
        {
            "smoke": {"channels": "1,3", "runs": 2, "budget_s": 1.5, "epochs": 1, "n_train": 256, "n_val": 128,
                      "n_test": 128, "extra_c": 3, "reading": "diameter"},
            "book": {"channels": "1,3,13", "runs": 3, "budget_s": 10.0, "epochs": 3, "n_train": 2000, "n_val": 500,
                     "n_test": 500, "extra_c": 3, "reading": "diameter"},
            "full": {"channels": "1,2,3,5,7,9,11,13", "runs": 10, "budget_s": 60.0, "epochs": 4, "n_train": 10000,
                     "n_val": 2000, "n_test": 2000, "extra_c": 3, "reading": "diameter"},
        },
        {
            "channels": Spec("str", help="channel hyperparameters c trained, from 1, 2, 3, 5, 7, 9, 11, 13 (the thesis: all)"),
            "runs": Spec("int", low=1, high=100, help="runs per model and c, with their own seeds and training caps"),
            "budget_s": Spec("float", low=0.1, high=3600.0, help="seconds of training per run (evaluation not counted); errors read at exactly this time"),
            "epochs": Spec("int", low=1, high=10_000, help="epochs every run trains at least: the equal-epochs comparison, which does not depend on the machine"),
            "n_train": Spec("int", low=8, high=1_000_000, help="training caps per run (one epoch)"),
            "n_val": Spec("int", low=8, high=1_000_000, help="validation caps, the same for every run: they choose the best c"),
            "n_test": Spec("int", low=8, high=1_000_000, help="test caps, the same for every run: every reported error"),
            "extra_c": Spec("int", low=1, high=13, help="c of both models in the experiments beyond the thesis"),
            "reading": Spec("str", choices=("diameter", "radius"), help="what the cap's size d is: its arc length across, or its angular radius (the thesis's formula)"),
        },
    ),
    "06_vehicle_distances": (
        {
            "smoke": {"n_train_frames": 16, "n_val_frames": 8, "n_test_frames": 8, "runs_no_pixel": 2, "runs_pixels": 2,
                      "epochs_no_pixel": 3, "epochs_pixels": 2, "cosine_periods": 1, "extra_runs": 1, "k_noise": 0.2,
                      "noise_draws": "independent", "crop_size": 32, "workers": 2},
            "book": {"n_train_frames": 240, "n_val_frames": 64, "n_test_frames": 64, "runs_no_pixel": 3, "runs_pixels": 3,
                     "epochs_no_pixel": 120, "epochs_pixels": 20, "cosine_periods": 3, "extra_runs": 3, "k_noise": 0.2,
                     "noise_draws": "independent", "crop_size": 32, "workers": 2},
            "full": {"n_train_frames": 1200, "n_val_frames": 300, "n_test_frames": 300, "runs_no_pixel": 6, "runs_pixels": 5,
                     "epochs_no_pixel": 150, "epochs_pixels": 135, "cosine_periods": 3, "extra_runs": 5, "k_noise": 0.2,
                     "noise_draws": "independent", "crop_size": 32, "workers": 2},
        },
        {
            "n_train_frames": Spec("int", low=1, high=99_999, help="simulated frames for training (every pair of detected vehicles in them)"),
            "n_val_frames": Spec("int", low=1, high=99_999, help="simulated frames for validation (best epoch), from another seed"),
            "n_test_frames": Spec("int", low=1, high=99_999, help="simulated frames for the reported errors, from a third seed; nothing selects on them"),
            "runs_no_pixel": Spec("int", low=1, high=50, help="training runs of D_d^no-pixel (the thesis: 6)"),
            "runs_pixels": Spec("int", low=1, high=50, help="training runs of D_d, each started from a no-pixel run (the thesis: 3), and as many of its control arm"),
            "epochs_no_pixel": Spec("int", low=1, help="epochs of each no-pixel run (the thesis: 150-212)"),
            "epochs_pixels": Spec("int", low=1, help="epochs of each D_d run (the thesis: 131-140)"),
            "cosine_periods": Spec("int", low=1, help="periods of the cosine learning rate (warm restarts) per run"),
            "extra_runs": Spec("int", low=1, high=50, help="no-pixel runs per extra experiment (closest distance, mask boxes), paired with the first no-pixel runs"),
            "k_noise": Spec("float", low=0.0, high=1.0, help="box noise for training and validation (the thesis: 0.2)"),
            "noise_draws": Spec("str", choices=("independent", "shared"), help="noise per box corner, or one draw for both corners (a translation)"),
            "crop_size": Spec("int", low=8, high=128, help="side of the roi_align crop fed to D_pixels"),
            "workers": Spec("int", low=1, high=64, help="processes simulating frames in parallel"),
        },
    ),
    "08_close_calls": (
        {
            "smoke": {"n_train_sequences": 2, "n_val_sequences": 1, "n_test_sequences": 2, "seconds": 15.0, "runs": 2,
                      "epochs": 2, "train_stride": 5, "k_noise": 0.2, "ttc_s": 1.5, "flow_per_lane_h": 300.0,
                      "risky_rate": 0.3, "workers": 2},
            "book": {"n_train_sequences": 4, "n_val_sequences": 3, "n_test_sequences": 16, "seconds": 60.0, "runs": 3,
                     "epochs": 40, "train_stride": 5, "k_noise": 0.2, "ttc_s": 1.5, "flow_per_lane_h": 300.0,
                     "risky_rate": 0.3, "workers": 2},
            "full": {"n_train_sequences": 20, "n_val_sequences": 10, "n_test_sequences": 40, "seconds": 120.0, "runs": 5,
                     "epochs": 150, "train_stride": 3, "k_noise": 0.2, "ttc_s": 1.5, "flow_per_lane_h": 300.0,
                     "risky_rate": 0.3, "workers": 2},
        },
        {
            "n_train_sequences": Spec("int", low=1, high=999, help="simulated sequences whose frames train the distance module"),
            "n_val_sequences": Spec("int", low=1, high=999, help="sequences from another seed: the module's best epoch and each estimator's TTC threshold"),
            "n_test_sequences": Spec("int", low=1, high=999, help="sequences from a third seed: every reported count, map and AUC"),
            "seconds": Spec("float", low=5.0, high=3600.0, help="simulated seconds per sequence (10 frames a second, after 30 s of warm-up)"),
            "runs": Spec("int", low=1, high=50, help="runs: distance-module seeds, each with its own box-noise draws, shared by every estimator"),
            "epochs": Spec("int", low=1, high=10_000, help="epochs of each distance module (the no-pixel schedule of notebook 06)"),
            "train_stride": Spec("int", low=1, high=100, help="every train_stride-th frame of the training sequences trains the module"),
            "k_noise": Spec("float", low=0.0, high=1.0, help="the thesis's box noise, on every box of every frame"),
            "ttc_s": Spec("float", low=0.1, high=10.0, help="a true close call: time to collision below this (SSAM's default: 1.5 s)"),
            "flow_per_lane_h": Spec("float", low=10.0, high=1500.0, help="vehicles per hour per lane of the main road (the side road: 0.6 of it)"),
            "risky_rate": Spec("float", low=0.0, high=1.0, help="share of drivers who accept short gaps and headways"),
            "workers": Spec("int", low=1, high=64, help="processes simulating sequences in parallel"),
        },
    ),
    "09_picking_order": (
        {
            "smoke": {"n_scenes": 2, "model_runs": 1, "policies": "oracle,gn,baseline,gn_closed,baseline_closed,depth,random,direct",
                      "settle_steps": 120, "max_picks": 30},
            "book": {"n_scenes": 12, "model_runs": 3, "policies": "oracle,gn,baseline,gn_closed,baseline_closed,depth,random,direct",
                     "settle_steps": 240, "max_picks": 30},
            "full": {"n_scenes": 300, "model_runs": 3, "policies": "oracle,gn,baseline,gn_closed,baseline_closed,depth,random,direct",
                     "settle_steps": 240, "max_picks": 30},
        },
        {
            "n_scenes": Spec("int", low=1, high=999_999, help="picking scenes per family: the first of notebook 03's test scenes (one target each)"),
            "model_runs": Spec("int", low=1, high=50, help="seeds of each learned model (notebook 03's runs 0, 1, ...), each a run of its policies"),
            "policies": Spec("str", help="policies compared, from oracle, gn, baseline, gn_closed, baseline_closed, depth, random, direct, everything, separated by commas"),
            "settle_steps": Spec("int", low=0, high=10_000, help="simulation steps (240 a second) the scene settles after each removal"),
            "max_picks": Spec("int", low=0, high=1000, help="removals before the target is lifted, at most"),
        },
    ),
}


# Constraints between a notebook's resolved parameters: (test, message) pairs.
CONSTRAINTS: dict[str, tuple[tuple[Callable[[dict], bool], str], ...]] = {
    "03_relationship_models": (
        (lambda p: p["n_val"] + p["n_test"] + p["detector_holdout"] <= p["n_scenes"] - 4,
         "n_val, n_test and detector_holdout must leave the detector at least 4 training scenes "
         "(n_val + n_test + detector_holdout <= n_scenes - 4)"),
        (lambda p: _names_ok(p["families"], ("bin", "table")), "families must be distinct values of bin, table separated by commas"),
        (lambda p: p["ablation_family"] in p["families"].split(","), "ablation_family must be one of families"),
        (lambda p: p["checkpoints"] <= p["iterations"], "checkpoints must be at most iterations"),
        (lambda p: _counts_ok(p["timing_objects"], 2, 60), "timing_objects must be integers in [2, 60] separated by commas"),
        (lambda p: p["rgbd_runs"] <= p["runs"], "rgbd_runs must be at most runs (each RGB-D run is paired with the RGB run of its seed)"),
    ),
    "09_picking_order": (
        (lambda p: p["n_scenes"] <= NOTEBOOKS["03_relationship_models"][0][p["profile"]]["n_test"],
         "n_scenes must be at most notebook 03's n_test at this profile (the picking scenes are its test scenes)"),
        (lambda p: p["model_runs"] <= NOTEBOOKS["03_relationship_models"][0][p["profile"]]["runs"],
         "model_runs must be at most notebook 03's runs at this profile (the learned policies use its trained models)"),
        (lambda p: _names_ok(p["policies"], ("oracle", "gn", "baseline", "gn_closed", "baseline_closed", "depth", "random",
                                              "direct", "everything")),
         "policies must be distinct values of oracle, gn, baseline, gn_closed, baseline_closed, depth, random, direct, "
         "everything separated by commas"),
    ),
    "05_spherical_disks": (
        (lambda p: _channels_ok(p["channels"]),
         "channels must be distinct values of 1, 2, 3, 5, 7, 9, 11, 13 separated by commas"),
        (lambda p: p["extra_c"] in CHANNELS, "extra_c must be one of 1, 2, 3, 5, 7, 9, 11, 13"),
    ),
    "06_vehicle_distances": (
        (lambda p: p["runs_pixels"] <= p["runs_no_pixel"],
         "runs_pixels must be at most runs_no_pixel (each D_d run starts from a no-pixel run's box layers)"),
        (lambda p: p["extra_runs"] <= p["runs_no_pixel"],
         "extra_runs must be at most runs_no_pixel (each extra run is paired with the no-pixel run of its seed)"),
        (lambda p: p["cosine_periods"] <= min(p["epochs_no_pixel"], p["epochs_pixels"]),
         "cosine_periods must be at most epochs_no_pixel and epochs_pixels (a period lasts at least one epoch)"),
    ),
}


# Notebooks whose work runs on the CPU whatever ``device`` says (graph metrics, the simulator,
# symbolic checks): they still refuse a device the machine lacks, and their results record ``cpu``.
CPU_ONLY = ("01_graph_metrics", "02_bin_scenes", "04_projection_invariance")

CHANNELS = (1, 2, 3, 5, 7, 9, 11, 13)  # the channel hyperparameters of the thesis's Table 4.1


def parse_channels(text: str) -> list[int]:
    """``"1,3,7"`` → ``[1, 3, 7]``; ``ValueError`` unless distinct values of :data:`CHANNELS`."""
    try:
        values = [int(v) for v in str(text).split(",") if v.strip()]
    except ValueError:
        values = []
    if not values or len(set(values)) != len(values) or any(v not in CHANNELS for v in values):
        raise ValueError(f"channels must be distinct values of {', '.join(map(str, CHANNELS))} separated by commas; "
                         f"got {text!r}")
    return values


def _names_ok(text: str, allowed: tuple[str, ...]) -> bool:
    names = str(text).split(",")
    return bool(names) and len(set(names)) == len(names) and all(v in allowed for v in names)


def parse_counts(text: str) -> list[int]:
    """``"2,4,8"`` → ``[2, 4, 8]``; ``ValueError`` unless integers separated by commas."""
    try:
        return [int(v) for v in str(text).split(",")]
    except ValueError:
        raise ValueError(f"expected integers separated by commas, got {text!r}") from None


def _counts_ok(text: str, low: int, high: int) -> bool:
    try:
        values = parse_counts(text)
    except ValueError:
        return False
    return bool(values) and all(low <= v <= high for v in values)


def _channels_ok(text: str) -> bool:
    try:
        return bool(parse_channels(text))
    except ValueError:
        return False


def resolve_notebook(notebook: str, profile: str, **params: Any) -> dict[str, Any]:
    """:func:`resolve` with the profile table of ``notebook`` (a key of :data:`NOTEBOOKS`), then its
    :data:`CONSTRAINTS`."""
    if notebook not in NOTEBOOKS:
        raise ValueError(f"notebook must be one of {', '.join(NOTEBOOKS)}; got {notebook!r}")
    table, specs = NOTEBOOKS[notebook]
    resolved = resolve(profile, table, specs, **params)
    for test, message in CONSTRAINTS.get(notebook, ()):
        if not test(resolved):
            raise ValueError(f"{message}; got " + ", ".join(f"{k}={resolved[k]}" for k in specs if k in message))
    return resolved
