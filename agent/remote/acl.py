"""The service's access-control policy: default deny, per-flow rules, one subject per user.

Zenoh's ACL (shared/ref/stack-notes.md, 3) checks every message crossing a link of the
service's session, in each direction. What a remote session may do:

* viewers and owners: `declare_subscriber` in and `put` out on `agent/events`; `query` in
  and `reply` / `declare_queryable` out on `agent/memory`; `liveliness_query` and
  `declare_liveliness_subscriber` in, `liveliness_token` out on `alive/agent`;
* owner X also: `query` in and `reply` / `declare_queryable` out on `agent/say/X` only.

Everything else is denied, notably: any `put` or `declare_queryable` *from* a client (no one
can publish fake events or pose as the agent), `say/<someone else>`, and the robot's own
keys `pga/<robot>/robot/**` and `sim/**` — those are reached only by the agent, over its
own session to the robot node, which remote clients are never linked to. A declaration's key
must fit inside an allowed key expression, so the service declares `say/X` for each user.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from agent.remote.names import OWNER, RemoteKeys

IDENTITY_FIELDS = {"password": "usernames", "tls": "cert_common_names"}
ANYONE = "anyone-on-loopback"


def _rule(rule_id: str, flow: str, messages: list[str], keys: list[str]) -> dict[str, Any]:
    return {
        "id": rule_id,
        "permission": "allow",
        "flows": [flow],
        "messages": messages,
        "key_exprs": keys,
    }


def _read_rules(k: RemoteKeys) -> list[dict[str, Any]]:
    return [
        _rule("events-in", "ingress", ["declare_subscriber"], [k.events]),
        _rule("events-out", "egress", ["put"], [k.events]),
        _rule("memory-in", "ingress", ["query"], [k.memory]),
        _rule("memory-out", "egress", ["reply", "declare_queryable"], [k.memory]),
        _rule(
            "alive-in", "ingress", ["liveliness_query", "declare_liveliness_subscriber"], [k.alive]
        ),
        _rule("alive-out", "egress", ["liveliness_token"], [k.alive]),
    ]


def _say_rules(rule_id: str, keys: list[str]) -> list[dict[str, Any]]:
    return [
        _rule(f"{rule_id}-in", "ingress", ["query"], keys),
        _rule(f"{rule_id}-out", "egress", ["reply", "declare_queryable"], keys),
    ]


def access_control(robot: str, mode: str, users: Mapping[str, str]) -> dict[str, Any]:
    """The `access_control` section of the service's Zenoh config.

    `mode`: "password" (subjects by user name), "tls" (by certificate common name) or "none"
    (loopback only, no identities: anyone on this machine may speak as any user).
    `users`: user name -> role.
    """
    k = RemoteKeys(robot)
    read = _read_rules(k)
    read_ids = [r["id"] for r in read]
    rules = list(read)
    subjects: list[dict[str, Any]] = []
    policies: list[dict[str, Any]] = []
    if mode == "none":
        say = _say_rules("say-any", [k.say, f"{k.say}/*"])
        rules += say
        subjects.append({"id": ANYONE})  # an empty subject matches every link
        policies.append(
            {"id": "local", "rules": read_ids + [r["id"] for r in say], "subjects": [ANYONE]}
        )
    else:
        field = IDENTITY_FIELDS[mode]
        for n, (name, role) in enumerate(sorted(users.items())):
            subject = f"user-{n}"
            subjects.append({"id": subject, field: [name]})
            ids = list(read_ids)
            if role == OWNER:
                say = _say_rules(f"say-{n}", [k.say_as(name)])
                rules += say
                ids += [r["id"] for r in say]
            policies.append({"id": f"policy-{n}", "rules": ids, "subjects": [subject]})
    return {
        "enabled": True,
        "default_permission": "deny",
        "rules": rules,
        "subjects": subjects,
        "policies": policies,
    }
