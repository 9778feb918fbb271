"""The `.stick` project file, version 2 (version 1 is migrated): read, validate, write (atomically).

Reading goes text -> plain JSON -> format and version check -> schema check (jsonschema,
the schema is `stick_schema.json` next to this module) -> the `Project` model. Every refusal
is a `StickFileError` whose message is one sentence naming the field. The layout is described
in docs/file-format.md.
"""

from __future__ import annotations

import json
import math
import os
import re
import secrets
import shutil
import stat
import time
from functools import cache
from pathlib import Path

import numpy as np

from ..core.anatomy import FORMAT_VERSION
from ..core.pose import N_PARTS, N_POINTS, N_SEGMENTS, PART_INDEX, PART_NAMES, Pose
from ..core.project import AvatarRef, Playback, Project, ReferenceRef, Settings
from .limits import UnreadableFile, read_regular_file, shown

FORMAT_NAME = "stickanimator"
VERSION = FORMAT_VERSION
SUFFIX = ".stick"
BACKUP_SUFFIX = ".bak"

#: A project with a key on every frame of the longest animation (36,000 frames) is about
#: 45 MB; anything larger is not a project, and refusing it before reading bounds the
#: reader's memory (docs/reliability.md gives the figures).
MAX_FILE_BYTES = 64 * 1024 * 1024
#: JSON values (counted as commas and opening brackets, before parsing) a project may hold:
#: the longest animation keyed on every frame has about 3.5 million. Each parsed value
#: costs 30 to 60 bytes, so this bounds the parsed tree to a few hundred MB.
MAX_JSON_VALUES = 8_000_000
#: Unknown top-level values are kept, but no deeper than this, so writing them back cannot
#: overflow the encoder's recursion.
MAX_EXTRA_DEPTH = 64
#: Coordinates and the head radius are bounded (the schema says the same) so that the
#: engine's squares and sums stay finite.
MAX_COORDINATE = 1_000_000

_KNOWN_TOP = ("format", "version", "settings", "avatar", "keyframes", "reference")
_CHUNK_SIZE = 1 << 16


class StickFileError(ValueError):
    """A `.stick` file that cannot be read. `str(error)` is one sentence naming the field;
    `field` is that field's path (e.g. ``keyframes[2].parts.left_arm``) or None; `path` is
    the file when one was read."""

    def __init__(self, message: str, field: str | None = None, path: Path | None = None):
        super().__init__(message)
        self.field = field
        self.path = path


# -- schema ---------------------------------------------------------------------------------
SCHEMA_PATH = Path(__file__).with_name("stick_schema.json")


@cache
def _schema() -> dict:
    with open(SCHEMA_PATH, encoding="utf-8") as f:
        return json.load(f)


def schema() -> dict:
    """The JSON schema (draft 2020-12) of a version-2 file, as a new dict."""
    import copy

    return copy.deepcopy(_schema())


@cache
def _validator():
    """The full schema's validator: the authority, used on every refusal."""
    import jsonschema

    cls = jsonschema.validators.validator_for(_schema())
    return cls(_schema())


@cache
def _outline_validator():
    """The schema, made cheap: $refs inlined, and the objects of 5-point parts and depth
    flags checked only for their property names. Their values (the bulk: 25 points and 20
    flags per key, ~2 ms per key in jsonschema) are checked by `_first_bad_bulk`. The fuzz
    tests check that outline + bulk accept exactly what the full schema accepts."""
    import copy

    import jsonschema

    root = schema()
    defs = root["$defs"]

    def inline(node):
        if isinstance(node, dict):
            if "$ref" in node:
                return inline(copy.deepcopy(defs[node["$ref"].rsplit("/", 1)[1]]))
            return {k: inline(v) for k, v in node.items() if k != "$defs"}
        if isinstance(node, list):
            return [inline(v) for v in node]
        return node

    outline = inline(root)
    key = outline["properties"]["keyframes"]["items"]["properties"]
    for name in ("parts", "depth"):
        names = list(key[name]["properties"])
        key[name] = {"type": "object", "propertyNames": {"enum": names}}
    cls = jsonschema.validators.validator_for(root)
    return cls(outline)


