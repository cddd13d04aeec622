"""Provenance tells code versions apart: each consumer's code hash covers its module and the project
modules it imports (by name, wherever installed), and the files it reads are hashed too."""

from __future__ import annotations

import hashlib
import json
import shutil
import subprocess
import sys
from pathlib import Path

import msgspec

from consumers import Consumer
from eventlog.runtime.consumer_specs import ConsumerSpec
from eventlog.runtime.hashes import closure, code_sha256

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("schemas", "consumers", "producers", "eventlog")
PROBE = ("import json, sys; from eventlog.runtime.hashes import code_sha256; "
         "print(json.dumps({m: code_sha256(m) for m in sys.argv[1:]}))")
MODULES = ["consumers.laser.grasp", "consumers.laser.drag"]


def _copy(to: Path) -> Path:
    for package in PACKAGES:
        shutil.copytree(ROOT / package, to / package, ignore=shutil.ignore_patterns("__pycache__"))
    return to


def _hashes(tree: Path) -> dict[str, str]:
    out = subprocess.run([sys.executable, "-c", PROBE, *MODULES], cwd=tree, env={"PYTHONPATH": str(tree)},
                         capture_output=True, text=True, check=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def test_the_code_hash_follows_the_code_not_the_install_path(tmp_path: Path) -> None:
    here = {m: code_sha256(m) for m in MODULES}
    a, b = _copy(tmp_path / "a"), _copy(tmp_path / "b")
    assert _hashes(a) == here
    plane = b / "consumers" / "laser" / "plane.py"  # imported by the grasp consumer, not by the drag one
    plane.write_text(plane.read_text() + "\n# changed\n")
    changed = _hashes(b)
    assert changed["consumers.laser.grasp"] != here["consumers.laser.grasp"]
    assert changed["consumers.laser.drag"] == here["consumers.laser.drag"]


def test_the_closure_is_the_module_and_what_it_imports() -> None:
    modules = closure("consumers.laser.grasp")
    assert {"consumers.laser.grasp", "consumers.laser.plane", "consumers.base", "schemas.conventions.rng"} <= set(
        modules)
    assert "consumers.teach.lapel" not in modules and not any(m.split(".")[0] == "numpy" for m in modules)


def test_provenance_records_the_code_and_every_file_the_consumer_reads(tmp_path: Path) -> None:
    model = tmp_path / "arm.urdf"
    model.write_text("<robot name='arm'/>")

    class Reader(Consumer):
        model_files = (str(model),)

        def on_event(self, topic, event):  # type: ignore[no-untyped-def]
            return ()

    Reader.name = "test.reader"  # set after the class body: the consumer is not registered
    spec = ConsumerSpec(Reader, Reader.Params(), {"model": b"weights"})
    record = spec.provenance()
    assert record["code_sha256"] == code_sha256(__name__)
    assert record["files_sha256"] == {"model": hashlib.sha256(b"weights").hexdigest()}
    first = record["model_files_sha256"]["arm.urdf"]
    model.write_text("<robot name='other'/>")
    assert spec.provenance()["model_files_sha256"]["arm.urdf"] != first
    assert msgspec.json.decode(msgspec.json.encode(record)) == record


def test_the_teach_arm_planner_hashes_the_panda_urdf_it_loads() -> None:
    from eventlog.runtime.consumer_specs import specs_for

    (spec,) = specs_for(["teach.arm"], {})
    assert set(spec.provenance()["model_files_sha256"]) == {"panda.urdf"}
