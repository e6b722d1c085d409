"""Errors of the encoder package."""

from __future__ import annotations

from skills.errors import PgaError


class EncoderInputError(ValueError):
    """An image or box the encoder cannot embed; the message says which and why."""


class EncoderLoadError(PgaError):
    """A model or its weights cannot be loaded; the message says what to install or fix."""
