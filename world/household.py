"""Household files (`world/households/<name>.yaml`): who lives there, their personal objects, and
the other objects in the home; loading and validation.

A file looks like::

    description: A couple's flat, used by the demo.
    default_speaker: Alex          # optional; the first owner otherwise
    owners:
      Alex:
        objects:
          - name: sleeping pills    # as the owner says it, without "my"
            instance: pill_bottle_03
            paraphrases: [pills I take at night, sleep medication]
            heldout_paraphrases: [the medicine that helps me sleep]   # never used in training
      Sam: {objects: []}
    others: [pill_bottle_01, mug_02]

Every mistake raises a `HouseholdError` (a ValueError) that names the household and the place
in the file: unknown instances (with close matches), duplicates, a personal object that is
also listed in ``others``, two owners claiming one instance, missing or unknown fields.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import yaml

from world.catalog import Instance, catalog, lookalikes
from world.catalog import instance as catalog_instance
from world.constants import HOUSEHOLDS_DIR
from world.exceptions import (
    HouseholdError,
    UnknownHouseholdError,
    UnknownHouseholdInstanceError,
    UnknownInstanceError,
)

DEMO_HOUSEHOLD = "demo"
EVAL_HOUSEHOLDS = ("kim", "garcia")
PRETRAIN_HOUSEHOLDS = ("pretrain_a", "pretrain_b")  # share no instance with EVAL_HOUSEHOLDS

_TOP_FIELDS = {"name", "description", "default_speaker", "owners", "others"}
_OWNER_FIELDS = {"objects"}
_OBJECT_FIELDS = {"name", "instance", "paraphrases", "heldout_paraphrases"}

__all__ = [
    "DEMO_HOUSEHOLD",
    "EVAL_HOUSEHOLDS",
    "PRETRAIN_HOUSEHOLDS",
    "Household",
    "HouseholdError",
    "Owner",
    "PersonalObject",
    "UnknownHouseholdError",
    "UnknownHouseholdInstanceError",
    "available_households",
    "load_household",
    "load_household_file",
    "parse_household",
]


@dataclass(frozen=True)
class PersonalObject:
    """One owner's object: "my sleeping pills" -> instance pill_bottle_03."""

    owner: str
    name: str  # as the owner says it, without "my"
    instance: str
    paraphrases: tuple[str, ...]  # other ways of saying it, usable in training
    heldout_paraphrases: tuple[str, ...]  # for evaluation only, never in training

    @property
    def training_phrases(self) -> tuple[str, ...]:
        """The name and the paraphrases (not the held-out ones)."""
        return (self.name, *self.paraphrases)


@dataclass(frozen=True)
class Owner:
    """A person living in the household, with their personal objects."""

    name: str
    objects: tuple[PersonalObject, ...]


@dataclass(frozen=True)
class Household:
    """A validated household."""

    name: str
    description: str
    owners: tuple[Owner, ...]
    default_speaker: str
    others: tuple[str, ...]  # instance names of the objects nobody claims

    @property
    def personal_objects(self) -> tuple[PersonalObject, ...]:
        return tuple(o for owner in self.owners for o in owner.objects)

    @property
    def instance_names(self) -> tuple[str, ...]:
        """Names of every instance in the home: personal objects first, then the others."""
        return tuple(o.instance for o in self.personal_objects) + self.others

    @property
    def instances(self) -> tuple[Instance, ...]:
        """Every catalog instance in the home, in `instance_names` order."""
        return tuple(catalog_instance(n) for n in self.instance_names)

    def instance(self, name: str) -> Instance:
        """One instance of this home; `UnknownInstanceError` (a KeyError) lists close matches."""
        if name not in self.instance_names:
            raise UnknownInstanceError(name, self.instance_names, f"household {self.name!r}")
        return catalog_instance(name)

    def unknown_instance_message(self, name: str) -> str:
        """What to tell someone who asked for `name`, which is not in this home."""
        return str(UnknownInstanceError(name, self.instance_names, f"household {self.name!r}"))

    def owner(self, name: str) -> Owner:
        """The owner called `name`; KeyError listing the owners otherwise."""
        for owner in self.owners:
            if owner.name == name:
                return owner
        known = ", ".join(o.name for o in self.owners)
        raise KeyError(f"household {self.name!r} has no owner {name!r} (owners: {known})")

    def personal_object(self, instance: str) -> PersonalObject | None:
        """Whose object `instance` is, or None if it belongs to nobody in particular."""
        return next((o for o in self.personal_objects if o.instance == instance), None)

    def lookalikes_in_home(self, instance: str) -> tuple[str, ...]:
        """The instances of this home in `instance`'s look-alike group, `instance` excluded."""
        here = set(self.instance_names)
        return tuple(n for n in lookalikes(instance) if n in here)


