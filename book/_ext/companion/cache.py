"""The notebooks' execution cache, which never serves old results: it is keyed by the content of
every file of ``thesislib``, by the run profile and by the environment (the lock's hash and the CPU
kernels' instruction set, :func:`thesislib.environment.environment_key`), so that changing any of
them selects a new cache folder (every notebook re-executes) and a new config value (Sphinx re-reads
every page). Old cache folders are removed."""

from __future__ import annotations

import shutil
from pathlib import Path


def code_hash(root: Path, profile: str) -> str:
    """The execution cache's key: every file of ``thesislib``, the profile and the environment
    (``make book ISA=avx2`` after ``make book``, or another lock, executes every notebook again)."""
    from thesislib.codehash import tree_hash
    from thesislib.environment import environment_key

    return tree_hash(root, f"profile={profile}\nenvironment={environment_key()}")


def _profile() -> str:
    from thesislib.profiles import default_profile

    return default_profile()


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
