"""Stick-figure keys traced from body landmarks (a photo or the frames of a video).

The landmarks are MediaPipe BlazePose's 33 (`io/pose_detect.py` finds them); this module knows
only their numbering and axes, so another detector that fills the same arrays can replace it.

Per frame, a key is made as a user would draw it over the picture:
- the torso from the head through the shoulders' midpoint (torso point 1, where the arms hang)
  to the hips' midpoint (point 4), points 2-3 spread evenly between shoulders and hips;
- each arm shoulder-elbow-wrist and each leg hip-knee-ankle, resampled by arc length to 5
  points and moved so it starts at its torso joint (a stick figure has no shoulder or hip
  width; the limb keeps its drawn shape and length);
- the head circle from the ears and the nose, the eyes from where the face points;
- a depth flag per segment from the world landmarks' z, and the facing yaw from the 3D
  shoulder and hip lines.
A part whose landmarks are not clearly seen is left undrawn, with a message.

Over a clip the landmarks are smoothed in time (Savitzky-Golay) before keys are made, and keys
go where the motion changes most: the frame farthest from the app's own in-between of the
keys so far, until every traced frame is within a tolerance of what the app will show.

Axes: image landmarks are pixels, x right, y down. World landmarks are MediaPipe's: metres,
origin between the hips, x to the image's right, y down, z *away from* the camera. The project
is +y up and +z toward the viewer, so world (x, y, z) becomes (x, -y, -z).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.signal import savgol_filter

from .interpolate import evaluate
from .pose import DEPTH_AUTO, DEPTH_AWAY, DEPTH_TOWARD, N_POINTS, N_SEGMENTS, PART_NAMES, Pose
from .strokes import resample_polyline

# -- BlazePose's landmark numbering (the 17 of the 33 that a stick figure uses) ---------------
N_LANDMARKS = 33
NOSE = 0
LEFT_EAR, RIGHT_EAR = 7, 8
LEFT_SHOULDER, RIGHT_SHOULDER = 11, 12
LEFT_ELBOW, RIGHT_ELBOW = 13, 14
LEFT_WRIST, RIGHT_WRIST = 15, 16
LEFT_HIP, RIGHT_HIP = 23, 24
LEFT_KNEE, RIGHT_KNEE = 25, 26
LEFT_ANKLE, RIGHT_ANKLE = 27, 28

#: Each limb's landmarks, root to tip, and the torso joint it hangs from.
LIMB_LANDMARKS: dict[str, tuple[int, int, int]] = {
    "left_arm": (LEFT_SHOULDER, LEFT_ELBOW, LEFT_WRIST),
    "right_arm": (RIGHT_SHOULDER, RIGHT_ELBOW, RIGHT_WRIST),
    "left_leg": (LEFT_HIP, LEFT_KNEE, LEFT_ANKLE),
    "right_leg": (RIGHT_HIP, RIGHT_KNEE, RIGHT_ANKLE),
}
SHOULDERS = (LEFT_SHOULDER, RIGHT_SHOULDER)
HIPS = (LEFT_HIP, RIGHT_HIP)
FACE = (NOSE, LEFT_EAR, RIGHT_EAR)
USED_LANDMARKS = tuple(sorted({*FACE, *(i for ids in LIMB_LANDMARKS.values() for i in ids)}))

#: A landmark is taken when the detector's visibility is at least this.
MIN_VISIBILITY = 0.5
#: The traced figure's height on the canvas (head top to ankles of the figure at its tallest),
#: in canvas units; the default head (radius 25 at y = 120) belongs to a figure of about this.
CANVAS_FIGURE_HEIGHT = 300.0
#: Where the tallest figure's head top goes on the canvas (the default head's top).
CANVAS_HEAD_TOP = 145.0
#: The head circle is a little larger than the ears' span (ears sit inside the skull's outline).
HEAD_RADIUS_PER_EAR_SPAN = 0.62
#: ... and never smaller than this fraction of the trunk (a head seen from the side).
MIN_HEAD_RADIUS_PER_TRUNK = 0.22
#: A segment turned out of the picture by less than this (sine of the angle) keeps the flag 0
#: ("infer"). Every other segment takes the world landmarks' sign: even where BlazePose's z is
#: small, its sign is right more often than the drawing-based lift's guess (docs/video.md,
#: "Depth flags": the keys lift closer to the truth with flags from 1 degree than from 12).
DEPTH_FLAG_MIN_SINE = float(np.sin(np.radians(1.0)))
#: A reading's body faces the camera or away from it when its yaw is within this of 0 or 180
#: degrees (the cosine): nearer profile, front and back are not told apart.
FRONT_BACK_MIN_COSINE = float(np.cos(np.radians(60.0)))
#: Head turn and tilt for eyes at the edge of their box (as `core.retarget` reads them).
EYES_YAW_LIMIT_DEG = 60.0
EYES_PITCH_LIMIT_DEG = 35.0
#: The nose sits this far below the ears' line when the face looks straight ahead (radians).
NOSE_PITCH_AT_REST = float(np.radians(-10.0))
#: Smoothing window in seconds, and the filter's polynomial order.
SMOOTHING_SECONDS = 0.2
SMOOTHING_ORDER = 2
#: A key is added where the clip strays from the keys' interpolation by more than this
#: fraction of the figure's height (the default for `choose_keys`).
KEY_TOLERANCE = 0.04
#: Gaps of undetected frames up to this long are bridged by interpolation before smoothing.
MAX_BRIDGED_GAP_SECONDS = 0.25
#: BlazePose's world landmarks put each limb bone ahead of where it is, in the body's own
#: frame: the mean error of the forward part of the bone's direction (a unit vector), upper
#: bone and lower bone, on the tuning runs of `benchmarks/video_accuracy.py` (docs/video.md,
#: "Limbs put ahead of the body"). The same with the camera level as looking down 8 degrees,
#: so it is the detector's, not the camera's. `unbias_limbs` takes it out.
LIMB_FORWARD_BIAS = {"arm": (0.19, 0.18), "leg": (0.08, 0.17)}

_PROJECT_AXES = np.array([1.0, -1.0, -1.0])  # MediaPipe world axes -> the project's


@dataclass(frozen=True, eq=False)
class Landmarks:
    """A detector's answer for F frames (F = 1 for a photo).

    image: (F, 33, 2) pixels, x right, y down. world: (F, 33, 3) metres, MediaPipe's axes
    (origin between the hips, y down, z away from the camera). visibility: (F, 33) in [0, 1].
    found: (F,) whether a person was found at all (a frame without one is all NaN / 0).
    size: (width, height) of the frames in pixels. fps: frames per second (0 for a photo).
    image_depth: (F, 33) the image landmarks' own depth in pixels (BlazePose's normalized z
    times the width: from the hips' midpoint, growing away from the camera), or None when
    the detector gives none.
    """

    image: np.ndarray
    world: np.ndarray
    visibility: np.ndarray
    found: np.ndarray
    size: tuple[int, int]
    fps: float = 0.0
    image_depth: np.ndarray | None = None

    @property
    def frame_count(self) -> int:
        return len(self.found)


@dataclass(frozen=True)
class Placement:
    """Pixels -> canvas units: canvas = ((x - origin_x) * scale, (origin_y - y) * scale)."""

    scale: float
    origin: tuple[float, float]

    def to_canvas(self, xy: np.ndarray) -> np.ndarray:
        xy = np.asarray(xy, dtype=float)
        out = np.empty_like(xy)
        out[..., 0] = (xy[..., 0] - self.origin[0]) * self.scale
        out[..., 1] = (self.origin[1] - xy[..., 1]) * self.scale
        return out


@dataclass(frozen=True, eq=False)
class TracedKey:
    """One traced frame: the key (None when not even the torso was seen), the facing yaw in
    degrees (0 faces the viewer, +90 faces the screen's right: a turn about +y; NaN when the
    shoulders and hips were not seen), and sentences about the parts left undrawn."""

    pose: Pose | None
    yaw_deg: float
    messages: tuple[str, ...] = ()


@dataclass(frozen=True, eq=False)
class ClipTrace:
    """A traced clip: keys by frame (only the chosen frames), every frame's traced key (for
    benchmarks and previews; None where no person was found), and sentences for the user."""

    keys: dict[int, TracedKey]
    frames: list[TracedKey | None]
    messages: tuple[str, ...] = field(default=())


# -- one frame ---------------------------------------------------------------------------------
def to_project_axes(world: np.ndarray) -> np.ndarray:
    """MediaPipe world landmarks (..., 3) -> the project's axes (+y up, +z toward the viewer)."""
    return np.asarray(world, dtype=float) * _PROJECT_AXES


