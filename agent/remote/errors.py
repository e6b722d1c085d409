"""Errors of the remote API; each message says what to do (the CLI prints it as is)."""

from __future__ import annotations

from skills.errors import PgaError


class RemoteError(PgaError):
    """Base of the remote API's errors."""


class AgentNotAnswering(RemoteError):
    """No `pga serve` answers at the endpoint (down, unreachable, or the login was refused)."""


class RequestRefused(RemoteError):
    """The service answered with an error reply (bad request, not allowed, shutting down)."""


class SetupError(RemoteError):
    """The service's security set-up is incomplete or unsafe (no users, missing certificates)."""


class BadRequest(ValueError):
    """A malformed request on `agent/say` (turned into an error reply, never raised to a user)."""
