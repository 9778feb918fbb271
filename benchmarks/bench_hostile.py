"""Time and peak memory of the readers on hostile and large inputs (issue 15), each case in a
fresh child process (peak RSS from getrusage). Figures go to docs/reliability.md.

    python -m benchmarks.bench_hostile            # all cases
    python -m benchmarks.bench_hostile md5 stick  # some
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: name -> (what it shows, setup code writing files into `tmp`, measured code)
CASES: dict[str, tuple[str, str, str]] = {
    "stick_longest": (
        "the longest project keyed on every frame (36,000 keys), read",
        """
from stickanimator.core.project import MAX_DURATION_FRAMES, Project, Settings
from stickanimator.io.stickfile import write_project
from tests.io.test_stickfile import full_pose
keys = {f: full_pose(f % 50) for f in range(MAX_DURATION_FRAMES)}
write_project(Project(Settings(duration_frames=MAX_DURATION_FRAMES), None, keys), tmp / "p.stick")
""",
        "from stickanimator.io.stickfile import read_project; read_project(tmp / 'p.stick')",
    ),
    "stick_64mb_extra": (
        "a 64 MB file whose unknown field is one list of 7.9 million numbers (just under the value cap), read",
        """
import json
from stickanimator.core.project import Project
from stickanimator.io.stickfile import dumps_project
raw = json.loads(dumps_project(Project()))
raw["notes"] = [0.25] * 7_900_000
(tmp / "p.stick").write_text(json.dumps(raw, separators=(",", ":")))
""",
        """
from stickanimator.io.stickfile import StickFileError, read_project
try:
    read_project(tmp / 'p.stick')
except StickFileError as e:
    print('refused:', e)
""",
    ),
    "export_longest": (
        "`export -o frames.json` of the longest animation (36,000 frames, a key every 15)",
        """
from stickanimator.api import Animation
from stickanimator.core.project import MAX_DURATION_FRAMES
from tests.core.figures import figure
anim = Animation.new(duration_frames=MAX_DURATION_FRAMES)
for f in range(0, MAX_DURATION_FRAMES, 15):
    anim.set_key(f, figure(-60 + (f // 15) % 7 * 20))
anim.save(tmp / "long.stick")
""",
        "from stickanimator.cli import main; print('exit', main(['export', str(tmp / 'long.stick'), '-o', str(tmp / 'f.json')]))",
    ),
    "stick_200mb": (
        "a 200 MB .stick (under the old 256 MB cap), refused before reading",
        "(tmp / 'p.stick').write_bytes(b' ' * (200 << 20))",
        """
from stickanimator.io.stickfile import StickFileError, read_project
try:
    read_project(tmp / 'p.stick')
except StickFileError as e:
    print('refused:', e)
""",
    ),
    "md5_700kb": (
        "700 KB of MD5 text that made the old regexes quadratic (>150 s)",
        """
from tests.io.hostile import MD5_TRIANGLE
text = MD5_TRIANGLE + "mesh {\\n vert 0 ( 0 0 ) 0 1\\n" * 25_000
(tmp / "a.md5mesh").write_text(text[: 700_000])
""",
        """
from stickanimator.io.avatar import AvatarError, load_avatar
try:
    load_avatar(tmp / 'a.md5mesh')
except AvatarError as e:
    print('refused:', e)
""",
    ),
    "md5_weight_count": (
        "an MD5 vertex claiming 10 million weights (7.1 GB before)",
        """
from tests.io.hostile import MD5_TRIANGLE
(tmp / "a.md5mesh").write_text(MD5_TRIANGLE.replace("2 2\\n", "2 9999999\\n", 1))
""",
        """
from stickanimator.io.avatar import AvatarError, load_avatar
try:
    load_avatar(tmp / 'a.md5mesh')
except AvatarError as e:
    print('refused:', e)
""",
    ),
    "gltf_count_2_31": (
        "a glTF accessor with no bufferView and count 2^31 (24 GiB before)",
        """
from tests.io.hostile import skinned_triangle, write_gltf
doc, blob = skinned_triangle()
doc["accessors"][0].update(bufferView=None, count=2**31)
write_gltf(tmp, doc, blob)
""",
        """
from stickanimator.io.avatar import AvatarError, load_avatar
try:
    load_avatar(tmp / 'hero.gltf')
except AvatarError as e:
    print('refused:', e)
""",
    ),
    "gltf_20k_joints": (
        "a glTF with 20,000 skin joints of one name (the limit), loaded",
        """
from tests.io.hostile import skinned_triangle, write_gltf
doc, blob = skinned_triangle()
n = 20_000
doc["nodes"] = [{"name": "bone", "children": [i + 1]} for i in range(n - 1)] + [{"name": "bone"}]
doc["nodes"] = [dict(d, children=[]) if "children" in d else d for d in doc["nodes"]]
doc["nodes"][0]["children"] = list(range(1, n))
doc["nodes"].append({"name": "Body", "mesh": 0, "skin": 0})
doc["skins"] = [{"joints": list(range(n))}]
write_gltf(tmp, doc, blob)
""",
        "from stickanimator.io.avatar import load_avatar; print(load_avatar(tmp / 'hero.gltf').skeleton.n_joints, 'joints')",
    ),
    "texture_bomb": (
        "a 12 KB PNG of 10000 x 10000 pixels as a texture (1.9 GB before), refused",
        """
from PIL import Image
from tests.io.hostile import skinned_triangle, with_texture, write_gltf
Image.new("1", (10_000, 10_000)).save(tmp / "bomb.png")
doc, blob = skinned_triangle()
write_gltf(tmp, with_texture(doc, "bomb.png"), blob)
""",
        """
from stickanimator.io.avatar import AvatarError, load_avatar
try:
    load_avatar(tmp / 'hero.gltf')
except AvatarError as e:
    print('refused:', e)
""",
    ),
}

_CHILD = """
import resource, sys, time
from pathlib import Path
tmp = Path(sys.argv[1])
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
import stickanimator.io.avatar, stickanimator.io.stickfile, numpy, scipy.spatial.transform, pygltflib
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
t = time.perf_counter()
{code}
dt = time.perf_counter() - t
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print("RESULT", dt, before, peak)
"""


def measure(name: str) -> dict:
    what, setup, code = CASES[name]
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run(
            [sys.executable, "-c", f"from pathlib import Path; tmp = Path({tmp!r})\n"
             + textwrap.dedent(setup)], check=True, cwd=ROOT,
        )  # fmt: skip
        run = subprocess.run(
            [sys.executable, "-c", _CHILD.format(code=textwrap.dedent(code)), tmp],
            capture_output=True, text=True, cwd=ROOT, timeout=1800,
        )  # fmt: skip
    if run.returncode != 0:
        raise RuntimeError(run.stderr)
    lines = run.stdout.strip().splitlines()
    _, dt, before, peak = lines[-1].split()
    return {
        "case": name,
        "what": what,
        "seconds": round(float(dt), 3),
        "peak_mb": round(int(peak) / 1024),
        "growth_mb": round((int(peak) - int(before)) / 1024),
        "output": " | ".join(lines[:-1])[:200],
    }


def main(names: list[str]) -> None:
    for name in names or list(CASES):
        print(json.dumps(measure(name), ensure_ascii=False), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
