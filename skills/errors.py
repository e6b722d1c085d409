"""The base of errors a person can act on: the CLI prints their message, not a traceback."""

from __future__ import annotations


class PgaError(Exception):
    """Something the person (or their set-up) can fix; the message says what to do."""
