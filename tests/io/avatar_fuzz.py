"""The avatar reader fuzz: mutated glTF JSON, GLB chunks and MD5 text, each run through
`stickanimator inspect` in a child process capped at 1 GB of memory and 10 s a case.

Every case must exit 0, or 2 with one line on stderr (never the "too large for the memory
available" line, which would mean a reader allocated past its limits under the cap). The
cases come from a fixed seed, so a failure can be replayed:

    python -m tests.io.avatar_fuzz --cases 3000 --seed 15      # prints a summary
"""

from __future__ import annotations

import argparse
import base64
import contextlib
import io
import json
import math
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from tests.io.hostile import MD5_TRIANGLE, glb_bytes, skinned_triangle

MEMORY_CAP = 1 << 30
CASE_SECONDS = 10
KINDS = ("gltf_json", "glb_chunks", "md5_text")

_NASTY: list[object] = [
    -1, 0, 1, 2, 3, 7, 255, 65535, 2**31, 2**32 + 5, -(2**31), 10**30, 1e308, -1e308,
    math.nan, math.inf, 0.5, "x", "", None, True, [], {}, [0] * 17, [1e9, 0, 0],
    [math.nan, 0, 0, 1], "../secret.bin", "/etc/passwd", "%2e%2e/secret.bin",
    "data:application/octet-stream;base64,AAAA", "data:,xx", {"node": 99}, {"node": -5},
    5120, 5126, "VEC4", "MAT4", "SCALAR", {"EXT_meshopt_compression": {"buffer": 0}},
    ["KHR_draco_mesh_compression"], ["EXT_meshopt_compression"], "\x1b[2J",
]  # fmt: skip
_NASTY_NUMBERS = ["-1", "0", "1e9", "nan", "inf", "99999999999999999999", "0.5", "3", "-0",
                  "1e400", "(", ")", '"', "{", "}"]  # fmt: skip


def _paths(value, prefix=()):
    yield prefix
    if isinstance(value, dict):
        for key, child in value.items():
            yield from _paths(child, (*prefix, key))
    elif isinstance(value, list):
        for i, child in enumerate(value[:40]):
            yield from _paths(child, (*prefix, i))


def _mutate_json(doc: dict, rng: np.random.Generator) -> dict:
    doc = json.loads(json.dumps(doc))
    for _ in range(int(rng.integers(1, 4))):
        paths = [p for p in _paths(doc) if p]
        path = paths[int(rng.integers(len(paths)))]
        parent = doc
        for item in path[:-1]:
            parent = parent[item]
        op = rng.choice(["replace", "replace", "delete", "add", "copy"])
        nasty = json.loads(json.dumps(_NASTY[int(rng.integers(len(_NASTY)))]))
        if op == "replace":
            parent[path[-1]] = nasty
        elif op == "delete":
            del parent[path[-1]]
        elif op == "add" and isinstance(parent, dict):
            key = rng.choice(["bufferView", "byteOffset", "count", "sparse", "extensions",
                              "children", "matrix", "uri", "byteStride", "node"])  # fmt: skip
            parent[str(key)] = nasty
        elif op == "copy":
            other = paths[int(rng.integers(len(paths)))]
            source = doc
            try:
                for item in other:
                    source = source[item]
            except (KeyError, IndexError, TypeError):
                continue
            parent[path[-1]] = json.loads(json.dumps(source))
    return doc


def _default_parts() -> tuple[dict, bytes]:
    """The default avatar's glTF JSON and binary chunk: a real humanoid, so that harmless
    mutations go the whole way (mapping, the report) and exit 0."""
    import struct

    from stickanimator.resources import resource_path

    data = resource_path("avatars", "default.glb").read_bytes()
    json_len = struct.unpack_from("<I", data, 12)[0]
    doc = json.loads(data[20 : 20 + json_len])
    bin_len = struct.unpack_from("<I", data, 20 + json_len)[0]
    return doc, data[28 + json_len : 28 + json_len + bin_len]


