"""The per-key facing of `.stick` version 2, and the migration of version 1 files."""

from __future__ import annotations

import json

import numpy as np
import pytest

from stickanimator.core.pose import Pose
from stickanimator.core.project import Project
from stickanimator.io.stickfile import StickFileError, dumps_project, loads_project


def _v1_text() -> str:
    raw = json.loads(dumps_project(Project(keys={0: Pose(), 12: Pose()})))
    raw["version"] = 1
    for key in raw["keyframes"]:
        del key["facing"]
    return json.dumps(raw)


def test_a_version_1_file_is_migrated_with_every_facing_guessed():
    project = loads_project(_v1_text())
    assert [p.facing for p in project.keys.values()] == [None, None]
    written = json.loads(dumps_project(project))
    assert written["version"] == 2
    assert [k["facing"] for k in written["keyframes"]] == [None, None]


@pytest.mark.parametrize("yaw", [0.0, 45.0, 90.0, 180.0, -90.0, -45.0, None])
def test_facing_round_trips_to_the_same_bytes(yaw):
    pose = Pose().with_part("torso", np.c_[np.zeros(5), np.linspace(95, 0, 5)]).with_facing(yaw)
    text = dumps_project(Project(keys={5: pose}))
    back = loads_project(text)
    assert back.keys[5].facing == yaw
    assert dumps_project(back) == text


@pytest.mark.parametrize(
    "value, words",
    [("left", "keyframes[0].facing"), (400, "keyframes[0].facing"), (True, "keyframes[0].facing")],
)
def test_a_bad_facing_is_refused_with_its_field(value, words):
    raw = json.loads(dumps_project(Project(keys={0: Pose()})))
    raw["keyframes"][0]["facing"] = value
    with pytest.raises(StickFileError) as caught:
        loads_project(json.dumps(raw))
    assert words in str(caught.value)
