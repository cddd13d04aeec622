"""Secured links over real zenoh sessions: TLS, mutual TLS and user/password, with a throwaway CA.

What is refused must also leave nothing in the recording.
"""

from __future__ import annotations

import datetime
import ipaddress
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import pytest
from cryptography import x509
from cryptography.hazmat.primitives import hashes, serialization
from cryptography.hazmat.primitives.asymmetric import ec
from cryptography.x509.oid import NameOID

from eventlog.bus.recorder import Recorder
from eventlog.bus.security import Security, exposure_warning
from eventlog.bus.session import EventPublisher, free_endpoint, open_session
from eventlog.errors import EventlogError
from eventlog.files.reader import LogReader
from tests.log_support import START_NS, laser

WAIT_S = 3.0


@dataclass(frozen=True)
class Pki:
    """A CA and certificates it signed, as PEM files."""

    ca: Path
    server: tuple[Path, Path]
    client: tuple[Path, Path]
    stranger: tuple[Path, Path]
    """A certificate and key from another CA."""


def _key_pem(key: ec.EllipticCurvePrivateKey) -> bytes:
    return key.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8,
                             serialization.NoEncryption())


def _certificate(name: str, key: ec.EllipticCurvePrivateKey, issuer: x509.Name, issuer_key: ec.EllipticCurvePrivateKey,
                 *, ca: bool) -> x509.Certificate:
    now = datetime.datetime.now(datetime.UTC)
    builder = (x509.CertificateBuilder().subject_name(x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, name)]))
               .issuer_name(issuer).public_key(key.public_key()).serial_number(x509.random_serial_number())
               .not_valid_before(now - datetime.timedelta(minutes=5)).not_valid_after(now + datetime.timedelta(days=1))
               .add_extension(x509.BasicConstraints(ca=ca, path_length=None), critical=True))
    if not ca:
        builder = builder.add_extension(x509.SubjectAlternativeName(
            [x509.DNSName("localhost"), x509.IPAddress(ipaddress.ip_address("127.0.0.1"))]), critical=False)
    return builder.sign(issuer_key, hashes.SHA256())


def _authority(directory: Path, name: str) -> tuple[x509.Name, ec.EllipticCurvePrivateKey, Path]:
    key = ec.generate_private_key(ec.SECP256R1())
    subject = x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, name)])
    path = directory / f"{name}.pem"
    path.write_bytes(_certificate(name, key, subject, key, ca=True).public_bytes(serialization.Encoding.PEM))
    return subject, key, path


def _leaf(directory: Path, name: str, issuer: x509.Name, issuer_key: ec.EllipticCurvePrivateKey) -> tuple[Path, Path]:
    key = ec.generate_private_key(ec.SECP256R1())
    cert, key_path = directory / f"{name}.pem", directory / f"{name}-key.pem"
    cert.write_bytes(_certificate(name, key, issuer, issuer_key, ca=False).public_bytes(serialization.Encoding.PEM))
    key_path.write_bytes(_key_pem(key))
    return cert, key_path


@pytest.fixture(scope="module")
def pki(tmp_path_factory: pytest.TempPathFactory) -> Pki:
    d = tmp_path_factory.mktemp("pki")
    name, key, ca = _authority(d, "lab-ca")
    other_name, other_key, _ = _authority(d, "other-ca")
    return Pki(ca, _leaf(d, "recorder", name, key), _leaf(d, "kinect-pc", name, key),
               _leaf(d, "intruder", other_name, other_key))


@pytest.fixture
def credentials(tmp_path: Path) -> Path:
    path = tmp_path / "credentials.txt"
    path.write_text("kinect:s3cret\nleap:other\n")
    return path