def _gltf_case(folder: Path, rng: np.random.Generator, bases) -> Path:
    doc, blob = bases[int(rng.integers(len(bases)))]
    doc = json.loads(json.dumps(doc))
    if rng.random() < 0.5:
        doc["buffers"][0]["uri"] = "hero.bin"
        (folder / "hero.bin").write_bytes(blob)
    else:
        doc["buffers"][0]["uri"] = (
            "data:application/octet-stream;base64," + base64.b64encode(blob).decode()
        )
    path = folder / "hero.gltf"
    path.write_text(json.dumps(_mutate_json(doc, rng)), encoding="utf-8")
    return path


def _glb_case(folder: Path, rng: np.random.Generator, bases) -> Path:
    doc, blob = bases[int(rng.integers(len(bases)))]
    if rng.random() < 0.3:
        doc = _mutate_json(doc, rng)
    data = bytearray(glb_bytes(doc, blob))
    json_len = int.from_bytes(data[12:16], "little")
    fields = [8, 12, 16, 20 + json_len, 24 + json_len]  # length, chunk lengths and types
    for _ in range(int(rng.integers(1, 4))):
        op = rng.choice(["field", "flip", "flip_json", "truncate", "append", "repeat"])
        if len(data) < 32:
            break
        json_end = min(20 + json_len, len(data))
        if op == "field":
            at = fields[int(rng.integers(len(fields)))]
            value = int(rng.choice([0, 1, 3, 4, 7, 2**31, 2**32 - 1, len(data), len(data) + 8]))
            data[at : at + 4] = value.to_bytes(4, "little")
        elif op == "flip":
            for pos in rng.integers(0, len(data), size=int(rng.integers(1, 16))):
                data[int(pos)] = int(rng.integers(256))
        elif op == "flip_json":
            for pos in rng.integers(20, max(json_end, 21), size=int(rng.integers(1, 6))):
                data[int(pos)] = int(rng.choice(list(b'{}[]",:0123456789-e')))
        elif op == "truncate":
            del data[int(rng.integers(0, len(data))) :]
        elif op == "append":
            data += bytes(rng.integers(0, 256, int(rng.integers(1, 64)), dtype=np.uint8))
        else:
            data += data[12:]
    path = folder / "hero.glb"
    path.write_bytes(bytes(data))
    return path


def _md5_case(folder: Path, rng: np.random.Generator) -> Path:
    lines = MD5_TRIANGLE.splitlines()
    for _ in range(int(rng.integers(1, 5))):
        op = rng.choice(["token", "token", "delete", "duplicate", "garbage", "truncate"])
        i = int(rng.integers(len(lines))) if lines else 0
        if not lines:
            break
        if op == "token":
            words = lines[i].split(" ")
            j = int(rng.integers(len(words)))
            words[j] = _NASTY_NUMBERS[int(rng.integers(len(_NASTY_NUMBERS)))]
            lines[i] = " ".join(words)
        elif op == "delete":
            del lines[i]
        elif op == "duplicate":
            lines.insert(i, lines[i])
        elif op == "garbage":
            junk = bytes(rng.integers(32, 127, int(rng.integers(1, 40)), dtype=np.uint8))
            lines.insert(i, junk.decode())
        else:
            lines = lines[:i]
    path = folder / "hero.md5mesh"
    path.write_text("\n".join(lines) + "\n", encoding="latin-1")
    return path


def make_cases(root: Path, count: int, seed: int) -> list[tuple[str, Path]]:
    """`count` cases, a third of each kind, in folders under `root` (each with a
    `secret.bin` beside its folder, for URIs that try to leave it)."""
    rng = np.random.default_rng(seed)
    bases = [skinned_triangle(), _default_parts()]
    (root / "secret.bin").write_bytes(b"\x00" * 4096)
    cases = []
    for i in range(count):
        kind = KINDS[i % len(KINDS)]
        folder = root / f"case{i:05d}"
        folder.mkdir()
        if kind == "gltf_json":
            path = _gltf_case(folder, rng, bases)
        elif kind == "glb_chunks":
            path = _glb_case(folder, rng, bases)
        else:
            path = _md5_case(folder, rng)
        cases.append((kind, path))
    return cases