def placement_for(landmarks: Landmarks) -> Placement:
    """One placement for the whole clip, so the figure keeps its motion across the canvas:
    the figure at its tallest is CANVAS_FIGURE_HEIGHT, its head top at CANVAS_HEAD_TOP, and the
    hips' median x at 0. Each bone's longest drawn length over the clip stands for its true
    length (a bone is never drawn longer than it is), so a squat does not shrink the scale."""
    img, vis = landmarks.image, landmarks.visibility
    seen = vis >= MIN_VISIBILITY

    def longest(a: int, b: int) -> float:
        ok = seen[:, a] & seen[:, b]
        if not ok.any():
            return np.nan
        return float(np.max(np.linalg.norm(img[ok, a] - img[ok, b], axis=1)))

    shoulders = 0.5 * (img[:, LEFT_SHOULDER] + img[:, RIGHT_SHOULDER])
    hips = 0.5 * (img[:, LEFT_HIP] + img[:, RIGHT_HIP])
    ok = seen[:, SHOULDERS].all(1) & seen[:, HIPS].all(1)
    if not ok.any():
        ok = landmarks.found.astype(bool)
    trunk = float(np.max(np.linalg.norm(shoulders[ok] - hips[ok], axis=1))) if ok.any() else 0.0
    legs = [
        longest(LEFT_HIP, LEFT_KNEE) + longest(LEFT_KNEE, LEFT_ANKLE),
        longest(RIGHT_HIP, RIGHT_KNEE) + longest(RIGHT_KNEE, RIGHT_ANKLE),
    ]
    leg = np.nanmax(legs) if np.isfinite(legs).any() else 1.1 * trunk  # legs out of the picture
    # neck and head above the shoulders: about 0.55 of the trunk on an adult
    height = trunk * 1.55 + leg
    if not np.isfinite(height) or height <= 0:
        height = float(landmarks.size[1])
    scale = CANVAS_FIGURE_HEIGHT / height
    x0 = float(np.median(hips[ok, 0])) if ok.any() else landmarks.size[0] / 2
    tallest = int(np.argmax(np.where(ok, np.linalg.norm(shoulders - hips, axis=1), -1.0)))
    head_top = shoulders[tallest, 1] - 0.55 * trunk
    y0 = float(head_top + CANVAS_HEAD_TOP / scale)
    return Placement(scale, (x0, y0))


