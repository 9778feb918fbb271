"""How often the facing guess is right on stick figures drawn as a user draws them
(`benchmarks/drawn_poses.py`): each pose's strokes go through the sketch's own stroke builder
(`core.strokes.build_pose`: limbs named by screen side at a first key, by the limb they
continue at the keys after), alone as a single key and in sequences of keys 15 frames apart,
and the evaluator's facing (`Evaluator.key_facing`) is compared with the facing the drawer
meant. Right: profile within 45° on the right side; front within 45° of facing the viewer.

Unlike benchmarks/facing_accuracy.py (mocap traced with the limbs' true names), the limbs here
are named as the app names drawn strokes. No threshold is chosen on these drawings; they are a
check. Prints Markdown for docs/lifting.md.

    python benchmarks/facing_drawn.py            # the held-out drawings
    python benchmarks/facing_drawn.py --tuning   # benchmarks/drawn_poses_tuning.py
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks import drawn_poses, drawn_poses_tuning  # noqa: E402
from benchmarks.drawn_poses import dense  # noqa: E402
from stickanimator.core.animation import Evaluator  # noqa: E402
from stickanimator.core.facing import wrap_degrees  # noqa: E402
from stickanimator.core.pose import Pose  # noqa: E402
from stickanimator.core.strokes import build_pose, expected_pose  # noqa: E402

GAP = 15


def drawn(strokes, keys: dict[int, Pose] | None = None, frame: int = 0) -> Pose:
    """The key the sketch makes of `strokes` drawn at `frame` next to `keys`."""
    pose, results = build_pose(
        [dense(s) for s in strokes], expected=expected_pose(keys or {}, frame)
    )
    refused = [r.message for r in results if not r.accepted]
    if refused or not pose.is_complete:
        raise ValueError(f"the drawing was refused: {refused}")
    return pose


def right(yaw: float, meant: float) -> bool:
    return bool(abs(wrap_degrees(yaw - meant)) <= 45.0)


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--tuning", action="store_true", help="the tuning drawings instead")
    source = drawn_poses_tuning if p.parse_args().tuning else None
    poses = lambda: drawn_poses.poses(source)  # noqa: E731
    sequences = lambda: drawn_poses.sequences(source)  # noqa: E731
    print("| pose (one key) | meant | guessed | right |")
    print("|---|---|---|---|")
    single = {"profile": [], "front": []}
    for name, strokes, meant in poses():
        yaw = float(Evaluator({0: drawn(strokes)}, 30).key_facing[0])
        ok = right(yaw, meant)
        single["front" if meant == 0 else "profile"].append(ok)
        print(f"| {name} | {meant:+.0f}° | {yaw:+.0f}° | {'yes' if ok else '**no**'} |")
    print()
    seq = {}
    for first_set in (False, True):
        print(
            "| sequence (keys 15 frames apart"
            + (", the first key's facing set by the user" if first_set else "")
            + ") | meant | guessed per key | keys right |"
        )
        print("|---|---|---|---|")
        for name, key_strokes, meant in sequences():
            keys: dict[int, Pose] = {}
            for i, strokes in enumerate(key_strokes):
                keys[i * GAP] = drawn(strokes, keys, i * GAP)
            if first_set:
                keys[0] = keys[0].replace(facing=meant)
            yaw = Evaluator(keys, GAP * len(keys)).key_facing
            oks = [right(float(y), meant) for y in yaw[int(first_set) :]]
            group = seq.setdefault((first_set, "front" if meant == 0 else "profile"), [0, 0])
            group[0] += sum(oks)
            group[1] += len(oks)
            shown = ", ".join(f"{y:+.0f}°" for y in yaw)
            print(f"| {name} | {meant:+.0f}° | {shown} | {sum(oks)}/{len(oks)} |")
        print()
    for view in ("profile", "front"):
        ones = single[view]
        alone, after = seq[(False, view)], seq[(True, view)]
        print(
            f"- {view}: single keys {sum(ones)}/{len(ones)} right; keys of sequences "
            f"{alone[0]}/{alone[1]}; with the first key set, the keys after it {after[0]}/{after[1]}"
        )


if __name__ == "__main__":
    main()
