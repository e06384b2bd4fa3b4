"""The chapter object of notebook 04 (projection and translation equivariance, Section 4.3)."""

from __future__ import annotations

from dataclasses import dataclass

from ..claims import Claim
from ..profiles import Chapter, Field, Param
from ..typed_results import Record, field, number

PROPOSITIONS = ("prop_4_1", "prop_4_2", "prop_4_3")


@dataclass(frozen=True)
class Proposition41(Record):
    """The check of Proposition 4.1 (``metrics["prop_4_1"]``): whether it holds on every random
    motion, their number, the largest violation, per kind and per step of the decomposition, the
    proof's remarks, and the whole-motion witness of combined motions."""

    holds: bool
    cases: int
    largest_violation: float = field(number)
    kinds: dict
    steps: dict
    proof_remarks: dict
    combined: dict


@dataclass(frozen=True)
class Proposition42(Record):
    """The check of Proposition 4.2 (``metrics["prop_4_2"]``)."""

    holds: bool
    cases: int
    largest_violation: float = field(number)
    smallest_relative_decrease: float = field(number)
    median_relative_decrease: float = field(number)
    symbolic: dict


@dataclass(frozen=True)
class Proposition43(Record):
    """The check of Proposition 4.3 (``metrics["prop_4_3"]``)."""

    holds: bool
    cases: int
    largest_violation: float = field(number)
    smallest_relative_gap: float = field(number)
    points_on_circle: bool
    symbolic_conditions: bool


def _props_ours(m) -> str:
    parts = [f"{k[5:].replace('_', '.')}: {'holds' if getattr(m, k).holds else 'FAILS'} ({getattr(m, k).cases} "
             f"cases, worst {getattr(m, k).largest_violation:.0e})" for k in PROPOSITIONS]
    return "; ".join(parts)


def _props_verdict(m) -> str:
    ok = all(getattr(m, k).holds for k in PROPOSITIONS)
    remark, combined = m.prop_4_1.proof_remarks, m.prop_4_1.combined
    notes = (["two proof steps corrected"] if remark.get("half_turn_same_projections") is False else []) + \
        ([f"combined motions: the proof's factor-by-factor gap closed by a whole-motion witness "
          f"({combined['cases']} cases)"] if combined and combined.get("holds") else [])
    state = "holds" if ok else "does not hold"
    return f"{state} ({'; '.join(notes)})" if notes else state


_PROPOSITION = "{}: whether it holds on every random case, the cases, the largest violation and the symbolic checks"

PROJECTION_INVARIANCE = Chapter(
    notebook="04_projection_invariance",
    title="Why rectilinear projection breaks translation equivariance (Section 4.3)",
    thesis_chapter=4,
    params={
        "n_transforms": Param(int, smoke=40, book=2000, full=20000, low=1,
                              help="random rigid motions tried per kind of the decomposition (4.15)"),
        "n_pairs": Param(int, smoke=50, book=200, full=500, low=1, help="random point pairs each motion is applied to"),
        "n_configs": Param(int, smoke=300, book=5000, full=100000, low=1,
                           help="random configurations for Propositions 4.2 and 4.3"),
    },
    metrics={
        "box_aspect_by_place": Field(dict, "aspect ratio of one vehicle's box at places of the narrow and wide images"),
        "shape_sweep": Field(dict, "the box's shape as the object moves or turns across the field of view"),
        "prop_4_1": Field(dict, _PROPOSITION.format("Proposition 4.1") + ", per kind of motion, and the proof's remarks",
                         parse=Proposition41.from_dict),
        "prop_4_2": Field(dict, _PROPOSITION.format("Proposition 4.2"),
                         parse=Proposition42.from_dict),
        "prop_4_2_figure": Field(dict, "the figure of Proposition 4.2: its rotation and point angles (degrees) and "
                                       "d_P of the two points before and after the rotation"),
        "prop_4_3": Field(dict, _PROPOSITION.format("Proposition 4.3"),
                         parse=Proposition43.from_dict),
        "spherical": Field(dict, "the same checks for the spherical projection (every rotation preserves its distances)"),
    },
    claims=(
        Claim(key="props_4_1_to_4_3", where="§4.3, Props 4.1–4.3", statement="Rectilinear projection preserves "
              "projected distances only under rotations about the optical axis (and π-rotations about orthogonal "
              "axes); spherical projection under all rotations.", thesis="proved", ours=_props_ours,
              verdict=_props_verdict),
    ),
    seed_help="random seed of the random motions, point pairs and configurations",
    device_help="auto | cpu | cuda (this notebook computes on the CPU only)",
    cpu_only=True,
)