def _part_label(name: str) -> str:
    return name.replace("_", " ")


def _depth_flags(poly2: np.ndarray, poly3: np.ndarray, points2: np.ndarray) -> np.ndarray:
    """(4,) flags for the segments between `points2` (5, 2), which lie on the 2D polyline
    `poly2` (V, 2) in order, from the same places on the 3D polyline `poly3` (V, 3, project
    axes): a point at a fraction of a 2D segment is at that fraction of the 3D segment."""
    seg = np.zeros(len(points2), int)
    d = np.diff(poly2, axis=0)
    dd = np.einsum("ij,ij->i", d, d)
    best, t = np.full(len(points2), np.inf), np.zeros(len(points2))
    for i in range(len(d)):  # V - 1 = 2 segments: each point takes the one it lies on
        t_i = np.clip(np.einsum("ij,j->i", points2 - poly2[i], d[i]) / max(dd[i], 1e-12), 0, 1)
        dist_i = np.linalg.norm(poly2[i] + t_i[:, None] * d[i] - points2, axis=1)
        better = dist_i < best - 1e-9
        seg[better], t[better], best[better] = i, t_i[better], dist_i[better]
    p3 = poly3[seg] + t[:, None] * (poly3[seg + 1] - poly3[seg])
    dz = np.diff(p3, axis=0)
    length = np.linalg.norm(dz, axis=1)
    sine = np.divide(dz[:, 2], length, out=np.zeros(N_SEGMENTS), where=length > 0)
    flags = np.full(N_SEGMENTS, DEPTH_AUTO, np.int8)
    flags[sine > DEPTH_FLAG_MIN_SINE] = DEPTH_TOWARD
    flags[sine < -DEPTH_FLAG_MIN_SINE] = DEPTH_AWAY
    return flags


