"""The chapter object of notebook 05 (spherical against planar convolutions on caps, Section 4.4).

A parameter's ``help`` is one line, what ``papermill --help-notebook`` and the parameters cell
show; where there is more to say, it is said here.

Parameters of notebook 05, in more words:

- ``epochs``: the equal-epochs comparison, which, unlike the comparison at the time budget, does
  not depend on the machine.
- ``reading``: ``diameter``: the cap's size d is its arc length across; ``radius``: its angular
  radius (the thesis's formula).
"""

from __future__ import annotations

from ..claims import Claim, stated
from ..declarations import REVISIONS
from ..profiles import SUMMARY, Chapter, Constraint, Field, Option, Param, non_empty_path
from ..typed_results import comparisons, mapping, number
from ..stats import Comparison

# The thesis's Table 4.1: trainable parameters (spherical, planar) of the two RPNs for each channel
# hyperparameter c, quoted here once; its keys are the values of c the thesis trained.
TABLE_4_1 = {1: (17833, 5417), 2: (19567, 5864), 3: (21685, 6409), 5: (32095, 9122), 7: (45577, 12619),
             9: (62131, 16900), 11: (81757, 21965), 13: (104455, 27814)}
CHANNELS = tuple(TABLE_4_1)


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


def _channels_ok(text: str) -> bool:
    try:
        return bool(parse_channels(text))
    except ValueError:
        return False


def _by_c(table: dict) -> dict:
    """``{kind: {"3": x}}`` (JSON) → ``{kind: {3: x}}``."""
    return {kind: {int(c): v for c, v in by_c.items()} for kind, by_c in table.items()}


def _params_ours(m) -> str:
    pc = m.param_counts
    return "; ".join(f"c = {c}: {pc['spherical'][c]:,} spherical vs {pc['planar'][c]:,} planar"
                     for c in (min(CHANNELS), max(CHANNELS)))


# The design check of Table 4.1: our spherical/planar parameter ratio within this share of the thesis's, at each c
RATIO_TOLERANCE = 0.25


def params_check(counts: dict) -> dict:
    """Per c of Table 4.1 that ``counts`` (``{kind: {c: n}}``) holds: the thesis's and our
    spherical/planar ratios and whether ours lies within :data:`RATIO_TOLERANCE` of the thesis's."""
    out = {}
    for c, (spherical, planar) in TABLE_4_1.items():
        if c in counts["spherical"] and c in counts["planar"]:
            ours, thesis = counts["spherical"][c] / counts["planar"][c], spherical / planar
            out[c] = {"ours": ours, "thesis": thesis, "within": abs(ours / thesis - 1) <= RATIO_TOLERANCE}
    return out


def _params_verdict(m) -> str:
    check = params_check(m.param_counts)
    held = [c for c, v in check.items() if v["within"]]
    ratios = lambda key: f"{min(v[key] for v in check.values()):.1f}–{max(v[key] for v in check.values()):.1f}"
    state = "holds" if len(held) == len(check) else "does not hold" if not held else "holds in part"
    return (f"{state}: the spherical/planar parameter ratio is {ratios('ours')} here against the thesis's "
            f"{ratios('thesis')} (within ±{RATIO_TOLERANCE:.0%} at {len(held)} of {len(check)} values of c); our "
            "networks are much smaller than the thesis's")


def _spherical_ours(m) -> str:
    best, cmp = m.best_p20_at_10s, m.comparisons
    fmt = lambda v: "—" if v is None else f"{v:.1f} %"
    wins = m.spherical_lower_at_budget
    return (f"test, c chosen on validation (spherical {cmp['best_c']['spherical']}, planar {cmp['best_c']['planar']}): "
            f"p20 after 10 s ({'one CPU core' if m.get('device', 'cpu') == 'cpu' else m.device}) "
            f"{fmt(best['spherical'])} vs {fmt(best['planar'])}; mean error after "
            f"{cmp['epochs']} epochs: {stated(cmp['best_at_epochs'], 'points')}; spherical lower "
            f"with an interval above 0 for {wins['wins']} of {wins['of']} values of c at the budget")


def _spherical_primary(m) -> Comparison:
    return m.comparisons["best_at_budget"]


def _spherical_secondary(m) -> dict:
    cmp = m.comparisons
    out = {f"best of each, after {cmp['epochs']} epochs": cmp["best_at_epochs"]}
    if "best_p20_at_budget" in cmp:  # Figure 4.8's reading, exploratory (a file written before it lacks it)
        out[f"Figure 4.8's reading, 20th percentile over runs at {cmp['budget_s']:g} s"] = cmp["best_p20_at_budget"]
    for point, label in (("at_budget", f"at {cmp['budget_s']:g} s"), ("at_epochs", f"after {cmp['epochs']} epochs")):
        out.update({f"c = {c}, {label}": x for c, x in cmp[f"by_c_{point}"].items()})
    return out


_BY_KIND_C = "per kind (planar, spherical) and c: "

