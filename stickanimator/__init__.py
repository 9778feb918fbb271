"""StickAnimator: animate a 3D character by drawing stick figures."""

__version__ = "0.1.0"
