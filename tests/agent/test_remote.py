"""The agent over Zenoh: `pga serve` in its own process on loopback, clients in this one.

Most tests serve `EchoAgent` (instant answers, no robot) behind the real security set-up:
user/password or mTLS logins and the default-deny access-control policy. One slow test
serves the real agent with its sim node.
"""

from __future__ import annotations

import json
import os
import stat
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from agent.remote import acl, payloads
from agent.remote.client import RemoteClient
from agent.remote.errors import AgentNotAnswering, BadRequest, RequestRefused, SetupError
from agent.remote.names import RemoteKeys, is_loopback
from agent.remote.security import Login, client_config, resolve, to_zenoh
from agent.remote.users import UserStore
from agent.simproc import free_port
from tests.conftest import PASSWORDS, ROLES

ROOT = Path(__file__).resolve().parents[2]

START_TIMEOUT = 30.0  # [s]

# A service with the echo agent, plus a stand-in for the robot node's trajectory key on the
# same session: were the ACL to let a client through, this queryable would answer it.
LAUNCHER = r"""
import json, signal, sys, threading
from pathlib import Path
from agent.remote.echo import EchoAgent
from agent.remote.security import resolve
from agent.remote.server import RemoteServer, ServeConfig
from agent.remote.users import UserStore
from memory import Memory

listen, auth, mem, ready = sys.argv[1:5]
done = threading.Event()
signal.signal(signal.SIGTERM, lambda *_: done.set())
security = resolve([listen], UserStore(Path(auth)))
with Memory.open(Path(mem)) as memory, RemoteServer(
    EchoAgent(memory), ServeConfig(listen=(listen,), security=security)
) as server:
    trajectory = "pga/sim/robot/trajectory"
    server.session.declare_queryable(trajectory, lambda q: q.reply(q.key_expr, '{"ok": true}'))
    local = [r for r in server.session.get(trajectory, timeout=2.0) if r.ok is not None]
    Path(ready).write_text(json.dumps({"local_trajectory_replies": len(local)}))
    done.wait()
"""


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _start(cmd: list[str], ready: Path, log: Path) -> subprocess.Popen:
    with log.open("w") as out:
        proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, cwd=ROOT, env=_env())
    deadline = time.monotonic() + START_TIMEOUT
    while not ready.exists():
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            pytest.fail(f"the service did not start:\n{log.read_text()}")
        time.sleep(0.05)
    return proc


def _stop(proc: subprocess.Popen) -> None:
    proc.terminate()
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(timeout=5)


def _cli(*args: str, timeout: float = 30.0) -> subprocess.CompletedProcess:
    code = "import sys; from agent.remote_cli import main; sys.exit(main(sys.argv[1:]))"
    return subprocess.run(
        [sys.executable, "-c", code, *args],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env=_env(),
        timeout=timeout,
    )


def _serve_cli(args: list[str], tmp: Path) -> subprocess.Popen:
    ready = tmp / f"ready-{free_port()}"
    code = "import sys; from agent.remote_cli import main; sys.exit(main(sys.argv[1:]))"
    cmd = [sys.executable, "-c", code, "serve", *args, "--ready-file", str(ready)]
    return _start(cmd, ready, tmp / f"{ready.name}.log")


@pytest.fixture(scope="module")
def service(tmp_path_factory, auth_dir) -> Iterator[dict]:
    """The echo agent served with user/password logins; Alex already owns a wallet."""
    from memory import Memory

    tmp = tmp_path_factory.mktemp("serve")
    mem = tmp / "memory"
    with Memory.open(mem) as m:
        m.add_object(m.ensure_user("Alex").id, "wallet")
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    ready = tmp / "ready"
    cmd = [sys.executable, "-c", LAUNCHER, endpoint, str(auth_dir), str(mem), str(ready)]
    proc = _start(cmd, ready, tmp / "serve.log")
    info = json.loads(ready.read_text())
    yield {"endpoint": endpoint, "proc": proc, **info}
    _stop(proc)