SPHERICAL_DISKS = Chapter(
    notebook="05_spherical_disks",
    title="Spherical against planar convolutions on spherical caps (Sections 2.4, 4.4)",
    thesis_chapter=4,
    params={
        "channels": Param(str, smoke="1,3", book="1,3,13", full=",".join(map(str, CHANNELS)),
                          help=f"channel hyperparameters c trained, from {', '.join(map(str, CHANNELS))} "
                          "(the thesis: all)"),
        "runs": Param(int, smoke=2, book=5, full=10, low=1, high=100,
                      help="runs per model and c, with their own seeds and training caps"),
        "budget_s": Param(float, smoke=1.5, book=10.0, full=60.0, low=0.1, high=3600.0,
                          help="seconds of training per run (evaluation not counted); errors read at exactly this time"),
        "epochs": Param(int, smoke=1, book=3, full=4, low=1, high=10_000,
                        help="epochs every run trains at least: the equal-epochs comparison"),
        "n_train": Param(int, smoke=256, book=2000, full=10000, low=8, high=1_000_000,
                         help="training caps per run (one epoch)"),
        "n_val": Param(int, smoke=128, book=500, full=2000, low=8, high=1_000_000,
                       help="validation caps, the same for every run: they choose the best c"),
        "n_test": Param(int, smoke=128, book=500, full=2000, low=8, high=1_000_000,
                        help="test caps, the same for every run: every reported error"),
        "extra_c": Param(int, smoke=3, book=3, full=3, low=1, high=13,
                         help="c of both models in the experiments beyond the thesis"),
        # one worker's peak memory (MiB), about twice what was measured: one rpn_run at c = 13 with book's
        # caps (1 s, 1 epoch) peaks at 583 MiB in a forked child (os.wait4's ru_maxrss), with full's 629 MiB
        "workers": Param.workers(smoke_mib=1200, book_mib=1200, full_mib=1300,
                                 help="runs trained side by side (default: the cores this process may use, capped by memory)"),
        "reading": Param(str, smoke="diameter", book="diameter", full="diameter", choices=("diameter", "radius"),
                         help="what the cap's size d is: diameter (arc length across) | radius (angular)"),
    },
    constraints=(
        Constraint(lambda p: _channels_ok(p["channels"]),
         f"channels must be distinct values of {', '.join(map(str, CHANNELS))} separated by commas", ('channels',)),
        Constraint(lambda p: p["extra_c"] in CHANNELS, f"extra_c must be one of {', '.join(map(str, CHANNELS))}", ('extra_c',)),
    ),
    metrics={
        "device": Field(str, "where the networks trained (the budget's seconds are that device's)"),
        "param_counts": Field(dict, _BY_KIND_C + "trainable parameters (Table 4.1)", parse=_by_c),
        "p20_error_curves": Field(dict, _BY_KIND_C + "the 20th-percentile test error against training time"),
        "p20_error_at_budget": Field(dict, _BY_KIND_C + "the 20th-percentile test error at the budget", parse=_by_c),
        "p20_error_at_10s": Field(dict, _BY_KIND_C + "the same after 10 s (None when the budget is shorter)", parse=_by_c),
        "val_mean_error_at_budget": Field(dict, _BY_KIND_C + "the mean validation error at the budget: it chooses c",
                                          parse=_by_c),
        "epochs": Field(dict, _BY_KIND_C + "the epochs each run trained"),
        "epochs_within_budget": Field(dict, _BY_KIND_C + "the epochs each run finished within the budget"),
        "best_p20_at_10s": Field(dict, "per kind: the 20th-percentile error after 10 s of the c chosen on validation", parse=mapping(number)),
        "comparisons": Field(dict, "the chosen c of each kind, and spherical against planar at the budget and at "
                                   "equal epochs (thesislib.stats)", parse=comparisons),
        "extras": Field(dict, "the experiments beyond the thesis at c = extra_c"),
        "spherical_lower_at_budget": Field(dict, "for how many values of c the spherical network is lower, or higher, "
                                                 "with an interval excluding 0", parse=mapping(int)),
        "summary": SUMMARY,
    },
    claims=(
        Claim(key="rpn_param_counts", where="§4.4, Table 4.1", statement="Parameter counts of the planar and spherical "
              "RPNs for each channel setting c (a design check: the spherical/planar ratio within ±25 % of Table 4.1's "
              "at each c).", thesis="Table 4.1", ours=_params_ours, verdict=_params_verdict, kind="design"),
        Claim(key="spherical_beats_planar", where="§4.4, Fig 4.8", statement="The spherical RPN reaches a lower error "
              "on the cap's curved diameter for the same training time (ours: the mean test error of the best c of "
              "each, chosen on validation, at the time budget; after equal epochs and each c are secondary).",
              thesis="≈ 7 % vs > 10 % after 10 s", ours=_spherical_ours, short="spherical vs planar RPN, error",
              primary=_spherical_primary, primary_label="best of each, at the budget", secondary=_spherical_secondary,
              unit="points", smallest_effect=1.0, smallest_effect_reason="one percentage point of size error: a tenth "
              "of the error level (7-10 %) at which the thesis compares the two networks",
              revisions=REVISIONS["spherical_beats_planar"]),
    ),
    references={"table_4_1": TABLE_4_1},
    seed_help="base random seed; run r uses seed + 1000 r (and its training caps), the validation and test caps "
              "10000 + seed and 20000 + seed",
    device_help="auto | cpu | cuda: where the networks train (the budget is seconds of that device's time)",
    options={"data_dir": Option("data", "where the runs' job folders (<data_dir>/jobs) are cached (relative: from "
                                "the repository root)", check=non_empty_path)},
    jobs=True,  # every run is a job of thesislib.jobs
)
