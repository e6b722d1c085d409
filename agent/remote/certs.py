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
import re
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
    if path.exists() and not path.is_dir():
        raise SetupError(f"{path} is a file, not a folder: give a folder for the certificates")
    try:
        path.mkdir(parents=True, exist_ok=True, mode=0o700)
        os.chmod(path, 0o700)
    except OSError as exc:  # a file where a parent folder should be, no permission
        raise SetupError(f"cannot make the folder {path}: {exc.strerror or exc}") from None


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


# A host name as a certificate's subjectAltName holds it: dot-separated labels of letters,
# digits and '-' (a leading '*.' for a wildcard), so no ',' or ':' that would add entries.
_LABEL = r"[A-Za-z0-9]([A-Za-z0-9-]{0,61}[A-Za-z0-9])?"
_DNS = re.compile(rf"^(\*\.)?{_LABEL}(\.{_LABEL})*$")


def check_request(
    root: Path,
    clients: Sequence[str] = (),
    server_ips: Sequence[str] = (),
    server_dns: Sequence[str] = (),
) -> None:
    """SetupError for a request `make_certs` cannot carry out — a file where the folder
    should be, an address that is not one, a bad device name — before anything is written."""
    root = Path(root)
    if root.exists() and not root.is_dir():
        raise SetupError(f"{root} is a file, not a folder: give a folder for the certificates")
    there = next(p for p in root.absolute().parents if p.exists())  # the folders to make go here
    if not there.is_dir():
        raise SetupError(f"cannot make the folder {root}: {there} is a file")
    for ip in server_ips:
        try:
            ipaddress.ip_address(ip)
        except ValueError:
            raise SetupError(
                f"--server-ip {ip!r} is not an IP address (e.g. 192.168.1.20); give a host "
                "name with --server-dns"
            ) from None
    for name in server_dns:
        if not _DNS.match(name) or len(name) > 253:
            raise SetupError(f"--server-dns {name!r} is not a host name (e.g. robot.local)")
    for name in clients:
        try:
            check_user(name)
        except ValueError as exc:
            raise SetupError(f"--client: {exc}") from None


def kept_files(
    root: Path,
    clients: Sequence[str] = (),
    server_ips: Sequence[str] = (),
    server_dns: Sequence[str] = (),
) -> list[str]:
    """What `make_certs` would keep as it is in `root`, one line each, saying how to make it
    again where the request asks for something the kept file may lack."""
    paths = CertPaths(Path(root))
    out = []
    if paths.ca.exists():
        out.append(f"kept {paths.ca} and {paths.ca_key} (the home CA; the devices trust it)")
    if paths.server_cert.exists():
        line = f"kept {paths.server_cert} and {paths.server_key}"
        if server_ips or server_dns:
            line += (
                " — it keeps the addresses it was made with, which may not be those given now; "
                f"to make it with them, delete {paths.server_cert.name} and "
                f"{paths.server_key.name} and run this again (the CA and devices stay)"
            )
        out.append(line)
    out += [f"kept {paths.client_cert(n)}" for n in clients if paths.client_cert(n).exists()]
    return out


def _san(ips: Sequence[str], dns: Sequence[str]) -> str:
    entries = [f"IP:{ip}" for ip in dict.fromkeys(["127.0.0.1", *ips])]
    entries += [f"DNS:{d}" for d in dict.fromkeys(["localhost", *dns])]
    return ",".join(entries)


def make_certs(
    root: Path,
    clients: Sequence[str] = (),
    server_ips: Sequence[str] = (),
    server_dns: Sequence[str] = (),
) -> list[Path]:
    """Create what is missing in `root`: the CA, the server certificate, the clients'
    certificates. Returns the files written; nothing is written for a bad request
    (`check_request`)."""
    check_request(root, clients, server_ips, server_dns)
    paths = CertPaths(Path(root).absolute())  # openssl runs in it: a relative path would not do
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
