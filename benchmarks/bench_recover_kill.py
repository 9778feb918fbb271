"""`kill -9` during crash recovery (issue 15): a child process recovers an autosave left by a
crashed session and is killed at a random moment around `ProjectDocument.recover`; afterwards
some autosave in the folder must still hold the work. Figures go to docs/reliability.md.

    python -m benchmarks.bench_recover_kill            # 70 runs
    python -m benchmarks.bench_recover_kill 200        # more
"""

from __future__ import annotations

import random
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: leaves an autosave behind as a crash does (the process ends without a clean exit)
CRASH = """
import os, sys
from PySide6.QtCore import QCoreApplication
from stickanimator.document.document import ProjectDocument
from tests.document.conftest import figure
app = QCoreApplication([])
doc = ProjectDocument(autosave_dir=sys.argv[1])
doc.paste_keys({0: figure(), 15: figure(10), 30: figure(-10)})
assert doc.autosave.save_now() is not None
os._exit(0)
"""

#: recovers it, saying when it is about to, then waits to be killed
RECOVER = """
import sys
from PySide6.QtCore import QCoreApplication
from stickanimator.document.autosave import find_recovered
from stickanimator.document.document import ProjectDocument
app = QCoreApplication([])
doc = ProjectDocument(autosave_dir=sys.argv[1])
(entry,) = find_recovered(sys.argv[1])
print("ready", flush=True)
sys.stdin.readline()
doc.recover(entry)
print("done", flush=True)
sys.stdin.readline()
"""


def work_survives(folder: Path, keys: set[int]) -> bool:
    from stickanimator.io.stickfile import StickFileError, read_project

    for path in folder.glob("*.stick"):
        try:
            if set(read_project(path).keys) == keys:
                return True
        except StickFileError:
            continue
    return False


def start_recovery(tmp: str) -> subprocess.Popen:
    """A crashed session's autosave in `tmp`, and a child about to recover it."""
    subprocess.run([sys.executable, "-c", CRASH, tmp], cwd=ROOT, check=True)
    child = subprocess.Popen(
        [sys.executable, "-c", RECOVER, tmp],
        cwd=ROOT,
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    assert child.stdin is not None and child.stdout is not None
    assert child.stdout.readline().strip() == "ready"
    return child


def go(child: subprocess.Popen) -> None:
    assert child.stdin is not None
    child.stdin.write("\n")
    child.stdin.flush()


def stop(child: subprocess.Popen) -> None:
    child.kill()  # SIGKILL: what kill -9 does
    child.wait()
    for pipe in (child.stdin, child.stdout):
        if pipe is not None:
            pipe.close()


def recover_seconds() -> float:
    """How long a recovery takes in the child, from the go to its "done"."""
    with tempfile.TemporaryDirectory() as tmp:
        child = start_recovery(tmp)
        start = time.perf_counter()
        go(child)
        assert child.stdout is not None and child.stdout.readline().strip() == "done"
        seconds = time.perf_counter() - start
        stop(child)
    return seconds


def run(count: int, seed: int = 15) -> tuple[int, int, float]:
    """Kill `count` recoveries at moments spread evenly over a recovery's duration."""
    rng = random.Random(seed)
    span = recover_seconds()
    lost = 0
    for _ in range(count):
        with tempfile.TemporaryDirectory() as tmp:
            child = start_recovery(tmp)
            go(child)
            time.sleep(rng.uniform(0.0, 1.2 * span))
            stop(child)
            if not work_survives(Path(tmp), {0, 15, 30}):
                lost += 1
    return count, lost, span


def main() -> None:
    count = int(sys.argv[1]) if len(sys.argv) > 1 else 70
    start = time.perf_counter()
    runs, lost, span = run(count)
    print(
        f"{runs} kills spread over recover() ({span * 1000:.0f} ms): work lost in {lost} "
        f"({time.perf_counter() - start:.0f} s)"
    )


if __name__ == "__main__":
    main()
