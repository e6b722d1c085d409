"""The schema, as a list of migrations from day one.

``PRAGMA user_version`` holds the schema version of a database; migration *n* turns a version
*n - 1* database into version *n*, in one transaction. To change the schema, append a
:class:`Migration` to :data:`MIGRATIONS` (never edit a released one) and keep
``tests/fixtures/memory_v1`` opening: ``tests/memory/test_memory_fixture.py`` checks it.
"""

from __future__ import annotations

import sqlite3
from collections.abc import Callable, Sequence
from dataclasses import dataclass

#: ``PRAGMA application_id`` of a pga memory ("PGA1"): tells our databases from other SQLite files.
APPLICATION_ID = 0x50474131


@dataclass(frozen=True)
class Migration:
    """One step of the schema.

    ``statements`` run in order, then ``apply`` (for data changes that need Python), inside one
    transaction. ``foreign_keys_off`` is for SQLite's twelve-step table rebuild: foreign keys are
    switched off around the transaction and ``PRAGMA foreign_key_check`` must pass before commit.
    """

    version: int
    description: str
    statements: tuple[str, ...] = ()
    apply: Callable[[sqlite3.Connection], None] | None = None
    foreign_keys_off: bool = False

    def __post_init__(self) -> None:
        if self.version < 1:
            raise ValueError(f"migration versions start at 1, got {self.version}")
        if not self.statements and self.apply is None:
            raise ValueError(f"migration {self.version} does nothing")


_V1 = (
    """CREATE TABLE meta (
        key   TEXT PRIMARY KEY,
        value TEXT NOT NULL
    )""",
    """CREATE TABLE users (
        id       INTEGER PRIMARY KEY,
        name     TEXT NOT NULL CHECK (length(trim(name)) > 0),
        name_key TEXT NOT NULL UNIQUE,
        created  REAL NOT NULL
    )""",
    """CREATE TABLE objects (
        id            INTEGER PRIMARY KEY,
        owner         INTEGER NOT NULL REFERENCES users(id) ON DELETE RESTRICT,
        name          TEXT NOT NULL CHECK (length(trim(name)) > 0),
        name_key      TEXT NOT NULL,
        paraphrases   TEXT NOT NULL DEFAULT '[]'
                      CHECK (json_valid(paraphrases) AND json_type(paraphrases) = 'array'),
        instance_hint TEXT,
        created       REAL NOT NULL,
        updated       REAL NOT NULL,
        UNIQUE (owner, name_key)
    )""",
    """CREATE TABLE teach_sessions (
        id         INTEGER PRIMARY KEY,
        object     INTEGER REFERENCES objects(id) ON DELETE SET NULL,
        state      TEXT NOT NULL CHECK (state IN ('started', 'captured', 'stored', 'propagated',
                                                  'finetuned', 'done', 'rolled_back')),
        new_object INTEGER NOT NULL DEFAULT 0 CHECK (new_object IN (0, 1)),
        started    REAL NOT NULL,
        updated    REAL NOT NULL
    )""",
    "CREATE INDEX teach_sessions_state ON teach_sessions(state)",
    "CREATE INDEX teach_sessions_object ON teach_sessions(object)",
    """CREATE TABLE images (
        id      INTEGER PRIMARY KEY,
        kind    TEXT NOT NULL CHECK (kind IN ('taught', 'view', 'reminiscence', 'fetch')),
        path    TEXT NOT NULL UNIQUE,
        width   INTEGER NOT NULL CHECK (width > 0),
        height  INTEGER NOT NULL CHECK (height > 0),
        scene   TEXT,
        object  INTEGER REFERENCES objects(id) ON DELETE SET NULL,
        teach   INTEGER REFERENCES teach_sessions(id) ON DELETE SET NULL,
        created REAL NOT NULL,
        meta    TEXT NOT NULL DEFAULT '{}' CHECK (json_valid(meta))
    )""",
    "CREATE INDEX images_kind ON images(kind)",
    "CREATE INDEX images_scene ON images(scene) WHERE scene IS NOT NULL",
    "CREATE INDEX images_object ON images(object) WHERE object IS NOT NULL",
    "CREATE INDEX images_teach ON images(teach) WHERE teach IS NOT NULL",
    """CREATE TABLE embeddings (
        id         INTEGER PRIMARY KEY,
        image      INTEGER NOT NULL REFERENCES images(id) ON DELETE CASCADE,
        path       TEXT NOT NULL UNIQUE,
        encoder_id TEXT NOT NULL,
        rows       INTEGER NOT NULL CHECK (rows > 0),
        dim        INTEGER NOT NULL CHECK (dim > 0),
        created    REAL NOT NULL
    )""",
    "CREATE INDEX embeddings_image ON embeddings(image)",
    """CREATE TABLE nodes (
        id           INTEGER PRIMARY KEY,
        image        INTEGER NOT NULL REFERENCES images(id) ON DELETE CASCADE,
        x1           REAL NOT NULL,
        y1           REAL NOT NULL,
        x2           REAL NOT NULL,
        y2           REAL NOT NULL,
        embedding    INTEGER NOT NULL REFERENCES embeddings(id) ON DELETE CASCADE,
        row          INTEGER NOT NULL CHECK (row >= 0),
        encoder_id   TEXT NOT NULL,
        crop         TEXT UNIQUE,
        label        INTEGER REFERENCES objects(id) ON DELETE RESTRICT,
        label_source TEXT CHECK (label_source IN ('taught', 'view', 'propagated', 'corrected')),
        confidence   REAL,
        is_initial   INTEGER NOT NULL DEFAULT 0 CHECK (is_initial IN (0, 1)),
        CHECK (x2 >= x1 AND y2 >= y1),
        -- a label has a source; a NULL label may keep 'corrected': a person said "none of mine"
        CHECK (label IS NOT NULL OR label_source IS NULL OR label_source = 'corrected'),
        CHECK (label IS NULL OR label_source IS NOT NULL),
        UNIQUE (embedding, row)
    )""",
    "CREATE INDEX nodes_image ON nodes(image)",
    "CREATE INDEX nodes_label ON nodes(label) WHERE label IS NOT NULL",
    "CREATE INDEX nodes_encoder ON nodes(encoder_id)",
    """CREATE TABLE models (
        id           INTEGER PRIMARY KEY,
        kind         TEXT NOT NULL CHECK (kind IN ('generic', 'personal')),
        path         TEXT NOT NULL UNIQUE,
        encoder_id   TEXT NOT NULL,
        created      REAL NOT NULL,
        trained_on   TEXT NOT NULL DEFAULT '{}' CHECK (json_valid(trained_on)),
        metrics      TEXT NOT NULL DEFAULT '{}' CHECK (json_valid(metrics)),
        stale        INTEGER NOT NULL DEFAULT 0 CHECK (stale IN (0, 1)),
        stale_reason TEXT,
        teach        INTEGER REFERENCES teach_sessions(id) ON DELETE SET NULL
    )""",
    "CREATE INDEX models_latest ON models(kind, stale, created)",
    "CREATE INDEX models_teach ON models(teach) WHERE teach IS NOT NULL",
)