def _is_number(value: object, low: float, high: float) -> bool:
    return isinstance(value, (int, float)) and type(value) is not bool and low <= value <= high


def _points_ok(points: object) -> bool:
    """Exactly what the schema's "points" says: 5 lists of 2 numbers within the bounds."""
    lim = MAX_COORDINATE
    return (
        type(points) is list
        and len(points) == N_POINTS
        and all(
            type(p) is list
            and len(p) == 2
            and _is_number(p[0], -lim, lim)
            and _is_number(p[1], -lim, lim)
            for p in points
        )
    )


def _flags_ok(flags: object) -> bool:
    """Exactly what the schema's "flags" says: 4 of -1, 0, 1."""
    return (
        type(flags) is list
        and len(flags) == N_SEGMENTS
        and all(type(v) in (int, float) and v in (-1, 0, 1) for v in flags)
    )


def _first_bad_bulk(raw: dict) -> int | None:
    """The index of the first keyframe whose points or flags break the schema, or None."""
    for i, key in enumerate(raw["keyframes"]):
        if not all(_points_ok(v) for v in key["parts"].values()):
            return i
        if not all(_flags_ok(v) for v in key.get("depth", {}).values()):
            return i
    return None


# -- reading --------------------------------------------------------------------------------
def read_project(path: str | os.PathLike) -> Project:
    """Read a `.stick` file. Raises StickFileError (also for a file that cannot be read,
    that is not a regular file, e.g. a FIFO, or that is larger than MAX_FILE_BYTES)."""
    path = Path(path)
    try:
        data = read_regular_file(path, MAX_FILE_BYTES)
    except UnreadableFile as error:
        raise StickFileError(f"the file {error}", path=path) from None
    try:
        return loads_project(data)
    except StickFileError as error:
        error.path = path
        raise


def loads_project(data: str | bytes | bytearray) -> Project:
    """Parse a project (version 2, or an older one migrated) from text or UTF-8 bytes.
    Relative avatar and reference paths are kept as written (`resolve_avatar_path`,
    `with_absolute_avatar` and `with_absolute_reference` resolve them)."""
    raw = _parse_json(data)
    _check_header(raw)
    assert isinstance(raw, dict)  # _check_header refuses anything else
    raw = _migrated(raw)
    error = _first_schema_error(raw)
    if error is not None:
        raise error
    return _build_project(raw)


def _parse_json(data: str | bytes | bytearray) -> object:
    if isinstance(data, (bytes, bytearray)):
        if len(data) > MAX_FILE_BYTES:
            raise StickFileError(
                f"the file is larger than {MAX_FILE_BYTES // 2**20} MB, too large for a project"
            )
        try:
            text = bytes(data).decode("utf-8-sig")
        except UnicodeDecodeError as error:
            raise StickFileError(
                f"the file is not UTF-8 text "
                f"(byte 0x{data[error.start]:02x} at position {error.start})"
            ) from None
    elif isinstance(data, str):
        text = data
        if len(text) > MAX_FILE_BYTES:
            raise StickFileError(
                f"the file is larger than {MAX_FILE_BYTES // 2**20} MB, too large for a project"
            )
    else:
        raise TypeError(f"loads_project takes str or bytes, not {type(data).__name__}")
    if not text.strip():
        raise StickFileError("the file is empty")
    values = text.count(",") + text.count("[") + text.count("{")
    if values > MAX_JSON_VALUES:
        raise StickFileError(
            f"the file holds more than {MAX_JSON_VALUES // 1_000_000} million values, "
            "too many for a project"
        )
    try:
        raw = json.loads(
            text,
            parse_constant=_refuse_constant,
            parse_float=_finite_float,
            object_pairs_hook=_unique_keys,
        )
    except StickFileError:
        raise
    except json.JSONDecodeError as error:
        raise StickFileError(
            f"the file is not valid JSON ({error.msg}: line {error.lineno}, column {error.colno})"
        ) from None
    except RecursionError:
        raise StickFileError("the file's JSON is nested too deeply to be a project") from None
    except ValueError as error:  # e.g. an integer with more digits than Python converts
        raise StickFileError(f"the file holds a number that cannot be read ({error})") from None
    if _MAYBE_SURROGATE.search(text):
        _refuse_lone_surrogates(raw)
    return raw


