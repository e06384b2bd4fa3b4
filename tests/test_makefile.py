"""The Makefile's targets: `make help` lists every one of them, one line each."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_make_help_lists_every_target_once():
    makefile = (ROOT / "Makefile").read_text()
    targets = re.search(r"^\.PHONY:(.*)$", makefile, re.M).group(1).split()
    recipe = re.search(r"^help:\n((?:\t.*\n)+)", makefile, re.M).group(1).splitlines()
    assert all(line.startswith('\t@echo "make ') for line in recipe), "a help line that names no target"
    listed = [re.match(r'\t@echo "make ([\w-]+)', line).group(1) for line in recipe]
    assert len(listed) == len(set(listed)), "a target listed twice"
    assert set(listed) == set(targets), (f"make help misses {sorted(set(targets) - set(listed))}, "
                                         f"lists {sorted(set(listed) - set(targets))} not in .PHONY")
    for target in targets:
        assert re.search(rf"^{re.escape(target)}:", makefile, re.M), f"{target} has no rule"
    assert "book-smoke" in listed