# v2: an embedding file may be *aligned* to another one of the same image — row r of both
# describes the same node — so a second encoder's vectors (the instance encoder,
# `skills.encoders.instance`) live beside the first's without a node per encoder. Deleting
# the image, or the file it is aligned to, deletes it.
_V2 = (
    "ALTER TABLE embeddings ADD COLUMN aligned_to INTEGER"
    " REFERENCES embeddings(id) ON DELETE CASCADE",
    "CREATE UNIQUE INDEX embeddings_aligned ON embeddings(aligned_to, encoder_id)"
    " WHERE aligned_to IS NOT NULL",
)

# v3: a user's voice profile — the speech recogniser's adaptation to their voice
# (`memory.voices`, `pga voice enrol`): a file kept as a blob, and optionally a second one for
# denoised speech.
_V3 = (
    """CREATE TABLE voice_profiles (
        user          INTEGER PRIMARY KEY REFERENCES users(id) ON DELETE CASCADE,
        path          TEXT NOT NULL UNIQUE,
        denoised_path TEXT UNIQUE,
        created       REAL NOT NULL,
        info          TEXT NOT NULL DEFAULT '{}' CHECK (json_valid(info))
    )""",
)

# v4: a voice profile that grows from use (`agent.voice.usage`): per user, the adaptation
# statistics of the commands heard from them (and of their enrolment), a few tens of KB each
# and no audio, how many commands went in, when the profile was last solved from them, and
# whether they want it at all.
_V4 = (
    """CREATE TABLE voice_learning (
        user           INTEGER PRIMARY KEY REFERENCES users(id) ON DELETE CASCADE,
        enabled        INTEGER NOT NULL DEFAULT 1 CHECK (enabled IN (0, 1)),
        commands       INTEGER NOT NULL DEFAULT 0 CHECK (commands >= 0),
        solved_at      INTEGER NOT NULL DEFAULT 0 CHECK (solved_at >= 0),
        from_enrolment INTEGER NOT NULL DEFAULT 0 CHECK (from_enrolment IN (0, 1)),
        statistics     BLOB,
        denoised_statistics BLOB,
        updated        REAL NOT NULL
    )""",
)

MIGRATIONS: tuple[Migration, ...] = (
    Migration(1, "initial schema: users, objects, images, nodes, models, teach journal", _V1),
    Migration(2, "aligned embedding files (a second encoder's vectors of the same nodes)", _V2),
    Migration(3, "voice profiles (a user's speaker adaptation of the recogniser)", _V3),
    Migration(4, "voice learning (a voice profile's statistics, growing from use)", _V4),
)


def check_migrations(migrations: Sequence[Migration]) -> int:
    """The version the migrations lead to; they must be numbered 1, 2, 3, … without gaps."""
    for expected, migration in enumerate(migrations, start=1):
        if migration.version != expected:
            raise ValueError(
                f"migration {expected} expected, found version {migration.version}: "
                "migrations are numbered 1, 2, 3, … in order"
            )
    if not migrations:
        raise ValueError("no migrations")
    return len(migrations)