def facing_yaw(world: np.ndarray, visibility: np.ndarray) -> float:
    """Degrees: the body's facing from the 3D shoulder and hip lines (project axes in, or
    MediaPipe's: pass `to_project_axes` of them). 0 faces the viewer, 90 the screen's right,
    180 away; NaN when neither line is seen."""
    lines = []
    for left, right in (SHOULDERS, HIPS):
        if visibility[left] >= MIN_VISIBILITY and visibility[right] >= MIN_VISIBILITY:
            lines.append(world[left] - world[right])
    if not lines:
        return float("nan")
    across = np.mean(lines, axis=0)  # the body's right -> left
    forward = np.cross(across, [0.0, 1.0, 0.0])
    if np.hypot(forward[0], forward[2]) < 1e-9:
        return float("nan")
    return float(np.degrees(np.arctan2(forward[0], forward[2])))


def _eyes(world: np.ndarray, visibility: np.ndarray) -> np.ndarray:
    """Eyes offset in [-1, 1]^2 from where the face points: the nose from the ears' midpoint."""
    if visibility[NOSE] < MIN_VISIBILITY:
        return np.zeros(2)
    ears = [e for e in (LEFT_EAR, RIGHT_EAR) if visibility[e] >= MIN_VISIBILITY]
    if not ears:
        return np.zeros(2)
    d = world[NOSE] - world[ears].mean(axis=0)
    if len(ears) == 1:
        d[0] = 0.0 if abs(d[0]) < 1e-9 else d[0]
    yaw = np.degrees(np.arctan2(d[0], max(d[2], 1e-9)))
    pitch = np.degrees(np.arctan2(d[1], np.hypot(d[0], d[2])) - NOSE_PITCH_AT_REST)
    return np.clip([yaw / EYES_YAW_LIMIT_DEG, pitch / EYES_PITCH_LIMIT_DEG], -1.0, 1.0)


def trace_frame(
    image: np.ndarray,
    world: np.ndarray,
    visibility: np.ndarray,
    placement: Placement,
    frame: int | None = None,
) -> TracedKey:
    """One key from one frame's landmarks: image (33, 2) pixels, world (33, 3) MediaPipe
    axes, visibility (33,). `frame` only words the messages."""
    where = f" in frame {frame}" if frame is not None else ""
    seen = np.asarray(visibility) >= MIN_VISIBILITY
    xy = placement.to_canvas(image)
    w3 = to_project_axes(world)
    yaw = facing_yaw(w3, visibility)
    if not (seen[list(SHOULDERS)].all() and seen[list(HIPS)].all()):
        return TracedKey(None, yaw, (f"No whole body was seen{where}: no key made there.",))
    messages: list[str] = []
    shoulders2, hips2 = xy[list(SHOULDERS)].mean(0), xy[list(HIPS)].mean(0)
    shoulders3, hips3 = w3[list(SHOULDERS)].mean(0), w3[list(HIPS)].mean(0)
    trunk = float(np.linalg.norm(shoulders2 - hips2))
    # the head: centre between the ears (or the seen ear and the nose), radius from their span
    face = [i for i in FACE if seen[i]]
    ears = [i for i in (LEFT_EAR, RIGHT_EAR) if seen[i]]
    if face:
        centre_ids = ears if len(ears) == 2 else face
        centre = xy[centre_ids].mean(0)
        centre3 = w3[centre_ids].mean(0)
        span = max((np.linalg.norm(xy[a] - xy[b]) for a in face for b in face), default=0.0)
        radius = max(HEAD_RADIUS_PER_EAR_SPAN * span, MIN_HEAD_RADIUS_PER_TRUNK * trunk)
    else:
        messages.append(f"The face was not seen{where}: the head is placed above the shoulders.")
        up = shoulders2 - hips2
        up = up / max(np.linalg.norm(up), 1e-9)
        radius = MIN_HEAD_RADIUS_PER_TRUNK * trunk * 1.2
        centre = shoulders2 + up * (0.3 * trunk + radius)
        centre3 = shoulders3 + (shoulders3 - hips3) * 0.45
    radius = max(float(radius), 1e-3)
    parts = np.full((len(PART_NAMES), N_POINTS, 2), np.nan)
    depth = np.zeros((len(PART_NAMES), N_SEGMENTS), np.int8)
    # torso: neck on the head circle, point 1 at the shoulders, 2-4 evenly down to the hips
    to_shoulders = shoulders2 - centre
    dist = float(np.linalg.norm(to_shoulders))
    if dist > radius:
        neck = centre + to_shoulders / dist * radius
    else:  # the head drawn over the shoulders (a bow): start the torso at the shoulders
        neck = shoulders2 + (shoulders2 - hips2) * 0.05
    torso = np.vstack([neck, shoulders2, resample_polyline(np.vstack([shoulders2, hips2]), 4)[1:]])
    parts[0] = torso
    neck3 = centre3 + (shoulders3 - centre3) * min(radius / max(dist, 1e-9), 1.0)
    depth[0] = _depth_flags(
        np.vstack([neck, shoulders2, hips2]), np.vstack([neck3, shoulders3, hips3]), torso
    )
    for p, name in enumerate(PART_NAMES[1:], start=1):
        ids = LIMB_LANDMARKS[name]
        if not seen[list(ids)].all():
            messages.append(
                f"The {_part_label(name)} was not seen clearly{where}: it is left undrawn."
            )
            continue
        root2 = shoulders2 if "arm" in name else hips2
        poly2 = xy[list(ids)]
        points = resample_polyline(poly2) + (root2 - poly2[0])
        parts[p] = points
        depth[p] = _depth_flags(poly2 + (root2 - poly2[0]), w3[list(ids)], points)
    pose = Pose(
        head_center=centre,
        head_radius=radius,
        eyes=_eyes(w3, visibility),
        parts=parts,
        depth=depth,
    )
    return TracedKey(pose, yaw, tuple(messages))


