"""Records the memory hands out: frozen dataclasses, validated where they are built.

Times are Unix time in seconds (UTC). Ids are SQLite row ids, stable for the life of a memory
(and kept by backup, restore, export and import).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal, get_args

ImageKind = Literal["taught", "view", "reminiscence", "fetch"]
LabelSource = Literal["taught", "view", "propagated", "corrected"]
ModelKind = Literal["generic", "personal"]
TeachState = Literal[
    "started", "captured", "stored", "propagated", "finetuned", "done", "rolled_back"
]

IMAGE_KINDS: tuple[str, ...] = get_args(ImageKind)
LABEL_SOURCES: tuple[str, ...] = get_args(LabelSource)
MODEL_KINDS: tuple[str, ...] = get_args(ModelKind)
#: Teach states in the order a teach moves through them; ``rolled_back`` ends it from any state.
TEACH_STATES: tuple[str, ...] = get_args(TeachState)
#: Label sources a person gave (directly or by showing); propagation never overwrites them.
HUMAN_SOURCES: tuple[str, ...] = ("taught", "view", "corrected")


def check_choice(value: str, choices: tuple[str, ...], what: str) -> None:
    """Raise ``ValueError`` naming the valid choices when ``value`` is not one of them."""
    if value not in choices:
        raise ValueError(f"unknown {what} {value!r}; use one of {', '.join(choices)}")


@dataclass(frozen=True)
class UserRecord:
    id: int
    name: str
    created: float


@dataclass(frozen=True)
class VoiceProfileRecord:
    """A user's speaker adaptation (``memory.voices``): ``path`` is relative to the memory."""

    user_id: int
    path: str
    created: float
    info: dict[str, Any] = field(default_factory=dict)
    denoised_path: str | None = None  # the adaptation for denoised speech, if there is one


@dataclass(frozen=True)
class VoiceLearningRecord:
    """What a user's voice profile is solved from as it grows from use (``agent.voice.usage``).

    ``statistics`` / ``denoised_statistics``: ``agent.voice.adapt.Statistics`` bytes (None:
    none yet); ``commands``: commands heard from them that went in; ``solved_at``: the value of
    ``commands`` when the profile was last solved from them; ``from_enrolment``: the statistics
    started from an enrolment's."""

    user_id: int
    enabled: bool = True
    commands: int = 0
    solved_at: int = 0
    from_enrolment: bool = False
    statistics: bytes | None = field(default=None, repr=False)
    denoised_statistics: bytes | None = field(default=None, repr=False)
    updated: float = 0.0


@dataclass(frozen=True)
class ObjectRecord:
    """A personal object: ``name`` is its personal indicator ("my sleeping pills")."""

    id: int
    owner: int
    name: str
    paraphrases: tuple[str, ...]
    instance_hint: str | None
    created: float
    updated: float

    @property
    def indicators(self) -> tuple[str, ...]:
        """The name, then the paraphrases."""
        return (self.name, *self.paraphrases)


@dataclass(frozen=True)
class ImageRecord:
    """An image file; ``path`` is relative to the memory directory."""

    id: int
    kind: ImageKind
    path: str
    width: int
    height: int
    scene: str | None
    object_id: int | None
    teach_id: int | None
    created: float
    meta: dict[str, Any] = field(default_factory=dict, compare=False)


@dataclass(frozen=True)
class ModelRecord:
    """A model checkpoint; ``stale`` means an object it was trained on was forgotten or renamed."""

    id: int
    kind: ModelKind
    path: str
    encoder_id: str
    created: float
    trained_on: dict[str, Any] = field(compare=False)
    metrics: dict[str, Any] = field(compare=False)
    stale: bool
    stale_reason: str | None
    teach_id: int | None


@dataclass(frozen=True)
class TeachSession:
    """The journal of one teach, so a teach cut off by a crash can be finished or undone.

    ``new_object``: the teach created its object, so rolling it back forgets the object.
    ``object_id`` is ``None`` once the object is gone.
    """

    id: int
    object_id: int | None
    state: TeachState
    new_object: bool
    started: float
    updated: float

    @property
    def finished(self) -> bool:
        return self.state in ("done", "rolled_back")


@dataclass(frozen=True)
class ForgetReport:
    """What ``forget_object`` removed, for the reply to the person."""

    object: ObjectRecord
    images_removed: int
    nodes_removed: int
    labels_cleared: int
    models_marked_stale: int


@dataclass(frozen=True)
class ObjectStats:
    object_id: int
    owner: int
    name: str
    taught_images: int
    view_images: int
    #: Labelled nodes per label source (taught, view, propagated, corrected).
    nodes: dict[str, int]


@dataclass(frozen=True)
class MemoryStats:
    users: int
    objects: int
    images: dict[str, int]
    nodes: int
    labelled_nodes: dict[str, int]
    models: dict[str, int]
    stale_models: int
    unfinished_teaches: int
    per_object: tuple[ObjectStats, ...]