#: A JSON escape of a surrogate, or a surrogate itself (in text given as str): only then is
#: the parsed tree walked for an unpaired one.
_MAYBE_SURROGATE = re.compile(r"\\u[dD][89a-fA-F]|[\ud800-\udfff]")


def _refuse_lone_surrogates(raw: object) -> None:
    """Refuse text holding an unpaired surrogate (e.g. an escaped \\ud800): it is not
    Unicode, so the file could be opened but never saved again."""
    stack: list[tuple[object, list]] = [(raw, [])]
    while stack:
        value, path = stack.pop()
        if isinstance(value, str):
            bad = _lone_surrogate(value)
            if bad is not None:
                where = _field(path) or "the project"
                raise StickFileError(
                    f"{where} holds text with a lone surrogate (\\u{ord(bad):04x}), which is "
                    "not valid Unicode and could not be saved again",
                    field=_field(path) or None,
                )
        elif isinstance(value, dict):
            for key, child in value.items():
                if _lone_surrogate(key) is not None:
                    raise StickFileError(
                        f"{_field(path) or 'the project'} has a key with a lone surrogate, "
                        "which is not valid Unicode and could not be saved again",
                        field=_field(path) or None,
                    )
                stack.append((child, [*path, key]))
        elif isinstance(value, list):
            stack.extend((child, [*path, i]) for i, child in enumerate(value))


def _lone_surrogate(text: str) -> str | None:
    try:
        text.encode("utf-8")
    except UnicodeEncodeError as error:
        return text[error.start]
    return None


def _refuse_constant(name: str):
    raise StickFileError(f"the file contains {name}, which is not a number a project may hold")


def _finite_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise StickFileError(f"the number {text[:40]} is too large to be a coordinate")
    return value


def _unique_keys(pairs: list[tuple[str, object]]) -> dict:
    result: dict = {}
    for key, value in pairs:
        if key in result:
            raise StickFileError(f"the key {_quote(key)} appears twice in one object", field=key)
        result[key] = value
    return result


def _check_header(raw: object) -> int:
    """The format name and version, before anything else, so a newer file gets the right
    sentence rather than a schema complaint about a field it added."""
    if not isinstance(raw, dict):
        raise StickFileError(f"the file must hold one JSON object, found {_kind(raw)}")
    if "format" not in raw:
        raise StickFileError(
            'this is not a StickAnimator project: "format" is missing', field="format"
        )
    if raw["format"] != FORMAT_NAME:
        raise StickFileError(
            f'format must be "{FORMAT_NAME}", found {_show(raw["format"])}', field="format"
        )
    if "version" not in raw:
        raise StickFileError("version is missing", field="version")
    version = raw["version"]
    if (
        isinstance(version, bool)
        or not isinstance(version, (int, float))
        or version != int(version)
    ):
        raise StickFileError(
            f"version must be a whole number, found {_show(version)}", field="version"
        )
    version = int(version)
    if version > VERSION:
        raise StickFileError(
            f"the file was written by a newer StickAnimator (version {version}); "
            f"this one reads version {VERSION}",
            field="version",
        )
    if version < 1:
        raise StickFileError(f"version must be 1 to {VERSION}, found {version}", field="version")
    return version


def _migrated(raw: dict) -> dict:
    """The file's plain data in the current layout: each older version is brought one step
    up until it is the current one (docs/file-format.md, "Versions"), before the schema
    check; anything malformed is left for the schema to name."""
    if int(raw["version"]) == 1:
        raw = _v2_from_v1(raw)
    return raw


