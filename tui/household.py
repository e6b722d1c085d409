"""The household's objects for the show-spot picker (sim homes only)."""

from __future__ import annotations

import logging
from dataclasses import dataclass

from skills.errors import PgaError

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Choice:
    instance: str  # catalog instance name, what `sim_place` takes
    hint: str = ""  # whose it is in the household file ("Alex's sleeping pills"), or ""


def household_objects(name: str) -> list[Choice]:
    """Every object of the household `name`, personal ones first; [] when there is no such
    household file (a real home has none)."""
    try:
        from world.household import load_household

        home = load_household(name)
    except (ImportError, OSError, PgaError) as exc:
        log.warning("no object list for household %r: %s", name, exc)
        return []
    hints = {o.instance: f"{o.owner}'s {o.name}" for o in home.personal_objects}
    return [Choice(n, hints.get(n, "")) for n in home.instance_names]