def _client(service: dict, user: str, password: str | None = None) -> RemoteClient:
    return RemoteClient(service["endpoint"], Login(user, password or PASSWORDS[user]))


def _raw_get(session, key: str, payload: bytes | None = None, timeout: float = 2.0) -> list:
    return list(session.get(key, payload=payload, timeout=timeout))


# -- several clients ----------------------------------------------------------------------------
CHATTER = r"""
import json, sys, threading
from agent.remote.client import RemoteClient
from agent.remote.security import Login
endpoint, user, password, n = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
out, lock = [], threading.Lock()
with RemoteClient(endpoint, Login(user, password)) as client:
    def talk(thread):
        for i in range(n):
            rid = f"{user}-{thread}-{i}"
            a = client.say(f"message {rid}", timeout=60, request_id=rid)
            with lock:
                out.append({"id": a.raw.get("id"), "sent": rid, "speaker": a.speaker,
                            "texts": [r.text for r in a.replies]})
    threads = [threading.Thread(target=talk, args=(t,)) for t in range(3)]
    [t.start() for t in threads]
    [t.join() for t in threads]
print(json.dumps(out))
"""


def test_two_clients_chat_at_once_and_no_reply_is_lost_or_crossed(service) -> None:
    n = 6  # per thread; 3 threads per client process
    procs = {
        user: subprocess.Popen(
            [sys.executable, "-c", CHATTER, service["endpoint"], user, PASSWORDS[user], str(n)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            cwd=ROOT,
            env=_env(),
        )
        for user in ("Sam", "Alex")
    }
    for user, proc in procs.items():
        stdout, stderr = proc.communicate(timeout=90)
        assert proc.returncode == 0, stderr
        answers = json.loads(stdout)
        assert len(answers) == 3 * n  # none lost
        for a in answers:
            # each answer went to the query that asked, and "my" is the asker's
            assert a["id"] == a["sent"]
            assert a["speaker"] == user
            assert a["texts"] == [f"{user} said: message {a['sent']}"]
        assert len({a["id"] for a in answers}) == 3 * n
    # The echo agent refuses to be re-entered, so an answer above would have been an error
    # had the service run two utterances at once.


def test_stop_overtakes_the_queue_while_the_robot_is_busy(service) -> None:
    with _client(service, "Sam") as sam, _client(service, "Alex") as alex:
        result: dict = {}
        worker = threading.Thread(target=lambda: result.update(a=sam.say("slow 5", timeout=20)))
        worker.start()
        time.sleep(0.5)
        t0 = time.monotonic()
        stop = alex.say("stop")
        stopped_in = time.monotonic() - t0
        worker.join(timeout=20)
    assert [r.text for r in stop.replies] == ["Stopping."]
    assert stopped_in < 2.0
    assert [r.text for r in result["a"].replies] == ["Stopped."]


# -- logins -------------------------------------------------------------------------------------
def test_a_wrong_password_gets_no_session(service) -> None:
    import zenoh

    with pytest.raises(AgentNotAnswering, match="no pga agent is answering"):
        _client(service, "Sam", password="not-the-password")
    # a peer session (which keeps trying instead of failing) has no link and no answers
    cfg = client_config(service["endpoint"], Login("Sam", "not-the-password"))
    cfg["mode"] = "peer"
    with zenoh.open(to_zenoh(cfg)) as session:
        time.sleep(0.5)
        assert session.info.peers_zid() == []
        assert _raw_get(session, RemoteKeys().say_as("Sam"), b'{"text": "hi"}') == []
    with _client(service, "Sam") as sam:  # the right one does
        assert sam.say("hi").replies[0].text == "Sam said: hi"


def test_a_viewer_watches_but_cannot_speak_or_move_the_arm(service) -> None:
    assert service["local_trajectory_replies"] == 1  # the stand-in robot key does answer
    seen: list = []
    with _client(service, "Vic") as vic, _client(service, "Sam") as sam:
        vic.watch(seen.append)
        time.sleep(0.3)
        sam.say("slow 0.2")
        deadline = time.monotonic() + 5
        while not any(e.kind == "reply" for e in seen) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert [e.fraction for e in seen if e.kind == "progress"] == [0.2, 0.4, 0.6, 0.8, 1.0]
        assert "Sam said: slow 0.2" in [e.text for e in seen if e.kind == "reply"]
        assert any(o["name"] == "wallet" for o in vic.memory()["objects"])
        with pytest.raises(RequestRefused, match="may not speak"):
            vic.say("get my wallet")
        traj = {"times": [0.0], "positions": [[0] * 6], "velocities": [[0] * 6]}
        for who in (vic, sam):  # neither a viewer nor an owner reaches the robot's keys
            for key in ("pga/sim/robot/trajectory", "pga/sim/robot/**", "pga/sim/**"):
                assert _raw_get(who.session, key, json.dumps(traj).encode()) == []


def test_the_speaker_comes_from_the_login_not_the_message(service) -> None:
    keys = RemoteKeys()
    with _client(service, "Sam") as sam:
        # Sam's own key: "my" is Sam's
        answer = sam.say("this is my umbrella")
        assert answer.speaker == "Sam"
        owners = {o["name"]: o["owner"] for o in sam.memory()["objects"]}
        assert owners["umbrella"] == "Sam" and owners["wallet"] == "Alex"
        # Alex's key is not Sam's to ask on, not even with a wildcard
        for key in (keys.say_as("Alex"), f"{keys.say}/*", keys.say):
            assert _raw_get(sam.session, key, b'{"text": "this is my wallet"}') == []
        # naming a speaker in the message is refused
        with pytest.raises(RequestRefused, match="the speaker is the user you logged in as"):
            sam.say_raw(b'{"text": "get my wallet", "speaker": "Alex"}')
        # "I am Alex" does not make Sam Alex
        note = sam.say("I am Alex")
        assert "logged in as Sam" in note.replies[-1].text
        assert sam.say("get my wallet").replies[0].text == "Sam said: get my wallet"
    with _client(service, "Vic") as vic:
        assert sorted(o["owner"] for o in vic.memory()["objects"]) == ["Alex", "Sam"]


# -- garbage --------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("payload", "says"),
    [
        (b"", "empty request"),
        (b"get my wallet", "not JSON"),
        (b"\xff\xfe\x00", "not JSON"),
        (b"[1, 2]", "expected a JSON object"),
        (b'{"text": 5}', '"text" must be a string'),
        (b'{"text": "   "}', "empty"),
        (b'{"text": "hi", "wav_b64": "UklGRg=="}', "exactly one"),
        (b'{"wav_b64": "%%%"}', "not valid base64"),
        (b'{"text": "hi", "colour": "red"}', "unknown fields"),
        (b'{"text": "hi", "id": [1]}', "id must be"),
        (b'{"text": "hi", "id": 123456789012345678901234567890}', "id must be"),
        (b'{"text": "hi", "id": ' + b"9" * 5000 + b"}", "not JSON"),  # past int()'s digits
        (b"[" * 100_000, "nested too deeply"),  # was a RecursionError, "internal error"
        (b'{"text": "hi", "unsure": "yes"}', '"unsure" must be true or false'),
        (b'{"wav_b64": "UklGRg==", "unsure": true}', '"unsure" goes with "text"'),
        (json.dumps({"text": "x" * 5000}).encode(), "too long"),
        (b'{"text": "' + b"x" * (2 * 1024 * 1024) + b'"}', "too large"),
    ],
)
def test_garbage_gets_an_error_reply_and_the_service_keeps_running(service, payload, says):
    with _client(service, "Sam") as sam:
        with pytest.raises(RequestRefused, match=says):
            sam.say_raw(payload, timeout=10)
        assert sam.say("still there?").replies[0].text == "Sam said: still there?"
    assert service["proc"].poll() is None


