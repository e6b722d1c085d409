"""Errors of the simulated home's catalog and household files; each says what would fix it."""

from __future__ import annotations

import difflib
import re
from collections.abc import Iterable

from skills.errors import PgaError

MAX_NAME_CHARS = 200  # longer is not a name a person or the catalog gives


def close_matches(name: str, choices: Iterable[str], n: int = 3) -> list[str]:
    """Up to n names from `choices` that look like `name` (difflib), best first.

    A name written with other separators, case or an unpadded number ("Pill bottle 3") puts
    the catalog spelling ("pill_bottle_03") first, ahead of difflib's ties.
    """
    pool = list(choices)
    if len(name) > MAX_NAME_CHARS:  # no catalog name is this long; difflib and a regex over
        return []  # thousands of characters would hold the sim thread for seconds
    matches = difflib.get_close_matches(name, pool, n=n, cutoff=0.6)
    norm = re.sub(r"[\s\-]+", "_", name.strip().lower())
    stem = norm.rstrip("0123456789")
    digits = norm[len(stem) :]
    if digits:  # "pill bottle 3" -> "pill_bottle_03"
        norm = f"{stem.removesuffix('_')}_{int(digits):02d}"
    if norm != name and norm in pool:
        matches = [norm, *(m for m in matches if m != norm)][:n]
    return matches


def _hint(matches: list[str]) -> str:
    return f"; did you mean: {', '.join(matches)}?" if matches else ""


class UnknownInstanceError(PgaError, KeyError):
    """An instance name that is not in the catalog (or not in one household)."""

    def __init__(self, name: str, choices: Iterable[str], where: str = "the catalog") -> None:
        self.name = name
        self.matches = close_matches(name, choices)
        shown = name if len(name) <= 80 else f"{name[:80]}…"
        self.message = f"unknown instance {shown!r} in {where}{_hint(self.matches)}"
        super().__init__(self.message)

    def __str__(self) -> str:  # KeyError would print the message quoted
        return self.message


class HouseholdError(PgaError, ValueError):
    """A household file that cannot be used, with the place in the file that is wrong."""


class UnknownHouseholdInstanceError(HouseholdError):
    """A household file names an instance that the catalog does not have."""

    def __init__(self, name: str, household: str, where: str, choices: Iterable[str]) -> None:
        self.name = name
        self.household = household
        self.where = where
        self.matches = close_matches(name, choices)
        super().__init__(
            f"unknown instance {name!r} in household {household!r} ({where}){_hint(self.matches)}"
        )


class UnknownHouseholdError(HouseholdError):
    """A household name with no file; lists those that exist."""

    def __init__(self, name: str, available: Iterable[str]) -> None:
        self.name = name
        self.available = tuple(available)
        matches = close_matches(name, self.available)
        super().__init__(
            f"unknown household {name!r}{_hint(matches)} "
            f"(available: {', '.join(self.available) or 'none'})"
        )
