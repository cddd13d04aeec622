"""Readers never return silently wrong data from a damaged file (issue 17, items 2, 3, 7 and 8).

A flipped bit in the summary is caught by its CRC and the file is read linearly instead, with a
warning; recover keeps at least what the index-guided readers read; a chunk or record declaring
more bytes than the limit is refused before anything is allocated; stamps up to 2^64-1 read.
"""

from __future__ import annotations

import struct
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from eventlog.errors import EventlogError
from eventlog.files.chunks import DEFAULT_CHUNK_LIMIT_MB, set_chunk_limit
from eventlog.files.reader import LogReader
from tests.log_support import stream, write_log

FOOTER = 8 + 29
"""The footer record and the closing magic."""


@pytest.fixture(scope="module")
def good(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_log(tmp_path_factory.mktemp("integrity") / "good.mcap", stream(400, 10_000_000))


def _summary_start(data: bytes) -> int:
    return struct.unpack_from("<Q", data, len(data) - FOOTER + 9)[0]


def _read(path: Path) -> list[tuple[str, int, int, bytes]]:
    with LogReader(path) as reader:
        return [(m.topic, m.log_time, m.sequence, m.data) for m in reader.messages(raw=True)]


def test_a_flipped_bit_in_a_summary_channel_is_caught_and_the_file_read_linearly(good: Path, tmp_path: Path,
                                                                               capsys) -> None:
    data = bytearray(good.read_bytes())
    at = data.index(b"eventlog/leap/gesture", _summary_start(data))  # the topic in the summary's Channel record
    data[at + len("eventlog/l")] ^= 0x04  # leap -> lgap
    damaged = tmp_path / "damaged.mcap"
    damaged.write_bytes(bytes(data))
    capsys.readouterr()
    assert _read(damaged) == _read(good)
    warning = capsys.readouterr().err
    assert warning == (f"eventlog: warning: {damaged}: the summary fails its CRC check; reading the file "
                       "linearly instead of by its index\n")


def test_info_says_the_summary_is_damaged(good: Path, tmp_path: Path, cli) -> None:
    data = bytearray(good.read_bytes())
    data[_summary_start(data) + 20] ^= 0x01
    damaged = tmp_path / "damaged.mcap"
    damaged.write_bytes(bytes(data))
    result = cli("info", damaged).ok()
    assert "the summary fails its CRC check" in result.stderr
    assert cli("info", good).ok().flat.split()[1:6] == result.flat.split()[1:6]


@settings(max_examples=60, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(where=st.floats(0, 1, exclude_max=True), bit=st.integers(0, 7))
def test_a_bit_flipped_anywhere_in_summary_or_footer_never_changes_what_is_read(good: Path, tmp_path: Path,
                                                                                where: float, bit: int) -> None:
    data = bytearray(good.read_bytes())
    start = _summary_start(data)
    at = start + int(where * (len(data) - start))
    data[at] ^= 1 << bit
    damaged = tmp_path / "flipped.mcap"
    damaged.write_bytes(bytes(data))
    try:
        assert _read(damaged) == _read(good)
    except EventlogError as e:  # refused in one line is fine; different data is not
        assert "\n" not in str(e)


def _chunk_offsets(data: bytes) -> list[int]:
    """Where each Chunk record starts, walking the records of the data section."""
    offsets, pos = [], 8
    while pos < len(data) - 8 and data[pos] != 0x0F:  # up to DataEnd
        if data[pos] == 0x06:
            offsets.append(pos)
        pos += 9 + struct.unpack_from("<Q", data, pos + 1)[0]
    return offsets


def _bomb_file(path: Path, declared: int, payload: bytes) -> Path:
    """A file of one zstd chunk declaring ``declared`` bytes uncompressed and holding ``payload`` compressed."""
    import zstandard
    from mcap.data_stream import RecordBuilder
    from mcap.records import Chunk, DataEnd, Footer, Header

    builder = RecordBuilder()
    for record in (Header(profile="", library="bomb"),
                   Chunk(compression="zstd", data=zstandard.ZstdCompressor().compress(payload), message_start_time=0,
                         message_end_time=0, uncompressed_crc=0, uncompressed_size=declared),
                   DataEnd(data_section_crc=0), Footer(summary_start=0, summary_offset_start=0, summary_crc=0)):
        record.write(builder)
    path.write_bytes(b"\x89MCAP0\r\n" + builder.end() + b"\x89MCAP0\r\n")
    return path


@pytest.mark.parametrize("verb", ["recover", "replay", "view"])
def test_a_chunk_declaring_more_than_the_limit_is_refused_before_it_is_read(good: Path, tmp_path: Path, cli,
                                                                            verb: str) -> None:
    data = bytearray(good.read_bytes())
    at = _chunk_offsets(bytes(data))[0]
    struct.pack_into("<Q", data, at + 25, 4 << 30)  # uncompressed_size: 4 GiB
    bomb = tmp_path / "bomb.mcap"
    bomb.write_bytes(bytes(data))
    rest = {"view": ["-o", tmp_path / "out.rrd"], "recover": ["-o", tmp_path / "out.mcap"],
            "replay": ["-o", tmp_path / "res.mcap"]}[verb]
    result = cli(verb, bomb, *rest)
    said = result.stdout + result.stderr
    assert "declares 4294967296 bytes uncompressed, over the limit of 512 MB (eventlog --max-chunk-mb raises it)" \
        in " ".join(said.split()), said
    assert "Traceback" not in said and result.code in (0, 2)


def test_a_chunk_holding_more_than_it_declares_stops_at_what_it_declares(tmp_path: Path, cli) -> None:
    bomb = _bomb_file(tmp_path / "bomb.mcap", 1_000, bytes(64 << 20))  # 64 MiB of zeros in a few KB
    assert bomb.stat().st_size < 10_000
    error = cli("recover", bomb, "-o", tmp_path / "out.mcap").ok()
    assert "decompresses to more bytes, not the 1000 it declares" in error.flat
    with pytest.raises(EventlogError, match="decompresses to more bytes, not the 1000 it declares"):
        _read(bomb)


def test_a_chunk_of_zeros_is_refused_at_its_first_record(tmp_path: Path, cli) -> None:
    """Zeros are records of the reserved opcode 0 and length 0: 16 MiB of them were 1.9 million records to walk."""
    zeros = _bomb_file(tmp_path / "zeros.mcap", 16 << 20, bytes(16 << 20))
    with pytest.raises(EventlogError, match="a record has the reserved opcode 0"):
        _read(zeros)
    result = cli("recover", zeros, "-o", tmp_path / "out.mcap").ok()
    assert "recovered 0 messages" in result.flat and "reserved opcode 0" in result.flat
    assert "reserved opcode 0" in cli("info", zeros).ok().flat


def test_the_limit_is_an_option(tmp_path: Path, cli) -> None:
    bomb = _bomb_file(tmp_path / "zeros.mcap", 2 << 20, bytes(2 << 20))
    assert "over the limit of 1 MB" in " ".join(cli("--max-chunk-mb", "1", "info", bomb).ok().stdout.split())
    assert "over the limit" not in cli("--max-chunk-mb", "3", "info", bomb).stdout
    for bad in ("0", "-1", "nan", "inf", "1e300"):
        assert cli("--max-chunk-mb", bad, "info", bomb).one_line_error() == (
            f"eventlog: --max-chunk-mb (a memory limit) must be above 0 and at most 65536, not {float(bad):g}")


@pytest.fixture(scope="module")
def far_future(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A log whose last messages carry the largest stamps MCAP holds (2^64-1), in log time and in the header."""
    from eventlog.files.writer import LogWriter
    from schemas import topics
    from tests.log_support import laser

    path = tmp_path_factory.mktemp("stamps") / "far.mcap"
    with LogWriter(path) as writer:
        for seq, stamp in enumerate((1_000, 2**63 - 1, 2**63, 2**64 - 1)):
            writer.write(topics.LASER_SAMPLE, laser(seq, stamp))
    return path


@pytest.mark.parametrize("verb", ["info", "info --json", "recover", "replay", "diff", "view", "play"])
def test_stamps_up_to_2_64_minus_1_read_in_every_verb(far_future: Path, tmp_path: Path, cli, verb: str) -> None:
    from eventlog.bus.session import free_endpoint

    rest = {"info": [], "info --json": ["--json"], "recover": ["-o", tmp_path / "out.mcap"],
            "replay": ["-o", tmp_path / "res.mcap"], "diff": [far_future], "view": ["-o", tmp_path / "v.rrd"],
            "play": ["--rate", "0", "--listen", free_endpoint()]}[verb]
    cli(verb.split()[0], far_future, *rest).ok()
    if verb == "recover":
        assert [m[1] for m in _read(tmp_path / "out.mcap")] == [1_000, 2**63 - 1, 2**63, 2**64 - 1]


def test_recover_keeps_at_least_what_the_index_guided_readers_read(good: Path, tmp_path: Path, cli) -> None:
    data = bytearray(good.read_bytes())
    first = _chunk_offsets(bytes(data))[0]
    after = first + 9 + struct.unpack_from("<Q", data, first + 1)[0]  # the record after the first chunk
    struct.pack_into("<Q", data, after + 1, 1 << 40)  # one bad record length, past which the index stays valid
    damaged = tmp_path / "damaged.mcap"
    damaged.write_bytes(bytes(data))
    assert _read(damaged) == _read(good)  # the index-guided reader reads it whole
    result = cli("recover", damaged, "-o", tmp_path / "out.mcap").ok()
    assert sorted(_read(tmp_path / "out.mcap")) == sorted(_read(good))
    assert "recovered 440 messages" in result.flat and "by its index" in result.flat


def test_a_flipped_bit_outside_the_chunks_is_caught_by_the_data_section_crc(tmp_path: Path, capsys) -> None:
    suite = Path(__file__).parent / "data" / "mcap-conformance" / "OneMessage" / "OneMessage-ch-chx-mx-st-sum.mcap"
    data = bytearray(suite.read_bytes())  # another writer's file, with a DataEnd CRC
    first = _chunk_offsets(bytes(data))[0]
    after = first + 9 + struct.unpack_from("<Q", data, first + 1)[0]
    assert data[after] == 0x07  # the message index after the chunk, which the chunk's CRC does not cover
    data[after + 9] ^= 0x01
    damaged = tmp_path / "damaged.mcap"
    damaged.write_bytes(bytes(data))
    capsys.readouterr()
    assert _read(damaged) == _read(suite)
    assert capsys.readouterr().err == (f"eventlog: warning: {damaged}: the data section fails its CRC check (every "
                                       "chunk passes its own, so the messages read are whole)\n")
    _read(suite)
    assert capsys.readouterr().err == ""


def test_a_flipped_digit_in_the_loss_counts_is_caught_by_the_data_section_crc(tmp_path: Path, cli) -> None:
    """LogWriter writes the data section's CRC, so a changed count in the ``recording`` metadata is not silent."""
    from eventlog.files.writer import RECORDING_METADATA, LogWriter

    path = tmp_path / "log.mcap"
    with LogWriter(path) as writer:
        channel = writer.channel("eventlog/laser/sample", "eventlog.LaserSample")
        writer.write_bytes(channel, b"{}", 1, 1, 0)
        writer.metadata(RECORDING_METADATA, {"eventlog/laser/sample": '{"gaps": 2}'})
    assert "fails its CRC" not in cli("info", path).ok().stderr
    data = bytearray(path.read_bytes())
    at = data.index(b'"gaps": 2')
    data[at + len('"gaps": ')] = ord("0")
    path.write_bytes(bytes(data))
    result = cli("info", path).ok()
    assert result.stderr == f"eventlog: warning: {path}: the data section fails its CRC check\n"
    _read(path)  # every chunk passes its own CRC: the messages read are whole


def _many_messages(path: Path, count: int) -> Path:
    """One chunk of ``count`` one-byte messages: a few KB compressed, each message a Python object when read."""
    from mcap.data_stream import RecordBuilder
    from mcap.records import Channel, Message, Schema

    builder = RecordBuilder()
    Schema(id=1, name="raw", encoding="", data=b"").write(builder)
    Channel(id=1, schema_id=1, topic="many/topic", message_encoding="application/octet-stream",
            metadata={}).write(builder)
    head = builder.end()
    one = RecordBuilder()
    Message(channel_id=1, sequence=0, log_time=1, publish_time=1, data=b"x").write(one)
    records = head + one.end() * count
    return _bomb_file(path, len(records), records)


def test_a_chunk_of_many_small_messages_is_bounded_by_the_chunk_limit_too(tmp_path: Path, cli) -> None:
    """Each message read costs a few hundred bytes of Python objects beside its bytes: 8 million one-byte messages
    in one 256 MB chunk (a 24 KB file) took `info` to 2 GB. A chunk's messages count against the limit too."""
    many = _many_messages(tmp_path / "many.mcap", 100_000)  # 3.2 MB of records; about 25 MB held when read
    refused = "its messages would take over the limit of 8 MB to hold (eventlog --max-chunk-mb raises it)"
    assert refused in " ".join(cli("--max-chunk-mb", "8", "info", many).ok().stdout.split())
    result = cli("--max-chunk-mb", "8", "recover", many, "-o", tmp_path / "out.mcap").ok()
    assert "recovered 0 messages" in result.flat and refused in result.flat
    with pytest.raises(EventlogError, match="over the limit of 8 MB to hold"):
        set_chunk_limit(8)
        try:
            _read(many)
        finally:
            set_chunk_limit(DEFAULT_CHUNK_LIMIT_MB)
    assert len(_read(many)) == 100_000  # within the default limit


def _without_summary_crc(data: bytearray) -> bytearray:
    struct.pack_into("<I", data, len(data) - 8 - 4, 0)  # the footer's summary CRC: 0, "not computed"
    return data


@pytest.mark.parametrize("damage", ["channel topic", "chunk index time", "chunk index offset"])
def test_a_summary_without_a_crc_is_cross_checked_against_the_data_section(good: Path, tmp_path: Path, capsys,
                                                                           damage: str) -> None:
    data = _without_summary_crc(bytearray(good.read_bytes()))
    start = _summary_start(data)
    if damage == "channel topic":
        at = data.index(b"eventlog/leap/gesture", start)
        data[at + len("eventlog/l")] ^= 0x04  # leap -> lgap
    else:
        with LogReader(good) as reader:
            index = min(reader.summary.chunk_indexes, key=lambda i: i.chunk_start_offset)
        at = data.index(struct.pack("<QQ", index.message_start_time, index.message_end_time), start)
        if damage == "chunk index time":
            struct.pack_into("<Q", data, at, index.message_start_time + 1)
        else:
            struct.pack_into("<Q", data, at + 16, index.chunk_start_offset + 1)
    damaged = tmp_path / "damaged.mcap"
    damaged.write_bytes(bytes(data))
    capsys.readouterr()
    assert _read(damaged) == _read(good)
    warning = capsys.readouterr().err
    assert warning.startswith(f"eventlog: warning: {damaged}: the summary has no CRC and disagrees with the data "
                              "section (")
    assert warning.endswith("); reading the file linearly instead of by its index\n")
    assert warning.count("\n") == 1


def test_a_whole_summary_without_a_crc_is_read_by_its_index_in_silence(good: Path, tmp_path: Path, capsys) -> None:
    plain = tmp_path / "plain.mcap"
    plain.write_bytes(bytes(_without_summary_crc(bytearray(good.read_bytes()))))
    capsys.readouterr()
    with LogReader(plain) as reader:
        assert reader.indexed
    assert _read(plain) == _read(good) and capsys.readouterr().err == ""


def test_replay_warns_of_a_damaged_summary_once(good: Path, tmp_path: Path, cli) -> None:
    data = bytearray(good.read_bytes())
    data[_summary_start(data) + 20] ^= 0x01
    damaged = tmp_path / "damaged.mcap"
    damaged.write_bytes(bytes(data))
    result = cli("replay", damaged, "-o", tmp_path / "results.mcap").ok()
    assert result.stderr.count("the summary fails its CRC check") == 1


def test_recover_names_chunks_over_the_limit_as_such_not_as_damaged(good: Path, tmp_path: Path, cli) -> None:
    """--max-chunk-mb is a resource limit: a chunk over it is not read, which says nothing of its being whole."""
    result = cli("--max-chunk-mb", "0.001", "recover", good, "-o", tmp_path / "out.mcap").ok()
    assert "damaged chunk" not in result.flat, result.flat
    assert "over the limit of 0.001 MB uncompressed, whole or not (eventlog --max-chunk-mb raises it)" in result.flat