def _v2_from_v1(raw: dict) -> dict:
    """Version 1 -> 2: the defaults of the fields version 2 added."""
    raw = dict(raw, version=2)
    # -- reference (top level): no reference picture ----------------------------------------
    raw["reference"] = None
    # -- playback range and easing: settings.playback gets the defaults (play up to the last
    # key, not looped, real time); keys get no easing (null: the project's interpolation)
    settings = raw.get("settings")
    if isinstance(settings, dict) and "playback" not in settings:
        raw["settings"] = dict(settings, playback=_playback_json(Playback()))
    keys = raw.get("keyframes")
    if isinstance(keys, list):
        # -- per key: no easing (null: the project's interpolation), no facing (null:
        # guessed from the drawing)
        raw["keyframes"] = [
            {"easing": None, "facing": None, **key} if isinstance(key, dict) else key
            for key in keys
        ]
    return raw


def _playback_json(playback: Playback) -> dict:
    return {
        "start": playback.start,
        "end": playback.end,
        "loop": playback.loop,
        "speed": float(playback.speed),
    }


def _playback_from_json(raw: dict) -> Playback:
    return Playback(
        start=int(raw["start"]),
        end=None if raw["end"] is None else int(raw["end"]),
        loop=raw["loop"],
        speed=float(raw["speed"]),
    )


def _first_schema_error(raw: dict) -> StickFileError | None:
    """Validate against the schema: the outline with jsonschema, the bulk numbers in
    Python; whatever fails is described by the full validator, so the sentence is always
    the schema's."""
    if _outline_validator().is_valid(raw):
        bad = _first_bad_bulk(raw)
        if bad is None:
            return _semantic_error(raw)
        # describe it from that key alone (the full validator on 120 keys takes 250 ms)
        only = dict(raw, keyframes=[raw["keyframes"][bad]])
        return _schema_error(only, keyframe_index=bad)
    return _schema_error(raw)


def _schema_error(raw: dict, keyframe_index: int | None = None) -> StickFileError:
    import jsonschema.exceptions

    best = jsonschema.exceptions.best_match(_validator().iter_errors(raw))
    if best is None:  # the two checks disagree: a bug, never user input
        raise AssertionError("the schema accepts what the bulk check refused")
    path = list(best.absolute_path)
    if keyframe_index is not None and len(path) >= 2 and path[0] == "keyframes":
        path[1] = keyframe_index
    return StickFileError(_sentence(best, path), field=_field(path) or None)


def _semantic_error(raw: dict) -> StickFileError | None:
    """What a schema cannot say: frames are unique and inside the animation, the extra
    values are not absurdly deep."""
    duration = int(raw["settings"]["duration_frames"])
    seen: dict[int, int] = {}
    for i, key in enumerate(raw["keyframes"]):
        frame = int(key["frame"])
        name = f"keyframes[{i}].frame"
        if frame in seen:
            return StickFileError(
                f"{name} is {frame}, a frame keyframes[{seen[frame]}] already uses", field=name
            )
        if frame >= duration:
            return StickFileError(
                f"{name} must be less than settings.duration_frames ({duration}), found {frame}",
                field=name,
            )
        seen[frame] = i
    for key, value in raw.items():
        if key not in _KNOWN_TOP and _deeper_than(value, MAX_EXTRA_DEPTH):
            return StickFileError(
                f"{_field([key])} is nested more than {MAX_EXTRA_DEPTH} levels deep", field=key
            )
    return None


def _deeper_than(value: object, limit: int) -> bool:
    """Whether lists and objects nest more than `limit` deep in `value`: a walk with one
    iterator per level, so it costs memory for the depth (at most `limit`), not the size."""
    stack = [iter((value,))]
    while stack:
        for item in stack[-1]:
            if isinstance(item, (dict, list)):
                if len(stack) > limit:
                    return True
                stack.append(iter(item.values() if isinstance(item, dict) else item))
                break
        else:
            stack.pop()
    return False


