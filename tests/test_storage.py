"""Logs and results at fsspec URLs (issue 15, item 4): memory:// and file:// round trips, replay from and to
URLs, export of a URL, and ranged reads (a buffered fsspec file like s3fs's) fetching only what a window needs."""

from __future__ import annotations

import json
import random
from pathlib import Path

import fsspec
import pytest
from fsspec.implementations.memory import MemoryFileSystem
from fsspec.spec import AbstractBufferedFile

import eventlog
from schemas import Header, RawImage, topics
from tests.log_support import stream

REPO = Path(__file__).resolve().parents[1]


class _RangedFile(AbstractBufferedFile):
    """A read-only file whose bytes come in ranges, as from an object store, counted as they are fetched."""

    def _fetch_range(self, start: int, end: int) -> bytes:
        type(self.fs).fetched += end - start
        return self.fs.store[self.path].getvalue()[start:end]


class RangedFS(MemoryFileSystem):
    """The in-memory store, read through fsspec's buffered, block-caching file (the object stores' path)."""

    protocol = "ranged"
    store: dict = {}
    pseudo_dirs = [""]
    fetched = 0

    @classmethod
    def _strip_protocol(cls, path: str) -> str:
        return MemoryFileSystem._strip_protocol("memory://" + str(path).removeprefix("ranged://"))

    def _open(self, path: str, mode: str = "rb", block_size: int | None = None, **kwargs: object):
        if mode != "rb":
            return super()._open(path, mode, **kwargs)
        path = self._strip_protocol(path)
        return _RangedFile(self, path, mode, block_size=block_size or 1 << 20, size=self.size(path),
                           cache_type=kwargs.get("cache_type", "readahead"))


fsspec.register_implementation("ranged", RangedFS, clobber=True)


@pytest.fixture
def memory() -> str:
    """A fresh memory:// folder."""
    folder = f"memory://t{random.getrandbits(48):x}"
    yield folder
    fsspec.filesystem("memory").rm(folder.removeprefix("memory:/"), recursive=True)


def _write(url: str, events) -> None:
    with eventlog.Writer(url) as writer:
        for topic, event in events:
            writer.write(topic, event)


def test_memory_and_file_urls_round_trip(memory: str, tmp_path: Path) -> None:
    events = stream(200, 10_000_000)
    _write(f"{memory}/a.mcap", events)
    _write(f"file://{tmp_path}/a.mcap", events)
    assert (tmp_path / "a.mcap").read_bytes() == fsspec.open(f"{memory}/a.mcap", "rb").open().read()
    with eventlog.open(f"{memory}/a.mcap", topics=[topics.LASER_SAMPLE], start=0.5, end=1.0) as log:
        assert [e.header.seq for _, e in log.events()] == list(range(50, 100))
        assert log.path == f"{memory}/a.mcap"


def test_a_time_window_fetches_only_its_chunks(capsys: pytest.CaptureFixture[str]) -> None:
    """60 s of 16 KiB images at 10 Hz (one chunk per second): a 1 s window reads the summary and its chunk."""
    rng = random.Random(4)
    images = [(topics.KINECT_DEPTH, RawImage(header=Header(seq=i, stamp_ns=i * 100_000_000), width=64, height=128,
                                             encoding="16UC1", step=128, data=rng.randbytes(128 * 128)))
              for i in range(600)]
    _write("ranged://bucket/images.mcap", images)
    size = RangedFS().size("/bucket/images.mcap")
    RangedFS.fetched = 0
    with eventlog.open("ranged://bucket/images.mcap", start=30, end=31) as log:
        assert [e.header.seq for _, e in log.events()] == list(range(300, 310))
    window = RangedFS.fetched
    RangedFS.fetched = 0
    with eventlog.open("ranged://bucket/images.mcap") as log:
        assert sum(1 for _ in log.events()) == 600
    whole = RangedFS.fetched
    with capsys.disabled():
        print(f"\nfile {size} B: a 1 s window fetched {window} B ({window / size:.1%}), all of it {whole} B")
    assert whole >= size and window < size / 8


def test_replay_reads_and_writes_urls(memory: str, tmp_path: Path, cli) -> None:
    recording = REPO / "recordings" / "laser.mcap"
    fsspec.filesystem("memory").put_file(str(recording), f"{memory.removeprefix('memory:/')}/laser.mcap")
    result = eventlog.replay(f"{memory}/laser.mcap", f"{memory}/laser.results.mcap", consumers="laser.drag")
    assert result.output == f"{memory}/laser.results.mcap" and result.events_out > 0
    eventlog.replay(recording, tmp_path / "local.mcap", consumers="laser.drag")
    assert fsspec.open(f"{memory}/laser.results.mcap", "rb").open().read() == (tmp_path / "local.mcap").read_bytes()
    with pytest.raises(eventlog.EventlogError, match="already exists"):
        eventlog.replay(f"{memory}/laser.mcap", f"{memory}/laser.results.mcap", consumers="laser.drag")
    cli("export", f"{memory}/laser.results.mcap", "-o", tmp_path / "tables").ok()
    assert (tmp_path / "tables" / "eventlog.laser.drag.parquet").is_file()


