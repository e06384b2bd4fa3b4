"""The book renders notebooks executed before it is built, never during it.

``tools/execute_notebooks.py`` executes every notebook into ``.executed/<profile>/`` (keyed by the
notebook, every file of ``thesislib``, the profile and the environment) and stamps each copy's
metadata (``thesislib.execution``); ``tools/stage_book.py`` links those copies in, and
``_config.yml`` switches myst-nb's execution off. This module refuses a notebook that was not
executed so, or was executed at another profile than this build's (a book built from the
repository's bare notebooks would show no output at all), and gives Sphinx a config value that
changes with ``thesislib``'s code, so that every page (the API reference, which autodoc reads from
the code, included) is read again when the code changes."""

from __future__ import annotations

import json
from pathlib import Path

from sphinx.errors import ExtensionError

STAMP = "thesislib"  # tools/execute_notebooks.py's metadata entry


def code_hash(root: Path, profile: str) -> str:
    """The config value's key: every file of ``thesislib`` and the profile."""
    from thesislib.codehash import tree_hash

    return tree_hash(root, f"profile={profile}")


def _profile() -> str:
    from thesislib.profiles import default_profile

    return default_profile()


def on_config_inited(app, config):
    config.companion_code_hash = code_hash(Path(app.srcdir), _profile())


def execution_problem(path: Path, profile: str) -> str | None:
    """Why the notebook at ``path`` cannot be rendered by a build at ``profile`` (``None`` where it can)."""
    try:
        notebook = json.loads(Path(path).read_text(encoding="utf-8"))
    except json.JSONDecodeError as error:
        return f"is not a notebook that JSON can read ({error})"
    stamp = notebook.get("metadata", {}).get(STAMP, {}).get("execution")
    if stamp is None:
        return "was not executed by tools/execute_notebooks.py"
    if stamp.get("profile") != profile:
        return f"was executed at {stamp.get('profile')}, and this build is at {profile}"
    return None


def check_executed(app, env, docnames):
    """Refuse, before any page is read, a notebook that :func:`execution_problem` rejects."""
    profile = _profile()
    problems = []
    for doc in docnames:
        path = Path(env.doc2path(doc))
        if path.suffix == ".ipynb":
            problem = execution_problem(path, profile)
            if problem:
                problems.append(f"{doc} {problem}")
    if problems:
        raise ExtensionError("; ".join(problems) + ". Build the book with make book (or make book-smoke), which "
                             "executes the notebooks into .executed/ first and renders those copies")
