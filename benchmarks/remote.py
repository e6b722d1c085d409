"""`pga bench remote`: the agent over Zenoh — round trip of a `say`, event throughput.

The service runs in this process behind its real security (user/password logins, the
default-deny ACL) on a free loopback port; the clients are separate processes
(`python -m benchmarks.remote say|watch …`), as a phone or another computer would be.

* round trip: an utterance that needs no motion ("help" by default), `--calls` times, to the
  real agent (its own fast sim node) and, as the baseline of the service alone, to the echo
  agent, which answers at once;
* throughput: `--events` progress events published on the agent's bus as fast as possible,
  received by `--watchers` watchers; events/s delivered per watcher and the fraction received.
"""

from __future__ import annotations

import argparse
import itertools
import json
import secrets
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Sequence
from contextlib import ExitStack
from pathlib import Path
from typing import Any

from benchmarks import results
from benchmarks.cli import command_line

WARMUP = 10  # calls before timing (first query, caches)
WATCH_IDLE = 3.0  # [s] a watcher stops this long after its last event
START_TIMEOUT = 30.0  # [s] for the probes to connect


def _percentile(xs: Sequence[float], q: float) -> float:
    s = sorted(xs)
    return s[min(len(s) - 1, max(0, round(q * (len(s) - 1))))]


# -- the probes (separate processes) ----------------------------------------------------------
def _login(endpoint: str, user: str, password_file: str) -> Any:
    from agent.remote.client import RemoteClient
    from agent.remote.security import Login

    password = Path(password_file).read_text().strip()
    return RemoteClient(endpoint, Login(user, password))


def _probe_say(endpoint: str, user: str, password_file: str, text: str, calls: int) -> None:
    with _login(endpoint, user, password_file) as client:
        for _ in range(WARMUP):
            client.say(text, timeout=60)
        rtt = []
        for _ in range(calls):
            t0 = time.perf_counter()
            answer = client.say(text, timeout=60)
            rtt.append((time.perf_counter() - t0) * 1000)
            assert answer.replies, "an answer without replies"
    print(json.dumps({"rtt_ms": rtt}))


def _probe_watch(endpoint: str, user: str, password_file: str, expect: int, ready: str) -> None:
    arrivals: list[float] = []
    fractions: list[float] = []
    lock = threading.Lock()

    def on_event(event: Any) -> None:
        if event.kind == "progress" and event.task == "bench":
            with lock:
                arrivals.append(time.time())
                fractions.append(event.fraction)

    with _login(endpoint, user, password_file) as client:
        client.watch(on_event)
        time.sleep(0.3)  # the subscription reaches the service
        Path(ready).write_text("ready")
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            time.sleep(0.05)
            with lock:
                if len(arrivals) >= expect:
                    break
                if arrivals and time.time() - arrivals[-1] > WATCH_IDLE:
                    break
    in_order = all(a < b for a, b in itertools.pairwise(fractions))
    print(
        json.dumps(
            {
                "received": len(arrivals),
                "first": arrivals[0] if arrivals else None,
                "last": arrivals[-1] if arrivals else None,
                "in_order": in_order,
            }
        )
    )


