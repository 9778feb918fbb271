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


def run(count: int, seed: int = 15) -> tuple[int, int]:
    rng = random.Random(seed)
    lost = 0
    for _ in range(count):
        with tempfile.TemporaryDirectory() as tmp:
            folder = Path(tmp)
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
            child.stdin.write("\n")
            child.stdin.flush()
            time.sleep(rng.uniform(0.0, 0.03))  # recover() takes a few milliseconds
            child.kill()
            child.wait()
            child.stdin.close()
            child.stdout.close()
            if not work_survives(folder, {0, 15, 30}):
                lost += 1
    return count, lost


def main() -> None:
    count = int(sys.argv[1]) if len(sys.argv) > 1 else 70
    start = time.perf_counter()
    runs, lost = run(count)
    print(f"{runs} kills during recover(): work lost in {lost} ({time.perf_counter() - start:.0f} s)")


if __name__ == "__main__":
    main()