@pytest.mark.parametrize(("url", "message"), [
    ("memory://nowhere/none.mcap", "memory://nowhere/none.mcap: no such file"),
    ("nope://x/y.mcap", "nope://x/y.mcap: cannot open: Protocol not known: nope"),
])
def test_bad_urls_are_one_line_errors(cli, url: str, message: str) -> None:
    with pytest.raises(eventlog.EventlogError, match=message):
        eventlog.open(url)
    assert cli("export", url, "-o", "unused").one_line_error() == f"eventlog: {message}"


def test_info_and_diff_read_urls(memory: str, cli) -> None:
    _write(f"{memory}/a.mcap", stream(30, 10_000_000))
    _write(f"{memory}/b.mcap", stream(31, 10_000_000))
    info = json.loads(cli("info", f"{memory}/a.mcap", "--json").ok().stdout)
    assert info["messages"] == 33 and info["size_bytes"] == fsspec.filesystem("memory").size(
        f"{memory.removeprefix('memory:/')}/a.mcap")
    assert cli("diff", f"{memory}/a.mcap", f"{memory}/a.mcap").code == 0
    assert cli("diff", f"{memory}/a.mcap", f"{memory}/b.mcap").code == 1


def test_export_writes_tables_to_a_url(memory: str, cli) -> None:
    import pyarrow.parquet as pq

    _write(f"{memory}/a.mcap", stream(30, 10_000_000))
    out = cli("export", f"{memory}/a.mcap", "-o", f"{memory}/tables").ok().stdout
    assert f"-> {memory}/tables/eventlog.laser.sample.parquet" in " ".join(out.split())
    with fsspec.open(f"{memory}/tables/eventlog.laser.sample.parquet", "rb") as f:
        assert pq.read_table(f).num_rows == 30
    assert "already exists" in cli("export", f"{memory}/a.mcap", "-o", f"{memory}/tables").one_line_error()
    cli("export", f"{memory}/a.mcap", "-o", f"{memory}/tables", "--force").ok()


def test_the_replay_verb_reads_and_writes_fsspec_urls(cli, tmp_path: Path) -> None:
    laser = REPO / "recordings" / "laser.mcap"
    cli("replay", laser, "-o", tmp_path / "local.mcap").ok()
    memory = fsspec.filesystem("memory")
    memory.pipe("/recordings/laser.mcap", laser.read_bytes())
    result = cli("replay", "memory://recordings/laser.mcap", "-o", "memory://results/laser.results.mcap").ok()
    assert "memory://recordings/laser.mcap" in result.flat
    assert memory.cat("/results/laser.results.mcap") == (tmp_path / "local.mcap").read_bytes()
    # several inputs into a URL folder, one results file each (file:// reaches worker processes too)
    (tmp_path / "copy").mkdir()
    (tmp_path / "copy" / "again.mcap").write_bytes(laser.read_bytes())
    cli("replay", laser, f"file://{tmp_path}/copy/again.mcap", "-o", f"file://{tmp_path}/out/", "-j", "2").ok()
    assert (tmp_path / "out" / "laser.results.mcap").read_bytes() == (tmp_path / "local.mcap").read_bytes()
    with eventlog.open(tmp_path / "out" / "again.results.mcap") as again, eventlog.open(tmp_path / "local.mcap") as ref:
        assert again.summary.messages == ref.summary.messages  # provenance names its own input
    assert "already exists" in cli("replay", "memory://recordings/laser.mcap", "-o",
                                   "memory://results/laser.results.mcap").one_line_error()


def test_a_sweep_reads_its_recordings_from_urls(cli, tmp_path: Path) -> None:
    laser = REPO / "recordings" / "laser.mcap"
    fsspec.filesystem("memory").pipe("/sweep/laser.mcap", laser.read_bytes())
    cli("sweep", "memory://sweep/laser.mcap", "--grid", "laser.grasp.min_points=20,40", "-o", tmp_path).ok()
    report = json.loads((tmp_path / "sweep.json").read_text())
    assert [sorted(row["recordings"]) for row in report["points"]] == [["laser.mcap"], ["laser.mcap"]]