def _build_project(raw: dict) -> Project:
    s = raw["settings"]
    try:
        settings = Settings(
            fps=int(s["fps"]),
            duration_frames=int(s["duration_frames"]),
            interpolation=s["interpolation"],
            proportions=s["proportions"],
            root_motion=s["root_motion"],
            playback=_playback_from_json(s["playback"]),
        )
    except ValueError as error:
        raise StickFileError(f"settings: {error}", field="settings") from None
    avatar = None
    if raw["avatar"] is not None:
        mapping = raw["avatar"].get("mapping", {})
        avatar = AvatarRef(
            raw["avatar"]["path"], {role: list(names) for role, names in mapping.items()}
        )
    keys: dict[int, Pose] = {}
    for i, key in enumerate(raw["keyframes"]):
        try:
            keys[int(key["frame"])] = _pose_from_json(key)
        except ValueError as error:
            raise StickFileError(f"keyframes[{i}]: {error}", field=f"keyframes[{i}]") from None
    extra = {k: v for k, v in raw.items() if k not in _KNOWN_TOP}
    reference = _reference_from_json(raw["reference"])
    return Project(settings=settings, avatar=avatar, keys=keys, extra=extra, reference=reference)


# -- reference (top level) ----------------------------------------------------------------------
def _reference_from_json(value: dict | None) -> ReferenceRef | None:
    if value is None:
        return None
    try:
        return ReferenceRef(
            value["path"],
            float(value["opacity"]),
            float(value["scale"]),
            (float(value["offset"][0]), float(value["offset"][1])),
        )
    except ValueError as error:
        raise StickFileError(f"reference: {error}", field="reference") from None


def _reference_to_json(ref: ReferenceRef | None) -> dict | None:
    if ref is None:
        return None
    return {
        "path": ref.path,
        "opacity": ref.opacity,
        "scale": ref.scale,
        "offset": list(ref.offset),
    }


def _pose_from_json(key: dict) -> Pose:
    parts = np.full((N_PARTS, N_POINTS, 2), np.nan)
    for name, points in key["parts"].items():
        parts[PART_INDEX[name]] = points
    depth = np.zeros((N_PARTS, N_SEGMENTS), np.int8)
    for name, flags in key.get("depth", {}).items():
        depth[PART_INDEX[name]] = flags
    head = key["head"]
    return Pose(
        head_center=head["center"],
        head_radius=head["radius"],
        eyes=head.get("eyes", [0.0, 0.0]),
        parts=parts,
        depth=depth,
        easing=key.get("easing"),
        facing=key.get("facing"),  # version 2: yaw in degrees, or None to guess
    )


# -- the sentences ----------------------------------------------------------------------------
def _field(path) -> str:
    """``keyframes[2].parts.left_arm``; a key that is not a plain name is quoted,
    ``avatar.mapping["my role"]``, so a sentence never holds a raw newline."""
    text = ""
    for item in path:
        if isinstance(item, int):
            text += f"[{item}]"
        elif _PLAIN_NAME.fullmatch(str(item)):
            text += f".{item}" if text else str(item)
        else:
            text += f"[{_quote(str(item))}]"
    return text


_PLAIN_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def _quote(text: str) -> str:
    """Text in double quotes with control and format characters escaped (`limits.shown`),
    shortened to 40 characters."""
    return '"' + shown(text, 40).replace('"', '\\"') + '"'


def _kind(value: object) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return f"the number {value!r}"
    if isinstance(value, str):
        return f"the text {_quote(value)}"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    if isinstance(value, dict):
        return "an object"
    return type(value).__name__


def _short(text: str, limit: int = 40) -> str:
    return text if len(text) <= limit else text[: limit - 1] + "…"


def _show(value: object) -> str:
    return _quote(value) if isinstance(value, str) else _kind(value)


_TYPE_WORDS = {
    "number": "a number",
    "integer": "a whole number",
    "string": "text",
    "boolean": "true or false",
    "array": "a list",
    "object": "an object",
    "null": "null",
}


