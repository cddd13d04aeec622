"""Every bad input to a reading verb ends with exit 2 and one ``eventlog: ...`` line, never a traceback.

(A bad payload or unknown schema on the bus is not an error of ``record``: it is kept on
``eventlog/_invalid`` and counted; see test_recorder.py and test_cli_record.py.)
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

from eventlog.bench.record import recorder_command
from eventlog.bus.session import free_endpoint
from eventlog.files.writer import LogWriter
from schemas import LaserSample, topics
from tests.log_support import laser, stream, write_log

LFS_POINTER = ("version https://git-lfs.github.com/spec/v1\n"
               "oid sha256:4d7a214614ab2935c943f9e0ff69d22eadbb8f32b1258daaa5e2ca24d17e2393\nsize 1234\n")
"""What git leaves in place of a file stored with Git LFS when ``git lfs pull`` has not run."""


def _verbs(tmp_path: Path, good: Path) -> dict[str, tuple[str, list[str | Path]]]:
    """The command and the arguments after the input file of each verb that reads one."""
    return {"info": ("info", []), "info --json": ("info", ["--json"]),
            "recover": ("recover", ["-o", tmp_path / "out.mcap"]),
            "play": ("play", ["--rate", "0", "--listen", free_endpoint()]),
            "replay": ("replay", ["-o", tmp_path / "results.mcap"]), "diff": ("diff", [good]),
            "view": ("view", ["-o", tmp_path / "out.rrd"]), "export": ("export", ["-o", tmp_path / "tables"])}


def _run(cli, tmp_path: Path, good: Path, verb: str, file: Path):
    command, rest = _verbs(tmp_path, good)[verb]
    return cli(command, file, *rest)


@pytest.fixture
def inputs(tmp_path: Path) -> dict[str, Path]:
    good = write_log(tmp_path / "good.mcap", stream(300, 10_000_000))
    data = good.read_bytes()
    (tmp_path / "cut.mcap").write_bytes(data[:len(data) // 3])
    (tmp_path / "notes.mcap").write_text("these are my notes, not a log\n")
    (tmp_path / "lfs.mcap").write_text(LFS_POINTER)
    os.mkfifo(tmp_path / "pipe.mcap")
    with LogWriter(tmp_path / "bad-payload.mcap") as writer:
        writer.write(topics.LASER_SAMPLE, laser(0, 5))
        writer.write_bytes(writer.channel(topics.LASER_SAMPLE, LaserSample.__schema__),
                           b'{"header":{"seq":1,"stamp_ns":6},"pan_rad":"left"}', 6, 6, 1)
    return {"good": good, "missing": tmp_path / "missing.mcap", "cut": tmp_path / "cut.mcap",
            "not mcap": tmp_path / "notes.mcap", "lfs": tmp_path / "lfs.mcap", "fifo": tmp_path / "pipe.mcap",
            "bad payload": tmp_path / "bad-payload.mcap"}


@pytest.mark.timeout(60)  # a FIFO opened for reading blocks until a writer comes: it must be refused first
@pytest.mark.parametrize("kind, reason", [
    ("missing", "no such file"), ("not mcap", "not an MCAP file"), ("lfs", "not an MCAP file but a Git LFS pointer"),
    ("fifo", "is a FIFO (named pipe), not an MCAP file (eventlog reads regular files only)")])
@pytest.mark.parametrize("verb", ["info", "info --json", "recover", "play", "replay", "diff", "view", "export"])
def test_a_file_that_is_not_a_log_is_refused_by_every_reading_verb(cli, inputs, tmp_path, verb, kind, reason) -> None:
    result = _run(cli, tmp_path, inputs["good"], verb, inputs[kind])
    assert result.one_line_error() == f"eventlog: {inputs[kind]}: {reason}" + (
        " (fetch it with `git lfs pull`)" if kind == "lfs" else "")


@pytest.mark.parametrize("verb", ["play", "replay", "diff", "export"])
def test_a_truncated_file_is_refused_by_the_verbs_that_need_it_whole(cli, inputs, tmp_path, verb) -> None:
    error = _run(cli, tmp_path, inputs["good"], verb, inputs["cut"]).one_line_error()
    assert error == (f"eventlog: {inputs['cut']}: the file is cut short (its writer did not finish it); "
                     "`eventlog recover` keeps what is whole")


def test_info_describes_a_truncated_file_and_says_how_to_recover_it(cli, inputs) -> None:
    result = cli("info", inputs["cut"]).ok()
    assert "damaged: the file is cut short (its writer did not finish it); `eventlog " \
                                "recover` rewrites it" in result.flat and "(no index)" in result.flat


def test_a_payload_that_does_not_match_its_schema_stops_replay_in_one_line(cli, inputs, tmp_path) -> None:
    error = cli("replay", inputs["bad payload"], "-o", tmp_path / "results.mcap").one_line_error()
    assert error.startswith(f"eventlog: {inputs['bad payload']}: message 1 on eventlog/laser/sample does not match "
                            "schema eventlog.LaserSample: Expected `float`, got `str`")
    assert not (tmp_path / "results.mcap").exists()


@pytest.mark.parametrize("verb", ["recover", "replay", "view"])
def test_an_existing_output_is_refused_without_force(cli, inputs, tmp_path, verb) -> None:
    _, rest = _verbs(tmp_path, inputs["good"])[verb]
    output = rest[rest.index("-o") + 1]
    output.write_bytes(b"keep me")
    assert _run(cli, tmp_path, inputs["good"], verb, inputs["good"]).one_line_error() == (
        f"eventlog: {output}: already exists (use --force to overwrite)")
    assert output.read_bytes() == b"keep me"


def test_the_installed_command_fails_in_one_line_too(inputs) -> None:
    result = subprocess.run(recorder_command("info", inputs["lfs"]), capture_output=True, text=True, timeout=60)
    assert result.returncode == 2 and result.stdout == ""
    assert result.stderr == (f"eventlog: {inputs['lfs']}: not an MCAP file but a Git LFS pointer "
                             "(fetch it with `git lfs pull`)\n")


def _aliases(good: Path, folder: Path, name: str = "out.mcap") -> dict[str, Path]:
    """The input itself, and ``folder/name`` as a symlink to it and as a hard link (the same inode)."""
    (folder / f"link-{name}").symlink_to(good)
    os.link(good, folder / f"hard-{name}")
    return {"same path": good, "symlink": folder / f"link-{name}", "hard link": folder / f"hard-{name}"}


def _refused_and_kept(result, output: Path, good: Path, before: bytes) -> None:
    error = result.one_line_error()
    assert error.startswith(f"eventlog: {output}: is also an input") and error.endswith("; give another output")
    assert good.read_bytes() == before and os.path.samefile(output, good)


@pytest.mark.parametrize("alias", ["same path", "symlink", "hard link"])
@pytest.mark.parametrize("verb", ["recover", "replay", "view", "diff --report", "train finddd"])
def test_no_verb_writes_over_one_of_its_inputs(cli, inputs, tmp_path, verb, alias) -> None:
    good = inputs["good"]
    before = good.read_bytes()
    output = _aliases(good, tmp_path)[alias]
    command = {"recover": ["recover", good], "replay": ["replay", good], "view": ["view", good],
               "diff --report": ["diff", good, good, "--report", "junit"], "train finddd": ["train", "finddd", good]}
    _refused_and_kept(cli(*command[verb], "-o", output, "--force"), output, good, before)


@pytest.mark.parametrize("alias", ["symlink", "hard link"])
def test_export_writes_no_table_over_its_input(cli, inputs, tmp_path, alias) -> None:
    good = inputs["good"]
    before = good.read_bytes()
    folder = tmp_path / "tables"
    folder.mkdir()
    table = _aliases(good, folder, "eventlog.laser.sample.parquet")[alias]
    table.rename(folder / "eventlog.laser.sample.parquet")
    output = folder / "eventlog.laser.sample.parquet"
    _refused_and_kept(cli("export", good, "-o", folder, "--force"), output, good, before)


URL_SPELLINGS = {"input as URL": (True, False), "output as URL": (False, True), "both as URLs": (True, True)}


@pytest.mark.parametrize("spelling", URL_SPELLINGS)
@pytest.mark.parametrize("verb", ["recover", "replay", "diff --report", "filter"])
def test_a_file_url_is_the_file_it_names_when_an_output_is_checked_against_the_inputs(cli, inputs, verb,
                                                                                       spelling) -> None:
    good = inputs["good"]
    before = good.read_bytes()
    source, output = (good.as_uri() if url else good for url in URL_SPELLINGS[spelling])
    command = {"recover": ["recover", source], "replay": ["replay", source], "filter": ["filter", source],
               "diff --report": ["diff", source, good, "--report", "junit"]}
    error = cli(*command[verb], "-o", output, "--force").one_line_error()
    assert "is also an input" in error and error.endswith("; give another output")
    assert good.read_bytes() == before


@pytest.mark.timeout(60)  # the copy of a URL used to open the FIFO, and block
@pytest.mark.parametrize("verb", ["info", "info --json", "recover", "play", "replay", "diff", "view", "export"])
def test_a_fifo_named_by_a_file_url_is_refused_at_once(cli, inputs, tmp_path, verb) -> None:
    result = _run(cli, tmp_path, inputs["good"], verb, inputs["fifo"].as_uri())
    assert result.one_line_error() == (f"eventlog: {inputs['fifo']}: is a FIFO (named pipe), not an MCAP file "
                                       "(eventlog reads regular files only)")


@pytest.mark.parametrize("verb", ["filter", "convert", "merge"])
def test_the_local_file_verbs_read_and_write_file_urls(cli, inputs, tmp_path, verb) -> None:
    output = tmp_path / "copy.mcap"
    cli(verb, inputs["good"].as_uri(), "-o", output.as_uri()).ok()
    assert cli("info", output).ok().flat.count("eventlog/laser/sample") == 1


def test_the_local_file_verbs_refuse_a_remote_url_in_one_line(cli, inputs, tmp_path) -> None:
    assert cli("convert", "memory://log.mcap", "-o", tmp_path / "copy.mcap").one_line_error() == (
        "eventlog: memory://log.mcap: this verb takes local files only (info, replay, diff and export read URLs)")


@pytest.mark.parametrize("verb", ["filter", "recover", "replay", "view", "diff --report junit", "export",
                                  "train finddd"])
def test_an_output_where_no_file_can_be_made_is_one_line(cli, inputs, tmp_path, verb) -> None:
    """Under a regular file, or in /proc (where root passes os.access): exit 2 and one line, no internal error."""
    command, *options = verb.split()
    before = [options.pop(0)] if command == "train" else []
    after = [inputs["good"], *options] if command == "diff" else options
    for output, reason in ((inputs["not mcap"] / "x.out", "not a directory"),
                           (Path("/proc/eventlog-test.out"), "")):
        error = cli(command, *before, inputs["good"], *after, "-o", output).one_line_error()
        assert error.startswith("eventlog: ") and "internal error" not in error and reason in error.lower(), error


@pytest.mark.parametrize("verb", ["replay", "export"])
def test_the_installed_command_refuses_an_output_in_its_own_memory(inputs, tmp_path, verb) -> None:
    """memory:// ends with the process: the ``eventlog`` program refuses to write there (``main`` in a longer-lived
    process, as these tests call it, keeps such outputs: test_storage.py)."""
    result = subprocess.run(recorder_command(verb, inputs["good"], "-o", "memory://out/x.mcap"),
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 2 and result.stderr.startswith("eventlog: memory://out/x.mcap: memory:// lives in "
                                                               "this process only"), result.stderr


def test_an_archive_url_without_an_archive_and_a_bad_consumer_setting_are_one_line(cli, inputs, tmp_path) -> None:
    assert "cannot open" in cli("info", "zip://x").one_line_error()
    for setting, message in (("laser.grasp.spike_half_window=-1", "Expected `int` >= 1"),
                             ("laser.grasp.ransac_iterations=1000000000", "Expected `int` <= 10000"),
                             ("laser.planner.bearing_step_deg=1e-9", "Expected `float` >= 0.1")):
        error = cli("replay", inputs["good"], "-o", tmp_path / "r.mcap", "--set", setting).one_line_error()
        assert message in error, error


def test_a_split_recording_refuses_an_earlier_ones_files_and_an_unreachable_peer(cli, tmp_path) -> None:
    (tmp_path / "z_1.mcap").write_text("precious")
    error = cli("record", "-o", tmp_path / "z.mcap", "--max-duration", "1", "--duration", "1",
                "-l", free_endpoint()).one_line_error()
    assert error == (f"eventlog: {tmp_path / 'z_1.mcap'}: already exists, a file an earlier split recording made "
                     "(use --force to overwrite, or another output)")
    assert (tmp_path / "z_1.mcap").read_text() == "precious"
    dead = free_endpoint()
    error = cli("record", "-o", tmp_path / "y.mcap", "--duration", "1", "-e", dead).one_line_error()
    assert error == f"eventlog: nothing answers on {dead} (waited 3 s)"


def test_experiment_seeds_past_the_range_and_a_bench_soak_of_nan_are_refused_before_any_work(cli, tmp_path) -> None:
    error = cli("experiment", "teach", "--trials", "1", "--seed", str(2**63 - 1), "--seeds", "2", "-o",
                tmp_path / "exp").one_line_error()
    assert error == f"eventlog: --seed {2**63 - 1} with --seeds 2: the seeds run must lie from 0 to 2^63-1"
    assert not (tmp_path / "exp").exists()
    assert cli("bench", "all", "--soak-minutes", "nan").one_line_error() == \
        "eventlog: --soak-minutes must be a finite number, not nan"


@pytest.mark.parametrize("verb", ["view", "train finddd", "merge"])
def test_a_file_given_twice_is_refused_where_it_would_count_twice(cli, inputs, tmp_path, verb) -> None:
    command, *sub = verb.split()
    error = cli(command, *sub, inputs["good"], inputs["good"], "-o", tmp_path / "out").one_line_error()
    assert error.startswith(f"eventlog: {inputs['good']}: given twice; "), error