def test_text_heard_unsurely_by_the_client_reaches_the_agent_as_such(service) -> None:
    # the echo agent asks back, as the real dialogue does for an action heard unsurely
    with _client(service, "Sam") as sam:
        assert sam.say("get my keys", unsure=True).replies[0].text == "Did you say “get my keys”?"
        assert sam.say("get my keys").replies[0].text == "Sam said: get my keys"


def test_audio_without_speech_recognition_or_not_a_wav_is_refused_clearly(service) -> None:
    with _client(service, "Sam") as sam, pytest.raises(RequestRefused, match="not a WAV file"):
        sam.say_audio(b"definitely not audio")


def test_camera_images_reach_watchers_at_a_modest_rate(service) -> None:
    images: list = []
    with _client(service, "Vic") as vic, _client(service, "Sam") as sam:

        def keep_images(event) -> None:
            if event.kind == "image":
                images.append(event)

        vic.watch(keep_images)
        time.sleep(0.3)
        t0 = time.monotonic()
        for _ in range(8):
            sam.say("show")
        elapsed = time.monotonic() - t0
        time.sleep(0.5)
    assert 1 <= len(images) <= 2 + 2 * elapsed  # at most 2 per second (plus the first)
    assert len(images) < 8
    assert images[0].png.startswith(b"\x89PNG")


