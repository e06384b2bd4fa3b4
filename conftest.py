"""pytest hooks for every path of the repository (tests/ has its own conftest.py as well).

Notebook 09 reads the models that notebook 03 trains into its cache. `make test` runs the smoke
notebooks in one xdist session with ``--dist loadgroup``; putting both in one ``xdist_group``
sends them to the same worker, 03 first, so that 09 never runs beside 03 and trains the same
jobs again into the same folders.
"""

import pytest

CHAINED = ("03_relationship_models.ipynb", "09_picking_order.ipynb")


@pytest.hookimpl(tryfirst=True)  # before xdist's own hook, which reads the group marks
def pytest_collection_modifyitems(items):
    for item in items:
        if item.path.name in CHAINED:
            item.add_marker(pytest.mark.xdist_group("chapter3_notebooks"))