def _body_forward(w3: np.ndarray) -> np.ndarray:
    """(F, 3) the body's forward unit axis in each frame, from its shoulder and hip lines and
    its trunk (landmarks (F, 33, 3), project axes); NaN where they are missing or degenerate."""
    with np.errstate(invalid="ignore", divide="ignore"):
        across = (w3[:, LEFT_SHOULDER] - w3[:, RIGHT_SHOULDER]) + (
            w3[:, LEFT_HIP] - w3[:, RIGHT_HIP]
        )
        up = w3[:, list(SHOULDERS)].mean(1) - w3[:, list(HIPS)].mean(1)
        n = np.linalg.norm(across, axis=1, keepdims=True)
        across = np.where(n > 1e-9, across / n, np.nan)
        up = up - np.einsum("ij,ij->i", up, across)[:, None] * across
        n = np.linalg.norm(up, axis=1, keepdims=True)
        up = np.where(n > 1e-9, up / n, np.nan)
    return np.cross(across, up)


def unbias_limbs(landmarks: Landmarks) -> Landmarks:
    """The world landmarks with BlazePose's forward bias of the limbs taken out
    (`LIMB_FORWARD_BIAS`): in each frame, each arm and leg bone, root to tip, turned back
    along the body's forward axis by its bias (its length kept), so the elbow or knee and
    the wrist or ankle move and the rest stays. Seen from the front the forward axis is the
    depth; from the side it lies in the picture and the depth hardly changes. A frame
    without its shoulders and hips is left as detected."""
    w3 = to_project_axes(landmarks.world)
    out = w3.copy()
    forward = _body_forward(w3)
    for name, ids in LIMB_LANDMARKS.items():
        bias = LIMB_FORWARD_BIAS["arm" if "arm" in name else "leg"]
        for (a, b), shift in zip(((ids[0], ids[1]), (ids[1], ids[2])), bias, strict=True):
            bone = w3[:, b] - w3[:, a]
            length = np.linalg.norm(bone, axis=1, keepdims=True)
            with np.errstate(invalid="ignore", divide="ignore"):
                turned = bone / length - shift * forward
                moved = out[:, a] + turned * (
                    length / np.linalg.norm(turned, axis=1, keepdims=True)
                )
            ok = np.isfinite(moved).all(axis=1) & (length[:, 0] > 1e-9)
            out[ok, b] = moved[ok]
    return Landmarks(
        landmarks.image,
        out * _PROJECT_AXES,
        landmarks.visibility,
        landmarks.found,
        landmarks.size,
        landmarks.fps,
        landmarks.image_depth,
    )


