"""How the service authenticates its clients, and the Zenoh configs that follow from it.

Three modes:

* `none` — only when every listen endpoint is loopback: no login, anyone on this machine may
  speak as any user (the same trust as running `pga chat` there);
* `password` — Zenoh usrpwd: the user names and passwords of `credentials.txt`;
* `tls` — mTLS: a client certificate signed by the home CA, its common name is the user.

In every mode the access-control policy (`agent.remote.acl`) denies what is not allowed.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from agent.remote.acl import access_control
from agent.remote.certs import CertPaths
from agent.remote.errors import SetupError
from agent.remote.names import is_loopback
from agent.remote.users import UserStore
from skills.protocol import zenoh_config

MODES = ("none", "password", "tls")
# [bytes] the largest Zenoh message the service accepts (bigger ones are dropped by Zenoh);
# requests up to it get an error reply when over the API's own limits.
MAX_TRANSPORT_MESSAGE = 8 * 1024 * 1024


@dataclass(frozen=True)
class Security:
    mode: str = "none"
    users: Mapping[str, str] = field(default_factory=dict)  # name -> role
    credentials: Path | None = None  # password: Zenoh's dictionary file
    certs: CertPaths | None = None  # tls: the CA and the server's certificate

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f"unknown security mode {self.mode!r}; use one of {MODES}")
        if self.mode == "password" and self.credentials is None:
            raise ValueError("password mode needs the credentials file")
        if self.mode == "tls" and self.certs is None:
            raise ValueError("tls mode needs the certificates folder")

    def describe(self) -> str:
        if self.mode == "none":
            return "no login (loopback only: anyone on this machine may speak as any user)"
        how = "user/password" if self.mode == "password" else "mTLS client certificates"
        people = ", ".join(f"{n} ({r})" for n, r in sorted(self.users.items()))
        return f"{how}; users: {people}"


def resolve(
    listen: Sequence[str],
    store: UserStore,
    tls: bool = False,
    certs: Path | None = None,
    no_auth: bool = False,
) -> Security:
    """The security the service runs with, or SetupError saying what is missing."""
    exposed = [e for e in listen if not is_loopback(e)]
    if no_auth:
        if exposed or tls:
            raise SetupError(
                f"--no-auth is only for loopback; {', '.join(exposed) or 'tls'} needs a login: "
                "add a user with `pga serve --add-user NAME` or use --tls"
            )
        return Security("none")
    if tls:
        paths = CertPaths(Path(certs) if certs else store.root / "certs")
        paths.require_server()
        plain = [e for e in listen if not e.startswith("tls/")]
        if plain:
            raise SetupError(f"--tls listens on tls/ endpoints only, not {', '.join(plain)}")
        users = store.roles()
        if not users:
            raise SetupError(
                "no users yet: make a device certificate with "
                f"`pga serve --make-certs {paths.root} --client NAME`"
            )
        return Security("tls", users, certs=paths)
    if store.has_passwords():
        users = {u.name: u.role for u in store.users() if u.password}
        return Security("password", users, credentials=store.credentials_file)
    if exposed:
        raise SetupError(
            f"listening on {', '.join(exposed)} reaches other computers, so clients must log "
            "in: add a user with `pga serve --add-user NAME [--role owner|viewer]` or use "
            "--tls with `pga serve --make-certs DIR --client NAME`"
        )
    return Security("none")


def server_config(listen: Sequence[str], robot: str, security: Security) -> dict[str, Any]:
    """The service's Zenoh session config: peer, explicit endpoints, no scouting, ACL on."""
    cfg = zenoh_config(listen=list(listen), mode="peer")
    transport: dict[str, Any] = {"link": {"rx": {"max_message_size": MAX_TRANSPORT_MESSAGE}}}
    if security.mode == "password":
        transport["auth"] = {"usrpwd": {"dictionary_file": str(security.credentials)}}
    if security.mode == "tls":
        c = security.certs
        assert c is not None
        transport["link"]["protocols"] = ["tls"]
        transport["link"]["tls"] = {
            "root_ca_certificate": str(c.ca),
            "listen_private_key": str(c.server_key),
            "listen_certificate": str(c.server_cert),
            "enable_mtls": True,
        }
    cfg["transport"] = transport
    cfg["access_control"] = access_control(robot, security.mode, security.users)
    return cfg


@dataclass(frozen=True)
class Login:
    """How a client logs in: nothing (loopback), a password, or a device certificate."""

    user: str
    password: str | None = None
    tls_cert: Path | None = None
    tls_key: Path | None = None
    ca: Path | None = None

    def __repr__(self) -> str:  # never show the password
        kind = "password" if self.password else ("tls" if self.tls_cert else "none")
        return f"Login(user={self.user!r}, {kind})"

    def __post_init__(self) -> None:
        tls = (self.tls_cert, self.tls_key, self.ca)
        if any(tls) and not all(tls):
            raise ValueError("TLS needs all three of --tls-cert, --tls-key and --ca")
        for p in tls:
            if p is not None and not Path(p).exists():
                raise SetupError(f"no such file: {p}")


def client_config(connect: str, login: Login) -> dict[str, Any]:
    """A client-mode session to the service: it never listens and fails fast when nothing
    answers (Zenoh's client default: one try, then `zenoh.open` raises)."""
    cfg = zenoh_config(connect=[connect], mode="client")
    transport: dict[str, Any] = {}
    if login.password is not None:
        transport["auth"] = {"usrpwd": {"user": login.user, "password": login.password}}
    if login.tls_cert is not None:
        transport["link"] = {
            "tls": {
                "root_ca_certificate": str(login.ca),
                "connect_private_key": str(login.tls_key),
                "connect_certificate": str(login.tls_cert),
                "enable_mtls": True,
            }
        }
    if transport:
        cfg["transport"] = transport
    return cfg


def to_zenoh(cfg: dict[str, Any]) -> Any:
    import zenoh

    return zenoh.Config.from_json5(json.dumps(cfg))
