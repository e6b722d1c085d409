"""Endpoints are checked before Zenoh sees them: a typo gets a sentence, not a ZError."""

from __future__ import annotations

import pytest

from agent.script import printable
from skills.errors import PgaError
from skills.protocol import BadEndpointError, check_endpoint, zenoh_config


@pytest.mark.parametrize(
    "endpoint",
    ["tcp/127.0.0.1:7447", "tls/[::1]:7448#iface=lo", "quic/localhost:7448", "udp/10.0.0.2:1"],
)
def test_endpoints_that_read_as_endpoints_pass(endpoint: str) -> None:
    assert check_endpoint(endpoint) == endpoint


@pytest.mark.parametrize(
    "endpoint", ["garbage", "tcp/127.0.0.1", "tcp/:7447", "tcp/host:port", "tcp/h:0", "tcp/h:70000",
                 "http/127.0.0.1:80", ""],
)  # fmt: skip
def test_anything_else_is_refused_with_an_example(endpoint: str) -> None:
    with pytest.raises(BadEndpointError, match=r"PROTOCOL/ADDRESS:PORT, e\.g\. tcp/127\.0\.0\.1"):
        zenoh_config(connect=[endpoint])
    assert issubclass(BadEndpointError, PgaError)  # the CLI prints it, exit status 2


def test_script_output_shows_control_characters_as_escapes() -> None:
    assert printable("a\x1b[31mb\x00c é\n") == "a\\x1b[31mb\\x00c é\\n"