# -- a frame and its mirror image ----------------------------------------------------------------
def _mirror_index() -> np.ndarray:
    """BlazePose's landmark numbers with left and right exchanged (the nose keeps its own)."""
    index = np.arange(N_LANDMARKS)
    pairs = [(1, 4), (2, 5), (3, 6)] + [(k, k + 1) for k in range(7, N_LANDMARKS, 2)]
    for a, b in pairs:
        index[a], index[b] = b, a
    return index


#: landmark i of a mirror image is landmark MIRROR_INDEX[i] of the picture itself
MIRROR_INDEX = _mirror_index()


def unmirror(mirrored: Landmarks) -> Landmarks:
    """The landmarks a detector found in the mirror image of the frames (`rgb[:, ::-1]`), put
    back in the frames' own pixels, axes and names: x reflected (pixels about the width, world
    metres about the hips) and every left landmark named right and the reverse."""
    image = mirrored.image[:, MIRROR_INDEX].copy()
    image[..., 0] = mirrored.size[0] - image[..., 0]
    world = mirrored.world[:, MIRROR_INDEX].copy()
    world[..., 0] *= -1.0
    vis = mirrored.visibility[:, MIRROR_INDEX]
    depth = None if mirrored.image_depth is None else mirrored.image_depth[:, MIRROR_INDEX]
    return Landmarks(image, world, vis, mirrored.found, mirrored.size, mirrored.fps, depth)


def _faces_viewer(world: np.ndarray, visibility: np.ndarray) -> float:
    """+1 when a reading (MediaPipe's axes) has the body facing the camera, -1 facing away,
    0 when it cannot tell (the shoulders and hips unseen, or in profile)."""
    yaw = facing_yaw(to_project_axes(world), visibility)
    if not np.isfinite(yaw):
        return 0.0
    c = np.cos(np.radians(yaw))
    return float(np.sign(c)) if abs(c) > FRONT_BACK_MIN_COSINE else 0.0


def combine_mirrored(direct: Landmarks, mirrored: Landmarks) -> Landmarks:
    """One reading from a frame's and its mirror image's (`mirrored` already `unmirror`ed).
    Where both have the body facing the same way (both towards the camera or both away),
    their world landmarks are averaged: two looks at the picture, each with errors of its
    own in depth (docs/video.md: the depth signs and the 3D come closer to the truth), while
    the image landmarks stay the frame's own (the mirror image's are no better in the picture).
    Where one reads the body as facing the camera and the other as facing away, the frame's
    own reading is kept (choosing the one whose face is seen and points where its body faces
    was tried: BlazePose sees a face even on a faceless mannequin, and it chose worse). A frame
    found in only one of the two keeps that one."""
    image, world = direct.image.copy(), direct.world.copy()
    vis = direct.visibility.copy()
    da, db = direct.image_depth, mirrored.image_depth
    depth = da.copy() if da is not None and db is not None else None
    found = direct.found.astype(bool) | mirrored.found.astype(bool)
    for i in range(direct.frame_count):
        if not mirrored.found[i]:
            continue
        if not direct.found[i]:
            image[i], world[i] = mirrored.image[i], mirrored.world[i]
            vis[i] = mirrored.visibility[i]
            if depth is not None and db is not None:
                depth[i] = db[i]
            continue
        fa = _faces_viewer(direct.world[i], direct.visibility[i])
        fb = _faces_viewer(mirrored.world[i], mirrored.visibility[i])
        if fa * fb >= 0:
            world[i] = 0.5 * (direct.world[i] + mirrored.world[i])
            vis[i] = 0.5 * (direct.visibility[i] + mirrored.visibility[i])
            if depth is not None and da is not None and db is not None:
                depth[i] = 0.5 * (da[i] + db[i])
    return Landmarks(image, world, vis, found, direct.size, direct.fps, depth)