# -- mTLS, no service, loopback without login --------------------------------------------------
def test_mtls_connects_with_the_right_certificate_only(tmp_path) -> None:
    from agent.remote.certs import make_certs

    auth, certs, evil = tmp_path / "auth", tmp_path / "auth" / "certs", tmp_path / "evil"
    made = _cli("serve", "--auth-dir", str(auth), "--make-certs", str(certs), "--client", "Sam")
    assert made.returncode == 0, made.stderr
    make_certs(evil, ["Sam"])  # the same name signed by another CA
    for key in (certs / "ca.key", certs / "clients" / "Sam.key", certs / "server.key"):
        assert stat.S_IMODE(key.stat().st_mode) == 0o600
    endpoint = f"tls/127.0.0.1:{free_port()}"
    proc = _serve_cli(["--echo", "--tls", "--auth-dir", str(auth), "--listen", endpoint], tmp_path)
    try:
        own = Login(
            "Sam",
            tls_cert=certs / "clients/Sam.pem",
            tls_key=certs / "clients/Sam.key",
            ca=certs / "ca.pem",
        )
        with RemoteClient(endpoint, own) as sam:
            assert sam.say("hello").replies[0].text == "Sam said: hello"
        with pytest.raises(AgentNotAnswering):  # no certificate
            RemoteClient(endpoint, Login("Sam"))
        foreign = Login(
            "Sam",
            tls_cert=evil / "clients/Sam.pem",
            tls_key=evil / "clients/Sam.key",
            ca=certs / "ca.pem",
        )
        with pytest.raises(AgentNotAnswering):  # a certificate the home CA did not sign
            RemoteClient(endpoint, foreign)
        with pytest.raises(AgentNotAnswering):  # plain TCP to a TLS-only service
            RemoteClient(endpoint.replace("tls/", "tcp/"), Login("Sam"))
    finally:
        _stop(proc)


def test_the_client_says_clearly_when_no_service_is_running() -> None:
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    done = _cli("remote", "say", "hello", "--connect", endpoint, "--user", "Sam")
    assert done.returncode == 2
    assert f"no pga agent is answering on {endpoint}: is `pga serve` running there?" in done.stderr
    assert "Traceback" not in done.stderr


