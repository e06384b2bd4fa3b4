"""Issue 45's remaining points in ``thesislib.claims``: every revision names a commit (none "issue 45"
any more), the declarations repeated across claims are one shared constant, and the removed
``CHAPTER_OF_NOTEBOOK`` reads again, computed from the chapter objects, with a DeprecationWarning."""

import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_every_revision_names_its_commit_and_repeated_declarations_are_shared():
    from thesislib.declarations import REFEREE, REVISIONS

    assert REFEREE == "3e1f0ec"
    named = [d.revised_in for ds in REVISIONS.values() for d in ds]
    assert not [n for n in named if n.startswith("issue")] and named.count(REFEREE) == 3
    assert REVISIONS["gap_not_only_detector"][0].revised_in == REFEREE
    history = subprocess.run(["git", "log", "--format=%h", "--abbrev=7"], capture_output=True, text=True, cwd=ROOT)
    if history.returncode == 0 and REFEREE in history.stdout.split():  # a clone with its history
        message = subprocess.run(["git", "log", "-1", "--format=%s", REFEREE], capture_output=True, text=True,
                                 cwd=ROOT).stdout
        assert "issue 45" in message
    # notebook 06's two claims share their declarations until 3e1f0ec, each revised for its own reason
    distance, beyond = REVISIONS["pixels_help_distance"], REVISIONS["pixels_beyond_training"]
    assert distance[1] is beyond[0]
    same = lambda d: (d.measured, d.comparator, d.since, d.revised_in, d.smallest_effect, d.thesis_effect)
    assert same(distance[2]) == same(beyond[1]) == (distance[2].measured, "the control arm", "05e1f4e", REFEREE,
                                                    0.05, 0.2435)
    assert distance[2].reason != beyond[1].reason


def test_chapter_of_notebook_is_a_deprecated_alias_computed_from_the_chapters():
    import thesislib.claims as claims
    from thesislib.profiles import chapters

    with pytest.warns(DeprecationWarning, match="CHAPTER_OF_NOTEBOOK is deprecated.*thesis_chapter_name"):
        mapping = claims.CHAPTER_OF_NOTEBOOK
    # the mapping as it was before its removal (4396f67), now read off the chapter objects
    assert mapping == {"01": "Chapter 3", "02": "Chapter 3", "03": "Chapter 3", "09": "Chapter 3", "04": "Chapter 4",
                       "05": "Chapter 4", "06": "Chapter 4", "07": "Chapter 4", "08": "Chapter 4"}
    assert mapping == {name[:2]: ch.thesis_chapter_name for name, ch in chapters().items()}
    with pytest.warns(DeprecationWarning):
        from thesislib.claims import CHAPTER_OF_NOTEBOOK  # noqa: F401
    with pytest.raises(AttributeError, match="NO_SUCH_NAME"):
        claims.NO_SUCH_NAME  # noqa: B018