def available_households(directory: Path | None = None) -> tuple[str, ...]:
    """Names of the household files shipped (or in `directory`), sorted."""
    return tuple(sorted(p.stem for p in (directory or HOUSEHOLDS_DIR).glob("*.yaml")))


def load_household(name: str, directory: Path | None = None) -> Household:
    """Load and validate `world/households/<name>.yaml` (or one in `directory`)."""
    directory = directory or HOUSEHOLDS_DIR
    path = directory / f"{name}.yaml"
    try:
        found = path.is_file()
    except (OSError, ValueError):  # a name too long for the file system, a NUL in it
        found = False
    if not name or Path(name).name != name or name.startswith(".") or not found:
        # a name, not a path: "../../x" would read a file from anywhere
        raise UnknownHouseholdError(name, available_households(directory))
    return load_household_file(path)


def load_household_file(path: Path) -> Household:
    """Load and validate one household file; the household is named after the file."""
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except yaml.YAMLError as e:
        raise HouseholdError(f"household file {path} is not valid YAML: {e}") from e
    except UnicodeDecodeError:
        raise HouseholdError(f"household file {path} is not text (YAML, UTF-8)") from None
    except RecursionError:
        raise HouseholdError(f"household file {path} is nested too deeply") from None
    except OSError as e:
        raise HouseholdError(f"cannot read household file {path}: {e.strerror or e}") from None
    return parse_household(data, path.stem)


def parse_household(data: object, name: str) -> Household:
    """Validate already-parsed YAML `data` of household `name`."""
    top = _mapping(data, name, "the file", _TOP_FIELDS, required={"owners", "others"})
    if "name" in top and top["name"] != name:
        raise HouseholdError(
            f"household {name!r}: the file says name: {top['name']!r}; rename one to match"
        )
    description = _text(top.get("description", ""), name, "description", allow_empty=True)
    cat = catalog()
    owners_data = _mapping(top["owners"], name, "owners", None)
    if not owners_data:
        raise HouseholdError(f"household {name!r}: 'owners' needs at least one person")
    claimed: dict[str, str] = {}  # instance -> where it was first listed
    owners = []
    for owner_name, owner_data in owners_data.items():
        where = f"owners.{owner_name}"
        _text(owner_name, name, "owners (a name)")
        fields = _mapping(owner_data or {}, name, where, _OWNER_FIELDS)
        objects_data = fields.get("objects") or []
        if not isinstance(objects_data, list):
            raise HouseholdError(f"household {name!r} ({where}.objects): expected a list")
        objects = []
        spoken: set[str] = set()
        for i, obj_data in enumerate(objects_data):
            obj_where = f"{where}.objects[{i}]"
            obj = _personal_object(obj_data, str(owner_name), name, obj_where)
            if obj.instance not in cat:
                raise UnknownHouseholdInstanceError(obj.instance, name, obj_where, cat)
            _claim(claimed, obj.instance, name, obj_where)
            if obj.name in spoken:
                raise HouseholdError(
                    f"household {name!r} ({obj_where}): {owner_name} already has an object "
                    f"called {obj.name!r}; names of one owner's objects must differ"
                )
            spoken.add(obj.name)
            objects.append(obj)
        owners.append(Owner(str(owner_name), tuple(objects)))
    others_data = top["others"]
    if not isinstance(others_data, list):
        raise HouseholdError(f"household {name!r} (others): expected a list of instance names")
    others = []
    for i, inst in enumerate(others_data):
        where = f"others[{i}]"
        inst = _text(inst, name, where)
        if inst not in cat:
            raise UnknownHouseholdInstanceError(inst, name, where, cat)
        _claim(claimed, inst, name, where)
        others.append(inst)
    speaker = top.get("default_speaker", owners[0].name)
    if speaker not in {o.name for o in owners}:
        known = ", ".join(o.name for o in owners)
        raise HouseholdError(
            f"household {name!r} (default_speaker): {speaker!r} is not an owner ({known})"
        )
    return Household(name, description, tuple(owners), str(speaker), tuple(others))