def test_loopback_without_users_needs_no_login_and_the_cli_round_trips(tmp_path) -> None:
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    proc = _serve_cli(
        [
            "--echo",
            "--auth-dir",
            str(tmp_path / "none"),
            "--listen",
            endpoint,
            "--memory",
            str(tmp_path / "mem"),
        ],
        tmp_path,
    )
    try:
        said = _cli("remote", "say", "this is my mug", "--connect", endpoint, "--user", "Kim")
        assert said.returncode == 0, said.stderr
        assert said.stdout.strip() == "OK Kim, that is your mug."
        mem = _cli("remote", "memory", "--connect", endpoint, "--user", "Kim", "--owner", "Kim")
        assert [o["name"] for o in json.loads(mem.stdout)["objects"]] == ["mug"]
    finally:
        _stop(proc)
    assert proc.returncode == 0  # SIGTERM is a clean shutdown


# -- the policy, the requests, the users (no Zenoh) ------------------------------------------
def test_the_policy_denies_by_default_and_never_names_the_robot_keys() -> None:
    policy = acl.access_control("kitchen", "password", ROLES)
    assert policy["enabled"] and policy["default_permission"] == "deny"
    keys = {k for rule in policy["rules"] for k in rule["key_exprs"]}
    assert keys == {
        "pga/kitchen/agent/events",
        "pga/kitchen/agent/memory",
        "pga/kitchen/alive/agent",
        "pga/kitchen/agent/say/Sam",
        "pga/kitchen/agent/say/Alex",
    }  # nothing under robot/** or sim/**, no wildcard, no say key for the viewer
    ingress = {m for r in policy["rules"] if "ingress" in r["flows"] for m in r["messages"]}
    assert "put" not in ingress and "declare_queryable" not in ingress
    by_subject = {s["id"]: s["usernames"] for s in policy["subjects"]}
    rules = {r["id"]: r for r in policy["rules"]}
    for p in policy["policies"]:
        [user] = by_subject[p["subjects"][0]]
        say_keys = {k for rid in p["rules"] for k in rules[rid]["key_exprs"] if "/say" in k}
        assert say_keys == ({f"pga/kitchen/agent/say/{user}"} if ROLES[user] == "owner" else set())


def test_listening_beyond_loopback_needs_a_login(tmp_path) -> None:
    empty = UserStore(tmp_path / "empty")
    assert resolve(["tcp/127.0.0.1:7448"], empty).mode == "none"
    with pytest.raises(SetupError, match="--add-user"):
        resolve(["tcp/0.0.0.0:7448"], empty)
    with pytest.raises(SetupError, match="only for loopback"):
        resolve(["tcp/192.168.1.20:7448"], empty, no_auth=True)
    with pytest.raises(SetupError, match="make-certs"):
        resolve(["tls/0.0.0.0:7448"], empty, tls=True)
    store = UserStore(tmp_path / "users")
    store.add("Sam", "owner", "sam-secret-1")
    assert resolve(["tcp/0.0.0.0:7448"], store).mode == "password"
    assert is_loopback("tcp/[::1]:7448") and not is_loopback("tcp/robot.local:7447")


def test_users_are_stored_privately_and_passwords_are_never_shown(tmp_path, caplog) -> None:
    store = UserStore(tmp_path / "auth")
    store.add("Sam", "owner", "sam-secret-1")
    store.add("Vic", "viewer", "vic-secret-1")
    assert stat.S_IMODE(store.root.stat().st_mode) == 0o700
    for f in (store.users_file, store.credentials_file):
        assert stat.S_IMODE(f.stat().st_mode) == 0o600
    assert "sam-secret-1" not in store.users_file.read_text()
    assert "sam-secret-1" not in repr(Login("Sam", "sam-secret-1"))
    assert "sam-secret-1" not in caplog.text
    with pytest.raises(ValueError, match="8 to 128"):
        store.add("Kim", "owner", "short")
    with pytest.raises(ValueError, match="invalid user name"):
        store.add("Sam/../Alex", "owner", "sam-secret-1")


