"""Errors of the simulated home's catalog and household files; each says what would fix it."""

from __future__ import annotations

import difflib
import re
from collections.abc import Iterable

from skills.errors import PgaError


def close_matches(name: str, choices: Iterable[str], n: int = 3) -> list[str]:
    """Up to n names from `choices` that look like `name` (difflib), best first.

    A name written with other separators, case or an unpadded number ("Pill bottle 3") puts
    the catalog spelling ("pill_bottle_03") first, ahead of difflib's ties.
    """
    pool = list(choices)
    matches = difflib.get_close_matches(name, pool, n=n, cutoff=0.6)
    norm = re.sub(r"[\s\-]+", "_", name.strip().lower())
    norm = re.sub(r"_?(\d+)$", lambda m: f"_{int(m.group(1)):02d}", norm)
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
        self.message = f"unknown instance {name!r} in {where}{_hint(self.matches)}"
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
