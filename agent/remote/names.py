"""Key expressions, roles and user names of the remote API (docs/remote.md, "Keys").

Each user speaks on a key of their own, `pga/<robot>/agent/say/<user>`, because a Zenoh
queryable is not told who asked: the access-control policy lets user X declare queries only
on `…/agent/say/X`, so the key the question arrives on *is* the authenticated speaker.
"""

from __future__ import annotations

import ipaddress
import re

from skills.protocol import Keys

DEFAULT_LISTEN = "tcp/127.0.0.1:7448"  # the agent's port (the sim robot node has 7447)

OWNER = "owner"  # may speak (and so teach), watch and read the memory
VIEWER = "viewer"  # may watch the events and read the memory
ROLES = (OWNER, VIEWER)

# Letters first, then letters, digits, '.', '_' or '-': safe in a key expression, in Zenoh's
# `user:password` dictionary file and in a certificate's CN.
_USER = re.compile(r"^[A-Za-z][A-Za-z0-9._-]{0,31}$")


def check_user(name: str) -> str:
    """The user name unchanged, or ValueError saying what a name may contain."""
    if not isinstance(name, str) or not _USER.match(name):
        raise ValueError(
            f"invalid user name {name!r}: start with a letter, then up to 31 letters, digits, "
            "'.', '_' or '-' (it becomes part of a key expression and a certificate name)"
        )
    return name


def check_role(role: str) -> str:
    if role not in ROLES:
        raise ValueError(f"unknown role {role!r}; use one of {', '.join(ROLES)}")
    return role


class RemoteKeys:
    """The agent's keys under `pga/<robot>/` (shared/DESIGN.md, the keys table)."""

    def __init__(self, robot: str = "sim") -> None:
        keys = Keys(robot)
        self.robot = robot
        self.say = keys.agent_say  # no user: only served without authentication (loopback)
        self.events = keys.agent_events
        self.memory = keys.agent_memory
        self.alive = keys.agent_alive
        self.base = f"pga/{robot}"

    def say_as(self, user: str) -> str:
        return f"{self.say}/{check_user(user)}"

    def user_of(self, key: str) -> str | None:
        """The user a `say/<user>` key names; None for the plain `say` key."""
        key = str(key)
        if key == self.say:
            return None
        prefix = self.say + "/"
        if not key.startswith(prefix):
            raise ValueError(f"{key} is not a say key")
        return check_user(key[len(prefix) :])


def endpoint_host(endpoint: str) -> str:
    """`tcp/127.0.0.1:7448` -> `127.0.0.1`; `tls/[::1]:7448#iface=lo` -> `::1`."""
    try:
        _proto, rest = endpoint.split("/", 1)
    except ValueError:
        raise ValueError(f"invalid endpoint {endpoint!r}: write it as tcp/HOST:PORT") from None
    rest = re.split(r"[?#]", rest, maxsplit=1)[0]
    host, sep, _port = rest.rpartition(":")
    if not sep or not host:
        raise ValueError(f"invalid endpoint {endpoint!r}: write it as tcp/HOST:PORT")
    return host.strip("[]")


def is_loopback(endpoint: str) -> bool:
    """Whether an endpoint only reaches this machine (127.0.0.0/8, ::1, localhost)."""
    host = endpoint_host(endpoint)
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False  # a DNS name: assume it can be reached from elsewhere
