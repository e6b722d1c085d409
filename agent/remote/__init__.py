"""The agent over Zenoh (`pga serve`, `pga remote …`): see docs/remote.md.

* `server.RemoteServer(agent, ServeConfig)` serves an agent on `pga/<robot>/agent/*`;
* `client.RemoteClient(connect, Login)` talks to it (say, watch, memory);
* `security` resolves the login mode (none on loopback, user/password, mTLS) and builds the
  Zenoh configs; `acl` the default-deny access-control policy; `users` the user store;
  `certs` the openssl helper; `echo.EchoAgent` a stand-in agent without a robot.

Nothing here imports zenoh, torch or mujoco at import time.
"""

from __future__ import annotations

from agent.remote.errors import (
    AgentNotAnswering,
    BadRequest,
    RemoteError,
    RequestRefused,
    SetupError,
)
from agent.remote.names import DEFAULT_LISTEN, OWNER, ROLES, VIEWER, RemoteKeys
from agent.remote.security import Login, Security, resolve
from agent.remote.users import UserStore, default_auth_dir

__all__ = [
    "DEFAULT_LISTEN",
    "OWNER",
    "ROLES",
    "VIEWER",
    "AgentNotAnswering",
    "BadRequest",
    "Login",
    "RemoteError",
    "RemoteKeys",
    "RequestRefused",
    "Security",
    "SetupError",
    "UserStore",
    "default_auth_dir",
    "resolve",
]
