"""The one setup call of every notebook: its parameters checked, its run opened, seeds set, its device,
executor and folders.

>>> nb = start("03_relationship_models", globals())   # doctest: +SKIP
>>> params, used_device = nb.params, nb.device         # doctest: +SKIP

:func:`start` resolves the parameters cell through the notebook's chapter object (a name that is no
parameter, or a value out of range, is refused before any work), lets the chapter adjust them
(``Chapter.prepare``: notebook 03 checks its data source there), opens the
:class:`~thesislib.results.Run` that will write the results file, seeds python, numpy and torch,
resolves the device and applies the book's plotting style. A notebook whose chapter has a
``data_dir`` option gets that folder (``nb.data``, relative paths from the repository root) and the
jobs' folder under it (``nb.jobs``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np


@dataclass
class Notebook:
    """What :func:`start` sets up for one notebook's run."""

    params: dict[str, Any]  # the resolved, checked parameters (and the options)
    run: Any  # thesislib.results.Run: writes the results file at the end
    device: str  # where the notebook computes: "cpu" or "cuda"
    rng: np.random.Generator  # seeded with params["seed"], for code that takes a generator
    executor: Any  # thesislib.jobs.Executor: where the notebook's independent runs go
    data: Path | None = None  # the data_dir option from the repository root, where the chapter has one
    jobs: Path | None = None  # data / "jobs": every job's output folder

    def run_jobs(self, planned: Mapping[Any, Any]) -> dict[Any, dict[str, Any]]:
        """:func:`thesislib.jobs.run_mapping` of ``planned`` on this notebook's executor, device and folder."""
        from . import jobs

        if self.jobs is None:
            raise ValueError("jobs: this notebook's chapter has no data_dir, so it has no folder for jobs")
        return jobs.run_mapping(planned, self.jobs, self.executor, self.device)


def start(notebook: str, scope: Mapping[str, Any]) -> Notebook:
    """Set up the run of ``notebook`` from its parameters cell's ``scope`` (``globals()``)."""
    from . import style
    from .jobs import Executor
    from .profiles import chapter
    from .reproducibility import choose_device, seed_everything
    from .results import Run, from_repo_root

    ch = chapter(notebook)
    params = ch.resolve_scope(scope)
    run_options = ch.prepare(params) if ch.prepare is not None else {}
    run = Run(notebook, params, **run_options)
    rng = seed_everything(params["seed"])
    device = choose_device(params["device"])
    style.use()
    data = from_repo_root(params["data_dir"]) if "data_dir" in params else None
    return Notebook(params=params, run=run, device=device, rng=rng, executor=Executor.of(params), data=data,
                    jobs=None if data is None else data / "jobs")
