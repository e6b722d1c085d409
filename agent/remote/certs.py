"""Certificates for mTLS (`pga serve --make-certs DIR --client NAME`), made with openssl.

DIR holds a home CA (`ca.pem`, `ca.key`), the service's certificate (`server.pem`,
`server.key`: SAN IP:127.0.0.1 + DNS:localhost + whatever addresses the service is reached
by, since Zenoh verifies the server's name) and one certificate per device in `clients/`
(`NAME.pem`, `NAME.key`) whose common name is the user name — the ACL's `cert_common_names`
subject. Existing files are kept, so adding a device later reuses the CA. Keys are 0600 in
folders that are 0700; give a device its `NAME.pem`, `NAME.key` and `ca.pem`, never `ca.key`.
"""

from __future__ import annotations

import ipaddress
import os
import secrets
import shutil
import subprocess
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from agent.remote.errors import SetupError
from agent.remote.names import check_user

CA_DAYS = 3650  # the home CA: ten years
CERT_DAYS = 825  # leaf certificates: the longest validity clients commonly accept
CURVE = "P-256"  # ECDSA keys (rustls, which Zenoh uses, accepts P-256 and P-384)
SERVER_CN = "pga-serve"


@dataclass(frozen=True)
class CertPaths:
    root: Path

    @property
    def ca(self) -> Path:
        return self.root / "ca.pem"

    @property
    def ca_key(self) -> Path:
        return self.root / "ca.key"

    @property
    def server_cert(self) -> Path:
        return self.root / "server.pem"

    @property
    def server_key(self) -> Path:
        return self.root / "server.key"

    def client_cert(self, name: str) -> Path:
        return self.root / "clients" / f"{check_user(name)}.pem"

    def client_key(self, name: str) -> Path:
        return self.root / "clients" / f"{check_user(name)}.key"

    def require_server(self) -> None:
        missing = [p for p in (self.ca, self.server_cert, self.server_key) if not p.exists()]
        if missing:
            raise SetupError(
                f"TLS needs {', '.join(str(p) for p in missing)}: make them with "
                f"`pga serve --make-certs {self.root}`"
            )


def _openssl(*args: str, cwd: Path) -> None:
    exe = shutil.which("openssl")
    if exe is None:
        raise SetupError("openssl is not installed; install it (apt-get install openssl)")
    done = subprocess.run([exe, *args], cwd=cwd, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise SetupError(f"openssl {args[0]} failed: {done.stderr.strip()[-400:]}")


def _private_dir(path: Path) -> None:
    path.mkdir(parents=True, exist_ok=True, mode=0o700)
    os.chmod(path, 0o700)


def _new_key_and_csr(key: Path, csr: Path, cn: str, cwd: Path) -> None:
    _openssl(
        "req",
        "-new",
        "-newkey",
        "ec",
        "-pkeyopt",
        f"ec_paramgen_curve:{CURVE}",
        "-nodes",
        "-keyout",
        str(key),
        "-out",
        str(csr),
        "-subj",
        f"/CN={cn}",
        cwd=cwd,
    )
    os.chmod(key, 0o600)


def _sign(csr: Path, out: Path, ext: str, paths: CertPaths) -> None:
    ext_file = csr.with_suffix(".ext")
    ext_file.write_text(ext)
    try:
        _openssl(
            "x509",
            "-req",
            "-in",
            str(csr),
            "-CA",
            str(paths.ca),
            "-CAkey",
            str(paths.ca_key),
            "-set_serial",
            f"0x{secrets.token_hex(8)}",
            "-days",
            str(CERT_DAYS),
            "-sha256",
            "-out",
            str(out),
            "-extfile",
            str(ext_file),
            cwd=paths.root,
        )
    finally:
        ext_file.unlink(missing_ok=True)
        csr.unlink(missing_ok=True)


def _san(ips: Sequence[str], dns: Sequence[str]) -> str:
    entries = []
    for ip in dict.fromkeys(["127.0.0.1", *ips]):
        ipaddress.ip_address(ip)  # ValueError on a typo
        entries.append(f"IP:{ip}")
    entries += [f"DNS:{d}" for d in dict.fromkeys(["localhost", *dns])]
    return ",".join(entries)


def make_certs(
    root: Path,
    clients: Sequence[str] = (),
    server_ips: Sequence[str] = (),
    server_dns: Sequence[str] = (),
) -> list[Path]:
    """Create what is missing in `root`: the CA, the server certificate, the clients'
    certificates. Returns the files written."""
    paths = CertPaths(Path(root))
    _private_dir(paths.root)
    written: list[Path] = []
    if not paths.ca.exists():
        _openssl(
            "req",
            "-x509",
            "-newkey",
            "ec",
            "-pkeyopt",
            f"ec_paramgen_curve:{CURVE}",
            "-nodes",
            "-keyout",
            str(paths.ca_key),
            "-out",
            str(paths.ca),
            "-days",
            str(CA_DAYS),
            "-sha256",
            "-subj",
            "/CN=pga home CA",
            "-addext",
            "basicConstraints=critical,CA:TRUE",
            "-addext",
            "keyUsage=critical,keyCertSign,cRLSign",
            cwd=paths.root,
        )
        os.chmod(paths.ca_key, 0o600)
        written += [paths.ca, paths.ca_key]
    if not paths.server_cert.exists():
        csr = paths.root / "server.csr"
        _new_key_and_csr(paths.server_key, csr, SERVER_CN, paths.root)
        ext = (
            "basicConstraints=CA:FALSE\nkeyUsage=critical,digitalSignature\n"
            f"extendedKeyUsage=serverAuth\nsubjectAltName={_san(server_ips, server_dns)}\n"
        )
        _sign(csr, paths.server_cert, ext, paths)
        written += [paths.server_cert, paths.server_key]
    if clients:
        _private_dir(paths.root / "clients")
    for name in clients:
        cert, key = paths.client_cert(name), paths.client_key(name)
        if cert.exists():
            continue
        csr = cert.with_suffix(".csr")
        _new_key_and_csr(key, csr, name, paths.root)
        ext = "basicConstraints=CA:FALSE\nkeyUsage=critical,digitalSignature\n"
        _sign(csr, cert, ext + "extendedKeyUsage=clientAuth\n", paths)
        written += [cert, key]
    return written
