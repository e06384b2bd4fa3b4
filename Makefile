# Entry points of the companion. `make book` and `make test` are the README's two commands;
# both set up the virtual environment first and skip that step when nothing changed.
SHELL := /bin/bash
.SHELLFLAGS := -eu -o pipefail -c
.DEFAULT_GOAL := help

PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
# The install stamp is named after the content of the files that define the environment (the lock
# included), so editing one of them (or checking out another version) reinstalls, and nothing else does.
ENV_HASH := $(shell cat environment.txt environment.lock pyproject.toml | sha256sum | cut -c1-16)
STAMP := $(VENV)/.installed-$(ENV_HASH)
# Tests run in a network namespace with loopback only, where the machine allows it,
# which proves that nothing downloads at run time.
NONET := tools/nonet
export PATH := $(abspath $(BIN)):$(PATH)
export PYTHONHASHSEED := 0
# Python keeps the bytecode it compiles (in __pycache__ folders, git-ignored): a shell that sets
# PYTHONDONTWRITEBYTECODE makes every process compile torch, torchvision, scipy and sympy again
# from source: importing thesislib's two chapter packages took 12 s so and 5 s from the kept bytecode
# here, for each of the fifteen or so Python processes of make test.
unexport PYTHONDONTWRITEBYTECODE

