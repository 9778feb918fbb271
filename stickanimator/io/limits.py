"""The limits on what the readers take from a file, and the few helpers that keep them.

Every reader of a file the user was given (projects, avatars, their buffers and textures)
goes through `read_regular_file` (only regular files, size checked before reading) and
`decode_image` (Pillow's bomb check, large textures downscaled); every message that quotes a
file's contents or names passes it through `shown`. docs/reliability.md lists the limits.
"""

from __future__ import annotations

import io as _io
import logging
import os
import stat
import warnings
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np

log = logging.getLogger("stickanimator.io")

MB = 1 << 20
#: An avatar file (.gltf, .glb, .vrm, .md5mesh) and each external buffer or image file.
MAX_AVATAR_FILE_BYTES = 256 * MB
#: Everything one avatar reads: its file, external buffers and images together.
MAX_AVATAR_TOTAL_BYTES = 512 * MB
#: A `data:` URI's decoded bytes.
MAX_DATA_URI_BYTES = 64 * MB
#: Numbers (components) in all the accessors one avatar reads, and in one decoded
#: (meshopt) bufferView's bytes: what the arrays built from them may cost.
MAX_ACCESSOR_COMPONENTS = 32_000_000
MAX_DECODED_VIEW_BYTES = 128 * MB
#: Joints a skeleton may have (real rigs have tens to a few hundred).
MAX_JOINTS = 20_000
#: Magnitude of any coordinate, translation or matrix entry an avatar may hold.
MAX_AVATAR_COORDINATE = 1e7
#: Texture pixels: more than this is refused (a decompression bomb or no real texture);
#: a side longer than MAX_TEXTURE_SIDE is downscaled to it, keeping the aspect.
MAX_TEXTURE_PIXELS = 8192 * 8192
MAX_TEXTURE_SIDE = 4096


class UnreadableFile(Exception):
    """A file that cannot or may not be read; str is a phrase to follow the file's name,
    e.g. "is not a regular file (it is a FIFO)". `missing` is True when it does not exist."""

    def __init__(self, phrase: str, missing: bool = False) -> None:
        super().__init__(phrase)
        self.missing = missing


