"""Payloads of the remote API (docs/remote.md, "Payloads"): JSON in, JSON out.

`agent/say/<user>` request: `{"text": "get my wallet"}` or `{"wav_b64": "<base64 WAV>"}`,
optionally `"id"` (a string or number echoed in the answer). Unknown fields are refused, in
particular `speaker`: the speaker is the user the key names.
"""

from __future__ import annotations

import base64
import binascii
import json
import unicodedata
from dataclasses import asdict, dataclass, is_dataclass
from typing import Any

from agent.remote.errors import BadRequest

MAX_REQUEST_BYTES = 1024 * 1024  # a 16 kHz 16-bit mono WAV of ~20 s, base64-encoded
MAX_TEXT_CHARS = 2000
MAX_ID_CHARS = 64
FIELDS = ("text", "wav_b64", "id", "unsure")


_BIDI = frozenset("\u202a\u202b\u202c\u202d\u202e\u2066\u2067\u2068\u2069")


def _unsafe(c: str) -> bool:
    """A character the agent should not get: a control, a surrogate, private or unassigned,
    or a bidi override (text that displays in another order than it reads)."""
    return unicodedata.category(c) in ("Cc", "Cs", "Co", "Cn") or c in _BIDI


@dataclass(frozen=True)
class SayRequest:
    text: str | None = None
    wav: bytes | None = None
    id: str | int | None = None
    # text heard by the sender's own recogniser, only just clearly: an action in it is
    # confirmed first (`DialogueManager.handle(unsure=True)`)
    unsure: bool = False


def parse_say(payload: bytes | None, max_bytes: int = MAX_REQUEST_BYTES) -> SayRequest:
    """A validated request, or BadRequest saying what is wrong and what to send."""
    if not payload:
        raise BadRequest('empty request: send JSON {"text": "what you say"}')
    if len(payload) > max_bytes:
        raise BadRequest(f"request too large ({len(payload)} bytes; at most {max_bytes})")
    try:
        data = json.loads(payload.decode("utf-8"))
    except RecursionError:  # "[[[[…": deeper than the parser goes
        raise BadRequest('not JSON this agent reads (nested too deeply): send '
                         '{"text": "what you say"}') from None  # fmt: skip
    except ValueError as exc:  # not UTF-8, not JSON, or an integer of thousands of digits
        raise BadRequest(f'not JSON ({exc}): send {{"text": "what you say"}}') from None
    if not isinstance(data, dict):
        raise BadRequest(f'expected a JSON object like {{"text": "…"}}, got {type(data).__name__}')
    unknown = sorted(set(data) - set(FIELDS))
    if {"speaker", "user"} & set(unknown):
        raise BadRequest(
            "the speaker is the user you logged in as (the key agent/say/<user>); "
            f"remove {', '.join(repr(u) for u in unknown)}"
        )
    if unknown:
        raise BadRequest(f"unknown fields {unknown}; a request has {', '.join(FIELDS)}")
    rid = data.get("id")
    if rid is not None and not (
        (isinstance(rid, str) and len(rid) <= MAX_ID_CHARS)
        or (isinstance(rid, int) and not isinstance(rid, bool) and abs(rid) < 2**63)
    ):
        raise BadRequest(
            f"id must be a whole number (64-bit) or a string of at most {MAX_ID_CHARS} characters"
        )
    text, wav = data.get("text"), data.get("wav_b64")
    if (text is None) == (wav is None):
        raise BadRequest('send exactly one of "text" and "wav_b64"')
    unsure = data.get("unsure", False)
    if not isinstance(unsure, bool):
        raise BadRequest(f'"unsure" must be true or false, not {type(unsure).__name__}')
    if unsure and text is None:
        raise BadRequest('"unsure" goes with "text" (audio is heard, and judged, here)')
    if text is not None:
        if not isinstance(text, str):
            raise BadRequest(f'"text" must be a string, not {type(text).__name__}')
        # no control characters (escape sequences, NUL), lone surrogates, bidi overrides or
        # line breaks reach the agent; other format characters (joiners in a name) stay
        text = " ".join("".join(" " if _unsafe(c) else c for c in text).split())
        if not text:
            raise BadRequest('"text" is empty: say something')
        if len(text) > MAX_TEXT_CHARS:
            raise BadRequest(f'"text" too long ({len(text)} characters; at most {MAX_TEXT_CHARS})')
        return SayRequest(text=text, id=rid, unsure=unsure)
    if not isinstance(wav, str):
        raise BadRequest(f'"wav_b64" must be a base64 string, not {type(wav).__name__}')
    try:
        audio = base64.b64decode(wav, validate=True)
    except (binascii.Error, ValueError):
        raise BadRequest('"wav_b64" is not valid base64') from None
    if audio[:4] != b"RIFF" or audio[8:12] != b"WAVE":
        raise BadRequest('"wav_b64" is not a WAV file (16 kHz mono 16-bit PCM)')
    return SayRequest(wav=audio, id=rid)


def event_dict(event: Any) -> dict[str, Any]:
    """An agent event as JSON (`Event.to_dict`, or a plain dataclass / dict for fakes)."""
    if hasattr(event, "to_dict"):
        return dict(event.to_dict())
    if is_dataclass(event) and not isinstance(event, type):
        return asdict(event)
    return dict(event)


def answer(speaker: str | None, replies: list[Any], rid: Any = None, **extra: Any) -> bytes:
    """The ok answer to one utterance."""
    body: dict[str, Any] = {"ok": True, "speaker": speaker}
    if rid is not None:
        body["id"] = rid
    body["replies"] = [event_dict(r) for r in replies]
    body["turn"] = max((int(getattr(r, "turn", 0)) for r in replies), default=0)
    body.update(extra)
    return json.dumps(body).encode()


def error(message: str, rid: Any = None) -> bytes:
    body: dict[str, Any] = {"ok": False, "error": message}
    if rid is not None:
        body["id"] = rid
    return json.dumps(body).encode()


def memory_view(memory: Any, owner: str | None = None) -> dict[str, Any]:
    """The read-only JSON view of the memory on `agent/memory`: users, objects with their
    owner, names and per-object counts of taught / view images and labelled nodes."""
    if memory is None:
        return {"ok": False, "error": "the agent has no memory open yet; try again shortly"}
    users = {u.id: u.name for u in memory.list_users()}
    counts = {s.object_id: s for s in memory.stats().per_object}
    objects = []
    for o in memory.list_objects():
        who = users.get(o.owner, str(o.owner))
        if owner is not None and who.lower() != owner.lower():
            continue
        s = counts.get(o.id)
        objects.append(
            {
                "id": o.id,
                "owner": who,
                "name": o.name,
                "paraphrases": list(o.paraphrases),
                "created": o.created,
                "updated": o.updated,
                "taught_images": s.taught_images if s else 0,
                "view_images": s.view_images if s else 0,
                "nodes": dict(s.nodes) if s else {},
            }
        )
    stats = memory.stats()
    return {
        "ok": True,
        "users": sorted(users.values()),
        "objects": objects,
        "images": dict(stats.images),
        "labelled_nodes": dict(stats.labelled_nodes),
    }