# -- the child: runs cases under the caps ------------------------------------------------------
def _child(paths: list[str]) -> None:
    import resource
    import signal

    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_CAP, MEMORY_CAP))

    class CaseTimeout(BaseException):
        pass

    def on_alarm(_signum, _frame):
        raise CaseTimeout

    signal.signal(signal.SIGALRM, on_alarm)
    from stickanimator.cli import main

    for path in paths:
        print(json.dumps({"start": path}), flush=True)
        out, err = io.StringIO(), io.StringIO()
        signal.setitimer(signal.ITIMER_REAL, CASE_SECONDS)
        try:
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                code = main(["inspect", path])
        except CaseTimeout:
            code = "timeout"
        except MemoryError:
            code = "MemoryError"
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
        print(json.dumps({"path": path, "code": code, "stderr": err.getvalue()}), flush=True)


def run_cases(cases: list[tuple[str, Path]]) -> dict:
    """Run the cases in a capped child; returns {"ran", "by_kind", "exit_0", "exit_2",
    "failures": [(kind, path, why)]}."""
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    kinds = {str(p): k for k, p in cases}
    pending = [str(p) for _, p in cases]
    results: dict = {"ran": 0, "exit_0": 0, "exit_2": 0, "failures": [],
                     "by_kind": dict.fromkeys(KINDS, 0)}  # fmt: skip
    while pending:
        child = subprocess.run(
            [
                sys.executable,
                "-c",
                "import sys, json; from tests.io.avatar_fuzz import _child;"
                " _child(json.load(sys.stdin))",
            ],  # fmt: skip
            input=json.dumps(pending),
            capture_output=True,
            text=True,
            env=env,
            cwd=Path(__file__).resolve().parents[2],
            timeout=CASE_SECONDS * len(pending) + 120,
        )
        started, done = None, set()
        for line in child.stdout.splitlines():
            record = json.loads(line)
            if "start" in record:
                started = record["start"]
                continue
            done.add(record["path"])
            results["ran"] += 1
            results["by_kind"][kinds[record["path"]]] += 1
            why = _verdict(record["code"], record["stderr"])
            if why is None:
                results["exit_0" if record["code"] == 0 else "exit_2"] += 1
            else:
                results["failures"].append((kinds[record["path"]], record["path"], why))
        remaining = [p for p in pending if p not in done]
        if remaining and started in remaining:  # the child died inside this case
            results["ran"] += 1
            results["by_kind"][kinds[started]] += 1
            results["failures"].append(
                (
                    kinds[started],
                    started,
                    f"the child died ({child.returncode}): "
                    f"{child.stderr.strip().splitlines()[-1:]}",
                )  # fmt: skip
            )
            remaining.remove(started)
        elif remaining:
            raise RuntimeError(f"the fuzz child failed to start: {child.stderr[-2000:]}")
        pending = remaining
    return results


def _verdict(code, stderr: str) -> str | None:
    """None for a good outcome, else why it is not."""
    if code == 0:
        return None
    if code != 2:
        return f"exit {code}: {stderr.strip()[-400:]}"
    lines = stderr.strip().splitlines()
    if len(lines) != 1:
        return f"{len(lines)} lines on stderr: {stderr[-400:]}"
    if "memory available" in lines[0]:
        return f"ran out of the memory cap: {lines[0]}"
    return None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--cases", type=int, default=3000)
    parser.add_argument("--seed", type=int, default=15)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        results = run_cases(make_cases(Path(tmp), args.cases, args.seed))
    print(json.dumps({k: v for k, v in results.items() if k != "failures"}, indent=1))
    for failure in results["failures"]:
        print("FAIL", *failure)


if __name__ == "__main__":
    main()
