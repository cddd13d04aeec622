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