# -- a clip ------------------------------------------------------------------------------------
def smooth(landmarks: Landmarks, seconds: float = SMOOTHING_SECONDS) -> Landmarks:
    """Savitzky-Golay smoothing of the landmarks a key uses over time (image and world), after bridging
    short gaps where the person was not found or a landmark was not seen. Frames outside any
    bridged run stay as detected; a photo or a clip shorter than the window is returned as is."""
    f = landmarks.frame_count
    fps = landmarks.fps if landmarks.fps > 0 else 30.0
    window = int(round(seconds * fps)) | 1  # odd
    window = max(window, SMOOTHING_ORDER + 3 if SMOOTHING_ORDER % 2 == 0 else SMOOTHING_ORDER + 2)
    if f < window:
        return landmarks
    max_gap = int(round(MAX_BRIDGED_GAP_SECONDS * fps))
    found = landmarks.found.astype(bool)
    seen = (landmarks.visibility >= MIN_VISIBILITY) & found[:, None]
    image, world = landmarks.image.copy(), landmarks.world.copy()
    depth = None if landmarks.image_depth is None else landmarks.image_depth[..., None].copy()
    t = np.arange(f)
    for j in USED_LANDMARKS:  # the others are never read
        ok = seen[:, j]
        if ok.sum() < window:
            continue
        runs = [(a, b) for a, b in _runs(_bridgeable(ok, max_gap)) if b - a >= window]
        for arr in (image, world) if depth is None else (image, world, depth):
            for k in range(arr.shape[2]):
                series = np.interp(t, t[ok], arr[ok, j, k])
                for a, b in runs:
                    done = savgol_filter(series[a:b], window, SMOOTHING_ORDER)
                    keep = ok[a:b]  # a landmark not seen stays as detected (and unused)
                    arr[a:b, j, k][keep] = done[keep]
    return Landmarks(
        image,
        world,
        landmarks.visibility,
        found,
        landmarks.size,
        landmarks.fps,
        None if depth is None else depth[..., 0],
    )


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, end) runs of True."""
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0], strict=True))


def _bridgeable(ok: np.ndarray, max_gap: int) -> np.ndarray:
    """`ok` with inner gaps of at most `max_gap` frames filled in."""
    out = ok.copy()
    for a, b in _runs(~ok):
        if a > 0 and b < len(ok) and b - a <= max_gap:
            out[a:b] = True
    return out


def _features(poses: list[Pose | None]) -> np.ndarray:
    """(F, D) what a key must reproduce: every part's points and the head centre, over the
    figure's height; NaN where not traced."""
    out = np.full((len(poses), len(PART_NAMES) * N_POINTS * 2 + 2), np.nan)
    for i, pose in enumerate(poses):
        if pose is not None:
            out[i, :-2] = pose.parts.reshape(-1) / CANVAS_FIGURE_HEIGHT
            out[i, -2:] = pose.head_center / CANVAS_FIGURE_HEIGHT
    return out


def _extremes(features: np.ndarray, every: int | None, tolerance: float) -> list[int]:
    """Key frames at the motion's extremes: start from the first and last traced frames
    (and every `every`-th traced frame when given), then add, again and again, the frame
    farthest from the linear interpolation of the keys around it, until every frame is within
    `tolerance` (the features' units; the largest of a frame's coordinates counts). Frames
    without a torso (the first 10 features NaN: nothing traced) are never keys and never
    measured."""
    usable = np.nonzero(np.isfinite(features[:, : 2 * N_POINTS]).all(axis=1))[0]  # a torso
    if len(usable) == 0:
        return []
    # a part missing in some frames only (a limb out of the picture) is measured where seen
    # and bridged in between
    features = features.copy()
    for c in range(features.shape[1]):
        column = features[usable, c]
        ok = np.isfinite(column)
        features[usable, c] = np.interp(usable, usable[ok], column[ok]) if ok.any() else 0.0
    keys = {int(usable[0]), int(usable[-1])}
    if every:
        keys |= {int(f) for f in usable if f % every == 0}
    while True:
        ordered = sorted(keys)
        worst, worst_frame = tolerance, None
        for a, b in zip(ordered, ordered[1:], strict=False):
            inner = usable[(usable > a) & (usable < b)]
            if len(inner) == 0:
                continue
            t = ((inner - a) / (b - a))[:, None]
            guess = features[a] * (1 - t) + features[b] * t
            err = np.abs(features[inner] - guess).max(axis=1)
            k = int(np.argmax(err))
            if err[k] > worst:
                worst, worst_frame = float(err[k]), int(inner[k])
        if worst_frame is None:
            return ordered
        keys.add(worst_frame)