def _sentence(error, path: list) -> str:
    """One sentence for one jsonschema error, naming the field at `path`."""
    where = _field(path)
    subject = where or "the project"
    schema = error.schema
    noun = schema.get("x-noun", "items")
    kind, value = error.validator, error.validator_value
    instance = error.instance
    if kind == "type":
        types = [value] if isinstance(value, str) else list(value)
        wanted = " or ".join(_TYPE_WORDS.get(t, t) for t in types)
        return f"{subject} must be {wanted}, found {_kind(instance)}"
    if kind in ("minItems", "maxItems"):
        lo, hi = schema.get("minItems"), schema.get("maxItems")
        count = (
            f"{lo}" if lo == hi else (f"at least {lo}" if kind == "minItems" else f"at most {hi}")
        )
        return f"{subject} must have {count} {noun}, found {len(instance)}"
    if kind == "required":
        missing = [name for name in value if name not in instance]
        return f'{subject} is missing "{missing[0]}"'
    if kind == "additionalProperties":
        known = set(schema.get("properties", {}))
        unknown = sorted(k for k in instance if k not in known)
        what = schema.get("x-unknown", "field")
        return f"{subject} has an unknown {what} {_quote(unknown[0])}"
    if kind == "enum":
        choices = ", ".join(json.dumps(v) for v in value)
        return f"{subject} must be one of {choices}, found {_show(instance)}"
    if kind == "const":
        return f"{subject} must be {json.dumps(value)}, found {_show(instance)}"
    if kind == "minimum":
        return f"{subject} must be at least {value}, found {instance!r}"
    if kind == "maximum":
        return f"{subject} must be at most {value}, found {instance!r}"
    if kind == "exclusiveMinimum":
        return f"{subject} must be more than {value}, found {instance!r}"
    if kind == "exclusiveMaximum":
        return f"{subject} must be less than {value}, found {instance!r}"
    if kind == "minLength":
        return f"{subject} must not be empty"
    return f"{subject} is not valid ({error.message})"


# -- writing ----------------------------------------------------------------------------------
def dumps_project(project: Project) -> str:
    """The file's text: stable key order, keys sorted by frame, one point per `[x, y]`, so
    the same project always gives the same bytes."""
    s = project.settings
    settings = {
        "fps": s.fps,
        "duration_frames": s.duration_frames,
        "interpolation": s.interpolation,
        "proportions": s.proportions,
        "root_motion": bool(s.root_motion),
        "playback": _playback_json(s.playback),
    }
    avatar = None
    if project.avatar is not None:
        mapping = {
            role: list(project.avatar.mapping[role]) for role in sorted(project.avatar.mapping)
        }
        avatar = {"path": project.avatar.path, "mapping": mapping}
    lines = [
        "{",
        f'  "format": {_compact(FORMAT_NAME)},',
        f'  "version": {VERSION},',
        f'  "settings": {_compact(settings)},',
        f'  "avatar": {_compact(avatar)},',
        f'  "reference": {_compact(_reference_to_json(project.reference))},',
    ]
    frames = sorted(project.keys)
    if frames:
        lines.append('  "keyframes": [')
        for n, frame in enumerate(frames):
            lines.extend(_key_lines(int(frame), project.keys[frame], last=n == len(frames) - 1))
        lines.append("  ]" + ("," if project.extra else ""))
    else:
        lines.append('  "keyframes": []' + ("," if project.extra else ""))
    extras = list(project.extra.items())
    for n, (key, value) in enumerate(extras):
        if key in _KNOWN_TOP:
            raise ValueError(f"Project.extra must not hold the known key {key!r}")
        body = json.dumps(value, indent=2, ensure_ascii=False, allow_nan=False).replace(
            "\n", "\n  "
        )
        lines.append(
            f"  {json.dumps(key, ensure_ascii=False)}: {body}"
            + ("," if n < len(extras) - 1 else "")
        )
    lines.append("}")
    return "\n".join(lines) + "\n"


def _compact(value: object) -> str:
    return json.dumps(value, ensure_ascii=False, allow_nan=False, separators=(", ", ": "))


