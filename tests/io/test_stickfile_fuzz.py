"""Fuzzing the .stick reader: any bytes, and mutations of valid files, give a Project or a
StickFileError with one sentence; never another exception, never a hang.

A few thousand cases by default; set STICK_FUZZ_EXAMPLES for more (e.g. 200000).
"""

from __future__ import annotations

import json
import os

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from stickanimator.core.pose import PART_NAMES, Pose
from stickanimator.core.project import AvatarRef, Project, Settings
from stickanimator.io import stickfile
from stickanimator.io.stickfile import StickFileError, dumps_project, loads_project

EXAMPLES = int(os.environ.get("STICK_FUZZ_EXAMPLES", "1000"))
FUZZ = settings(
    max_examples=EXAMPLES,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


def _valid_text() -> str:
    rng = np.random.default_rng(7)
    keys = {}
    for frame in (0, 10, 25):
        pose = Pose(head_radius=20.0, eyes=[0.5, -0.25])
        for name in PART_NAMES[: 2 + frame % 4]:
            pose = pose.with_part(name, rng.normal(0, 60, (5, 2)).round(2))
        keys[frame] = pose.with_depth("torso", 1, 1)
    project = Project(Settings(), AvatarRef("a.glb", {"head": ["Head"]}), keys, {"x": [1, "y"]})
    return dumps_project(project)


VALID = _valid_text()
VALID_RAW = json.loads(VALID)


def same_verdict_as_the_full_schema(data) -> None:
    """The reader's fast path (outline schema + bulk checks in Python) accepts exactly what
    the full shipped schema accepts."""
    try:
        raw = json.loads(data)
    except (ValueError, RecursionError):
        return
    if not isinstance(raw, dict):
        return
    full = stickfile._validator().is_valid(raw)
    fast = stickfile._outline_validator().is_valid(raw) and stickfile._first_bad_bulk(raw) is None
    assert full == fast, raw


def check(data) -> None:
    same_verdict_as_the_full_schema(data)
    try:
        project = loads_project(data)
    except StickFileError as error:
        text = str(error)
        assert text and "\n" not in text, repr(text)
    else:
        assert isinstance(project, Project)
        # whatever was accepted writes back and reads again to the same bytes
        text = dumps_project(project)
        assert dumps_project(loads_project(text)) == text


@FUZZ
@given(st.binary(max_size=2000))
def test_any_bytes(data):
    check(data)


@FUZZ
@given(
    st.text(alphabet=st.sampled_from(list('{}[]",:0123456789.-eE truefalsnNIity\\')), max_size=400)
)
def test_json_like_text(text):
    check(text)


@FUZZ
@given(st.data())
def test_byte_mutations_of_a_valid_file(data):
    raw = bytearray(VALID.encode())
    for _ in range(data.draw(st.integers(1, 8))):
        op = data.draw(st.sampled_from(["flip", "insert", "delete", "truncate"]))
        at = data.draw(st.integers(0, max(len(raw) - 1, 0)))
        if op == "flip" and raw:
            raw[at] = data.draw(st.integers(0, 255))
        elif op == "insert":
            raw[at:at] = data.draw(st.binary(min_size=1, max_size=8))
        elif op == "delete":
            del raw[at : at + data.draw(st.integers(1, 16))]
        else:
            del raw[at:]
    check(bytes(raw))


json_values = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-(10**6), 10**6)
    | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(max_size=8),
    lambda children: (
        st.lists(children, max_size=6) | st.dictionaries(st.text(max_size=8), children, max_size=6)
    ),
    max_leaves=20,
)


def _paths(value, prefix=()):
    yield prefix
    if isinstance(value, dict):
        for key, child in value.items():
            yield from _paths(child, prefix + (key,))
    elif isinstance(value, list):
        for i, child in enumerate(value):
            yield from _paths(child, prefix + (i,))


ALL_PATHS = [p for p in _paths(VALID_RAW) if p]


@FUZZ
@given(st.data())
def test_structural_mutations_of_a_valid_file(data):
    raw = json.loads(VALID)
    for _ in range(data.draw(st.integers(1, 3))):
        path = data.draw(st.sampled_from(ALL_PATHS))
        parent = raw
        try:
            for item in path[:-1]:
                parent = parent[item]
            op = data.draw(st.sampled_from(["replace", "delete", "add"]))
            if op == "replace":
                parent[path[-1]] = data.draw(json_values)
            elif op == "delete":
                del parent[path[-1]]
            elif isinstance(parent, dict):
                parent[data.draw(st.text(max_size=8))] = data.draw(json_values)
            else:
                parent.append(data.draw(json_values))
        except (KeyError, IndexError, TypeError, AttributeError):
            continue  # an earlier mutation removed or replaced this path
    check(json.dumps(raw))


numbers = st.one_of(
    st.integers(-(10**7), 10**7),
    st.floats(-2e6, 2e6, allow_nan=False),
    st.sampled_from([-1, 0, 1, -1.0, 0.0, 1.0, True, False, 1e6, -1e6, 1000001]),
)
leaf = st.one_of(numbers, json_values)
point_like = st.one_of(
    leaf, st.lists(leaf, min_size=1, max_size=3), st.lists(numbers, min_size=2, max_size=2)
)
points_like = st.one_of(
    st.lists(point_like, min_size=4, max_size=6),
    st.lists(st.lists(numbers, min_size=2, max_size=2), min_size=5, max_size=5),
    leaf,
)
flags_like = st.one_of(
    st.lists(leaf, min_size=3, max_size=5), st.lists(numbers, min_size=4, max_size=4)
)


@FUZZ
@given(points_like, flags_like, st.sampled_from(PART_NAMES))
def test_bulk_check_agrees_with_the_schema(points, flags, part):
    raw = json.loads(VALID)
    raw["keyframes"][1]["parts"][part] = points
    raw["keyframes"][2]["depth"][part] = flags
    check(json.dumps(raw))
