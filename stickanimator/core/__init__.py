"""The pure engine: numpy/scipy only. No Qt, no OpenGL, no files."""
