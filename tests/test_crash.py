"""Crash safety of the project file: a process applying edits, undos and redos is killed with
SIGKILL at random moments, many times; every reopen gives an intact database whose model, history
and log are exactly those after the last committed step (never a half-written one), and editing
and undoing go on from there.
"""

from __future__ import annotations

import json
import os
import random
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

from snapwright.model.project import Project
from snapwright.synth.models import building_with_windows

KILLS = 20
SEED = 20240611
# A step is an operation request or "undo" / "redo"; the child runs them as run_step does.
CHILD = """
import json, sys
from snapwright.model.project import Project

project = Project.open(sys.argv[1])
steps = json.load(open(sys.argv[2]))
print("ready", flush=True)
for k, step in enumerate(steps, 1):
    getattr(project, step)() if isinstance(step, str) else project.apply(step)
    print(f"done {k}", flush=True)
project.close()
"""


def run_step(project: Project, step) -> None:
    getattr(project, step)() if isinstance(step, str) else project.apply(step)


def action(step) -> str:
    """The log action a committed step writes."""
    return step if isinstance(step, str) else "op"


def script(project: Project, wall: int, windows: list[int]) -> list:
    """25 steps, each changing the model, so neighbouring states differ and an off-by-one commit shows.
    Undos and redos are interleaved with edits so that redo stacks are built and discarded."""
    corner = project.model.polygons[windows[1]]["outer"][0]
    return [
        {"op": "connect", "child": windows[0], "parent": wall},
        {"op": "move_vertex", "polygon": windows[1], "vertex": 0, "to": [corner[0] + 0.03, corner[1] + 0.01]},
        {"op": "move_polygon", "polygon": windows[1], "by": [0.05, 0.02]},
        {"op": "set_label", "polygon": wall, "label": ""},
        "undo",
        "undo",
        "redo",
        {"op": "add_vertex", "polygon": wall, "edge": 0},      # discards the set_label left to redo
        {"op": "set_label", "polygon": windows[1], "label": "balcony"},
        {"op": "connect", "child": windows[1], "parent": wall},
        "undo",
        "undo",
        "undo",
        "redo",
        "redo",
        "redo",
        {"op": "move_polygon", "polygon": windows[0], "by": [-0.02, 0.03]},
        {"op": "add_vertex", "polygon": windows[1], "edge": 2},
        {"op": "set_label", "polygon": 1, "label": "balcony"},      # another face of the house
        "undo",
        "undo",
        "redo",
        {"op": "move_polygon", "polygon": windows[1], "by": [-0.01, -0.01]},
        "undo",
        "undo",
    ]


def copy_project(source: Path, target: Path) -> Path:
    for suffix in ("", "-wal", "-shm"):
        if Path(f"{source}{suffix}").exists():
            shutil.copyfile(f"{source}{suffix}", f"{target}{suffix}")
    return target


def snapshot(project: Project) -> dict:
    """What a reopened project must reproduce: the model and both stacks of the history."""
    history = project.history()
    return {"model": project.model.canonical(), "undo": [op["op"] for op in history["undo"]],
            "redo": [op["op"] for op in history["redo"]]}


def reference_run(template: Path, target: Path, steps: list) -> tuple[list[dict], float]:
    """Snapshots after 0, 1, ... len(steps) steps, applied in this process, and how long the steps took."""
    project = Project.open(copy_project(template, target))
    expected = [snapshot(project)]
    started = time.perf_counter()
    for step in steps:
        run_step(project, step)
        expected.append(snapshot(project))
    duration = time.perf_counter() - started
    project.close()
    return expected, duration


def run_and_kill(path: Path, steps_file: Path, delay: float) -> int:
    """Start the child on ``path``, kill it ``delay`` seconds after it is ready; the last step it reported."""
    child = subprocess.Popen([sys.executable, "-c", CHILD, str(path), str(steps_file)],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    first = child.stdout.readline()
    if first == "ready\n":
        time.sleep(delay)
    os.kill(child.pid, signal.SIGKILL)   # not yet waited for: still our child even if it has finished
    # read to the end: the pipe keeps what the child wrote before it died
    rest, errors = child.stdout.read(), child.stderr.read()
    child.wait(timeout=30)
    assert first == "ready\n", f"the child did not start: {first!r}\n{errors}"
    # finishing before the kill is fine; failing with an error is not
    assert child.returncode in (0, -signal.SIGKILL), errors
    reported = [line for line in rest.splitlines() if line.startswith("done ")]
    return int(reported[-1].split()[1]) if reported else 0


def test_killed_edits_reopen_at_the_last_committed_step(tmp_path):
    polygons, groups = building_with_windows("gable", 0, columns=2)
    wall, *windows = groups[0]
    template = tmp_path / "template.snapwright"
    project = Project.from_polygons(template, polygons, r_max=0.1)
    steps = script(project, wall, windows)
    project.close()   # checkpoints the WAL: the template is one file to copy
    steps_file = tmp_path / "steps.json"
    steps_file.write_text(json.dumps(steps))

    expected, duration = reference_run(template, tmp_path / "reference.snapwright", steps)
    models = [state["model"] for state in expected]
    assert all(a != b for a, b in zip(models, models[1:])), "every step must change the model"

    # stratified: one delay in each of KILLS equal slices of the script's span (and a little past
    # its end), so kills land throughout the script rather than by luck
    rng = random.Random(SEED)
    span = 1.2 * duration
    delays = [span * (k + rng.random()) / KILLS for k in range(KILLS)]

    landed = []
    for k, delay in enumerate(delays):
        path = copy_project(template, tmp_path / f"killed{k}.snapwright")
        reported = run_and_kill(path, steps_file, delay)
        reopened = Project.open(path)
        try:
            assert reopened.store.db.execute("PRAGMA integrity_check").fetchone() == ("ok",)
            actions = [entry["action"] for entry in reopened.log()]
            committed = sum(a in ("op", "undo", "redo") for a in actions)
            # the child reports a step after committing it: at most the one step in between is unreported
            assert reported <= committed <= min(reported + 1, len(steps)), (delay, reported, committed)
            assert actions == ["create"] + [action(step) for step in steps[:committed]]
            assert snapshot(reopened) == expected[committed], f"kill {k} after {delay:.3f} s, {committed} steps"
            landed.append(committed)

            # the reopened history works: a new edit applies, and undoing it comes back to the same state
            reopened.apply({"op": "set_label", "polygon": windows[0], "label": "door"})
            assert reopened.model.canonical() != expected[committed]["model"]
            reopened.undo()
            assert reopened.model.canonical() == expected[committed]["model"]
            assert [op["op"] for op in reopened.history()["undo"]] == expected[committed]["undo"]
        finally:
            reopened.close()

    middle = [c for c in landed if 0 < c < len(steps)]
    assert len(middle) >= KILLS // 4, f"too few kills landed mid-script: {landed} (steps took {duration:.3f} s)"