# The instruction set of the CPU kernels (torch's, MKL's, oneDNN's). float32 sums in another order
# under another set, so a book built with AVX-512 kernels has other numbers than one built where
# only AVX2 exists (every trained number of notebook 03 changed, no verdict: the Reproduce page).
# ISA=avx2 limits every kernel to AVX2, which every machine of this kind has; empty: the CPU's own.
ISA ?=
ifeq ($(ISA),avx2)
export ATEN_CPU_CAPABILITY := avx2
export MKL_ENABLE_INSTRUCTIONS := AVX2
export MKL_CBWR := AVX2
export ONEDNN_MAX_CPU_ISA := AVX2
else ifneq ($(ISA),)
$(error ISA must be avx2 or empty (the CPU's own kernels); got '$(ISA)')
endif

NB ?= 01_graph_metrics
PROFILE ?= smoke
ARGS ?=

.PHONY: help setup lock book test test-cluster plan-full unit stage-smoke execute-smoke notebooks after-notebooks book-smoke smoke-book-build lab rerun publish-full bench strip clean

help:
	@echo "make help              this list: every target, one line each"
	@echo "make setup             create .venv from environment.lock (hashes required) and install thesislib (skipped when nothing changed)"
	@echo "make lock              regenerate environment.lock, every distribution pinned with hashes, from environment.txt's pins"
	@echo "make book              set up, execute every notebook at book into .executed/book (each kept while current), render _build/html (ISA=avx2: AVX2 kernels only)"
	@echo "make test              set up, unit/property tests and every notebook at smoke in one session, then the smoke book (-W): what CI runs"
	@echo "make book-smoke        every notebook at smoke, their results files checked, and the smoke book (-W): the whole book in minutes"
	@echo "make unit              the unit and property tests alone"
	@echo "make notebooks         every notebook executed at smoke into .executed/smoke, then their results files checked"
	@echo "make stage-smoke       empty .executed/smoke and results/smoke (a step of test, notebooks, book-smoke)"
	@echo "make execute-smoke     every notebook executed at smoke into .executed/smoke, two side by side (a step of notebooks, book-smoke)"
	@echo "make after-notebooks   check results/smoke's files against each chapter's metrics schema and claims"
	@echo "make smoke-book-build  render the smoke book from the executed copies under .executed/smoke (-W, then check_book_html.py)"
	@echo "make test-cluster      the notebooks' results on the local and the submitit-local executors, compared (slow)"
	@echo "make plan-full NB=06_vehicle_distances   the notebook's full jobs: which are done, the hours of the rest (DATA=<data_dir>)"
	@echo "make rerun NB=01_graph_metrics PROFILE=smoke ARGS='-p seed 7'   papermill rerun of one notebook (custom runs: results/custom/<hash>/)"
	@echo "make publish-full NB=01_graph_metrics   run one notebook at full and write results/full/ (clean tree only)"
	@echo "make lab               set up and open JupyterLab on notebooks/"
	@echo "make bench             install the benchmark extras and run the benchmarks/bench_*.py scripts"
	@echo "make strip             remove outputs from the notebooks before committing (nbstripout)"
	@echo "make clean             remove the build and generated data (keeps results/full, results/custom, results/unpublished)"

setup: $(STAMP)

# The install is environment.lock (every distribution of .venv pinned with the sha256 of its files,
# made from environment.txt by make lock) with hashes required, once tools/check_lock.py has checked
# that the lock holds environment.txt's pins; then thesislib itself, editable, without dependencies.
# uv (the lock's entry, installed by pip with its hashes) does it with pip's own package sources
# (tools/uv_flags.py; not its constraint files, which make lock resolved under): about 20 s here, where pip took 114 s for the same versions; where uv
# cannot be had, pip does it.
$(STAMP): environment.txt environment.lock pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	@$(BIN)/python tools/check_lock.py --pins-only
	@$(BIN)/python tools/check_lock.py --entry uv > $(VENV)/.uv-requirement.txt
	@$(BIN)/python -m pip install --quiet --disable-pip-version-check --require-hashes -r $(VENV)/.uv-requirement.txt || true
	if test -x $(BIN)/uv; then \
	  mapfile -t flags < <($(BIN)/python tools/uv_flags.py --no-constraints) && \
	  $(BIN)/uv pip install --quiet --python $(BIN)/python "$${flags[@]}" --require-hashes -r environment.lock && \
	  $(BIN)/uv pip install --quiet --python $(BIN)/python --no-deps --no-build-isolation -e .; \
	else \
	  $(BIN)/python -m pip install --quiet --disable-pip-version-check --require-hashes -r environment.lock && \
	  $(BIN)/python -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .; \
	fi
	@rm -f $(VENV)/.installed-* $(VENV)/.uv-requirement.txt
	@touch $@

# environment.lock from environment.txt: every distribution resolved for Linux x86-64 and the venv's
# CPython 3.11 with pip's package sources (tools/uv_flags.py), each pinned with the sha256 of its
# files. A version already in the lock stays where environment.txt allows it (uv keeps an output
# file's pins); LOCK_UPGRADE=1 resolves every one afresh. Commit the lock; make setup installs it.
lock:
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	@test -x $(BIN)/uv || $(BIN)/python -m pip install --quiet --disable-pip-version-check "$$(grep -m1 '^uv==' environment.txt)"
	mapfile -t flags < <($(BIN)/python tools/uv_flags.py) && \
	$(BIN)/uv pip compile --quiet "$${flags[@]}" environment.txt --generate-hashes --python $(BIN)/python \
	  --python-platform x86_64-manylinux_2_28 --custom-compile-command "make lock" $(if $(LOCK_UPGRADE),--upgrade) \
	  -o environment.lock
	$(BIN)/python tools/check_lock.py --pins-only

# Every build executes the notebooks the same way (tools/execute_notebooks.py: papermill, one after
# the other in _toc.yml's order, into .executed/<profile>/, each copy served again only while its key
# (the notebook, thesislib's code, the tool, the profile, the threads, the lock and the kernels) and
# the results files its run wrote hold), then Jupyter Book renders those copies with execution off
# (tools/stage_book.py refuses a missing or stale copy and links them in).
book: setup
	THESISLIB_PROFILE=book $(NONET) $(BIN)/python tools/execute_notebooks.py --profile book --out .executed/book
	$(BIN)/python tools/stage_book.py book .executed/book _build/book-src
	THESISLIB_PROFILE=book $(BIN)/jupyter-book build _build/book-src --path-output _build/book
	@rm -rf _build/html && cp -r _build/book/_build/html _build/html
	$(BIN)/python tools/check_book_html.py _build/html --strict
	@echo "The book is built: open $(abspath _build/html/index.html)"

# make test runs the unit and property tests and every notebook's execution at smoke
# (tests/test_execute_notebooks.py with --execute-notebooks: tools/execute_notebooks.py, as every
# build executes them) in one session of two workers (the unit tests see THESISLIB_PROFILE=smoke too;
# none reads it), the notebooks first and longest first (tests/conftest.py puts them first; pytest
# 9 reads `tests/test_execute_notebooks.py tests` as `tests`), each worker keeping two tests queued
# (--maxschedchunk 1), so that the short tests fill in around the long notebooks and both workers
# end together (notebook 05 runs beside other tests here: at smoke its numbers are not meaningful;
# make book runs it alone). Notebook 09 may start while 03 still trains the models it reads: a job
# that another process runs is waited for, not run twice (thesislib.jobs). The after_notebooks tests wait for the
# notebooks' results files (run alone, make unit makes its own); they and the smoke book's build
# (one process each, rendering the copies executed here) then run side by side.
test: setup stage-smoke
	THESISLIB_PROFILE=smoke $(ONE_THREAD) $(NONET) $(BIN)/python -m pytest -n 2 --maxschedchunk 1 --durations=12 \
	  -m "not cluster and not after_notebooks" --execute-notebooks .executed/smoke tests
	$(MAKE) --no-print-directory -j 2 --output-sync=target after-notebooks smoke-book-build
	@echo "All checks passed."

# Two workers, one thread each: two torch processes that each take both cores slow each other
# down many times over (the unit tests took 5 min 58 s so, 1 min 05 s with one thread each).
ONE_THREAD := OMP_NUM_THREADS=1 MKL_NUM_THREADS=1
UNIT_MARKS ?= not cluster

# worksteal: a worker that runs out of tests takes half of the other's queue, so the two end together
unit: setup
	$(ONE_THREAD) $(NONET) $(BIN)/python -m pytest -n 2 --dist worksteal --durations=12 -m "$(UNIT_MARKS)" tests

# What a notebook's full run would submit, what is done and the hours of the rest (thesislib.jobs)
plan-full: setup
	@test -n "$(NB)" || { echo "usage: make plan-full NB=06_vehicle_distances"; exit 1; }
	$(BIN)/python tools/plan_full.py $(NB) $(DATA)

# The executors of thesislib.jobs on whole notebooks (slow: each notebook runs once per executor)
test-cluster: setup
	$(ONE_THREAD) $(NONET) $(BIN)/python -m pytest -v -m cluster tests

# Every notebook executes once, at smoke, into .executed/smoke/ (git-ignored; the committed notebooks
# never get outputs), longest first on two workers (tests/test_execute_notebooks.py's order), and the
# smoke book renders those copies without executing them again. Their results files (results/smoke/,
# emptied first so that none is left from an older run) are then checked against each chapter's
# metrics schema and claims.
stage-smoke:
	@rm -rf .executed/smoke results/smoke && mkdir -p .executed/smoke

execute-smoke: setup stage-smoke
	THESISLIB_PROFILE=smoke $(ONE_THREAD) $(NONET) $(BIN)/python -m pytest -n 2 --maxschedchunk 1 -m notebooks \
	  --execute-notebooks .executed/smoke tests/test_execute_notebooks.py

notebooks: execute-smoke
	$(MAKE) --no-print-directory after-notebooks

after-notebooks: setup
	THESISLIB_RESULTS=results/smoke $(ONE_THREAD) $(NONET) $(BIN)/python -m pytest -q -m after_notebooks tests

book-smoke: execute-smoke
	$(MAKE) --no-print-directory -j 2 --output-sync=target after-notebooks smoke-book-build

smoke-book-build: setup
	$(ONE_THREAD) $(BIN)/python tools/stage_book.py smoke .executed/smoke _build/smoke-src
	THESISLIB_PROFILE=smoke $(NONET) $(BIN)/jupyter-book build _build/smoke-src -W --keep-going --path-output _build/smoke
	$(BIN)/python tools/check_book_html.py _build/smoke/_build/html --strict
	@echo "Smoke book: $(abspath _build/smoke/_build/html/index.html)"

lab: setup
	$(BIN)/jupyter lab notebooks

rerun: setup
	@mkdir -p _build/rerun
	THESISLIB_PROFILE=$(PROFILE) $(BIN)/papermill notebooks/$(NB).ipynb _build/rerun/$(NB)-$(PROFILE).ipynb -p profile $(PROFILE) $(ARGS)

publish-full: setup
	@git rev-parse HEAD > /dev/null || { echo "publish-full needs a git checkout, so the result names its code"; exit 1; }
	@test -z "$$(git status --porcelain -- . ':(exclude)results')" || \
		{ echo "publish-full refuses a tree with uncommitted changes: commit them first, so the result names its code"; exit 1; }
	@mkdir -p _build/rerun
	THESISLIB_PROFILE=full THESISLIB_PUBLISH=1 $(BIN)/papermill notebooks/$(NB).ipynb _build/rerun/$(NB)-full.ipynb -p profile full $(ARGS)
	@echo "Published results/full/$(NB).json: review it, then commit it (a run that could not publish, because"
	@echo "the tree or the code changed, wrote results/unpublished/full/$(NB).json instead; its notebook says where)."

# benchmark-only extras (e3nn, the peer of the spherical layers), installed here only
bench: setup
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -r benchmarks/requirements.txt
	@for f in benchmarks/bench_*.py; do echo "== $$f"; $(BIN)/python $$f; done

clean:
	rm -rf _build .executed data results/smoke results/book

strip: setup
	$(BIN)/nbstripout notebooks/*.ipynb
