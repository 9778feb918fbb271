"""The engine's work done the original StickAnimator's way: a Python loop over frames and
points, with plain floats and `math`. It computes what `core.animation.Evaluator` computes
(spline in-betweens in rig space, elbow/knee detection, lifting by foreshortening, signs
made consistent between keys) for complete keys without depth flags, so the benchmark
compares the same work, and a test checks that both give the same numbers (a cross-check of
two methods). The keys' guessed signs, and the share of a straight limb's shortfall its
upper bone takes, come from core.lift (automatic_signs, key_shares, bent_shares): table lookups per key,
not per frame.
"""

from __future__ import annotations

import bisect
import math

import numpy as np
from scipy.interpolate import PchipInterpolator

from stickanimator.core.facing import depth_facings, turned_signs
from stickanimator.core.lift import (
    FLAT_FRACTION,
    STRAIGHT_NOISE,
    STRAIGHT_TOLERANCE,
    automatic_signs,
    bent_shares,
    drawing_noise,
    expected_depths,
    key_shares,
    sign_probabilities,
    solve_lengths,
)
from stickanimator.core.proportions import upper_fraction

ATTACH = (None, 1, 1, 4, 4)


def _channels(keys: dict) -> tuple[list[float], np.ndarray]:
    """Rig-space channels at the keys, (K, 55): per part root (2), angles (4), lengths (4),
    then head offset from the neck (2), radius, eyes (2)."""
    frames = sorted(keys)
    rows = []
    for f in frames:
        pose = keys[f]
        parts = pose.parts
        row = []
        for p in range(5):
            pts = parts[p]
            seg = np.diff(pts, axis=0)
            ang = np.arctan2(seg[:, 1], seg[:, 0])
            length = np.hypot(seg[:, 0], seg[:, 1])
            root = pts[4] if p == 0 else pts[0] - parts[0, ATTACH[p]]
            row += [*root, *ang, *length]
        row += [*(pose.head_center - parts[0, 0]), pose.head_radius, *pose.eyes]
        rows.append(row)
    values = np.array(rows)
    for p in range(5):  # angles the short way round, as the engine does
        values[:, p * 10 + 2 : p * 10 + 6] = np.unwrap(values[:, p * 10 + 2 : p * 10 + 6], axis=0)
    return [float(f) for f in frames], values