def _record(tmp_path: Path, listen: str, security: Security, publish: Callable[[], int]) -> int:
    """Record on a secured listener while ``publish`` runs; the messages the file holds."""
    session = open_session([listen], security=security)
    recorder = Recorder(session, tmp_path / "log.mcap", scenario="test", seed=0)
    try:
        sent = publish()
        deadline = time.monotonic() + WAIT_S
        while recorder.taken < sent and time.monotonic() < deadline:
            time.sleep(0.01)
    finally:
        recorder.stop()
        session.close()
    with LogReader(tmp_path / "log.mcap") as reader:
        return sum(1 for m in reader.messages() if m.topic.startswith("eventlog/laser"))


def _producer(connect: str, security: Security) -> Callable[[], int]:
    """Connect with ``security``, publish ten laser samples, and return how many were sent (0 if refused)."""
    def publish() -> int:
        try:
            session = open_session([], [connect], connect_timeout_s=WAIT_S, security=security)
        except EventlogError:
            return 0
        publisher = EventPublisher(session)
        deadline = time.monotonic() + WAIT_S
        while not publisher.matching("eventlog/laser/sample") and time.monotonic() < deadline:
            time.sleep(0.01)
        for seq in range(10):
            publisher.publish("eventlog/laser/sample", laser(seq, START_NS + seq * 1_000_000))
        publisher.close()
        session.close()
        return 10
    return publish


def _tls_endpoint() -> str:
    return free_endpoint().replace("tcp/", "tls/")


def test_an_authenticated_producer_over_mutual_tls_is_recorded(pki: Pki, credentials: Path, tmp_path: Path) -> None:
    endpoint = _tls_endpoint()
    server = Security(ca=pki.ca, cert=pki.server[0], key=pki.server[1], mtls=True, credentials=credentials)
    client = Security(ca=pki.ca, cert=pki.client[0], key=pki.client[1], mtls=True, user="kinect", password="s3cret")
    assert _record(tmp_path, endpoint, server, _producer(endpoint, client)) == 10


@pytest.mark.parametrize("change", ["wrong password", "no certificate", "another CA's certificate",
                                    "plain TCP to a TLS endpoint"])
def test_a_client_that_cannot_prove_itself_is_refused_and_leaves_nothing(pki: Pki, credentials: Path,
                                                                          tmp_path: Path, change: str) -> None:
    endpoint = _tls_endpoint()
    server = Security(ca=pki.ca, cert=pki.server[0], key=pki.server[1], mtls=True, credentials=credentials)
    client = Security(ca=pki.ca, cert=pki.client[0], key=pki.client[1], mtls=True, user="kinect", password="s3cret")
    connect = endpoint
    if change == "wrong password":
        client = replace(client, password="guess")
    elif change == "no certificate":
        client = Security(ca=pki.ca, user="kinect", password="s3cret")
    elif change == "another CA's certificate":
        client = replace(client, cert=pki.stranger[0], key=pki.stranger[1])
    else:
        connect = endpoint.replace("tls/", "tcp/")
        client = Security(user="kinect", password="s3cret")
    assert _record(tmp_path, endpoint, server, _producer(connect, client)) == 0


def test_half_given_settings_are_one_line_errors(pki: Pki, tmp_path: Path) -> None:
    for security, message in [(Security(cert=pki.server[0]), "--tls-cert and --tls-key go together"),
                              (Security(user="u"), "--user and --password go together"),
                              (Security(mtls=True), "--mtls needs"),
                              (Security(ca=tmp_path / "missing.pem"), "no such file")]:
        with pytest.raises(EventlogError, match=message):
            open_session([free_endpoint()], security=security)


def test_listening_beyond_loopback_without_tls_or_authentication_is_warned_about(credentials: Path) -> None:
    assert exposure_warning(["tcp/127.0.0.1:7447", "tcp/[::1]:7447", "tcp/localhost:7447"], None) is None
    assert "without TLS on tcp/0.0.0.0:7447" in exposure_warning(["tcp/0.0.0.0:7447"], None)
    assert "without authentication" in exposure_warning(["tls/0.0.0.0:7447"], Security())
    assert exposure_warning(["tls/10.0.0.2:7447"], Security(credentials=credentials)) is None


