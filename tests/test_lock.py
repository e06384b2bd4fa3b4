"""environment.lock (tools/check_lock.py): every installed distribution pinned with hashes, at the
versions of environment.txt's direct pins and of the running environment."""

import importlib.util
from importlib import metadata

import pytest

from conftest import ROOT

_SPEC = importlib.util.spec_from_file_location("check_lock", ROOT / "tools" / "check_lock.py")
check_lock = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(check_lock)

LOCK = ROOT / "environment.lock"


def _installed() -> dict[str, str]:
    return {d.metadata["Name"]: d.version for d in metadata.distributions() if d.metadata["Name"]}


def test_the_running_environment_is_the_lock():
    assert check_lock.check(LOCK, installed=_installed()) == []


def test_every_entry_has_a_hash_and_every_direct_pin_is_locked_at_its_version():
    entries, problems = check_lock.parse_lock(LOCK.read_text(encoding="utf-8"))
    assert problems == [] and len(entries) > 100
    assert all(len(hashes) >= 1 and all(len(h) == 64 for h in hashes) for _, hashes in entries.values())
    pins = check_lock.parse_pins((ROOT / "environment.txt").read_text(encoding="utf-8"))
    assert {"torch", "torchvision", "jupyter-book", "uv", "pip"} <= set(pins)
    assert {name: entries[name][0] for name in pins} == pins
    # the dependencies that only the lock pins (issue 47: a fresh clone resolved these freely)
    assert {"sphinx", "myst-nb", "sphinx-book-theme", "docutils"} <= set(entries) - set(pins)
    assert check_lock.PROJECT not in entries


@pytest.mark.parametrize("name", ["numpy", "docutils"])
def test_a_changed_pin_fails_the_check(tmp_path, name):
    text = LOCK.read_text(encoding="utf-8")
    version = check_lock.parse_lock(text)[0][name][0]
    changed = tmp_path / "environment.lock"
    changed.write_text(text.replace(f"\n{name}=={version} ", f"\n{name}=={version}.1 "), encoding="utf-8")
    problems = check_lock.check(changed, installed=_installed())
    assert any(f"{name}=={version} is installed but environment.lock pins {name}=={version}.1" in p for p in problems)
    if name == "numpy":  # a direct pin: environment.txt disagrees too
        assert any(p.startswith(f"numpy=={version} of environment.txt is numpy=={version}.1") for p in problems)


def test_an_entry_without_a_hash_or_a_pin_and_an_unlocked_distribution_fail(tmp_path):
    lock = tmp_path / "environment.lock"
    lock.write_text("numpy==2.4.6\n    # via -r environment.txt\nscipy>=1.0 \\\n    --hash=sha256:" + "0" * 64 + "\n")
    pins = tmp_path / "environment.txt"
    pins.write_text("numpy==2.4.6\nsympy==1.14.0  # a pin\n")
    extras = tmp_path / "extras.txt"
    extras.write_text("e3nn==0.6.0\n")
    problems = check_lock.check(lock, pins, installed={"numpy": "2.4.6", "Requests": "2.0", "e3nn": "0.6.0",
                                                      "thesislib": "0.1"}, extras=extras)
    assert problems == ["environment.lock: not pinned with ==: scipy>=1.0",
                        "environment.lock: numpy==2.4.6 has no --hash=sha256: line",
                        "sympy==1.14.0 of environment.txt is not in environment.lock (run make lock)",
                        "requests==2.0 is installed but not in environment.lock"]
    assert check_lock.main(["--lock", str(lock), "--requirements", str(pins), "--pins-only"]) == 1
    assert check_lock.entry(LOCK, "uv").startswith("uv==") and "--hash=sha256:" in check_lock.entry(LOCK, "uv")
