"""Fixtures shared by the test modules. Each ``test_<name>.py`` tests the module, package or tool
whose path ends in ``<name>`` (underscores for the folders: ``test_close_calls_anticipation.py``
tests ``thesislib/traffic/close_calls/anticipation.py``), or is one of :data:`ACROSS_MODULES`;
``test_conftest.py`` holds that rule."""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# the test modules that check several modules together, and what they check
ACROSS_MODULES = {
    "frame": "the frame every notebook runs in: profiles, the results file, seeds and devices",
    "notebooks": "the committed notebooks: their parameters, their cells, the book's wiring",
    "results_files": "the results files that notebooks write, against the claims that read them",
    "executors_notebook": "notebooks run on each executor of thesislib.jobs",
    "import_graph": "the package's layout: no import circle, no module over 500 lines",
    "notebook_setup": "thesislib.notebook.start, the setup call every notebook makes",
    "picking_steps": "notebook 09's steps across binpicking.picking's episodes, report and figures",
    "seed_blocks": "every notebook's seed rules: full's seeds disjoint from book's and smoke's, all within range",
    "claims_revisions": "claims.REVISIONS across the chapters' claims: the commits they name, shared declarations",
    "stats_seeds": "each paired seed's difference, from thesislib.stats through the typed results files",
    "workers": "every notebook's parallel parts, equal at workers 1 and 2",
    "workers_default": "the machine's workers, through thesislib.machine, profiles, the chapters and results files",
    "citation": "how to cite: CITATION.cff, the cite page's and the README's BibTeX, the changelog, pyproject's version",
    "makefile": "the Makefile's targets: make help lists each one",
    "lock": "environment.lock against environment.txt and the running environment (tools/check_lock.py)",
}


@pytest.fixture
def repo() -> Path:
    """The repository's root folder."""
    return ROOT


def pytest_addoption(parser):
    parser.addoption("--execute-notebooks", metavar="DIR", default=None,
                     help="execute every notebook at THESISLIB_PROFILE into DIR with tools/execute_notebooks.py "
                          "(the tests marked notebooks; make test passes .executed/smoke). Without it they are deselected.")


def pytest_collection_modifyitems(config, items):
    # The notebooks' executions run only when asked for (make test, make notebooks): `pytest tests`
    # stays the unit and property tests. When asked for, they go first, in their own order (longest
    # first, tests/test_execute_notebooks.py), so that the short tests fill in around them.
    notebooks = [item for item in items if item.get_closest_marker("notebooks")]
    if config.getoption("--execute-notebooks") is None:
        if notebooks:
            config.hook.pytest_deselected(items=notebooks)
            items[:] = [item for item in items if not item.get_closest_marker("notebooks")]
    else:
        items[:] = notebooks + [item for item in items if not item.get_closest_marker("notebooks")]


def pytest_terminal_summary(terminalreporter, config):
    # One line per executed notebook, from the copies' stamps: the log shows what ran, once
    out = config.getoption("--execute-notebooks")
    if out is None or hasattr(config, "workerinput"):
        return
    import json

    for copy in sorted((Path(out) / "notebooks").glob("*.ipynb")):
        stamp = json.loads(copy.read_text(encoding="utf-8")).get("metadata", {}).get("thesislib", {}).get("execution")
        if stamp:
            terminalreporter.write_line(f"executed {copy.stem} at {stamp['profile']} in {stamp['elapsed_s']:.0f} s")