def _spawn(*args: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "benchmarks.remote", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _result(proc: subprocess.Popen, timeout: float) -> dict:
    out, err = proc.communicate(timeout=timeout)
    if proc.returncode != 0:
        raise RuntimeError(f"a benchmark client failed:\n{err[-2000:]}")
    return dict(json.loads(out.strip().splitlines()[-1]))


# -- the benchmark ------------------------------------------------------------------------------
def _serve(stack: ExitStack, agent: Any, auth: Path, users: dict[str, str]) -> tuple[str, Any]:
    from agent.remote.security import resolve
    from agent.remote.server import RemoteServer, ServeConfig
    from agent.remote.users import UserStore
    from agent.simproc import free_port

    store = UserStore(auth)
    for name, role in users.items():
        password = secrets.token_urlsafe(18)
        store.add(name, role, password)
        (auth / f"{name}.pw").write_text(password)
        (auth / f"{name}.pw").chmod(0o600)
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    sec = resolve([endpoint], store)
    server = RemoteServer(agent, ServeConfig(listen=(endpoint,), security=sec))
    stack.enter_context(server)
    return endpoint, server


def _round_trip(endpoint: str, auth: Path, text: str, calls: int) -> list[float]:
    proc = _spawn("say", endpoint, "bench", str(auth / "bench.pw"), text, str(calls))
    return list(_result(proc, timeout=60 + calls * 2)["rtt_ms"])


def _throughput(server: Any, auth: Path, bus: Any, watchers: int, n: int) -> dict[str, Any]:
    from agent.events import Progress

    endpoint = server.endpoints[0]
    readies = [auth / f"watch{i}.ready" for i in range(watchers)]
    procs = [
        _spawn("watch", endpoint, f"watch{i}", str(auth / f"watch{i}.pw"), str(n), str(r))
        for i, r in enumerate(readies)
    ]
    deadline = time.monotonic() + START_TIMEOUT
    while not all(r.exists() for r in readies):
        if time.monotonic() > deadline or any(p.poll() is not None for p in procs):
            for p in procs:
                p.kill()
            raise RuntimeError("the watchers did not start")
        time.sleep(0.05)
    published = server.counters["events"]
    t0 = time.time()
    for i in range(n):
        bus.publish(Progress("bench", (i + 1) / n, "burst"))
    while server.counters["events"] < published + n and time.time() - t0 < 60:
        time.sleep(0.001)
    publish_s = time.time() - t0  # until the service has handed the last one to Zenoh
    got = [_result(p, timeout=150) for p in procs]
    rates = [g["received"] / max(g["last"] - t0, 1e-6) if g["received"] else 0.0 for g in got]
    return {"start": t0, "publish_s": publish_s, "watchers": got, "rates": rates}


def main(argv: Sequence[str]) -> int:
    parser = argparse.ArgumentParser(prog="pga bench remote", description=__doc__)
    parser.add_argument("--calls", type=int, default=200, help="timed `say` calls per agent")
    parser.add_argument("--text", default="help", help="an utterance that needs no motion")
    parser.add_argument("--watchers", type=int, default=5)
    parser.add_argument("--events", type=int, default=2000, help="events in the burst")
    parser.add_argument("--household", default="demo")
    parser.add_argument("--no-real", action="store_true", help="echo agent only (no sim)")
    args = parser.parse_args(argv)

    from agent.remote.echo import EchoAgent

    users = {"bench": "owner", **{f"watch{i}": "viewer" for i in range(args.watchers)}}
    metrics: dict[str, float] = {}
    with tempfile.TemporaryDirectory(prefix="pga-bench-remote-") as tmp, ExitStack() as stack:
        root = Path(tmp)
        echo = EchoAgent()
        echo_ep, echo_server = _serve(stack, echo, root / "echo", users)
        echo_rtt = _round_trip(echo_ep, root / "echo", args.text, args.calls)
        metrics["say_rtt_echo_ms_median"] = round(statistics.median(echo_rtt), 3)
        metrics["say_rtt_echo_ms_p99"] = round(_percentile(echo_rtt, 0.99), 3)
        bus, agent_name = echo.bus, "echo"
        if not args.no_real:
            from agent.service import AgentService, ServiceConfig

            svc = stack.enter_context(
                AgentService(
                    ServiceConfig(
                        household=args.household,
                        memory=root / "memory",
                        fast=True,
                        reminiscence=0,
                    )
                )
            )
            real_ep, real_server = _serve(stack, svc, root / "real", users)
            real_rtt = _round_trip(real_ep, root / "real", args.text, args.calls)
            metrics["say_rtt_ms_median"] = round(statistics.median(real_rtt), 3)
            metrics["say_rtt_ms_p99"] = round(_percentile(real_rtt, 0.99), 3)
            metrics["say_rtt_ms_min"] = round(min(real_rtt), 3)
            bus, agent_name = svc.bus, "real"
            thr = _throughput(real_server, root / "real", bus, args.watchers, args.events)
        else:
            thr = _throughput(echo_server, root / "echo", bus, args.watchers, args.events)
    received = [w["received"] for w in thr["watchers"]]
    metrics.update(
        {
            "say_calls": args.calls,
            "events_burst": args.events,
            "watchers": args.watchers,
            "events_per_s_per_watcher_median": round(statistics.median(thr["rates"]), 1),
            "events_per_s_per_watcher_min": round(min(thr["rates"]), 1),
            "events_delivered_fraction_min": round(min(received) / args.events, 4),
            "events_in_order_all": float(all(w["in_order"] for w in thr["watchers"])),
            "service_publish_events_per_s": round(args.events / max(thr["publish_s"], 1e-6), 1),
        }
    )
    target_agent = "echo agent" if args.no_real else "real agent (fast sim node, no Reminiscence)"
    targets = {"events_delivered_fraction_min": results.Target(">=", 1.0)}
    notes = (
        f"Loopback TCP, user/password login and the default-deny ACL on; the service runs in "
        f"the benchmark's process, the clients each in their own. Round trip: {args.calls} "
        f"timed `say` calls of {args.text!r} after {WARMUP} warm-up calls, one client, "
        f"to the {target_agent} "
        "and to the echo agent (the service's own cost: JSON, queue, worker thread, Zenoh "
        f"query). Throughput: a burst of {args.events} progress events on the {agent_name} "
        f"agent's bus, {args.watchers} watchers; events/s per watcher = events received / "
        "(last arrival − burst start); the service's publish rate counts until its publisher "
        "thread has put the last event. Non-image events are published with blocking "
        "congestion control, so none is dropped; camera images are limited to 2 per second. "
        "The target (every event delivered) is ours; the issue names none."
    )
    res = results.BenchResult(
        "remote", None, metrics, targets, notes=notes, details={"per_watcher": thr["watchers"]}
    )
    path = results.write(res, command_line("remote", argv))
    for k, v in metrics.items():
        print(f"{k:>34}: {v}")
    print(f"wrote {path}")
    return 0


def _probe(argv: Sequence[str]) -> int:
    what, rest = argv[0], list(argv[1:])
    if what == "say":
        _probe_say(rest[0], rest[1], rest[2], rest[3], int(rest[4]))
    elif what == "watch":
        _probe_watch(rest[0], rest[1], rest[2], int(rest[3]), rest[4])
    else:
        raise SystemExit(f"unknown probe {what!r}")
    return 0


if __name__ == "__main__":
    sys.exit(_probe(sys.argv[1:]))