def test_add_user_reads_the_password_from_stdin_and_does_not_print_it(tmp_path) -> None:
    code = "import sys; from agent.remote_cli import main; sys.exit(main(sys.argv[1:]))"
    done = subprocess.run(
        [
            sys.executable,
            "-c",
            code,
            "serve",
            "--auth-dir",
            str(tmp_path),
            "--add-user",
            "Kim",
            "--role",
            "viewer",
            "--password-stdin",
        ],
        input="kim-secret-9\n",
        capture_output=True,
        text=True,
        cwd=ROOT,
        env=_env(),
    )
    assert done.returncode == 0, done.stderr
    assert "kim-secret-9" not in done.stdout + done.stderr
    assert UserStore(tmp_path).role_of("Kim") == "viewer"
    assert "Kim:kim-secret-9" in (tmp_path / "credentials.txt").read_text()


def test_parse_say_accepts_text_and_wav_and_echoes_the_id() -> None:
    assert payloads.parse_say(b'{"text": " get\\n my  wallet ", "id": 7}') == payloads.SayRequest(
        text="get my wallet", id=7
    )
    wav = b"RIFF\x24\x00\x00\x00WAVEfmt "
    import base64

    req = payloads.parse_say(json.dumps({"wav_b64": base64.b64encode(wav).decode()}).encode())
    assert req.wav == wav and req.text is None
    with pytest.raises(BadRequest):
        payloads.parse_say(b'{"text": true}')
    # escape sequences, NUL, lone surrogates and bidi overrides do not reach the agent (nor
    # its replies); a joiner inside a name does
    tricky = payloads.parse_say(b'{"text": "get\\u001b my\\u0000 wallet\\ud800\\u202e"}')
    assert tricky.text == "get my wallet"
    assert payloads.parse_say('{"text": "get my x\u200dy"}'.encode()).text == "get my x\u200dy"
    assert payloads.parse_say(b'{"text": "get my keys", "unsure": true}').unsure
    assert not payloads.parse_say(b'{"text": "get my keys"}').unsure


# -- the real agent ------------------------------------------------------------------------------
@pytest.mark.slow
def test_the_real_agent_answers_a_remote_client_end_to_end(tmp_path, auth_dir) -> None:
    """`pga serve` with its own sim node and a password login: help over Zenoh, the speaker
    from the login, the events, the memory."""
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    ready = tmp_path / "ready"
    code = "import sys; from agent.remote_cli import main; sys.exit(main(sys.argv[1:]))"
    cmd = [sys.executable, "-c", code, "serve", "--fast", "--reminiscence", "0",
           "--memory", str(tmp_path / "mem"), "--auth-dir", str(auth_dir),
           "--listen", endpoint, "--ready-file", str(ready)]  # fmt: skip
    proc = _start_slow(cmd, ready, tmp_path / "serve.log")
    try:
        seen: list = []
        with RemoteClient(endpoint, Login("Sam", PASSWORDS["Sam"])) as sam:
            sam.watch(seen.append)
            time.sleep(0.3)
            assert "Teach" in sam.say("help", timeout=120).replies[0].text
            answer = sam.say("what do you know?", timeout=120)
            assert answer.speaker == "Sam"
            assert "don't know any personal things" in answer.replies[0].text
            assert sam.memory()["objects"] == []
            deadline = time.monotonic() + 5
            while len([e for e in seen if e.kind == "reply"]) < 2 and time.monotonic() < deadline:
                time.sleep(0.05)
        assert answer.replies[0].text in [e.text for e in seen if e.kind == "reply"]
        with pytest.raises(AgentNotAnswering):
            RemoteClient(endpoint, Login("Sam", "not-the-password"))
    finally:
        _stop(proc)


def _start_slow(cmd: list[str], ready: Path, log: Path) -> subprocess.Popen:
    """Like `_start`, with time for the sim node and the models (2 shared cores)."""
    with log.open("w") as out:
        proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, cwd=ROOT, env=_env())
    deadline = time.monotonic() + 240
    while not ready.exists():
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            pytest.fail(f"pga serve did not start:\n{log.read_text()}")
        time.sleep(0.2)
    return proc
