"""The words of the replies that are built from numbers."""

from __future__ import annotations

from agent.phrases import teach_summary


def test_the_teach_summary_says_where_the_object_was_found() -> None:
    assert teach_summary("your", "sleeping pills", 37, 400) == (
        "Got it — I found your sleeping pills in 37 of my 400 pictures."
    )
    few = teach_summary("Sam's", "phone", 3, 40)
    assert few.startswith("Got it — I found Sam's phone in 3 of my 40 pictures.")
    assert "keep learning" in few


def test_found_nowhere_says_so_instead_of_found_in_zero() -> None:
    # An object whose look-alikes stand in the home can be found in none of the pictures
    # (each object's propagation threshold is above every look-alike's score).
    mine = teach_summary("your", "coffee mug", 0, 400)
    assert "0 of my" not in mine and "which one is yours, I'll ask" in mine
    assert "which one is Sam's" in teach_summary("Sam's", "mug", 0, 400)
    none = teach_summary("your", "mug", 0, 0)
    assert "0 of my" not in none and "no pictures of the home yet" in none
