"""Find a humanoid's torso, arms, legs and head in any skeleton.

Three ways, tried in order: the file's own humanoid map (VRM), the bone names of the common
conventions (Mixamo, Unity/VRM, Blender, MotionBuilder/CMU, 3ds Max Biped, numbered
`arm_joint_L_1`), and the hierarchy's shape (the original StickAnimator's rule: the five
largest unbranched chains). Names only say which chain is an arm or a leg; left and right are
always decided by position (left = +x on an avatar facing +z), because that is what makes the
drawing's left arm move the arm the viewer sees on the left of the screen, and because some
files (Bob.md5mesh) label their sides mirrored. Every result passes the same plausibility
checks, which is what refuses a quadruped whose bones happen to be called `LeftUpperArm`.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .skeleton import Avatar, Skeleton

ROLES: tuple[str, ...] = ("torso", "left_arm", "right_arm", "left_leg", "right_leg", "head")
LIMBS: tuple[str, ...] = ("left_arm", "right_arm", "left_leg", "right_leg")


class NotHumanoidError(ValueError):
    """The skeleton is not a humanoid. `reason` is a short clause ("found 1 leg chain")."""

    def __init__(self, reason: str) -> None:
        self.reason = reason
        super().__init__(f"This skeleton is not a humanoid: {reason}.")


@dataclass(frozen=True)
class Mapping:
    """Role -> joint indices. torso: pelvis to head; arms: upper arm to hand; legs: upper leg
    to foot (ankle); head: one joint. `method` says how it was found."""

    torso: tuple[int, ...]
    left_arm: tuple[int, ...]
    right_arm: tuple[int, ...]
    left_leg: tuple[int, ...]
    right_leg: tuple[int, ...]
    head: tuple[int, ...]
    method: str = "names"
    #: role -> how sure detection is (0..1) and why, for `inspect` and the mapping editor
    confidence: dict[str, float] = field(default_factory=dict, compare=False, hash=False)
    reasons: dict[str, str] = field(default_factory=dict, compare=False, hash=False)
    #: role -> other chains detection considered (best first), for the mapping editor
    candidates: dict[str, list[tuple[int, ...]]] = field(
        default_factory=dict, compare=False, hash=False
    )

    def chains(self) -> dict[str, tuple[int, ...]]:
        return {role: getattr(self, role) for role in ROLES}

    def names(self, skeleton: Skeleton) -> dict[str, list[str]]:
        """Role -> joint names, the form kept in projects and shown by `inspect`."""
        return {role: [skeleton.names[j] for j in chain] for role, chain in self.chains().items()}


# -- names ------------------------------------------------------------------------------------
_TOKEN = re.compile(r"[A-Z]+(?=[A-Z][a-z])|[A-Z]?[a-z]+|[A-Z]+|\d+")
_NOISE = {
    "mixamorig",
    "mixamorig1",
    "j",
    "bip",
    "bip01",
    "bip001",
    "b",
    "def",
    "jnt",
    "joint",
    "bone",
    "c",
    "sk",
}
_SIDES = {"l": "left", "left": "left", "r": "right", "right": "right"}
_HELPER_WORDS = (
    "ik",
    "pole",
    "target",
    "socket",
    "attach",
    "prop",
    "weapon",
    "sword",
    "sheath",
    "lamp",
    "lantern",
    "shield",
    "helper",
    "ctrl",
    "control",
    "nub",
    "end",
    "null",
    "grip",
    "fk",
    "tweak",
    "mch",
    "org",
    "mstr",
    "parent",
    "stretch",
    "orient",
    "aim",
    "tracker",
    "look",
)
#: Words of segment bones (Daz `lShldrBend`/`lShldrTwist`, Unreal `upperarm_twist_01_l`):
#: dropped from the base word, so a segment counts as part of its limb bone.
_SEGMENT_WORDS = {"bend", "twist", "roll", "share"}

#: Slot -> base names in order of preference (first match wins).
_ARM_UPPER = ("upperarm", "uparm", "humerus", "shldr", "arm")
_ARM_LOWER = ("lowerarm", "forearm", "loarm", "elbow", "radius", "ulna")
_ARM_END = ("hand", "wrist")
_LEG_UPPER = ("upperleg", "upleg", "thigh", "femur", "hip", "leg")
_LEG_LOWER = ("lowerleg", "leg", "shin", "calf", "knee", "loleg", "tibia")
_LEG_END = ("foot", "ankle")
_PELVIS = ("hips", "pelvis", "hip", "torso", "root")
_VRM_CHAINS = {
    "arm": ("UpperArm", "LowerArm", "Hand"),
    "leg": ("UpperLeg", "LowerLeg", "Foot"),
}


@dataclass(frozen=True)
class _Name:
    side: str | None
    base: str
    number: int | None


def parse_name(name: str) -> _Name:
    """Split a bone name into side, base word and trailing number:
    'mixamorig:LeftUpLeg' -> (left, 'upleg'), 'arm_joint_L_1' -> (left, 'arm', 1)."""
    tail = re.split(r"[:|]", name)[-1]
    tokens = [t for part in re.split(r"[_.\s\-]+", tail) for t in _TOKEN.findall(part)]
    side: str | None = None
    words: list[str] = []
    number: int | None = None
    after_noise = False
    for tok in tokens:
        low = tok.lower()
        if low in _SIDES and side is None:
            side = _SIDES[low]
        elif tok.isdigit():
            if not after_noise and number is None:  # "Bip01": the digits belong to the prefix
                number = int(tok)
        elif low not in _NOISE and not (words and low in _SEGMENT_WORDS):
            words.append(low)
        after_noise = low in _NOISE
    return _Name(side, "".join(words), number)


def _is_helper(name: str) -> bool:
    tail = re.split(r"[:|]", name)[-1]
    words = [t.lower() for t in _TOKEN.findall(tail)] + [tail.lower()]
    return any(w in _HELPER_WORDS or w.startswith(("ik", "pole")) and len(w) <= 6 for w in words)


def _ancestors(parents: np.ndarray, j: int) -> list[int]:
    out = []
    while j >= 0:
        out.append(j)
        j = int(parents[j])
    return out


def _path(parents: np.ndarray, top: int, bottom: int) -> list[int] | None:
    """Joints from `top` down to `bottom`, or None when top is not an ancestor of bottom."""
    chain = _ancestors(parents, bottom)
    if top not in chain:
        return None
    return chain[: chain.index(top) + 1][::-1]


def _depths(parents: np.ndarray) -> np.ndarray:
    depth = np.zeros(len(parents), dtype=np.int64)
    for j, p in enumerate(parents):
        depth[j] = 0 if p < 0 else depth[p] + 1
    return depth


def _limb_by_names(
    parsed: list[_Name],
    parents: np.ndarray,
    depth: np.ndarray,
    usable: np.ndarray,
    side: str,
    stem: str,
    upper: tuple[str, ...],
    lower: tuple[str, ...],
    end: tuple[str, ...],
) -> list[tuple[int, ...]]:
    """Candidate chains for one limb by names, best first: (upper, lower, hand/foot), or
    (upper, lower) when the limb has no hand bone, or (upper, hand) for a one-bone limb."""

    def cands(base: str, below: int | None = None) -> list[int]:
        out = [
            j
            for j, n in enumerate(parsed)
            if usable[j] and n.side == side and n.base == base and j != below
        ]
        if below is not None:
            out = [j for j in out if _path(parents, below, j)]
        return sorted(out, key=lambda j: depth[j])

    # numbered style: arm_joint_L_1, _2, _3 (upper arm, forearm, hand)
    numbered = sorted(
        (n.number, j)
        for j, n in enumerate(parsed)
        if usable[j] and n.side == side and n.base == stem and n.number is not None
    )
    found: list[tuple[int, ...]] = []
    if len(numbered) >= 3:
        chain = tuple(j for _, j in numbered[:3])
        if _path(parents, chain[0], chain[1]) and _path(parents, chain[1], chain[2]):
            found.append(chain)
    for top_base in upper:
        for top in cands(top_base):
            for mid_base in lower:
                for mid in cands(mid_base, below=top):
                    # of a wrist and a hand joint, the one nearer the body takes the drawn hand
                    tips = [c[0] for c in (cands(b, below=mid) for b in end) if c]
                    if not tips:
                        # an IK rig's foot hangs off the root, not the shin: still the leg's end
                        tips = [c[0] for c in (cands(b) for b in end) if c and c[0] != mid]
                    if tips:
                        found.append((top, mid, min(tips, key=lambda j: depth[j])))
                    else:
                        found.append((top, mid))
            if not found:
                tips = [c[0] for c in (cands(b, below=top) for b in end) if c]
                if tips:
                    found.append((top, min(tips, key=lambda j: depth[j])))
        if found:
            break
    # complete chains first, then by how high up the chain starts
    found.sort(key=lambda c: (-len(c), depth[c[0]]))
    unique: list[tuple[int, ...]] = []
    for c in found:
        if c not in unique:
            unique.append(c)
    return unique


def _full_path(
    parents: np.ndarray, chain: tuple[int, ...], positions: np.ndarray
) -> tuple[int, ...]:
    """The chain with every joint between its named joints (twist segments such as
    `upper_arm.L.001` join it), zero-length bones dropped."""
    out: list[int] = [chain[0]]
    for a, b in zip(chain, chain[1:], strict=False):
        out += (_path(parents, a, b) or [a, b])[1:]
    return _clean_chain(out, positions)


def _clean_chain(chain: list[int], positions: np.ndarray, fraction: float = 0.0) -> tuple[int, ...]:
    """Drop joints that sit on their successor (zero-length bones have no direction); with
    `fraction`, also bones shorter than that fraction of the chain (a spine's aim helpers)."""
    out = [chain[0]]
    scale = max(float(np.ptp(positions, axis=0).max()), 1e-9)
    total = float(np.linalg.norm(np.diff(positions[chain], axis=0), axis=1).sum())
    least = max(1e-6 * scale, fraction * total)
    for j in chain[1:]:
        if np.linalg.norm(positions[j] - positions[out[-1]]) > least:
            out.append(j)
        elif j == chain[-1] and len(out) > 1:
            out[-1] = j  # the chain's end joint stays: it is the named one
    return tuple(out)


def _head_above(
    parents: np.ndarray,
    shoulders: int,
    arms: list[tuple[int, ...]],
    positions: np.ndarray,
    usable: np.ndarray,
) -> int:
    """The head when no bone is called head or neck: from the arms' common joint, follow the
    child that is not an arm and reaches highest, to its end (a metarig's `spine.006`)."""
    arm_roots = {j for a in arms for j in _path(parents, shoulders, a[0]) or []} - {shoulders}
    j = shoulders
    while True:
        kids = [
            int(c)
            for c in np.flatnonzero(parents == j)
            if int(c) not in arm_roots and usable[int(c)]
        ]
        if not kids:
            return j
        j = max(kids, key=lambda c: positions[c, 1])


def _torso_by_names(
    parsed: list[_Name],
    parents: np.ndarray,
    depth: np.ndarray,
    positions: np.ndarray,
    usable: np.ndarray,
    limbs: dict[str, tuple[int, ...]],
) -> tuple[tuple[int, ...], int, str] | None:
    """(torso chain, head joint, how it was found) from names, else from the limbs."""
    how = "bones named as pelvis and head"
    heads = [j for j, n in enumerate(parsed) if usable[j] and n.base == "head" and n.side is None]
    if not heads:
        necks = sorted(
            (n.number or 0, j)
            for j, n in enumerate(parsed)
            if usable[j] and n.base == "neck" and n.side is None
        )
        heads = [necks[-1][1]] if necks else []
        how = "the highest neck bone"
    if not heads:
        arms = [limbs["left_arm"], limbs["right_arm"]]
        shoulders = _lca(parents, arms[0][0], arms[1][0])
        if shoulders < 0:
            return None
        heads = [_head_above(parents, shoulders, arms, positions, usable)]
        how = "the bones above the arms (no bone is called head)"
    head = min(heads, key=lambda j: depth[j])
    pelvises: list[int] = []
    for base in _PELVIS:
        pelvises += [
            j
            for _, _, j in sorted(
                (n.number or 0, depth[j], j)
                for j, n in enumerate(parsed)
                if usable[j] and n.base == base and n.side is None
            )
        ]
    hips = _lca(parents, limbs["left_leg"][0], limbs["right_leg"][0])
    if hips >= 0:
        pelvises.append(hips)
    for j in pelvises:
        path = _path(parents, j, head)
        if path and len(path) >= 2:
            if j == hips and j not in pelvises[:-1]:
                how += "; the pelvis is where the legs meet"
            return _clean_chain(path, positions, fraction=0.02), head, how
    return None


def _by_names(
    skeleton: Skeleton, positions: np.ndarray, deforming: np.ndarray | None
) -> dict[str, Any] | None:
    parsed = [parse_name(n) for n in skeleton.names]
    parents, depth = skeleton.parents, _depths(skeleton.parents)
    usable = np.array([not _is_helper(n) for n in skeleton.names])
    if deforming is not None and deforming.any():
        # bones that move no vertex (IK targets, controls, FK/IK copies) are never limbs
        usable &= deforming | _carries_deforming(skeleton, deforming)
    limbs: dict[str, tuple[int, ...]] = {}
    alternatives: dict[str, list[tuple[int, ...]]] = {}
    for side in ("left", "right"):
        for limb, bases in (
            ("arm", (_ARM_UPPER, _ARM_LOWER, _ARM_END)),
            ("leg", (_LEG_UPPER, _LEG_LOWER, _LEG_END)),
        ):
            found = _limb_by_names(parsed, parents, depth, usable, side, limb, *bases)
            if not found:
                return None
            limbs[f"{side}_{limb}"] = _full_path(parents, found[0], positions)
            alternatives[f"{side}_{limb}"] = [_full_path(parents, c, positions) for c in found[1:]]
    torso = _torso_by_names(parsed, parents, depth, positions, usable, limbs)
    if torso is None:
        return None
    reasons = {
        role: "bone names " + ", ".join(skeleton.names[j] for j in chain)
        for role, chain in limbs.items()
    }
    reasons["torso"] = torso[2]
    reasons["head"] = torso[2]
    confidence = {role: 0.9 if len(chain) >= 3 else 0.7 for role, chain in limbs.items()}
    confidence.update(torso=0.9 if "named" in torso[2] else 0.7)
    confidence["head"] = confidence["torso"]
    for role, chain in limbs.items():
        if len(chain) < 3:
            reasons[role] += " (one bone: follows the drawn limb from its root to its end)"
    return {
        "torso": torso[0],
        "head": (torso[1],),
        **limbs,
        "_reasons": reasons,
        "_confidence": confidence,
        "_candidates": alternatives,
    }


def _carries_deforming(skeleton: Skeleton, deforming: np.ndarray) -> np.ndarray:
    """(J,) bool: joints with a deforming joint below them (a spine's non-deforming waist)."""
    below = deforming.copy()
    for j in range(skeleton.n_joints - 1, 0, -1):
        p = skeleton.parents[j]
        if p >= 0 and below[j]:
            below[p] = True
    return below


def _by_vrm(
    named: dict[str, int], skeleton: Skeleton, positions
) -> dict[str, tuple[int, ...]] | None:
    need = ["hips", "head"] + [
        f"{s}{b}" for s in ("left", "right") for bs in _VRM_CHAINS.values() for b in bs
    ]
    if any(k not in named for k in need):
        return None
    torso = _path(skeleton.parents, named["hips"], named["head"])
    if torso is None:
        return None
    out: dict[str, Any] = {"torso": _clean_chain(torso, positions), "head": (named["head"],)}
    for side in ("left", "right"):
        for limb, bones in _VRM_CHAINS.items():
            out[f"{side}_{limb}"] = tuple(named[f"{side}{b}"] for b in bones)
    out["_reasons"] = {role: "the file's VRM humanoid map" for role in ROLES}
    out["_confidence"] = {role: 1.0 for role in ROLES}
    return out


# -- hierarchy shape --------------------------------------------------------------------------
def relevant_joints(skeleton: Skeleton, deforming: np.ndarray | None) -> np.ndarray:
    """(J,) bool: joints that matter for the body's shape (deforming ones, helpers left out)."""
    return _relevant_tree(skeleton, deforming)[0]


def _relevant_tree(skeleton: Skeleton, deforming: np.ndarray | None):
    """Parents in the tree of joints that matter (deforming, not helpers), compressed."""
    n = skeleton.n_joints
    size = np.ones(n, dtype=np.int64)  # joints in each subtree
    for j in range(n - 1, 0, -1):
        if skeleton.parents[j] >= 0:
            size[skeleton.parents[j]] += size[j]
    helper = np.array([_is_helper(name) for name in skeleton.names])
    # a helper's descendants (a sword's tip) are helpers too, unless the "helper" holds most
    # of the skeleton (a root called "rig_ctrl" is not a prop)
    for j, p in enumerate(skeleton.parents):
        if p >= 0 and helper[p] and 2 * size[p] < n:
            helper[j] = True
    helper &= 2 * size < n
    keep = ~helper
    if deforming is not None and deforming.any():
        keep &= deforming
    rel_parent = np.full(skeleton.n_joints, -1, dtype=np.int64)
    for j, p in enumerate(skeleton.parents):
        while p >= 0 and not keep[p]:
            p = skeleton.parents[p]
        rel_parent[j] = p
    return keep, rel_parent


def _chains(keep: np.ndarray, rel_parent: np.ndarray) -> list[list[int]]:
    kept = [int(j) for j in np.flatnonzero(keep)]
    kids: dict[int, list[int]] = {j: [] for j in kept}
    for j in kept:
        if rel_parent[j] >= 0:
            kids[int(rel_parent[j])].append(j)

    def next_joint(j: int) -> int | None:
        inner = [c for c in kids[j] if kids[c]]
        if len(inner) == 1:
            return inner[0]  # leaf side-branches (twist bones, eyes) do not split a chain
        if not inner and len(kids[j]) == 1:
            return kids[j][0]
        return None

    chains, continued = [], set()
    for j in kids:
        n = next_joint(j)
        if n is not None:
            continued.add(n)
    for j in kids:
        if j in continued:
            continue
        chain = [j]
        while (n := next_joint(chain[-1])) is not None:
            chain.append(n)
        chains.append(chain)
    return chains


def _lca(parents: np.ndarray, a: int, b: int) -> int:
    up = set(_ancestors(parents, a))
    for j in _ancestors(parents, b):
        if j in up:
            return j
    return -1


def _by_shape(
    skeleton: Skeleton, positions: np.ndarray, deforming, tips: set[int] | None = None
) -> dict[str, Any]:
    keep, rel_parent = _relevant_tree(skeleton, deforming)
    chains = [c for c in _chains(keep, rel_parent) if len(c) >= 2]

    def length(c):
        return float(np.linalg.norm(np.diff(positions[c], axis=0), axis=1).sum())

    if len(chains) < 5:
        plural = "chain" if len(chains) == 1 else "chains"
        raise NotHumanoidError(
            f"found only {len(chains)} {plural} of bones, and a humanoid needs a torso, two arms and two legs"
        )
    chains.sort(key=length, reverse=True)
    five = chains[:5]
    # how clearly the five stand out: a sixth chain nearly as long as the fifth makes it a guess
    rival = length(chains[5]) / max(length(five[4]), 1e-12) if len(chains) > 5 else 0.0
    sure = round(0.7 * (1.0 - 0.5 * min(rival, 1.0)), 2)
    centres = np.array([positions[c].mean(axis=0) for c in five])
    t = int(np.argmin(np.linalg.norm(centres - centres.mean(axis=0), axis=1)))
    others = [k for k in range(5) if k != t]
    above = [five[k] for k in others if centres[k, 1] > centres[t, 1]]
    below = [five[k] for k in others if centres[k, 1] <= centres[t, 1]]
    if len(below) != 2:
        plural = "chain" if len(below) == 1 else "chains"
        raise NotHumanoidError(f"found {len(below)} leg {plural} below the torso")
    if len(above) != 2:
        plural = "chain" if len(above) == 1 else "chains"
        raise NotHumanoidError(f"found {len(above)} arm {plural} above the hips")
    mid_x = positions[five[t], 0].mean()

    def limb(chain: list[int], arm: bool) -> tuple[int, ...]:
        # a clavicle or a hip-offset bone starts at the midline; the limb starts after it
        x0 = abs(positions[chain[0], 0] - mid_x)
        ref = (
            abs(positions[chain[-1], 0] - mid_x) * 0.15
            if arm
            else abs(positions[chain[1], 0] - mid_x) * 0.5
        )
        if len(chain) >= 4 and x0 < ref:
            chain = chain[1:]
        return tuple(chain[:3])  # upper, lower, hand/foot: fingers, toes and feet left out

    arms = [limb(c, True) for c in above]
    legs = [limb(c, False) for c in below]
    parents = skeleton.parents
    pelvis = _lca(parents, legs[0][0], legs[1][0])
    shoulders = _lca(parents, arms[0][0], arms[1][0])
    if pelvis < 0 or shoulders < 0:
        raise NotHumanoidError("its arms and legs do not hang from one body")
    # the head: the highest chain hanging from the shoulders that is not an arm
    arm_joints = {j for a in arms for j in _path(parents, shoulders, a[0]) or []} - {shoulders}
    tops = [
        j
        for j in np.flatnonzero(keep)
        if j not in arm_joints and j not in (tips or ()) and _path(parents, shoulders, int(j))
    ]
    head = int(max(tops, key=lambda j: positions[j, 1])) if tops else shoulders
    torso = _path(parents, pelvis, head)
    if torso is None or len(torso) < 2:
        raise NotHumanoidError("found no spine between the hips and the head")
    why = f"the hierarchy's shape: {{}} of the five longest chains ({len(chains)} in all)"
    reasons = {
        "torso": why.format("the central one"),
        "head": "the highest joint above the arms that is not in an arm",
        "arm": why.format("one of the two above the torso"),
        "leg": why.format("one of the two below the torso"),
    }
    rivals = [tuple(c[:3]) for c in chains[5:8]]
    return {
        "torso": _clean_chain(torso, positions),
        "head": (head,),
        "arms": arms,
        "legs": legs,
        "_reasons": {
            **{c: reasons["arm"] for c in arms},
            **{c: reasons["leg"] for c in legs},
            "torso": reasons["torso"],
            "head": reasons["head"],
        },
        "_confidence": {"all": sure},
        "_candidates": {"arm": rivals, "leg": rivals},
    }


# -- assembly and checks ----------------------------------------------------------------------
def _sided(
    chains: list[tuple[int, ...]], positions: np.ndarray
) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """(left, right): left is the chain further toward +x."""
    a, b = chains
    xa, xb = positions[list(a), 0].mean(), positions[list(b), 0].mean()
    return (a, b) if xa >= xb else (b, a)


def check_humanoid(mapping: Mapping, positions: np.ndarray) -> None:
    """Raise NotHumanoidError unless the mapped chains stand like a person in the rest pose:
    an upright spine, legs reaching down from the hips, arms hanging from above the hips."""
    torso = positions[list(mapping.torso)]
    pelvis, head = torso[0], torso[-1]
    span = np.linalg.norm(head - pelvis)
    if span == 0 or (head[1] - pelvis[1]) < 0.6 * span:
        raise NotHumanoidError(
            "its spine is not upright from the hips to the head (is it a quadruped?)"
        )
    for role in ("left_leg", "right_leg"):
        leg = positions[list(getattr(mapping, role))]
        leg_len = np.linalg.norm(np.diff(leg, axis=0), axis=1).sum()
        if len(leg) < 2 or leg[-1, 1] > pelvis[1] - 0.5 * leg_len:
            raise NotHumanoidError(
                f"its {role.replace('_', ' ')} does not reach down from the hips"
            )
    for role in ("left_arm", "right_arm"):
        arm = positions[list(getattr(mapping, role))]
        if len(arm) < 2 or arm[0, 1] < pelvis[1] + 0.4 * (head[1] - pelvis[1]):
            raise NotHumanoidError(f"its {role.replace('_', ' ')} does not start above the hips")
    l_x = positions[list(mapping.left_arm), 0].mean() - positions[list(mapping.right_arm), 0].mean()
    if l_x <= 0:
        raise NotHumanoidError("its arms are not on either side of the body")


def _finish(found: dict, positions: np.ndarray, method: str) -> Mapping:
    if "arms" in found:
        arms, legs = found["arms"], found["legs"]
    else:
        arms = [found["left_arm"], found["right_arm"]]
        legs = [found["left_leg"], found["right_leg"]]
    left_arm, right_arm = _sided(arms, positions)
    left_leg, right_leg = _sided(legs, positions)
    sided = {"left_arm": left_arm, "right_arm": right_arm, "left_leg": left_leg}
    sided["right_leg"] = right_leg
    # reasons were given per chain (names say a side, position decides it): follow the chains
    given_r, given_c = found.get("_reasons", {}), found.get("_confidence", {})
    given_k = found.get("_candidates", {})
    by_chain = {tuple(found[r]): r for r in LIMBS if r in found}
    reasons, confidence, candidates = {}, {}, {}
    for role in ROLES:
        chain = tuple(sided.get(role, found.get(role, ())))
        src = by_chain.get(chain, role)
        limb = "arm" if "arm" in role else "leg" if "leg" in role else role
        reasons[role] = given_r.get(src, given_r.get(chain, given_r.get(role, method)))
        confidence[role] = float(given_c.get(src, given_c.get(role, given_c.get("all", 0.5))))
        candidates[role] = list(given_k.get(src, given_k.get(limb, [])))
    mapping = Mapping(
        torso=tuple(int(j) for j in found["torso"]),
        left_arm=tuple(int(j) for j in left_arm),
        right_arm=tuple(int(j) for j in right_arm),
        left_leg=tuple(int(j) for j in left_leg),
        right_leg=tuple(int(j) for j in right_leg),
        head=tuple(int(j) for j in found["head"]),
        method=method,
        confidence=confidence,
        reasons=reasons,
        candidates=candidates,
    )
    check_humanoid(mapping, positions)
    return mapping


def detect_mapping(avatar_or_skeleton: Avatar | Skeleton) -> Mapping:
    """The role -> joints mapping of a humanoid, or NotHumanoidError with the reason."""
    if isinstance(avatar_or_skeleton, Avatar):
        skeleton = avatar_or_skeleton.skeleton
        named = avatar_or_skeleton.named_mapping
        deforming = avatar_or_skeleton.deforming_joints() if avatar_or_skeleton.meshes else None
        tips = avatar_or_skeleton.tip_joints
    else:
        skeleton, named, deforming, tips = avatar_or_skeleton, None, None, set()
    if skeleton.n_joints < 5:
        raise NotHumanoidError(f"it has only {skeleton.n_joints} joints")
    positions = skeleton.rest_world_positions()
    keep, _ = _relevant_tree(skeleton, deforming)
    body = positions[keep] if keep.sum() >= 5 else positions
    extent = np.ptp(body, axis=0)
    if extent[2] > extent[1]:
        raise NotHumanoidError(
            "its skeleton is longer front to back than it is tall (is it a quadruped?)"
        )
    if named:
        found = _by_vrm(named, skeleton, positions)
        if found is not None:
            return _finish(found, positions, "vrm")
    found = _by_names(skeleton, positions, deforming)
    if found is not None:
        try:
            return _finish(found, positions, "names")
        except NotHumanoidError as named_error:
            # names that do not stand like a person: the shape may still; else say why
            try:
                return _finish(
                    _by_shape(skeleton, positions, deforming, tips), positions, "hierarchy"
                )
            except NotHumanoidError:
                raise named_error from None
    return _finish(_by_shape(skeleton, positions, deforming, tips), positions, "hierarchy")


def apply_overrides(mapping: Mapping | None, skeleton: Skeleton, overrides: dict) -> Mapping:
    """The mapping with the project's `{role: [joint names]}` overrides applied. Each chain
    must run from the torso outward (each joint below the previous one)."""
    chains = mapping.chains() if mapping is not None else {}
    for role, names in (overrides or {}).items():
        if role not in ROLES:
            raise NotHumanoidError(f"'{role}' is not a role (use {', '.join(ROLES)})")
        if isinstance(names, str):
            names = [names]
        idx = []
        for name in names:
            if name not in skeleton.names:
                raise NotHumanoidError(
                    f"the {role} override names a joint '{name}' the skeleton does not have"
                )
            idx.append(skeleton.names.index(name))
        need = 1 if role == "head" else 2
        if len(idx) < need:
            raise NotHumanoidError(f"the {role} override needs at least {need} joint names")
        for a, b in zip(idx, idx[1:], strict=False):
            if _path(skeleton.parents, a, b) is None or a == b:
                raise NotHumanoidError(
                    f"in the {role} override, {skeleton.names[b]} does not hang below {skeleton.names[a]}"
                )
        chains[role] = tuple(idx)
    missing = [r for r in ROLES if r not in chains]
    if missing:
        raise NotHumanoidError(f"the mapping has no {', '.join(missing)}")
    return _mapping_of(chains, method="override")


def _mapping_of(chains: dict[str, tuple[int, ...]], **extra: Any) -> Mapping:
    return Mapping(
        torso=chains["torso"],
        left_arm=chains["left_arm"],
        right_arm=chains["right_arm"],
        left_leg=chains["left_leg"],
        right_leg=chains["right_leg"],
        head=chains["head"],
        **extra,
    )


#: A limb end needs at least this many vertices mostly bound to it to get a direction from them.
_TIP_MIN_VERTICES = 4


def _bound_vertices(avatar: Avatar) -> tuple[np.ndarray, np.ndarray]:
    """Rest-pose vertices (N, 3) of all meshes and the joint each is mostly bound to (N,)
    (-1 where no joint holds half its weight)."""
    from .skinning import skin

    world = avatar.skeleton.rest_world_matrices()
    pts, owner = [], []
    for mesh in avatar.meshes:
        if not len(mesh.positions):
            continue
        k = np.argmax(mesh.weights, axis=1)
        rows = np.arange(len(k))
        best = mesh.joints[rows, k]
        pts.append(skin(mesh, world)[0])
        owner.append(np.where(mesh.weights[rows, k] >= 0.5, best, -1))
    if not pts:
        return np.zeros((0, 3)), np.zeros(0, dtype=np.int64)
    return np.concatenate(pts), np.concatenate(owner)


def _leaf_tip(
    avatar: Avatar, joint: int, bound: tuple[np.ndarray, np.ndarray] | None = None
) -> np.ndarray | None:
    """Where a leaf bone ends, from the vertices it deforms most: from the joint toward their
    centroid, as far as the farthest of them reaches along that line."""
    points, owner = bound if bound is not None else _bound_vertices(avatar)
    verts = points[owner == joint]
    if len(verts) < _TIP_MIN_VERTICES:
        return None
    origin = avatar.skeleton.rest_world_positions()[joint]
    d = verts.mean(axis=0) - origin
    if np.linalg.norm(d) <= 1e-9:
        return None
    d /= np.linalg.norm(d)
    reach = float(np.max((verts - origin) @ d))
    return origin + d * reach if reach > 0 else None


def _leaf_bones(avatar: Avatar) -> list[int]:
    """Deforming joints with no deforming joint below them (sockets and helpers below a bone
    do not give it a direction)."""
    sk = avatar.skeleton
    deforming = avatar.deforming_joints()
    below = np.zeros(sk.n_joints, dtype=bool)
    for j in range(sk.n_joints - 1, 0, -1):
        p = sk.parents[j]
        if p >= 0 and (deforming[j] or below[j]):
            below[p] = True
    return [int(j) for j in np.flatnonzero(deforming & ~below)]


def _with_tips(avatar: Avatar, tips: dict[int, np.ndarray]) -> tuple[Avatar, dict[int, int]]:
    """The avatar with a new leaf joint `<name>_tip` under each joint of `tips` (joint ->
    world point), deforming nothing; returns it and joint -> its tip's index."""
    from .skeleton import SkinnedMesh

    sk = avatar.skeleton
    world = sk.rest_world_matrices()
    names, parents = list(sk.names), list(sk.parents)
    t, r, s = list(sk.rest_translations), list(sk.rest_rotations), list(sk.rest_scales)
    made: dict[int, int] = {}
    for end, tip in tips.items():
        name = f"{names[end]}_tip"
        while name in names:
            name += "_"
        names.append(name)
        parents.append(end)
        t.append(np.linalg.solve(world[end], np.append(tip, 1.0))[:3])
        r.append(np.array([0.0, 0.0, 0.0, 1.0]))
        s.append(np.ones(3))
        made[end] = len(names) - 1
    skeleton = Skeleton(names, np.array(parents), np.array(t), np.array(r), np.array(s))
    extra = len(names) - sk.n_joints
    meshes = [
        SkinnedMesh(
            positions=m.positions,
            normals=m.normals,
            indices=m.indices,
            joints=m.joints,
            weights=m.weights,
            inverse_bind=np.concatenate([m.inverse_bind, np.tile(np.eye(4), (extra, 1, 1))]),
            base_color=m.base_color,
            uvs=m.uvs,
            texture=m.texture,
            name=m.name,
        )
        for m in avatar.meshes
    ]
    out = Avatar(
        avatar.name,
        avatar.source,
        skeleton,
        meshes,
        avatar.named_mapping,
        avatar.turned_degrees,
        avatar.facing_reason,
    )
    out.tip_joints = set(avatar.tip_joints) | set(made.values())
    return out, made


def complete_limbs(avatar: Avatar, mapping: Mapping) -> tuple[Avatar, Mapping]:
    """Make every limb a chain the retargeter can pose:

    - a hand or foot that does not hang below its limb (an IK rig's foot under the root) is
      hung below the limb's previous joint, keeping its rest pose, so it follows the limb;
    - a limb that ends in a leaf bone (no hand or foot joint, or a one-bone limb) gets an end
      point: a new joint at the tip of the vertices that leaf deforms, so the leaf bone follows
      the drawn limb's last part.

    The avatar and mapping are returned unchanged when no limb needs either."""
    from .skeleton import reparented

    moves = {
        chain[-1]: chain[-2]
        for chain in (getattr(mapping, r) for r in LIMBS)
        if len(chain) >= 2 and _path(avatar.skeleton.parents, chain[-2], chain[-1]) is None
    }
    if moves:
        avatar, new_index = reparented(avatar, moves)
        chains = {r: tuple(int(new_index[j]) for j in c) for r, c in mapping.chains().items()}
        mapping = _mapping_of(
            chains,
            method=mapping.method,
            confidence=dict(mapping.confidence),
            reasons={
                r: why
                + (
                    "; its end hangs off another bone and now follows the limb"
                    if r in LIMBS and getattr(mapping, r)[-1] in moves
                    else ""
                )
                for r, why in mapping.reasons.items()
            },
            candidates={
                r: [tuple(int(new_index[j]) for j in c) for c in cs]
                for r, cs in mapping.candidates.items()
            },
        )
    leaves = set(_leaf_bones(avatar))
    bound = _bound_vertices(avatar)
    tips: dict[int, np.ndarray] = {}
    for role in LIMBS:
        chain = getattr(mapping, role)
        end = chain[-1]
        if len(chain) >= 3 or end not in leaves:
            continue
        tip = _leaf_tip(avatar, end, bound)
        if tip is not None:
            tips[end] = tip
    if not tips:
        return avatar, mapping
    avatar, made = _with_tips(avatar, tips)
    chains = mapping.chains()
    reasons = dict(mapping.reasons)
    for role in LIMBS:
        if chains[role][-1] in made:
            chains[role] = (*chains[role], made[chains[role][-1]])
            reasons[role] = (
                reasons.get(role, "") + "; its last bone points where its vertices reach"
            )
    mapping = _mapping_of(
        chains,
        method=mapping.method,
        confidence=dict(mapping.confidence),
        reasons=reasons,
        candidates=dict(mapping.candidates),
    )
    return avatar, mapping


def find_humanoid(avatar: Avatar) -> tuple[Avatar, Mapping]:
    """Detect the mapping and complete the limbs (`complete_limbs`). A rig whose limbs are
    single leaf bones (no elbows or knees: the hierarchy has too few chains) is tried again
    with every such leaf given an end point from the vertices it deforms. Raises
    NotHumanoidError with the first reason when neither works."""
    try:
        return complete_limbs(avatar, detect_mapping(avatar))
    except NotHumanoidError as first:
        if not avatar.meshes or "chain" not in first.reason:
            raise
        leaves = _leaf_bones(avatar)
        bound = _bound_vertices(avatar)
        tips = {j: tip for j in leaves if (tip := _leaf_tip(avatar, j, bound)) is not None}
        if not tips:
            raise
        tipped, _ = _with_tips(avatar, tips)
        try:
            mapping = detect_mapping(tipped)
        except NotHumanoidError:
            raise first from None
        return complete_limbs(tipped, mapping)
