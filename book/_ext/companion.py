"""Sphinx extension of the companion book.

- **A cache that never serves old results.** The notebooks' execution cache is keyed by the
  content of every file of ``thesislib`` and by the run profile: changing either selects a new
  cache folder (so every notebook re-executes) and a new config value (so Sphinx re-reads every
  page). Old cache folders are removed.
- **The thesis-vs-reproduction table** (directive ``thesis-comparison``), generated from the
  results files at build time, after every notebook has run.
- **The profile tables** of the notebooks (directive ``profile-table``), from ``thesislib.profiles``.
- **The API reference** (directive ``thesislib-api``): every module of ``thesislib``, by autodoc.
- **The run times** (directive ``run-times``): each notebook's ``elapsed_s`` in this build and in
  its committed full run, from the results files' provenance.
"""

from __future__ import annotations

import hashlib
import os
import shutil
from pathlib import Path

from docutils import nodes
from docutils.parsers.rst import Directive

COMPARISON_DOC = "book/thesis_vs_reproduction"
REPRODUCE_DOC = "book/reproduce"  # its run-time table reads the results files too
RESULTS_DOCS = (REPRODUCE_DOC, COMPARISON_DOC)


def code_hash(root: Path, profile: str) -> str:
    digest = hashlib.sha256(f"profile={profile}\n".encode())
    for path in sorted((root / "thesislib").rglob("*")):
        if path.is_file() and "__pycache__" not in path.parts:
            digest.update(str(path.relative_to(root)).encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()[:16]


def _profile() -> str:
    return os.environ.get("THESISLIB_PROFILE", "book")


def on_config_inited(app, config):
    root = Path(app.srcdir)
    key = code_hash(root, _profile())
    config.companion_code_hash = key
    base = Path(config.nb_execution_cache_path or Path(app.outdir).parent / ".jupyter_cache")
    if base.name.startswith("thesislib-"):
        base = base.parent
    if base.is_dir():
        for old in base.glob("thesislib-*"):
            if old.name != f"thesislib-{key}":
                shutil.rmtree(old, ignore_errors=True)
    config.nb_execution_cache_path = str(base / f"thesislib-{key}")


def on_env_get_outdated(app, env, added, changed, removed):
    # The pages that read the results files, which the notebooks rewrite: always re-read them.
    return [doc for doc in RESULTS_DOCS if doc in env.found_docs]


def on_env_before_read_docs(app, env, docnames):
    # Read those pages last, once every notebook of this build has written its results.
    for doc in RESULTS_DOCS:
        if doc in docnames:
            docnames.remove(doc)
            docnames.append(doc)


def _table(header, rows, widths):
    table = nodes.table()
    group = nodes.tgroup(cols=len(header))
    table += group
    for w in widths:
        group += nodes.colspec(colwidth=w)
    head = nodes.thead()
    group += head
    row = nodes.row()
    for cell in header:
        row += nodes.entry("", nodes.paragraph(text=cell))
    head += row
    body = nodes.tbody()
    group += body
    for values in rows:
        row = nodes.row()
        for cell in values:
            row += nodes.entry("", nodes.paragraph(text=cell))
        body += row
    return table


class ThesisComparison(Directive):
    """The rows of the chapters' claims (:func:`thesislib.claims.all_claims`) with this build's and the committed full results."""

    has_content = False
    option_spec = {"kind": lambda text: text.strip()}

    def run(self):
        from thesislib.claims import KINDS, comparison_rows
        from thesislib.results import load_results

        root = Path(self.state.document.settings.env.srcdir)
        profile = _profile()
        full = load_results(root / "results", "full")
        # a book built at full shows its own runs (unpublished until make publish-full) beside the committed ones
        current = load_results(root / "results" / "unpublished", "full") if profile == "full" else \
            load_results(root / "results", profile)
        kind = self.options.get("kind")
        if kind is not None and kind not in KINDS:
            raise self.error(f"kind must be one of {', '.join(KINDS)}; got {kind!r}")
        rows = comparison_rows(current, full, kind)
        header = ["Thesis", "Claim", "Thesis's figure", f"Ours ({profile} profile)", "Ours (full profile)",
                  "Verdict" if kind != "design" else "Check"]
        values = [[r["where"], r["claim"], r["thesis"], r["ours"], r["ours_full"], r["verdict"]] for r in rows]
        where = "results/unpublished/full" if profile == "full" else f"results/{profile}"
        note = nodes.paragraph(text=(f"Built at the {profile} profile from {len(current)} results file(s) under "
                                     f"{where}/ and {len(full)} under results/full/."))
        return [note, _table(header, values, [8, 30, 14, 24, 14, 10])]


class ProfileTable(Directive):
    """The profile values of one notebook's parameters, from its chapter object."""

    required_arguments = 1

    def run(self):
        from thesislib.profiles import PROFILES, chapters

        name = self.arguments[0]
        if name not in chapters():
            raise self.error(f"unknown notebook {name!r}; known: {', '.join(chapters())}")
        params = chapters()[name].params
        rows = [[key, p.help, *(str(p.default(profile)) for profile in PROFILES)] for key, p in params.items()]
        return [_table(["parameter", "meaning", *PROFILES], rows, [14, 40, 10, 10, 10])]


def _duration(seconds: float) -> str:
    seconds = round(seconds)
    return f"{seconds} s" if seconds < 60 else f"{seconds // 60} min {seconds % 60:02d} s"


def _run_cell(record) -> str:
    if record is None:
        return "not in this build"
    prov = record["provenance"]
    return f"{_duration(prov['elapsed_s'])} ({prov['device']}, {prov['started'][:10]})"


class RunTimes(Directive):
    """Each notebook's wall-clock time in this build and in its committed full run, read from the
    results files' provenance (``elapsed_s``, the device, the date): no time is typed by hand."""

    has_content = False

    def run(self):
        from thesislib.profiles import chapters
        from thesislib.results import load_results

        root = Path(self.state.document.settings.env.srcdir)
        profile = _profile()
        current = load_results(root / "results", profile)
        full = load_results(root / "results", "full")
        rows = [[name, _run_cell(current.get(name)),
                 _run_cell(full[name]) if name in full else "not committed"] for name in chapters()]
        total = sum(r["provenance"]["elapsed_s"] for n, r in current.items() if n in chapters())
        note = nodes.paragraph(text=(f"Wall-clock time of each notebook (kernel start excluded) in the build of this page, "
                                     f"at the {profile} profile: {_duration(total)} in all, from the results files under "
                                     f"results/{profile}/; and in the committed full-profile runs under results/full/."))
        return [note, _table(["notebook", f"this build ({profile})", "committed full run"], rows, [20, 20, 20])]


class RunTime(Directive):
    """One notebook's run time, for its opening cell: in this build (its results file, written when
    it ran) and in the committed full run, read from their provenance."""

    required_arguments = 1

    def run(self):
        from thesislib.profiles import chapters
        from thesislib.results import load_results

        name = self.arguments[0]
        if name not in chapters():
            raise self.error(f"unknown notebook {name!r}; known: {', '.join(chapters())}")
        root = Path(self.state.document.settings.env.srcdir)
        profile = _profile()
        current = load_results(root / "results", profile).get(name)
        full = load_results(root / "results", "full").get(name) if profile != "full" else None
        parts = [f"{_run_cell(current) if current else 'not run yet'} at the {profile} profile in this build"]
        if profile != "full":
            parts.append(f"{_run_cell(full)} at full (committed)" if full else "the full profile not committed")
        return [nodes.paragraph(text="Time to run: " + "; ".join(parts) + " (wall clock, from the results files).")]


class ThesislibApi(Directive):
    """Every module of ``thesislib``, found by walking the package, each as a section with its
    ``automodule`` documentation: a new module is on the page without editing it."""

    has_content = False

    def run(self):
        import pkgutil

        from docutils.statemachine import StringList
        from sphinx.util.nodes import nested_parse_with_titles

        import thesislib

        names = ["thesislib", *sorted(m.name for m in pkgutil.walk_packages(thesislib.__path__, "thesislib."))]
        lines = []
        for name in names:
            lines += [f"``{name}``", "-" * (len(name) + 4), "", f".. automodule:: {name}", "   :members:", ""]
        holder = nodes.section()
        holder.document = self.state.document
        nested_parse_with_titles(self.state, StringList(lines, source="thesislib-api"), holder)
        return holder.children


def setup(app):
    app.add_config_value("companion_code_hash", "", "env")
    app.connect("config-inited", on_config_inited, priority=900)
    app.connect("env-get-outdated", on_env_get_outdated)
    app.connect("env-before-read-docs", on_env_before_read_docs)
    app.add_directive("thesis-comparison", ThesisComparison)
    app.add_directive("profile-table", ProfileTable)
    app.add_directive("thesislib-api", ThesislibApi)
    app.add_directive("run-times", RunTimes)
    app.add_directive("run-time", RunTime)
    return {"version": "0.1", "parallel_read_safe": False, "parallel_write_safe": True}
