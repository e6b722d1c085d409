"""The service's users: roles and passwords, kept in a private folder (0700, files 0600).

* `users.json` — `{"version": 1, "users": {"Sam": {"role": "owner"}}}`: every user, password
  or certificate, with the role the access-control policy gives them;
* `credentials.txt` — Zenoh's usrpwd dictionary file, `user:password` lines (Zenoh reads it
  when `pga serve` starts, so restart the service after adding a user).

Passwords are never logged or printed. Zenoh's usrpwd check needs them in clear in the
dictionary file, hence the permissions: only the service's own account can read the folder.
"""

from __future__ import annotations

import json
import logging
import os
from dataclasses import dataclass
from pathlib import Path

from agent.remote.names import OWNER, check_role, check_user

log = logging.getLogger(__name__)

USERS_FILE = "users.json"
CREDENTIALS_FILE = "credentials.txt"
MIN_PASSWORD = 8  # characters
MAX_PASSWORD = 128


def default_auth_dir() -> Path:
    """`$PGA_REMOTE_DIR`, else `$XDG_CONFIG_HOME/pga/remote` (default ~/.config/pga/remote)."""
    if os.environ.get("PGA_REMOTE_DIR"):
        return Path(os.environ["PGA_REMOTE_DIR"])
    base = Path(os.environ.get("XDG_CONFIG_HOME") or Path.home() / ".config")
    return base / "pga" / "remote"


def check_password(password: str) -> str:
    if not isinstance(password, str) or not MIN_PASSWORD <= len(password) <= MAX_PASSWORD:
        raise ValueError(f"a password has {MIN_PASSWORD} to {MAX_PASSWORD} characters")
    if any(c in password for c in ":\r\n") or not password.isprintable():
        raise ValueError("a password may not contain ':', line breaks or control characters")
    return password


def private_write(path: Path, text: str) -> None:
    """Write `text` to `path` readable by its owner only (0600), atomically."""
    path.parent.mkdir(parents=True, exist_ok=True, mode=0o700)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o600)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


@dataclass(frozen=True)
class User:
    name: str
    role: str
    password: bool  # has a password in the credentials file


class UserStore:
    """The users of one service (`pga serve --add-user`, `--remove-user`, `--list-users`)."""

    def __init__(self, root: Path | None = None) -> None:
        self.root = Path(root) if root is not None else default_auth_dir()

    @property
    def users_file(self) -> Path:
        return self.root / USERS_FILE

    @property
    def credentials_file(self) -> Path:
        return self.root / CREDENTIALS_FILE

    # -- reading ---------------------------------------------------------------------------
    def _roles(self) -> dict[str, str]:
        if not self.users_file.exists():
            return {}
        try:
            data = json.loads(self.users_file.read_text(encoding="utf-8"))
            return {check_user(n): check_role(u["role"]) for n, u in data["users"].items()}
        except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
            raise ValueError(f"{self.users_file} is damaged ({exc}); fix or remove it") from None

    def _passwords(self) -> dict[str, str]:
        if not self.credentials_file.exists():
            return {}
        out: dict[str, str] = {}
        for line in self.credentials_file.read_text(encoding="utf-8").splitlines():
            if line.strip():
                name, _, password = line.partition(":")
                out[name] = password
        return out

    def users(self) -> list[User]:
        roles, passwords = self._roles(), self._passwords()
        return [User(n, r, n in passwords) for n, r in sorted(roles.items())]

    def roles(self) -> dict[str, str]:
        return self._roles()

    def role_of(self, name: str) -> str | None:
        return self._roles().get(name)

    def has_passwords(self) -> bool:
        return any(u.password for u in self.users())

    # -- changes ---------------------------------------------------------------------------
    def add(self, name: str, role: str = OWNER, password: str | None = None) -> User:
        """Add or update a user; `password=None` keeps an existing password (or none: a
        certificate-only user)."""
        check_user(name)
        check_role(role)
        roles, passwords = self._roles(), self._passwords()
        roles[name] = role
        if password is not None:
            passwords[name] = check_password(password)
        self._save(roles, passwords)
        log.info("user %s saved with role %s", name, role)
        return User(name, role, name in passwords)

    def remove(self, name: str) -> bool:
        roles, passwords = self._roles(), self._passwords()
        found = roles.pop(name, None) is not None
        found = passwords.pop(name, None) is not None or found
        if found:
            self._save(roles, passwords)
        return found

    def _save(self, roles: dict[str, str], passwords: dict[str, str]) -> None:
        self.root.mkdir(parents=True, exist_ok=True, mode=0o700)
        os.chmod(self.root, 0o700)
        users = {n: {"role": r} for n, r in sorted(roles.items())}
        private_write(self.users_file, json.dumps({"version": 1, "users": users}, indent=2) + "\n")
        lines = "".join(f"{n}:{p}\n" for n, p in sorted(passwords.items()) if n in roles)
        private_write(self.credentials_file, lines)