def choose_keys(
    poses: list[Pose | None], every: int | None = None, tolerance: float = KEY_TOLERANCE
) -> list[int]:
    """Key frames where the motion changes most, within `tolerance` of the figure's height
    of what the app will show: the motion's extremes (`_extremes`: the first and last traced
    frames, every `every`-th when given, then the frames farthest from the keys' linear
    in-between); then, round by round, every stretch between two keys where the engine's own
    in-between (`interpolate.evaluate`, the spline the app draws, which a linear measure
    does not bound) strays from a traced frame by more than `tolerance` (a frame's worst
    point or head centre) gets its farthest frame as a key, until every traced frame is
    within it. Frames without a traced torso are never keys and never measured; a part not
    traced in a frame is not measured there."""
    traced = {
        i: pose
        for i, pose in enumerate(poses)
        if pose is not None and np.isfinite(pose.parts[0]).all()
    }
    if not traced:
        return []
    usable = list(traced)
    frames = np.array(usable)
    truth = np.stack([traced[f].parts for f in usable])
    heads = np.stack([traced[f].head_center for f in usable])
    keys = set(_extremes(_features(poses), every, tolerance))
    while True:
        ordered = sorted(keys)
        shown = evaluate({f: traced[f] for f in ordered}, frames)
        points = np.linalg.norm(shown.parts - truth, axis=-1).reshape(len(frames), -1)
        off = np.fmax(
            np.fmax.reduce(points, axis=1), np.linalg.norm(shown.head_center - heads, axis=-1)
        )
        off /= CANVAS_FIGURE_HEIGHT
        far = (off > tolerance) & ~np.isin(frames, ordered)  # NaN (not measured) is never far
        if not far.any():
            return ordered
        stretch = np.searchsorted(ordered, frames)  # between which two keys each frame lies
        for g in np.unique(stretch[far]):
            inside = np.nonzero(far & (stretch == g))[0]
            keys.add(int(frames[inside[np.argmax(off[inside])]]))


def trace_clip(
    landmarks: Landmarks,
    every: int | None = None,
    tolerance: float = KEY_TOLERANCE,
    smoothing: bool = True,
    placement: Placement | None = None,
    unbias: bool = True,
) -> ClipTrace:
    """Keys for a clip (or a photo, F = 1): smooth, take the detector's forward bias out of
    the limbs (`unbias_limbs`; `unbias=False` keeps the world landmarks as detected), trace
    every frame, choose the key frames. Frame numbers are the landmarks' own; the caller maps
    them to project frames. `placement` maps pixels to the canvas (e.g. where the sketch
    shows its reference image); by default the figure is fitted to the canvas
    (`placement_for`)."""
    if smoothing:
        landmarks = smooth(landmarks)
    if unbias:
        landmarks = unbias_limbs(landmarks)
    if placement is None:
        placement = placement_for(landmarks)
    frames: list[TracedKey | None] = []
    for i in range(landmarks.frame_count):
        if not landmarks.found[i]:
            frames.append(None)
            continue
        label = i if landmarks.frame_count > 1 else None
        frames.append(
            trace_frame(
                landmarks.image[i], landmarks.world[i], landmarks.visibility[i], placement, label
            )
        )
    chosen = choose_keys([k.pose if k is not None else None for k in frames], every, tolerance)
    keys = {f: k for f in chosen if (k := frames[f]) is not None and k.pose is not None}
    messages = _summary(frames, keys)
    return ClipTrace(keys, frames, messages)


def _summary(frames: list[TracedKey | None], keys: dict[int, TracedKey]) -> tuple[str, ...]:
    """The messages of the chosen keys, and one line for frames without a person."""
    out: list[str] = []
    for f in sorted(keys):
        out.extend(keys[f].messages)
    missing = sum(1 for k in frames if k is None or k.pose is None)
    if missing and len(frames) > 1:
        out.append(f"No person was found in {missing} of {len(frames)} frames.")
    return tuple(out)


def faced(pose: Pose, yaw_deg: float | None) -> Pose:
    """The traced pose with the facing the landmarks gave (whole degrees; None or NaN leaves
    it to the guess from the drawing)."""
    if yaw_deg is None or not np.isfinite(yaw_deg):
        return pose
    return pose.with_facing(float(round(yaw_deg)))