def _key_lines(frame: int, pose: Pose, last: bool) -> list[str]:
    head = {
        "center": [float(v) for v in pose.head_center],
        "radius": float(pose.head_radius),
        "eyes": [float(v) for v in pose.eyes],
    }
    drawn = [name for name in PART_NAMES if pose.has(name)]
    out = ["    {", f'      "frame": {frame},', f'      "head": {_compact(head)},']
    if drawn:
        out.append('      "parts": {')
        for n, name in enumerate(drawn):
            points = [[float(x), float(y)] for x, y in pose.part(name)]
            comma = "," if n < len(drawn) - 1 else ""
            out.append(f'        "{name}": {_compact(points)}{comma}')
        out.append("      },")
    else:
        out.append('      "parts": {},')
    depth = {name: [int(v) for v in pose.depth[i]] for i, name in enumerate(PART_NAMES)}
    out.append(f'      "depth": {_compact(depth)},')
    out.append(f'      "easing": {_compact(pose.easing)},')
    facing = None if pose.facing is None else float(pose.facing)
    out.append(f'      "facing": {_compact(facing)}')
    out.append("    }" + ("" if last else ","))
    return out


def backup_path(path: str | os.PathLike) -> Path:
    """Where `write_project` keeps the previous file: ``name.stick.bak``."""
    path = Path(path)
    return path.with_name(path.name + BACKUP_SUFFIX)


def write_project(project: Project, path: str | os.PathLike, backup: bool = True) -> None:
    """Save atomically (`write_atomic`); with `backup`, the previous file is also kept as
    ``name.stick.bak``. Raises OSError when the folder cannot be written, ValueError for an
    unwritable project."""
    write_atomic(path, dumps_project(project).encode("utf-8"), backup=backup)


#: Hidden temporaries of an interrupted save (`.name.1a2b3c4d.tmp`, `.name.bak.1a2b3c4d.tmp`)
#: older than this are removed by the next save of the same file; younger ones may belong
#: to a save still running in another process.
STALE_TEMP_SECONDS = 60.0


def write_atomic(path: str | os.PathLike, data: bytes, backup: bool = False) -> None:
    """Write `data` atomically: to a temporary file in the same folder, flushed to disk, then
    renamed over `path` in one step, so an interrupted write leaves the previous file as it
    was. Through a symlink, what it points to is replaced. With `backup`, the previous file is
    kept as ``name.bak``; when the file already holds exactly `data`, nothing is written, so
    the backup keeps the version before the last real change. Stale temporaries of earlier,
    interrupted saves of the same file are removed."""
    target = Path(os.path.realpath(path))
    folder = target.parent
    _remove_stale_temporaries(folder, target.name)
    if backup and _holds(target, data):
        return
    temp = _write_temp(folder, "." + target.name, data, _mode_like(target))
    try:
        if backup and target.exists():
            _keep_backup(target)
        os.replace(temp, target)
    except BaseException:
        _remove_quietly(temp)
        raise
    _fsync_folder(folder)


def _holds(target: Path, data: bytes) -> bool:
    """Whether `target` is a regular file holding exactly `data` (compared only when the
    sizes agree; a FIFO or device is never opened)."""
    try:
        info = os.stat(target)
    except OSError:
        return False
    if not stat.S_ISREG(info.st_mode) or info.st_size != len(data):
        return False
    try:
        return read_regular_file(target, len(data)) == data
    except UnreadableFile:
        return False


def _remove_stale_temporaries(folder: Path, name: str) -> None:
    pattern = re.compile(rf"\.{re.escape(name)}(?:{re.escape(BACKUP_SUFFIX)})?\.[0-9a-f]{{8}}\.tmp")
    now = time.time()
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return
    for entry in entries:
        if not pattern.fullmatch(entry.name):
            continue
        try:
            if entry.is_file(follow_symlinks=False) and (
                now - entry.stat(follow_symlinks=False).st_mtime > STALE_TEMP_SECONDS
            ):
                os.unlink(entry.path)
        except OSError:
            pass  # gone already, or not ours to remove


