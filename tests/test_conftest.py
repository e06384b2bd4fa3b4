"""The layout of the tests themselves (``conftest.py``'s rule): each test module is named after
what it tests, so that a module's tests are found from its name."""

from pathlib import Path

from conftest import ACROSS_MODULES, ROOT


def _tested_names() -> set[str]:
    """Every name a test module may take: the path of a module, package or tool, from any of its
    folders down, joined by underscores (``binpicking/sim/scenes.py``: ``scenes``, ``sim_scenes``,
    ``binpicking_sim_scenes``, ``thesislib_binpicking_sim_scenes``)."""
    names = {"conftest"}
    for folder in ("thesislib", "tools", "book/_ext"):
        for path in (ROOT / folder).rglob("*.py"):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            parts = parts[:-1] if parts[-1] == "__init__" else parts
            names |= {"_".join(parts[k:]) for k in range(len(parts))}
    return names


def test_every_test_module_is_named_after_what_it_tests():
    stems = {p.stem.removeprefix("test_") for p in (ROOT / "tests").glob("test_*.py")}
    unnamed = sorted(stems - _tested_names() - set(ACROSS_MODULES))
    assert not unnamed, (f"tests/test_{unnamed[0]}.py names no module, package or tool; name it after what it "
                         "tests, or list it in conftest.ACROSS_MODULES with what it checks")
    assert set(ACROSS_MODULES) <= stems, "conftest.ACROSS_MODULES lists a test module that is gone"


def test_the_rule_reads_folders_and_modules():
    names = _tested_names()
    assert {"close_calls_anticipation", "binpicking_sim", "sim", "stats", "plan_full", "companion"} <= names
    assert "relation_models" not in names and Path(__file__).stem.removeprefix("test_") in names
