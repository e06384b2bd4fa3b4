"""The tables of each notebook: its profile values (directive ``profile-table``, from
``thesislib.profiles``) and its run times (directives ``run-times`` and ``run-time``): each
notebook's ``elapsed_s`` in this build and in its committed full run, from the results files'
provenance."""

from __future__ import annotations

from pathlib import Path

from docutils import nodes
from docutils.parsers.rst import Directive

from .executed import _profile
from .tables import _table


class ProfileTable(Directive):
    """The profile values of one notebook's parameters, from its chapter object."""

    required_arguments = 1

    def run(self):
        from thesislib.profiles import PROFILES, chapters

        name = self.arguments[0]
        if name not in chapters():
            raise self.error(f"unknown notebook {name!r}; known: {', '.join(chapters())}")
        params = chapters()[name].params
        rows = [[key, p.help, *(p.shown(profile) for profile in PROFILES)] for key, p in params.items()]
        return [_table(["parameter", "meaning", *PROFILES], rows, [14, 40, 10, 10, 10])]


def _duration(seconds: float) -> str:
    seconds = round(seconds)
    return f"{seconds} s" if seconds < 60 else f"{seconds // 60} min {seconds % 60:02d} s"


def _run_cell(record) -> str:
    if record is None:
        return "not in this build"
    prov = record["provenance"]
    kernels = (prov.get("cpu") or {}).get("kernels")  # the instruction set of torch's CPU kernels, when recorded
    where = prov["device"] + (f", {kernels} kernels" if kernels and prov["device"] == "cpu" else "")
    return f"{_duration(prov['elapsed_s'])} ({where}, {prov['started'][:10]})"


class RunTimes(Directive):
    """Each notebook's wall-clock time in this build and in its committed full run, read from the
    results files' provenance (``elapsed_s``, the device, the date): no time is typed by hand."""

    has_content = False

    def run(self):
        from thesislib.profiles import chapters
        from thesislib.results import build_results, load_results

        root = Path(self.state.document.settings.env.srcdir)
        profile = _profile()
        folder, current = build_results(root / "results", profile)
        full = load_results(root / "results", "full")
        rows = [[name, _run_cell(current.get(name)),
                 _run_cell(full[name]) if name in full else "not committed"] for name in chapters()]
        total = sum(r["provenance"]["elapsed_s"] for n, r in current.items() if n in chapters())
        note = nodes.paragraph(text=(f"Wall-clock time of each notebook (kernel start excluded) in the build of this page, "
                                     f"at the {profile} profile: {_duration(total)} in all, from the results files under "
                                     f"{folder.relative_to(root).as_posix()}/; and in the committed full-profile runs under "
                                     "results/full/."))
        return [note, _table(["notebook", f"this build ({profile})", "committed full run"], rows, [20, 20, 20])]


class RunTime(Directive):
    """One notebook's run time, for its opening cell: in this build (its results file, written when
    it ran) and in the committed full run, read from their provenance."""

    required_arguments = 1

    def run(self):
        from thesislib.profiles import chapters
        from thesislib.results import build_results, load_results

        name = self.arguments[0]
        if name not in chapters():
            raise self.error(f"unknown notebook {name!r}; known: {', '.join(chapters())}")
        root = Path(self.state.document.settings.env.srcdir)
        profile = _profile()
        current = build_results(root / "results", profile)[1].get(name)
        full = load_results(root / "results", "full").get(name) if profile != "full" else None
        parts = [f"{_run_cell(current) if current else 'not run yet'} at the {profile} profile in this build"]
        if profile != "full":
            parts.append(f"{_run_cell(full)} at full (committed)" if full else "the full profile not committed")
        return [nodes.paragraph(text="Time to run: " + "; ".join(parts) + " (wall clock, from the results files).")]
