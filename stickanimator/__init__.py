"""StickAnimator: animate a 3D character by drawing stick figures."""

#: The one place the version is written: pyproject.toml reads it (`dynamic = ["version"]`),
#: `stickanimator --version` prints it and About shows it.
__version__ = "0.1.0"
