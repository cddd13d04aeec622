"""docs/foxglove-layout.json: every panel it places exists, and every topic and plotted field is in the goldens."""

from __future__ import annotations

import json
import re
from functools import cache
from pathlib import Path
from typing import Any

import msgspec
import pytest

from eventlog.files.reader import LogReader

ROOT = Path(__file__).resolve().parent.parent
LAYOUT = json.loads((ROOT / "docs" / "foxglove-layout.json").read_text())
GOLDENS = sorted((ROOT / "recordings").glob("*.mcap"))
PATH = re.compile(r"^(?P<topic>[A-Za-z0-9_/\-]+)\.(?P<field>[A-Za-z0-9_.\[\]]+)$")


@cache
def first_message(topic: str) -> Any | None:
    """The first event on ``topic`` in any golden, as plain data (None when no golden has the topic)."""
    for golden in GOLDENS:
        with LogReader(golden) as reader:
            if topic in {c.topic for c in reader.contents.channels.values()}:
                return msgspec.to_builtins(next(reader.messages([topic])).event)
    return None


def field(value: Any, path: str) -> Any:
    """Follow ``a.b[2].c`` into plain data; KeyError or IndexError when a step is missing."""
    for name, index in re.findall(r"([A-Za-z0-9_]+)|\[(\d+)\]", path):
        value = value[name] if name else value[int(index)]
    return value


def panels(node: Any) -> list[str]:
    """The panel ids a layout tree (or tab's layout) places."""
    if isinstance(node, str):
        found = [node]
        for tab in LAYOUT["configById"].get(node, {}).get("tabs", []):
            found += panels(tab["layout"])
        return found
    return panels(node["first"]) + panels(node["second"])


def topics_of(config: dict[str, Any]) -> set[str]:
    image = config.get("imageMode", {})
    return set(config.get("topics", {})) | {image[k] for k in ("imageTopic", "calibrationTopic") if k in image}


PLOT_PATHS = [p["value"] for c in LAYOUT["configById"].values() for p in c.get("paths", [])]
TOPICS = sorted({t for c in LAYOUT["configById"].values() for t in topics_of(c)})


def test_goldens_are_there() -> None:
    assert GOLDENS, "recordings/*.mcap are missing"


def test_every_panel_is_placed_once_and_defined() -> None:
    placed = panels(LAYOUT["layout"])
    assert sorted(placed) == sorted(LAYOUT["configById"]) and len(placed) == len(set(placed))


def test_both_experiments_have_a_scene_depth_and_plots() -> None:
    kinds = {p.split("!")[0] for p in LAYOUT["configById"]}
    assert {"3D", "Image", "Plot", "Tab"} <= kinds
    assert [t["title"] for t in LAYOUT["configById"]["Tab!experiments"]["tabs"]] == ["teach", "laser"]


@pytest.mark.parametrize("topic", TOPICS)
def test_every_topic_is_in_a_golden(topic: str) -> None:
    assert first_message(topic) is not None, f"{topic} is in no golden"


@pytest.mark.parametrize("path", PLOT_PATHS)
def test_every_plotted_field_is_a_number_in_the_goldens(path: str) -> None:
    match = PATH.match(path)
    assert match, f"{path} is not a topic.field path"
    message = first_message(match["topic"])
    assert message is not None, f"{match['topic']} is in no golden"
    assert isinstance(field(message, match["field"]), int | float), path
