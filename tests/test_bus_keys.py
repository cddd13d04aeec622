"""The one mapping between MCAP topics and zenoh keys: every topic gets a valid key and comes back whole."""

from __future__ import annotations

import zenoh
from hypothesis import given
from hypothesis import strategies as st

from eventlog.bus.keys import check_keyexpr, is_control, key_to_topic, topic_to_key
from eventlog.errors import EventlogError
from schemas import topics

TOPIC_CHARS = st.sampled_from("/ab*$?#@%2F_.-:é")


@given(st.text(TOPIC_CHARS, max_size=12) | st.text(max_size=8))
def test_every_topic_maps_to_a_valid_key_that_maps_back(topic: str) -> None:
    key = topic_to_key(topic)
    zenoh.KeyExpr(key)
    assert "*" not in key and "$" not in key and not key.startswith("@") and "/@" not in key
    assert key_to_topic(key) == topic


def test_ros_style_and_awkward_topics_get_readable_keys() -> None:
    assert [topic_to_key(t) for t in ("/tf", "a//b", "a/", "/", "", "x/**", "@admin", "50%")] == [
        "%2Ftf", "a%2F/b", "a%2F", "%2F", "%", "x/%2A%2A", "%40admin", "50%25"]


def test_eventlog_topics_are_their_own_keys() -> None:
    for topic in (topics.LASER_SAMPLE, topics.LEAP_GESTURE, topics.INVALID):
        assert topic_to_key(topic) == topic and key_to_topic(topic) == topic


def test_control_keys_are_told_apart() -> None:
    assert is_control("_eventlog/recorder/progress") and is_control("_eventlog")
    assert not is_control("_eventlogs/x") and not is_control("eventlog/_invalid")


def test_a_key_expression_zenoh_refuses_is_a_one_line_error() -> None:
    assert check_keyexpr("eventlog/**") == "eventlog/**"
    for bad in ("bad//key", "", "/tf", "a/$x"):
        try:
            check_keyexpr(bad)
        except EventlogError as e:
            assert str(e).startswith(f"invalid key expression {bad!r}") and "\n" not in str(e)
        else:
            raise AssertionError(bad)
