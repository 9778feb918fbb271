"""Files shipped with StickAnimator (default avatar, examples, icons, shaders)."""

from importlib.resources import as_file, files
from pathlib import Path


def resource_path(*parts: str) -> Path:
    """A real filesystem path to a shipped resource, e.g. resource_path("avatars", "default.glb")."""
    ref = files(__name__).joinpath(*parts)
    with as_file(ref) as path:  # wheels install as plain files, so this stays valid
        return Path(path)