@pytest.mark.parametrize("args, message", [
    (["--tls-cert", "{cert}"], "--tls-cert and --tls-key go together"),
    (["--user", "kinect"], "--user and --password go together"),
    (["--mtls"], "--mtls needs"),
    (["--tls-ca", "{missing}"], "no such file"),
])
def test_the_security_options_refuse_half_given_settings_in_one_line(cli, pki: Pki, tmp_path: Path,
                                                                    args: list[str], message: str) -> None:
    given = [a.format(cert=pki.server[0], missing=tmp_path / "missing.pem") for a in args]
    assert message in cli(*given, "record", "-o", tmp_path / "x.mcap", "--duration", "0").one_line_error()
    assert not (tmp_path / "x.mcap").exists()


def test_a_tls_recorder_from_the_command_line_records_an_authenticated_client(cli, pki: Pki, credentials: Path,
                                                                              tmp_path: Path) -> None:
    import threading

    endpoint = _tls_endpoint()
    client = Security(ca=pki.ca, user="kinect", password="s3cret")
    sent: list[int] = []
    producer = threading.Thread(target=lambda: (time.sleep(1.0), sent.append(_producer(endpoint, client)())))
    producer.start()
    result = cli("--tls-ca", pki.ca, "--tls-cert", pki.server[0], "--tls-key", pki.server[1],
                 "--credentials", credentials, "record", "-l", endpoint, "-o", tmp_path / "log.mcap",
                 "--duration", "4")
    producer.join()
    assert result.ok() and sent == [10]
    with LogReader(tmp_path / "log.mcap") as reader:
        assert sum(1 for m in reader.messages() if m.topic == "eventlog/laser/sample") == 10


def test_clients_on_other_hosts_reach_each_other_and_the_recorder_through_a_router(tmp_path: Path) -> None:
    """The deployment of docs/deploy.md on loopback: the recorder is the router, sensors and a consumer are
    clients that know only the router; what one client publishes reaches both the file and the other client."""
    router = free_endpoint()
    session = open_session([router], mode="router")
    recorder = Recorder(session, tmp_path / "log.mcap", scenario="test", seed=0)
    kinect_pc = open_session([], [router], mode="client", connect_timeout_s=WAIT_S)
    robot_pc = open_session([], [router], mode="client", connect_timeout_s=WAIT_S)
    received: list[bytes] = []
    subscriber = robot_pc.declare_subscriber("eventlog/laser/sample", lambda s: received.append(s.payload.to_bytes()))
    publisher = EventPublisher(kinect_pc)
    deadline = time.monotonic() + WAIT_S
    while not publisher.matching("eventlog/laser/sample") and time.monotonic() < deadline:
        time.sleep(0.01)
    time.sleep(0.2)  # the second subscriber's declaration travels through the router too
    for seq in range(10):
        publisher.publish("eventlog/laser/sample", laser(seq, START_NS + seq * 1_000_000))
    deadline = time.monotonic() + WAIT_S
    while (recorder.taken < 10 or len(received) < 10) and time.monotonic() < deadline:
        time.sleep(0.01)
    publisher.close()
    subscriber.undeclare()
    for s in (kinect_pc, robot_pc):
        s.close()
    recorder.stop()
    session.close()
    assert len(received) == 10
    with LogReader(tmp_path / "log.mcap") as reader:
        assert sum(1 for m in reader.messages() if m.topic == "eventlog/laser/sample") == 10


@pytest.mark.parametrize("name", ["router.json5", "client.json5"])
def test_the_deployment_config_files_are_what_zenoh_reads(name: str) -> None:
    import zenoh

    config = zenoh.Config.from_file(str(Path(__file__).resolve().parents[1] / "docs" / "deploy" / name))
    assert config.get_json("mode") == ('"router"' if name.startswith("router") else '"client"')
    assert config.get_json("transport/link/tls/enable_mtls") == "true"
