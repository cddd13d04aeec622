"""Every option validated (issue 17): each bad value is one ``eventlog: ...`` line and exit 2, before any
bus is opened or any work is done; usage errors are one line too, not a box."""

from __future__ import annotations

from pathlib import Path

import pytest

from eventlog.bus.endpoints import check_endpoint, resolve_ip, url_host
from eventlog.errors import EventlogError
from tests.log_support import stream, write_log

REC, OUT, NOT_A_MODEL = "<recording>", "<output>", "<not a model>"
CASES = [
    (["record", "-o", OUT, "--duration", "inf"], "--duration must be"),
    (["record", "-o", OUT, "--duration", "1e300"], "--duration must be at most"),
    (["record", "-o", OUT, "--duration", "-1"], "--duration must be > 0"),
    (["record", "-o", OUT, "--duration", "nan"], "--duration must be a finite number"),
    (["record", "-o", OUT, "--duration", "0"], "--duration must be > 0"),
    (["run", "--duration", "nan"], "--duration must be a finite number"),
    (["play", REC, "--rate", "nan"], "--rate must be a finite number"),
    (["play", REC, "--rate", "inf"], "--rate must be a finite number"),
    (["play", REC, "--rate", "1e-300"], "--rate must be >= 0.001"),
    (["play", REC, "--start", "nan"], "--start must be a finite number"),
    (["play", REC, "--start", "inf"], "--start must be a finite number"),
    (["play", REC, "--start", "1e300"], "is past the end of"),
    (["play", REC, "--topics", "nosuch"], "has none of the topics nosuch"),
    (["record", "-o", OUT, "--scenario", "teach", "--trials", str(10**12)], "--trials must be at most 10000"),
    (["record", "-o", OUT, "--scenario", "laser", "--users", str(10**8)], "--users must be at most 10000"),
    (["record", "-o", OUT, "--scenario", "laser", "--objects", "AZ"], "--objects must be distinct letters of"),
    (["record", "-o", OUT, "--scenario", "laser", "--objects", ""], "--objects must be distinct letters of"),
    (["record", "-o", OUT, "--scenario", "teach", "--objects", "A"], "the teach scenario does not take --objects"),
    (["experiment", "laser", "--objects", "GG", "-o", OUT], "--objects must be distinct letters of"),
    (["bench", "soak", "--minutes", "nan"], "--minutes must be a finite number"),
    (["bench", "soak", "--minutes", "0"], "--minutes must be > 0"),
    (["bench", "replay", "--runs", str(10**12)], "--runs must be at most 100"),
    (["bench", "record", "--runs", "0"], "--runs must be >= 1"),
    (["bench", "record", "--small", str(10**12)], "--small must be at most 1e+07"),
    (["experiment", "teach", "--trials", str(10**12), "-o", OUT], "--trials must be at most 10000"),
    (["record", "-o", OUT, "--listen", "bogus"], "eventlog: --listen 'bogus': an endpoint is <protocol>/<address>"),
    (["record", "-o", OUT, "-l", "tcp/256.0.0.1:7447"], "--listen tcp/256.0.0.1:7447: '256.0.0.1' is not an IPv4"),
    (["record", "-o", OUT, "-l", "tcp/0.0.0.0:99999"], "the port '99999' is not a number in 0..65535"),
    (["record", "-o", OUT, "-l", "tcp/bad_host:7447"], "'bad_host' is not a host name nor an IP address"),
    (["record", "-o", OUT, "-l", "foo/1.2.3.4:5"], "unknown protocol 'foo'"),
    (["record", "-o", OUT, "-l", "tcp/192.0.2.1:7447"], "192.0.2.1 is not an address of this machine"),
    (["record", "-o", OUT, "-l", "tcp/nosuchhost.invalid:7447"], "cannot resolve the host 'nosuchhost.invalid'"),
    (["play", REC, "-e", "tcp/127.0.0.1:0"], "--connect tcp/127.0.0.1:0: the port '0' is not a number in 1..65535"),
    (["play", REC, "-e", "tcp/[zz]:7447"], "'zz' is not an IPv6 address"),
    (["record", "-o", OUT, "bad//key"], "invalid key expression 'bad//key'"),
    (["record", "-o", OUT, ""], "invalid key expression ''"),
    (["replay", REC, "-o", OUT, "--consumers", "teach.lapel", "--set", f"teach.lapel.model={NOT_A_MODEL}"],
     "consumer teach.lapel: model file"),
    (["replay", REC, "-o", OUT, "--consumers", ""], "--consumers '' has an empty consumer name"),
    (["run", "--consumers", ""], "--consumers '' has an empty consumer name"),
    (["run", "--consumers", "laser.drag,"], "has an empty consumer name"),
    (["replay", REC, "-o", OUT, "-j", "100000"], "--jobs must be at most 64 (a resource limit"),
    (["replay", REC, "-o", OUT, "--jobs", "0"], "--jobs must be >= 1"),
    (["replay", REC, "-o", ""], "the output is empty: give a results file"),
    (["replay", REC, "-o", OUT, "--consumers", "laser.grasp"],
     "consumer laser.grasp reads eventlog/laser/drag, which the recording does not have and laser.drag writes: add it"),
    (["--user", "", "--password", "x", "record", "-o", OUT, "-d", "1"], "--user is empty"),
    (["sweep", REC, "--grid", "laser.drag.x=1,2", "-o", OUT, "-j", "1000"], "--jobs must be at most 64"),
    (["train"], "eventlog: train: missing command (one of: finddd); see eventlog train --help"),
    (["bench"], "bench: missing command (one of: record, replay,"),
    (["experiment"], "experiment: missing command (one of: teach, laser)"),
    (["golden"], "golden: missing command (one of: check, update)"),
    (["train", "finddd", REC, "-o", OUT, "--front-mm", "inf"], "--front-mm must be a finite number"),
    (["train", "finddd", REC, "-o", OUT, "--front-mm", "-1e9"], "--front-mm must be >= -1000 mm"),
    (["train", "finddd", REC, "-o", OUT, "--raise-mm", "nan"], "--raise-mm must be a finite number"),
    (["train", "finddd", REC, "-o", OUT, "--raise-mm", "-1"], "--raise-mm must be >= 0 mm"),
    (["train", "finddd", REC, "-o", OUT, "--pixels", "1"], "--pixels must be >= 2"),
    (["train", "finddd", REC, "-o", OUT, "--pixels", str(10**12)], "--pixels must be at most 1e+06 (a memory"),
    (["train", "finddd", REC, "-o", OUT, "--seed", "-1"], "--seed must be >= 0"),
    (["train", "finddd", REC, "-o", OUT, "--seed", str(2**64)], "--seed must be at most"),
    (["train", "finddd", REC, "-o", REC, "--force"], "is also an input; give another output"),
    (["info"], "Missing argument"),
    (["info", "--bogus", REC], "No such option: --bogus"),
    (["record", "--duration", "abc"], "Invalid value for '--duration'"),
]


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    root = tmp_path_factory.mktemp("options")
    not_a_model = root / "passwd"
    not_a_model.write_text("root:x:0:0:root:/root:/bin/bash\n")
    return {REC: str(write_log(root / "log.mcap", stream(30, 10_000_000))), OUT: str(root / "out.mcap"),
            NOT_A_MODEL: str(not_a_model)}