_KINDS = (
    (stat.S_ISDIR, "a folder"),
    (stat.S_ISFIFO, "a FIFO"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def _kind_of(mode: int) -> str:
    for test, name in _KINDS:
        if test(mode):
            return name
    return "not a plain file"


def size_text(n: int) -> str:
    """A byte count for a sentence: '2.0 GB', '300 MB', '12 KB'."""
    if n >= 1 << 30:
        return f"{n / (1 << 30):.1f} GB"
    if n >= MB:
        return f"{n / MB:.0f} MB"
    return f"{max(n, 1) / 1024:.0f} KB"


def _open_regular(path: str | os.PathLike[str]) -> tuple[int, os.stat_result]:
    """A descriptor of `path` opened without blocking, and its stat, if it is a regular file."""
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0)
    try:
        fd = os.open(path, flags)
    except (OSError, ValueError) as error:
        raise UnreadableFile(
            _os_reason(error), missing=isinstance(error, FileNotFoundError)
        ) from None
    try:
        info = os.fstat(fd)
    except OSError as error:
        os.close(fd)
        raise UnreadableFile(_os_reason(error)) from None
    if not stat.S_ISREG(info.st_mode):
        os.close(fd)
        raise UnreadableFile(f"is not a regular file (it is {_kind_of(info.st_mode)})")
    return fd, info


def read_head(path: str | os.PathLike[str], size: int) -> bytes:
    """The first `size` bytes of a regular file. Raises UnreadableFile."""
    fd, _ = _open_regular(path)
    try:
        return os.read(fd, size)
    except OSError as error:
        raise UnreadableFile(_os_reason(error)) from None
    finally:
        os.close(fd)


def read_regular_file(path: str | os.PathLike[str], limit: int) -> bytes:
    """The bytes of `path`, only if it is a regular file of at most `limit` bytes.

    The file is opened without blocking (a FIFO or a device never hangs the reader) and its
    kind and size are checked on the open descriptor before anything is read. Raises
    UnreadableFile (also for what the system refuses: a missing file, a name too long, a
    folder that cannot be entered)."""
    fd, info = _open_regular(path)
    try:
        if info.st_size > limit:
            raise UnreadableFile(
                f"is {size_text(info.st_size)}, larger than the {size_text(limit)} "
                "StickAnimator reads"
            )
        chunks, total = [], 0
        while True:
            chunk = os.read(fd, min(1 << 24, limit + 1 - total))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
            if total > limit:  # it grew while being read
                raise UnreadableFile(f"is larger than the {size_text(limit)} StickAnimator reads")
        return b"".join(chunks)
    except OSError as error:
        raise UnreadableFile(_os_reason(error)) from None
    finally:
        os.close(fd)


def _os_reason(error: Exception) -> str:
    if isinstance(error, FileNotFoundError):
        return "does not exist"
    if isinstance(error, IsADirectoryError):
        return "is not a regular file (it is a folder)"
    if isinstance(error, ValueError):  # a NUL character in the name
        return "has a name no file can have"
    reason = (getattr(error, "strerror", None) or type(error).__name__).lower()
    return f"could not be read ({reason})"


# -- text fit to quote ------------------------------------------------------------------------
_SHOWN_LIMIT = 80


def shown(text: object, limit: int = _SHOWN_LIMIT) -> str:
    """`text` as a message may quote it: control, format (bidi overrides) and unpaired
    surrogate characters escaped (\\x1b, \\u202e), so a file's contents or name can neither
    drive a terminal nor break a line; shortened to `limit` characters with '…'."""
    s = str(text)
    if len(s) > limit:
        s = s[: limit - 1] + "…"
    if s.isprintable():
        return s
    return "".join(ch if ch.isprintable() else _escaped(ch) for ch in s)


def _escaped(ch: str) -> str:
    code = ord(ch)
    return f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}"


# -- library warnings ---------------------------------------------------------------------------
@contextmanager
def warnings_to_log() -> Iterator[None]:
    """Warnings raised inside (pygltflib's, numpy's, Pillow's) go to the log, not stderr,
    which carries one line for the user."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            yield
        finally:
            for w in caught:
                log.info("%s: %s", w.category.__name__, w.message)


# -- images -------------------------------------------------------------------------------------
class ImageRefused(Exception):
    """A texture that may not be decoded; str is a phrase ("is 30000 x 30000 pixels, ...")."""


def decode_image(data: bytes) -> np.ndarray | None:
    """(H, W, 4) uint8 RGBA from PNG/JPEG/WebP/... bytes, downscaled so that no side is longer
    than MAX_TEXTURE_SIDE; None when Pillow cannot decode it. Raises ImageRefused for more
    than MAX_TEXTURE_PIXELS pixels (checked from the header, before decoding)."""
    from PIL import Image

    try:
        with warnings_to_log(), Image.open(_io.BytesIO(data)) as pic:
            width, height = pic.size
            if width * height > MAX_TEXTURE_PIXELS:
                raise ImageRefused(
                    f"is {width} x {height} pixels, more than the "
                    f"{MAX_TEXTURE_PIXELS // 1_000_000} million StickAnimator decodes"
                )
            if max(width, height) > MAX_TEXTURE_SIDE:
                pic.draft("RGB", (MAX_TEXTURE_SIDE, MAX_TEXTURE_SIDE))  # JPEG decodes smaller
                pic.thumbnail((MAX_TEXTURE_SIDE, MAX_TEXTURE_SIDE))
            return np.asarray(pic.convert("RGBA"), dtype=np.uint8)
    except Image.DecompressionBombError as error:
        raise ImageRefused(f"is too large to decode ({error})") from None
    except (OSError, ValueError, SyntaxError, EOFError):
        return None