def looped_frames(keys: dict, frame_count: int, proportions: str = "adult") -> np.ndarray:
    """Every frame in 3D, (F, 5, 5, 3). Each frame's numbers are computed with plain floats;
    only the finished frame is stored into an array, so the results take no more memory
    than the engine's."""
    x, values = _channels(keys)
    coeffs = PchipInterpolator(np.array(x), values, axis=0).c.tolist()  # (4, K-1, C)
    n_ch = values.shape[1]
    poses2d = np.empty((frame_count, 5, 5, 2))
    for frame in range(frame_count):
        f = min(max(float(frame), x[0]), x[-1])
        i = min(max(bisect.bisect_right(x, f) - 1, 0), len(x) - 2)
        dt = f - x[i]
        ch = [
            ((coeffs[0][i][c] * dt + coeffs[1][i][c]) * dt + coeffs[2][i][c]) * dt + coeffs[3][i][c]
            for c in range(n_ch)
        ]
        parts = []
        for p in range(5):
            base = p * 10
            px, py = 0.0, 0.0
            pts = [(0.0, 0.0)]
            for s in range(4):
                a, length = ch[base + 2 + s], ch[base + 6 + s]
                px += math.cos(a) * length
                py += math.sin(a) * length
                pts.append((px, py))
            if p == 0:
                ox, oy = ch[0] - pts[4][0], ch[1] - pts[4][1]
            else:
                jx, jy = parts[0][ATTACH[p]]
                ox, oy = jx + ch[base], jy + ch[base + 1]
            parts.append([(qx + ox, qy + oy) for qx, qy in pts])
        poses2d[frame] = parts

    share = upper_fraction(proportions).tolist()
    noise = drawing_noise(np.stack([keys[f].parts for f in sorted(keys)]))
    measured = []
    longest = [0.0] * 10
    for frame in range(frame_count):
        parts = poses2d[frame].tolist()
        torso = parts[0]
        t_arc = [0.0]
        for s in range(4):
            t_arc.append(t_arc[-1] + math.dist(torso[s], torso[s + 1]))
        lens = [math.dist(torso[0], torso[1]), math.dist(torso[1], torso[4])]
        limbs = []
        for p in range(1, 5):
            pts = parts[p]
            arc = [0.0]
            for s in range(4):
                arc.append(arc[-1] + math.dist(pts[s], pts[s + 1]))
            cx, cy = pts[4][0] - pts[0][0], pts[4][1] - pts[0][1]
            chord = max(math.hypot(cx, cy), 1e-12)
            dists = [
                abs((pts[k][0] - pts[0][0]) * cy - (pts[k][1] - pts[0][1]) * cx) / chord
                for k in (1, 2, 3)
            ]
            best = max(range(3), key=lambda k: dists[k])
            reach = max(arc[4], 1e-12)  # the limb reads straight within (lift.straight_tolerance)
            tolerance = STRAIGHT_TOLERANCE
            if noise > 0:
                tolerance = max(tolerance, STRAIGHT_NOISE * math.cbrt(noise / reach))
            if dists[best] > tolerance * reach:
                # the elbow/knee where the lines through the first and last segments meet
                ux, uy = pts[1][0] - pts[0][0], pts[1][1] - pts[0][1]
                wx, wy = pts[4][0] - pts[3][0], pts[4][1] - pts[3][1]
                det = ux * wy - uy * wx
                a = (cx * wy - cy * wx) / det if det != 0 else -1.0
                b = (ux * cy - uy * cx) / det if det != 0 else -1.0
                seg0, seg3 = arc[1] - arc[0], arc[4] - arc[3]
                if a >= 1 - 1e-9 and b >= 1 - 1e-9 and a * seg0 + b * seg3 <= 1.5 * arc[4]:
                    knee = (pts[0][0] + a * ux, pts[0][1] + a * uy)
                    to1, to3 = math.dist(knee, pts[1]), math.dist(pts[3], knee)
                    split = arc[1] + (arc[3] - arc[1]) * to1 / (to1 + to3)
                else:
                    knee = (pts[best + 1][0], pts[best + 1][1])
                    split = arc[best + 1]
                lens += [math.dist(pts[0], knee), math.dist(knee, pts[4])]
            else:  # drawn straight: lifted whole, marked by a negative split and lower length
                split = -arc[4] * share[p - 1]
                lens += [arc[4], -arc[4]]
            limbs.append((arc, split))
        for b in range(10):
            longest[b] = max(longest[b], lens[b])
        measured.append((t_arc, lens, limbs))

    key_at = [int(f) for f in x if int(f) < frame_count]
    key_rows = [measured[f][1] for f in key_at]
    solved, steady = solve_lengths(
        np.array(longest), proportions, np.array(key_rows), noise, np.array(key_at)
    )
    true = solved.tolist()
    # each bone's noise for its depth: none for the torso, nor for a bone drawn the same in
    # several keys (steady), which lies flat where drawn so (lift.depth_noise)
    bone_noise = [0.0, 0.0] + [0.0 if steady[b] else noise for b in range(2, 10)]
    # the keys' signs (a per-key guess from the pose prior; its table lookup is not per frame)
    signs = automatic_signs(poses2d[key_at], np.array(key_rows), np.array(true))
    # turned sideways, forward shows less and across the body more (a lookup per key)
    drawn = [keys[f] for f in sorted(keys) if int(f) < frame_count]
    yaw = depth_facings(
        np.stack([p.parts for p in drawn]),
        np.stack([p.eyes for p in drawn]),
        np.array([np.nan if p.facing is None else p.facing for p in drawn]),
    )
    signs = turned_signs(signs, yaw)
    costs = sign_probabilities(poses2d[key_at], np.array(key_rows), np.array(true))[-1]
    key_share = key_shares(signs, np.array(key_rows), np.array(true), costs)
    # a straight limb's stroke that still bends: the share its bend measures (a lookup per key)
    key_share = bent_shares(key_share, poses2d[key_at], np.array(key_rows), np.array(true), noise)
    key_share = key_share.tolist()
    key_signs = signs.tolist()
    abs_dz = []
    for frame, (_, lens, _) in enumerate(measured):
        row = [math.sqrt(max(true[b] ** 2 - lens[b] ** 2, 0.0)) for b in range(10)]
        for b in (2, 4, 6, 8):
            if lens[b + 1] >= 0:  # drawn bent by a hand: the mean depth
                for c in (b, b + 1):
                    if bone_noise[c] > 0:
                        row[c] = float(expected_depths(lens[c], true[c], bone_noise[c]))
            if lens[b + 1] < 0:  # a limb drawn straight: its shortfall shared by its bones
                share = _between_keys(key_at, [s[b // 2] for s in key_share], frame)
                drawn, reach = lens[b], true[b] + true[b + 1]
                whole_noise = min(bone_noise[b], bone_noise[b + 1])
                if whole_noise > 0:  # by a hand: shortened as a whole, for its mean depth
                    whole = float(expected_depths(drawn, reach, whole_noise))
                    drawn = math.sqrt(max(reach * reach - whole * whole, 0.0))
                deficit = max(reach - drawn, 0.0)
                du = min(
                    max(share * deficit, max(deficit - true[b + 1], 0.0)), min(true[b], deficit)
                )
                a, c = true[b] - du, true[b + 1] - (deficit - du)
                row[b] = math.sqrt(max(true[b] ** 2 - a * a, 0.0))
                row[b + 1] = math.sqrt(max(true[b + 1] ** 2 - c * c, 0.0))
        abs_dz.append(row)
    signs_at = _signs_over_time(key_at, key_signs, abs_dz, true)
    out = np.empty((frame_count, 5, 5, 3))
    for frame, (t_arc, _, limbs) in enumerate(measured):
        parts = poses2d[frame].tolist()
        dz = [abs_dz[frame][b] * signs_at[frame][b] for b in range(10)]
        span = t_arc[4] - t_arc[1]
        zt = [0.0] + [
            dz[0] + min(max((t_arc[i] - t_arc[1]) / (span if span > 0 else 1.0), 0.0), 1.0) * dz[1]
            for i in range(1, 5)
        ]
        zt = [z - zt[4] for z in zt]
        pose3d = [[(*parts[0][i], zt[i]) for i in range(5)]]
        for p in range(1, 5):
            arc, split = limbs[p - 1]
            attach_z = zt[ATTACH[p]]
            up, lo = dz[2 * p], dz[2 * p + 1]
            if split < 0:  # straight: the joint where the bones' depths and lengths put it
                a = math.sqrt(max(true[2 * p] ** 2 - up * up, 0.0))
                c = math.sqrt(max(true[2 * p + 1] ** 2 - lo * lo, 0.0))
                split = arc[4] * a / (a + c) if a + c > 0 else -split
            rest = arc[4] - split
            points = []
            for i in range(5):
                t_up = min(max(arc[i] / (split if split > 0 else 1.0), 0.0), 1.0)
                t_lo = min(max((arc[i] - split) / (rest if rest > 0 else 1.0), 0.0), 1.0)
                points.append((*parts[p][i], attach_z + t_up * up + t_lo * lo))
            pose3d.append(points)
        out[frame] = pose3d
    return out


def _between_keys(key_at: list[int], values: list[float], frame: int) -> float:
    """A value per key, linear in time between keys and held before the first and after the
    last."""
    if frame <= key_at[0]:
        return values[0]
    if frame >= key_at[-1]:
        return values[-1]
    j = bisect.bisect_right(key_at, frame) - 1
    t = (frame - key_at[j]) / (key_at[j + 1] - key_at[j])
    return values[j] + (values[j + 1] - values[j]) * t


def _signs_over_time(
    key_at: list[int], key_signs: list[list[int]], abs_dz: list[list[float]], true: list[float]
) -> list[list[float]]:
    """Per frame, per bone, the sign factor: a key's sign holds until the next key; where two
    keys differ, the bone changes side at its flattest frame between them when it comes
    within FLAT_FRACTION of its length of lying flat there, else turns over linearly."""
    out = []
    for frame in range(len(abs_dz)):
        j = bisect.bisect_right(key_at, frame) - 1
        if j < 0:
            out.append([float(v) for v in key_signs[0]])
            continue
        if frame == key_at[j] or j == len(key_at) - 1:
            out.append([float(v) for v in key_signs[j]])
            continue
        a, b = key_at[j], key_at[j + 1]
        row = []
        for bone in range(10):
            sa, sb = key_signs[j][bone], key_signs[j + 1][bone]
            if sa == sb:
                row.append(float(sa))
                continue
            inside = list(range(a + 1, b))
            depths = [abs_dz[f][bone] for f in inside]
            flattest = min(range(len(inside)), key=lambda i: depths[i])
            if depths[flattest] <= FLAT_FRACTION * true[bone]:
                row.append(float(sb if frame - (a + 1) >= flattest else sa))
            else:
                row.append(sa + (sb - sa) * (frame - a) / (b - a))
        out.append(row)
    return out
