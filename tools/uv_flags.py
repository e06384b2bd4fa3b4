"""The flags that give uv the package sources pip is configured with here.

``make setup`` installs with uv (parallel and cached: about 20 s here against pip's 2 min) but uv
reads no ``pip.conf``: this prints, from ``pip config list``, the index, the extra indexes, the
find-links folders and the constraint files pip would use, as uv's flags, one per line. With
``--index-strategy unsafe-best-match`` uv, like pip, takes the best version from every index.
``--no-constraints`` leaves the constraint files out: ``make setup`` installs ``environment.lock``
with hashes required, where uv refuses a constraint that is not pinned ``==`` with hashes (the
lock was resolved under them by ``make lock``, so it already keeps them).
"""

import os
import shlex
import subprocess
import sys

SOURCES = {"index-url": "--index-url", "extra-index-url": "--extra-index-url", "find-links": "--find-links",
           "constraint": "--constraint"}


def flags(config: str, constraints: bool = True) -> list[str]:
    """uv's flags from the text of ``pip config list`` (``scope.key='value'`` lines); without
    ``constraints``, the constraint files left out."""
    out, seen = ["--index-strategy", "unsafe-best-match"], set()
    for line in config.splitlines():
        key, sep, value = line.partition("=")
        name = key.rsplit(".", 1)[-1]
        if not sep or name not in SOURCES or (name == "constraint" and not constraints):
            continue
        for item in " ".join(shlex.split(value.strip())).split():
            if name == "constraint" and not os.path.exists(item):
                continue
            if (name, item) not in seen:
                seen.add((name, item))
                out += [SOURCES[name], item]
    return out


if __name__ == "__main__":
    listed = subprocess.run([sys.executable, "-m", "pip", "config", "list"], capture_output=True, text=True).stdout
    print("\n".join(flags(listed, constraints="--no-constraints" not in sys.argv[1:])))
