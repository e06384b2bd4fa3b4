# Jupyter Book 1.x configuration of the companion.
title: "Object relationships, reproduced"
author: the thesislib contributors
# shown in the footer beside the author, as LICENSE states it
copyright: "2026"
only_build_toc_files: true
# Hidden files and folders (".*", "**/.*") are never sources: make test leaves executed copies of the
# notebooks under .executed/, which Sphinx's own file search would read as extra documents.
exclude_patterns: [_build, .venv, data, results, "**.ipynb_checkpoints", README.md, CONTRIBUTING.md, CHANGELOG.md, ".*", "**/.*"]

execute:
  # Nothing executes at build time: tools/execute_notebooks.py runs every notebook first (papermill,
  # into .executed/<profile>/, each copy keyed by the notebook, thesislib's code, the profile and the
  # environment), and the book renders those copies (tools/stage_book.py links them in).
  execute_notebooks: "off"

parse:
  myst_enable_extensions: [amsmath, dollarmath, colon_fence, deflist]

bibtex_bibfiles:
  - book/references.bib

html:
  use_issues_button: false
  use_repository_button: false
  home_page_in_navbar: true
  extra_footer: "Every number in this book is computed by thesislib when the book is built."

sphinx:
  extra_extensions:
    - sphinx_proof
    - sphinx.ext.autodoc
    - sphinx.ext.napoleon
    - sphinx-mathjax-offline
  local_extensions:
    companion: book/_ext
  config:
    numfig: true
    autodoc_member_order: bysource
    numfig_secnum_depth: 0
    bibtex_reference_style: author_year
    bibtex_default_style: plain
    nb_execution_raise_on_error: true
    nb_merge_streams: true
    nb_render_markdown_format: myst
    language: en
