"""The dialogue manager: utterance -> intent -> plan of skill calls -> replies and events.

An explicit state machine:

* ``idle``: waiting for a request.
* ``busy``: the robot is working on a request; only "stop" (and questions about the state)
  are taken, anything else is asked to wait.
* ``confirming``: a yes/no question is open ("Forget your wallet?").
* ``clarifying``: the agent asked which of two objects was meant.

`handle(text, speaker)` runs one turn and returns its replies (also published as events);
it may block while the arm moves, so UIs call it from a worker thread. `stop()` may be
called from any thread at any time and halts the arm at once.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable
from dataclasses import dataclass
from enum import StrEnum

from agent.core import Agent
from agent.events import Progress, Reply, Status
from agent.phrases import HELP, owner_phrase, place_words, teach_summary

log = logging.getLogger(__name__)

ASK_LABEL = "this one?"  # the box of a candidate the agent asks "is it this one?" about

BACKGROUND_WAIT_S = 120.0  # [s] a turn waits this long for background re-learning to finish
# what a command heard unsurely (`handle(unsure=True)`) is confirmed for first: it would move
# the arm or change the memory
CONFIRM_HEARD = ("fetch", "teach", "forget", "rename", "correct")


class State(StrEnum):
    IDLE = "idle"
    BUSY = "busy"
    CONFIRMING = "confirming"
    CLARIFYING = "clarifying"


@dataclass
class Pending:
    """An open question: what to do with the answer."""

    on_yes: Callable[[], list[str]] | None = None
    on_no: Callable[[], list[str]] | None = None
    choices: dict[str, Callable[[], list[str]]] | None = None  # clarifying: words -> action
    choose: Callable[[str], list[str] | None] | None = None  # clarifying by free answer
    speaker: str | None = None  # who was asked: only they answer it (set by `handle`)


@dataclass
class LastAnswer:
    """What the last grounding answered, for "no, that's the other one"."""

    obs: object
    object_id: int
    chosen: int
    runner_up: int
    action: str  # "fetch" | "inspect"


class DialogueManager:
    def __init__(self, agent: Agent, speaker: str = "Alex") -> None:
        self.agent = agent
        self.speaker = speaker
        self.state = State.IDLE
        self.pending: Pending | None = None
        self.last: LastAnswer | None = None
        self._lock = threading.Lock()
        self.background: str | None = None  # what background work holds the lock, if any
        self.last_intent = None
        self.last_grounded: str | None = None  # name of the object last grounded
        self.notices: list[str] = []  # said before the next reply (e.g. after a crash)
        self._stored: tuple | None = None  # (frame, its node ids): the last frame kept
        # the words of the last "Did you say …?" the person said yes to: heard right, so a
        # voice profile may learn from that recording (`take_heard_confirmed`)
        self._heard_confirmed: str | None = None

    # -- the turn ----------------------------------------------------------------------------
    def handle(self, text: str, speaker: str | None = None, unsure: bool = False) -> list[Reply]:
        """One turn. `unsure`: the words were heard, not typed, and not clearly
        (`agent.voice.Transcript.unsure`): a command that would move the arm or change the
        memory is asked about first ("Did you say …?") and done on "yes"."""
        from agent.intents import parse

        self._heard_confirmed = None  # only this turn's "yes" counts
        if speaker:
            self.speaker = speaker
        agent = self.agent
        try:
            intent = parse(
                text, self.speaker, agent.known_objects(), agent.owners(), encoder=agent.text
            )
        except Exception as exc:  # a parser bug must not kill the turn
            log.exception("could not parse %r", text[:80])
            intent = None
            failure = f"Sorry, I couldn't understand that ({exc.__class__.__name__})."
        working = self.state == State.BUSY or self._lock.locked()
        if intent is not None and intent.kind in ("stop", "cancel") and working:
            # Any turn in progress, even one still looking before the arm moves: it gives
            # up at its next step (the flag is cleared only when the next turn starts).
            agent.stop()
            return self._say(["Stopping."])
        if not self._lock.acquire(blocking=False) and not self._wait_for_background():
            return self._say(["I'm still busy with the last request — say *stop* to interrupt."])
        try:
            agent.clear_stop()
            agent.turn += 1
            self.last_intent = intent
            if intent is None:
                return self._say([failure])
            # an open clarifying question of this speaker's may take this as its answer (it
            # offered the choice); any other open question gives way to the confirmation
            p = self.pending
            clarifying = (
                p is not None and p.choose is not None and p.speaker in (None, self.speaker)
            )
            if unsure and not clarifying and str(intent.kind) in CONFIRM_HEARD:
                lines = self._confirm_heard(intent)
            else:
                try:
                    lines = self._dispatch(intent)
                except Exception as exc:  # noqa: BLE001 - a failed turn is said, never raised
                    lines = self._failed(intent, exc)
            if self.pending is not None and self.pending.speaker is None:
                self.pending.speaker = self.speaker  # the question is this speaker's
            return self._say(lines)
        finally:
            self._lock.release()
            self._status()

    def _confirm_heard(self, intent) -> list[str]:
        def yes() -> list[str]:
            self._heard_confirmed = str(intent.text)
            return self._dispatch(intent)

        self.pending = Pending(on_yes=yes, on_no=lambda: ["OK — please say it again."])
        self.state = State.CONFIRMING
        return [f"Did you say “{intent.text}”?"]

    def take_heard_confirmed(self) -> str | None:
        """The words the person confirmed with "yes" to "Did you say …?" in the last turn
        (once; None when that turn confirmed nothing)."""
        words, self._heard_confirmed = self._heard_confirmed, None
        return words

    def _wait_for_background(self) -> bool:
        """When the lock is held by background learning (not by another person's request),
        wait for it to finish, saying so, instead of turning the person away."""
        if not self.background:
            return False
        self.agent.bus.publish(
            Progress("relearn", 0.5, f"one moment — {self.background}", turn=self.agent.turn)
        )
        return self._lock.acquire(timeout=BACKGROUND_WAIT_S)

    def _failed(self, intent, exc: Exception) -> list[str]:
        """The reply to a turn that raised: what went wrong, in a sentence."""
        from skills.errors import PgaError
        from skills.robot import RobotUnavailable

        self.pending = None
        self.state = State.IDLE
        if isinstance(exc, RobotUnavailable):
            return [f"I can't do that now: {exc}."]
        if isinstance(exc, PgaError):
            return [f"Sorry, that didn't work: {exc}."]
        log.exception("turn %r failed", str(getattr(intent, "text", ""))[:80])
        return [
            f"Sorry, something went wrong ({exc.__class__.__name__}); "
            "nothing was changed — please try again."
        ]

    def stop(self) -> None:
        """Halt the arm now (any thread)."""
        self.agent.stop()

    def _say(self, lines: list[str]) -> list[Reply]:
        lines, self.notices = [*self.notices, *lines], []
        asks = self.pending is not None
        replies = [
            Reply(t, asks=asks and k == len(lines) - 1, turn=self.agent.turn)
            for k, t in enumerate(lines)
            if t
        ]
        for r in replies:
            self.agent.bus.publish(r)
        return replies

    def _status(self) -> None:
        self.agent.bus.publish(
            Status(
                str(self.state),
                speaker=self.speaker,
                turn=self.agent.turn,
                reminiscence=self.agent.reminiscence_size(),
            )
        )

    def _busy(self, task: str):
        state = self

        class _Busy:
            def __enter__(self):
                state.state = State.BUSY
                state._status()

            def __exit__(self, *exc):
                state.state = State.IDLE if state.pending is None else state.state
                return False

        del task
        return _Busy()

    def _progress(self, task: str) -> Callable[[float, str], None]:
        def report(fraction: float, message: str) -> None:
            self.agent.bus.publish(Progress(task, fraction, message, turn=self.agent.turn))

        return report

    # -- dispatch ----------------------------------------------------------------------------
    def _dispatch(self, intent) -> list[str]:
        kind = str(intent.kind)
        asked = self.pending.speaker if self.pending is not None else None
        if asked is not None and asked != self.speaker:
            # another person's question ("Forget your wallet?"): theirs to answer
            if kind in ("yes", "no"):
                return [f"That was {asked}'s question — {asked}, yes or no?"]
            if kind not in ("stop", "cancel"):
                return self._handler(intent)  # a request of their own; the question stays
        if self.pending is not None and kind in ("yes", "no"):
            pending, self.pending = self.pending, None
            self.state = State.IDLE
            action = pending.on_yes if kind == "yes" else pending.on_no
            return action() if action else ["OK."]
        if (
            self.pending is not None
            and self.pending.choose is not None
            and kind not in ("stop", "cancel", "help", "identify")
        ):
            pending, self.pending = self.pending, None
            state, self.state = self.state, State.IDLE
            answer = pending.choose(intent.text)
            if answer is not None:
                return answer
            self.pending, self.state = pending, state  # not an answer: still waiting
        if self.pending is not None and kind in ("cancel", "stop", "no"):
            self.pending = None
            self.state = State.IDLE
            return ["OK, never mind."]
        return self._handler(intent)

    def _handler(self, intent) -> list[str]:
        handler = getattr(self, f"_on_{intent.kind}", None)
        if handler is None:
            return ["Sorry, I didn't get that. Say *help* to see what I understand."]
        return handler(intent)

    # -- simple intents ----------------------------------------------------------------------
    def _on_invalid(self, intent) -> list[str]:
        reason = intent.reason or "it was empty"
        return [f"I couldn't read that ({reason}). Please say it again, in a few words."]

    def _on_unknown(self, intent) -> list[str]:
        return ["Sorry, I didn't understand. Say *help* to see what I can do."]

    def _on_help(self, intent) -> list[str]:
        return [HELP]

    def _on_yes(self, intent) -> list[str]:
        return ["Yes to what? I haven't asked anything."]

    def _on_no(self, intent) -> list[str]:
        return ["OK."]

    def _on_stop(self, intent) -> list[str]:
        self.agent.stop()
        self.pending = None
        return ["Stopped."]

    def _on_cancel(self, intent) -> list[str]:
        self.pending = None
        return ["OK, cancelled."]

    def _on_identify(self, intent) -> list[str]:
        self.speaker = intent.speaker or self.speaker
        return [f"Hello {self.speaker}! I'll take *my* to mean yours from now on."]

    def _on_list(self, intent) -> list[str]:
        objs = self.agent.known_objects()
        if not objs:
            return ["I don't know any personal things yet — show me one and tell me what it is."]
        mine = [o for o in objs if o.owner.lower() == self.speaker.lower()]
        others = [o for o in objs if o.owner.lower() != self.speaker.lower()]
        lines = []
        if mine:
            lines.append("Yours: " + ", ".join(o.name for o in mine) + ".")
        if others:
            lines.append("Others': " + ", ".join(f"{o.owner}'s {o.name}" for o in others) + ".")
        return lines

    # -- resolving the object ----------------------------------------------------------------
    def _resolve(self, intent) -> tuple[int | None, list[str]]:
        """The memory object the person means, or the replies that say why there is none."""
        if intent.match is not None:
            return intent.match.object_id, []
        phrase = intent.object_phrase or "that"
        whose = owner_phrase(intent.owner or self.speaker, self.speaker)
        if intent.other_owner_match is not None:
            m = intent.other_owner_match
            return None, [
                f"I only know {owner_phrase(m.owner, self.speaker)} {m.name}, not "
                f"{whose} {phrase}. Show me yours and tell me what it is?"
            ]
        if len(intent.candidates) > 1:
            cands = intent.candidates[:3]
            names = " or ".join(f"{owner_phrase(c.owner, self.speaker)} {c.name}" for c in cands)
            self._ask_which(intent, cands)
            return None, [f"Do you mean {names}?"]
        return None, [
            f"I don't know {whose} {phrase} yet — could you show it to me? "
            "Put it on the show spot and say *this is my …*."
        ]

    def _ask_which(self, intent, candidates) -> None:
        """Name ambiguity: the answer ("the coffee mug") picks one; the request is re-run."""
        from dataclasses import replace

        self.state = State.CLARIFYING

        def choose(answer: str) -> list[str] | None:
            t = answer.lower()
            hits = [c for c in candidates if c.name.lower() in t or t.strip(" .!?") in c.name]
            if len(hits) != 1:
                return None
            picked = replace(intent, match=hits[0], candidates=())
            return self._dispatch(picked)

        self.pending = Pending(choose=choose)

    def _ground(self, obs, object_id: int):
        """(best index or None, runner-up, grounding) with the agent's confidence rules."""
        g = self.agent.ground_object(obs, object_id)
        cfg = self.agent.config
        if g.best < 0 or g.confidence < cfg.min_confidence:
            return None, None, g
        return g.best, g.runner_up, g

    def _ambiguous(self, g) -> bool:
        return g.runner_up >= 0 and g.margin < self.agent.config.ambiguity_margin

    # -- inspect -----------------------------------------------------------------------------
    def _on_inspect(self, intent) -> list[str]:
        question = str(intent.question)
        if question == "what_is_this":
            return self._what_is_this()
        if question == "which_is_mine":
            return self._which_is_mine()
        object_id, why = self._resolve(intent)
        if object_id is None:
            return why
        obj = self.agent.memory.get_object(object_id)
        owner = self.agent.memory.get_user(obj.owner).name
        whose = owner_phrase(owner, self.speaker)
        if question == "what_do_you_know":
            return [self._knowledge(obj, whose)]
        obs = self.agent.observe()
        best, runner, g = self._ground(obs, object_id)
        if best is None:
            return self._not_seen(
                obs, g, object_id, whose, obj.name,
                lambda i: self._say_where(obs, object_id, i, -1, whose, obj.name, question),
            )  # fmt: skip
        said = self._say_where(obs, object_id, best, runner, whose, obj.name, question)
        if g.unusual:  # said where, but honestly
            said[-1] += " It looks a little different from usual, though, so I am not sure."
        return said

    def _say_where(self, obs, object_id, best, runner, whose, name, question) -> list[str]:
        self.agent.show_image(obs, [(best, f"{whose} {name}")], f"{whose} {name}")
        self.last = LastAnswer(
            obs, object_id, best, runner if runner is not None else -1, "inspect"
        )
        self.last_grounded = name
        c = obs.proposals[best].centroid
        where = place_words(c[0], c[1])
        if question == "see":
            return [f"Yes — {whose} {name} is {where} (boxed in the picture)."]
        return [f"{whose.capitalize()} {name} is {where} of the table — I've boxed it."]

    def _not_seen(self, obs, g, object_id, whose, name, then) -> list[str]:
        """Say "I can't see it" — or, where only the check of what the object looks like
        ruled out the grounder's answer (`Grounding.doubted`), or where a proposal looks like
        the object usually does although the grounder said "not here"
        (`Grounding.looks_like`), ask with that one boxed: yes goes on with it
        (`then(index)`, the yes kept as a label: `_remember_yes`), no is "I can't see it"."""
        cannot = f"I can't see {whose} {name} on the table."
        i, looks = g.doubted, False
        if i < 0 or g.doubted_confidence < self.agent.config.min_confidence:
            # nothing ruled out, or a guess it would not have made anyway; but the grounder's
            # "not here" may still stand beside something that looks just like the object
            i, looks = g.looks_like, True
        if i < 0:
            self.agent.show_image(obs, [], f"no {name} here")
            return [cannot]
        where = self._ask_about(obs, i, object_id, whose, name, lambda: then(i), f"OK — {cannot}")
        if looks:
            return [f"I'm not sure I can see {whose} {name} — is it the one {where}?"]
        return [
            f"I'm not sure I can see {whose} {name}: the one {where} "
            "looks a little different. Is it this one?"
        ]

    def _knowledge(self, obj, whose: str) -> str:
        stats = {s.object_id: s for s in self.agent.memory.stats().per_object}.get(obj.id)
        if stats is None:
            return f"I know {whose} {obj.name}, but I have no pictures of it."
        found = stats.nodes.get("propagated", 0)
        tables = self.agent.reminiscence_size()
        also = f" You also call it {', '.join(obj.paraphrases)}." if obj.paraphrases else ""
        return (
            f"{whose.capitalize()} {obj.name}: you showed it to me once, I looked at it from "
            f"{stats.view_images} sides, and I've found it in {found} places among my "
            f"{tables} pictures.{also}"
        )

    def _what_is_this(self) -> list[str]:
        from agent.learning import show_spot_proposal

        obs = self.agent.observe()
        spot = self.agent.robot.description().get("show_spot", (0.33, 0.0))
        prop = show_spot_proposal(obs, spot)
        if prop is None:
            return ["I don't see anything on the show spot — put the thing there and ask again."]
        i = obs.proposals.index(prop)
        best_id, best_p = None, 0.0
        for o in self.agent.known_objects():
            g = self.agent.ground_object(obs, o.id)
            p = float(g.probs[i])
            if p > best_p:
                best_id, best_p = o, p
        if best_id is None or best_p < self.agent.config.min_confidence:
            self.agent.show_image(obs, [(i, "?")], "unknown")
            return ["I don't know this one yet — tell me what it is: *this is my …*."]
        self.agent.show_image(obs, [(i, best_id.name)], best_id.name)
        return [f"That's {owner_phrase(best_id.owner, self.speaker)} {best_id.name}."]

    def _which_is_mine(self) -> list[str]:
        mine = [o for o in self.agent.known_objects() if o.owner.lower() == self.speaker.lower()]
        if not mine:
            return ["You haven't shown me anything of yours yet."]
        obs = self.agent.observe()
        found, boxes = [], []
        for o in mine:
            best, _, _ = self._ground(obs, o.id)
            if best is not None:
                c = obs.proposals[best].centroid
                found.append(f"your {o.name} ({place_words(c[0], c[1])})")
                boxes.append((best, o.name))
        self.agent.show_image(obs, boxes, "yours")
        if not found:
            return ["None of the things on the table is yours, as far as I can tell."]
        return ["I see " + ", ".join(found) + "."]

    # -- fetch -------------------------------------------------------------------------------
    def _on_fetch(self, intent) -> list[str]:
        object_id, why = self._resolve(intent)
        if object_id is None:
            return why
        obj = self.agent.memory.get_object(object_id)
        whose = owner_phrase(self.agent.memory.get_user(obj.owner).name, self.speaker)
        obs = self.agent.observe()
        best, runner, g = self._ground(obs, object_id)
        if best is None:
            return self._not_seen(
                obs, g, object_id, whose, obj.name,
                lambda i: self._do_fetch(obs, object_id, i, -1, whose, obj.name),
            )  # fmt: skip
        if self._ambiguous(g):
            return self._clarify(obs, object_id, best, runner, whose, obj.name)
        if g.unusual:  # it looks less like the object than it usually does: ask first
            return self._confirm_unusual(
                obs, best, object_id, whose, obj.name,
                lambda: self._do_fetch(obs, object_id, best, runner, whose, obj.name),
            )  # fmt: skip
        return self._do_fetch(obs, object_id, best, runner, whose, obj.name)

    def _confirm_unusual(self, obs, best, object_id, whose, name, then) -> list[str]:
        """Ask about the best proposal, boxed, before acting on it: it looks less like the
        object than 90 % of its own pictures on the tables (`Grounding.unusual`). A yes is
        kept as a label (`_remember_yes`)."""
        no = f"OK — then I can't see {whose} {name} on the table."
        where = self._ask_about(obs, best, object_id, whose, name, then, no)
        return [f"Is this {whose} {name}, the one {where}? It looks a little different from usual."]

    def _ask_about(self, obs, index, object_id, whose, name, then, no: str) -> str:
        """Box proposal `index` (labelled ASK_LABEL) and wait for yes or no about it: yes is
        kept as a label (`_remember_yes`) and goes on with `then()`, no says `no`. Returns
        where on the table it is, for the question."""
        self.agent.show_image(obs, [(index, ASK_LABEL)], f"is this {whose} {name}?")
        self.state = State.CONFIRMING
        self.pending = Pending(
            on_yes=lambda: self._remember_yes(obs, index, object_id) or then(),
            on_no=lambda: [no],
        )
        c = obs.proposals[index].centroid
        return place_words(c[0], c[1])

    def _remember_yes(self, obs, index: int, object_id: int) -> None:
        """The person said yes, this boxed one is their object: keep the frame and label that
        box with it (source `corrected`, what a person said), so the look-alike checks know
        this appearance at once and the next relearn learns from it. A no is not kept: "not
        my pills" may well be someone else's. Never in the way of the answer (logged)."""
        from agent.events import MemoryChanged

        try:
            ids = self._frame_nodes(obs)
            self.agent.memory.set_labels([ids[index]], [object_id], "corrected")
        except Exception:
            log.warning("could not keep the answer as a label", exc_info=True)
            return
        self.agent.bus.publish(MemoryChanged("corrected", object_id, turn=self.agent.turn))

    def _frame_nodes(self, obs) -> list[int]:
        """The memory's node ids of this frame's proposals, storing the frame the first time
        (a yes and a later correction of the same answer share one picture)."""
        if self._stored is None or self._stored[0] is not obs:
            self._stored = (obs, self.agent.store_fetch_image(obs))
        return self._stored[1]

    def _clarify(self, obs, object_id, best, runner, whose, name) -> list[str]:
        a = self.agent.describe(obs, best, [runner])
        b = self.agent.describe(obs, runner, [best])
        self.agent.show_image(obs, [(best, "1"), (runner, "2")], "which one?")
        self.state = State.CLARIFYING

        def choose(answer: str) -> list[str] | None:
            t = answer.lower()
            for desc, idx, other in ((a, best, runner), (b, runner, best)):
                key = desc.replace("the ", "").replace(" one", "").strip()
                if key and key in t:
                    return self._do_fetch(obs, object_id, idx, other, whose, name)
            if "first" in t or t.strip() in ("1", "one"):
                return self._do_fetch(obs, object_id, best, runner, whose, name)
            if "second" in t or "other" in t or t.strip() in ("2", "two"):
                return self._do_fetch(obs, object_id, runner, best, whose, name)
            return None

        self.pending = Pending(choose=choose)
        return [f"I see two that could be {whose} {name} — {a} or {b}?"]

    def _do_fetch(self, obs, object_id, index, runner, whose, name) -> list[str]:
        from skills.grasp import GraspError
        from skills.kinematics import UnreachableError
        from skills.robot import MotionStopped, RobotError, RobotUnavailable

        self.agent.show_image(obs, [(index, f"{whose} {name}")], f"fetching {whose} {name}")
        self.last = LastAnswer(obs, object_id, index, runner if runner is not None else -1, "fetch")
        self.last_grounded = name
        said: list[str] = []
        with self._busy("fetch"):
            try:
                if not self.agent.still_there(obs, index):  # moved since it was grounded
                    obs = self.agent.observe()
                    index, runner, _g = self._ground(obs, object_id)
                    if index is None:
                        self.agent.show_image(obs, [], f"no {name} here")
                        return [
                            f"{whose.capitalize()} {name} isn't where I saw it any more, "
                            "and I can't see it on the table now."
                        ]
                    c = obs.proposals[index].centroid
                    said.append(f"{whose.capitalize()} {name} moved — I found it again "
                                f"{place_words(c[0], c[1])}.")  # fmt: skip
                    self.agent.show_image(obs, [(index, f"{whose} {name}")], "it moved")
                    self.last = LastAnswer(obs, object_id, index, -1 if runner is None else runner,
                                           "fetch")  # fmt: skip
                if self.agent.stopping:  # "stop" came while it was still looking
                    raise MotionStopped("stopped by request")
                self.agent.fetch(obs, index, name, progress=self._progress("fetch"))
            except MotionStopped as exc:
                if "stopped by request" in str(exc) or self.agent.stopping:
                    return [*said, "Stopped."]
                return [*said, f"I had to stop: {exc}. The arm is holding still."]
            except GraspError as exc:
                if exc.reason == "dropped":
                    return [*said, f"I dropped {whose} {name}: {exc}. I've moved the arm home "
                            "— ask me again and I'll look for it."]  # fmt: skip
                return [*said, f"I couldn't pick up {whose} {name}: {exc}."]
            except UnreachableError as exc:
                return [*said, f"I can't reach {whose} {name}: {exc}."]
            except RobotUnavailable as exc:
                return [*said, f"I lost the robot while fetching {whose} {name} ({exc}). "
                        "I'll move the arm home when it's back."]  # fmt: skip
            except RobotError as exc:
                return [*said, f"The robot isn't responding ({exc})."]
        where = "on the tray for you" if self.agent.config.hand_over else "back in its place"
        return [*said, f"Here's {whose} {name} — I put it {where}."]

    # -- teach -------------------------------------------------------------------------------
    def _on_teach(self, intent) -> list[str]:
        from agent.learning import TeachError
        from skills.grasp import GraspError
        from skills.robot import MotionStopped, RobotError, RobotUnavailable

        owner = intent.owner or self.speaker
        name = (intent.object_phrase or "").strip()
        if not name:
            return ["What should I call it? Say *this is my …*."]
        agent = self.agent
        target_box = None
        general = intent.general_indicator or "the object in front"
        if general != "the object in front":
            obs = agent.observe()
            g = agent.ground_text(obs, general)
            if g.best < 0:
                return [f"I can't find {general} on the table. Could you put it on the show spot?"]
            target_box = obs.proposals[g.best].box
            agent.show_image(obs, [(g.best, name)], general)
        whose = owner_phrase(owner, self.speaker)
        before = {t.id for t in agent.memory.unfinished_teaches()}
        with self._busy("teach"):
            try:
                result = agent.teach(owner, name, target_box, progress=self._progress("capture"))
                tables = agent.reminiscence_size()
                found = agent.relearn(progress=self._progress("finetune")).get(result.object_id, 0)
                agent.memory.advance_teach(result.teach_id, "done")
            except TeachError as exc:
                return [str(exc)]
            except MotionStopped:
                return ["Stopped. I didn't finish learning it — show it to me again when ready."]
            except RobotUnavailable as exc:
                return [f"I lost the robot while learning {whose} {name} ({exc}), so I didn't "
                        "learn it. I'll move the arm home when it's back."]  # fmt: skip
            except (GraspError, RobotError) as exc:
                return [f"I couldn't look at it closely: {exc}. Try putting it down again."]
            except BaseException:  # learning failed after the capture: undo the teach
                agent.rollback_new_teaches(before)
                raise
        return [teach_summary(whose, name, found, tables)]

    # -- memory edits ------------------------------------------------------------------------
    def _on_forget(self, intent) -> list[str]:
        object_id, why = self._resolve(intent)
        if object_id is None:
            return why
        mem = self.agent.memory
        obj = mem.get_object(object_id)
        whose = owner_phrase(mem.get_user(obj.owner).name, self.speaker)
        self.state = State.CONFIRMING

        def yes() -> list[str]:
            from agent.events import MemoryChanged

            mem.forget_object(object_id)
            self.agent.bus.publish(
                MemoryChanged("forgot", object_id, name=obj.name, turn=self.agent.turn)
            )
            if mem.list_objects():
                with self._busy("finetune"):
                    self.agent.relearn(progress=self._progress("finetune"))
            return [f"Done — I've forgotten {whose} {obj.name}."]

        self.pending = Pending(on_yes=yes, on_no=lambda: [f"OK, I'll keep {whose} {obj.name}."])
        return [f"Forget {whose} {obj.name} and everything I learned about it?"]

    def _on_rename(self, intent) -> list[str]:
        object_id, why = self._resolve(intent)
        if object_id is None:
            return why
        new = (intent.new_name or "").strip()
        if not new:
            return ["What should I call it instead?"]
        mem = self.agent.memory
        old = mem.get_object(object_id)
        mem.rename_object(object_id, new)
        from agent.events import MemoryChanged

        self.agent.bus.publish(MemoryChanged("renamed", object_id, name=new, turn=self.agent.turn))
        return [f"OK — your {old.name} is now called {new}.", *self._relearn_after_change()]

    def _on_correct(self, intent) -> list[str]:
        last = self.last
        if last is None:
            return ["Correct what? Ask me for something first."]
        mem = self.agent.memory
        obj = mem.get_object(last.object_id)
        whose = owner_phrase(mem.get_user(obj.owner).name, self.speaker)
        obs = last.obs
        right = None
        if intent.general_indicator:
            g = self.agent.ground_text(obs, intent.general_indicator)
            right = g.best if g.best >= 0 and g.best != last.chosen else None
        if right is None and last.runner_up >= 0:
            right = last.runner_up
        ids = self._frame_nodes(obs)
        mem.set_labels([ids[last.chosen]], [None], "corrected")
        msg = f"Sorry! I'll remember that wasn't {whose} {obj.name}."
        if right is not None:
            mem.set_labels([ids[right]], [last.object_id], "corrected")
            self.agent.show_image(obs, [(right, f"{whose} {obj.name}")], "corrected")
            msg = f"Sorry! So this is {whose} {obj.name} — I'll remember."
        self.last = None
        return [msg, *self._relearn_after_change()]

    def _relearn_after_change(self) -> list[str]:
        """Relearn after a change the memory already holds (a rename, a correction). If that
        fails, the change stays and the person is told so, rather than "nothing was changed"."""
        try:
            with self._busy("finetune"):
                self.agent.relearn(progress=self._progress("finetune"))
        except Exception as exc:
            log.exception("relearning after a memory change failed")
            return [
                f"(That is saved, but I couldn't relearn from it just now: "
                f"{exc.__class__.__name__}. I'll try again the next time I learn something.)"
            ]
        return []
