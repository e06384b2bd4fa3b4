"""Which documents the book reads: exactly those of ``_toc.yml``, and the pages that read the
results files (which the notebooks rewrite before the build) re-read in every build."""

from __future__ import annotations

from sphinx.errors import ExtensionError

COMPARISON_DOC = "book/thesis_vs_reproduction"
REPRODUCE_DOC = "book/reproduce"  # its run-time table reads the results files too
CHAPTER_DOCS = ("book/chapter3", "book/chapter4")  # their scale-to-decide tables read them too
RESULTS_DOCS = (REPRODUCE_DOC, *CHAPTER_DOCS, COMPARISON_DOC)


def on_env_get_outdated(app, env, added, changed, removed):
    # The pages that read the results files, which the notebooks rewrite: always re-read them.
    return [doc for doc in RESULTS_DOCS if doc in env.found_docs]


def extra_documents(found, toc) -> list[str]:
    """The documents Sphinx found that the table of contents does not list (each would be read
    as a page of its own, a notebook among them a second time)."""
    return sorted(set(found) - set(toc))


def on_env_before_read_docs(app, env, docnames):
    # The book reads exactly the documents of _toc.yml, whatever folders a test run, an editor or a
    # user left in the tree.
    site_map = getattr(app.config, "external_site_map", None)
    extra = extra_documents(env.found_docs, site_map) if site_map is not None else []
    if extra:
        raise ExtensionError(f"documents outside _toc.yml would be read: {', '.join(extra)}; add their folder "
                             "to exclude_patterns in _config.yml")