def _claim(claimed: dict[str, str], inst: str, household: str, where: str) -> None:
    """Each instance may appear once in a home: one owner's object, or one of the others."""
    first = claimed.get(inst)
    if first is not None:
        if first.startswith("owners.") and where.startswith("owners."):
            problem = "two personal objects (two owners, or one owner twice) claim it"
        elif first.startswith("owners."):
            problem = "it is a personal object and must not also be listed in others"
        else:
            problem = "it is listed twice"
        raise HouseholdError(
            f"household {household!r} ({where}): duplicate instance {inst!r}, first at {first}; "
            f"{problem}"
        )
    claimed[inst] = where


def _personal_object(data: object, owner: str, household: str, where: str) -> PersonalObject:
    fields = _mapping(data, household, where, _OBJECT_FIELDS, required=_OBJECT_FIELDS)
    spoken = _text(fields["name"], household, f"{where}.name")
    if spoken.lower().startswith("my "):
        raise HouseholdError(
            f"household {household!r} ({where}.name): write {spoken[3:]!r}, without 'my'"
        )
    paraphrases = _texts(fields["paraphrases"], household, f"{where}.paraphrases")
    heldout = _texts(fields["heldout_paraphrases"], household, f"{where}.heldout_paraphrases")
    seen = {spoken, *paraphrases}
    leaked = [p for p in heldout if p in seen]
    if leaked:
        raise HouseholdError(
            f"household {household!r} ({where}.heldout_paraphrases): {leaked} also appear as the "
            f"name or a paraphrase; held-out phrases must never be used in training"
        )
    instance = _text(fields["instance"], household, f"{where}.instance")
    return PersonalObject(owner, spoken, instance, paraphrases, heldout)


def _mapping(
    data: object,
    household: str,
    where: str,
    allowed: set[str] | None,
    required: set[str] | frozenset[str] = frozenset(),
) -> Mapping[str, object]:
    if not isinstance(data, Mapping):
        raise HouseholdError(f"household {household!r} ({where}): expected a mapping")
    missing = sorted(required - set(data))
    if missing:
        raise HouseholdError(
            f"household {household!r} ({where}): missing field(s) {', '.join(missing)}"
        )
    if allowed is not None:
        unknown = sorted(set(map(str, data)) - allowed)
        if unknown:
            raise HouseholdError(
                f"household {household!r} ({where}): unknown field(s) {', '.join(unknown)}; "
                f"expected {', '.join(sorted(allowed))}"
            )
    return data


def _text(value: object, household: str, where: str, allow_empty: bool = False) -> str:
    if not isinstance(value, str) or (not allow_empty and not value.strip()):
        raise HouseholdError(f"household {household!r} ({where}): expected text, got {value!r}")
    return value.strip()


def _texts(value: object, household: str, where: str) -> tuple[str, ...]:
    if not isinstance(value, list) or not value:
        raise HouseholdError(f"household {household!r} ({where}): expected a non-empty list")
    out = tuple(_text(v, household, f"{where}[{i}]") for i, v in enumerate(value))
    if len(set(out)) != len(out):
        raise HouseholdError(f"household {household!r} ({where}): repeated phrases")
    return out