@pytest.mark.parametrize(("args", "message"), CASES, ids=[" ".join(a) or "''" for a, _ in CASES])
def test_a_bad_option_is_one_line_and_exit_2(cli, files: dict[str, str], args: list[str], message: str) -> None:
    args = [a.replace(key, value) if key in a else a for a in args for key, value in [_key(a, files)]]
    error = cli(*args).one_line_error()
    assert message in error
    assert not Path(files[OUT]).exists()


def _key(arg: str, files: dict[str, str]) -> tuple[str, str]:
    return next(((k, v) for k, v in files.items() if k in arg), ("\0", ""))


@pytest.mark.parametrize("args, message", [
    (["play", "{log}", "--delay", "1e300"], "--delay must be at most"),
    (["play", "{log}", "--playback-duration", "1e300"], "--playback-duration must be at most"),
    (["play", "{log}", "--clock", "1e-300"], "--clock must be >= 0.001"),
    (["play", "{log}", "--clock", "1e300"], "--clock must be at most"),
    (["filter", "{log}", "-o", "{out}", "--start", "1e300"], "--start must be at most"),
    (["filter", "{log}", "-o", "{out}", "--end", "inf"], "--end must be a finite number"),
    (["diff", "{log}", "{log}", "--rtol", "inf"], "--rtol must be a finite number"),
    (["diff", "{log}", "{log}", "--atol", "nan"], "--atol must be a finite number"),
])
def test_huge_and_infinite_play_filter_and_diff_options_are_one_line_errors(cli, tmp_path: Path, args: list[str],
                                                                            message: str) -> None:
    log = write_log(tmp_path / "log.mcap", stream(20, 10_000_000))
    given = [a.format(log=log, out=tmp_path / "out.mcap") for a in args]
    assert message in cli(*given).one_line_error()


def test_bare_eventlog_prints_its_help_and_exits_0(cli) -> None:
    result = cli()
    assert result.code == 0, result.stderr
    assert "Usage: eventlog" in result.stdout and "replay" in result.stdout


@pytest.mark.parametrize("endpoint", ["tcp/127.0.0.1:7447", "tcp/localhost:0", "tcp/[::1]:7447", "udp/0.0.0.0:7447",
                                      "tls/robot-3.lab.example:7447", "tcp/127.0.0.1:7447#iface=lo",
                                      "quic/10.0.0.2:7447?prio=1", "unixsock-stream//tmp/zenoh.sock"])
def test_a_well_formed_endpoint_is_accepted(endpoint: str) -> None:
    check_endpoint("--listen", endpoint)


def test_hosts_in_urls_and_binds() -> None:
    assert [url_host(h) for h in ("::1", "[::1]", "127.0.0.1", "localhost")] == ["[::1]", "[::1]", "127.0.0.1",
                                                                                 "localhost"]
    assert resolve_ip("--serve-host", "localhost") in ("127.0.0.1", "::1")
    assert resolve_ip("--serve-host", "[::1]") == "::1"
    with pytest.raises(EventlogError, match="--serve-host no-such-host.invalid: not an address of a host"):
        resolve_ip("--serve-host", "no-such-host.invalid")