def _mode_like(target: Path) -> int:
    try:
        return os.stat(target).st_mode & 0o777
    except OSError:
        return 0o666  # a new file: the umask applies


def _write_temp(folder: Path, stem: str, data: bytes, mode: int) -> Path:
    temp = folder / f"{stem}.{secrets.token_hex(4)}.tmp"
    fd = os.open(temp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0), mode)
    try:
        try:
            view = memoryview(data)
            while view:
                written = os.write(fd, view[:_CHUNK_SIZE])
                view = view[written:]
            os.fsync(fd)
        finally:
            os.close(fd)
    except BaseException:
        _remove_quietly(temp)
        raise
    return temp


def _keep_backup(target: Path) -> None:
    """Copy (or hard-link) the current file to its backup name, through a temporary name so
    that an old backup is only replaced by a complete one."""
    backup = backup_path(target)
    temp = target.with_name(f".{backup.name}.{secrets.token_hex(4)}.tmp")
    try:
        try:
            os.link(target, temp)
        except OSError:  # no hard links here (FAT, some network shares): copy instead
            shutil.copy2(target, temp)
        os.replace(temp, backup)
    except BaseException:
        _remove_quietly(temp)
        raise


def _fsync_folder(folder: Path) -> None:
    """Make the rename itself durable where the platform allows it (POSIX)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass  # some file systems refuse fsync on a folder; the rename has happened anyway
    try:
        os.close(fd)
    except OSError:
        pass


def _remove_quietly(path: Path) -> None:
    try:
        os.unlink(path)
    except OSError:
        pass


def with_absolute_avatar(project: Project, read_from: str | os.PathLike) -> Project:
    """The project with its avatar path made absolute against the file it was read from, so a
    save elsewhere keeps pointing at the same avatar file."""
    ref = project.avatar
    if ref is None:
        return project
    resolved = resolve_avatar_path(ref, read_from)
    assert resolved is not None  # a reference always resolves
    project = project.copy()
    project.avatar = AvatarRef(str(resolved.absolute()), ref.mapping)
    return project


def with_avatar_relative_to(project: Project, target: str | os.PathLike) -> Project:
    """The project as written to `target`: an avatar file inside the project's folder (or
    below it) is written relative to it, so the folder can move as a whole; any other avatar
    path is written as it is."""
    ref = project.avatar
    if ref is None:
        return project
    try:
        written = Path(ref.path).relative_to(Path(target).parent.absolute()).as_posix()
    except ValueError:
        written = ref.path
    project = project.copy()
    project.avatar = AvatarRef(written, ref.mapping)
    return project


def with_absolute_reference(project: Project, read_from: str | os.PathLike) -> Project:
    """The project with its reference picture's path made absolute against the file it was
    read from (the avatar's rule, `with_absolute_avatar`)."""
    ref = project.reference
    if ref is None:
        return project
    path = Path(ref.path).expanduser()
    if not path.is_absolute():
        path = Path(read_from).parent / path
    project = project.copy()
    project.reference = ref.with_changes(path=str(path.absolute()))
    return project


def with_reference_relative_to(project: Project, target: str | os.PathLike) -> Project:
    """The project as written to `target`: a reference file inside the project's folder (or
    below it) is written relative to it, any other with its absolute path."""
    ref = project.reference
    if ref is None:
        return project
    try:
        written = Path(ref.path).relative_to(Path(target).parent.absolute()).as_posix()
    except ValueError:
        written = ref.path
    project = project.copy()
    project.reference = ref.with_changes(path=written)
    return project


def resolve_avatar_path(
    ref: AvatarRef | None, project_path: str | os.PathLike | None
) -> Path | None:
    """The avatar file a reference points to: relative paths are relative to the folder of
    the project file (or the current folder for an unsaved project)."""
    if ref is None:
        return None
    path = Path(ref.path).expanduser()
    if path.is_absolute() or project_path is None:
        return path
    return Path(project_path).parent / path
