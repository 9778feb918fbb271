# PyInstaller spec of the one-folder bundle: dist/StickAnimator/stickanimator plus its
# _internal/ folder. Build it with packaging/build-bundle.sh (which installs the package and
# PyInstaller from packaging/constraints.txt into a build venv first), not by hand.
# -*- mode: python -*-
from pathlib import Path

from PyInstaller.utils.hooks import collect_data_files, collect_submodules

here = Path(SPECPATH)  # noqa: F821 (PyInstaller defines SPECPATH)

datas = (
    # the default avatar, examples, icons, shaders and the .stick schema: read through
    # importlib.resources, which PyInstaller's frozen importer serves from _internal/
    collect_data_files("stickanimator")
    + collect_data_files("trimesh")
    + collect_data_files("pyqtgraph", excludes=["**/examples/**"])
)
hiddenimports = (
    collect_submodules("stickanimator")
    # PyOpenGL picks its platform (GLX/EGL) and array handlers at run time by name
    + collect_submodules("OpenGL.platform")
    + collect_submodules("OpenGL.arrays")
    + ["OpenGL.GL", "OpenGL.GL.shaders"]
)

a = Analysis(  # noqa: F821
    [str(here / "bundle_entry.py")],
    pathex=[],
    datas=datas,
    hiddenimports=hiddenimports,
    # Qt modules the app never loads; Essentials has no WebEngine, so little is left to drop
    excludes=["tkinter", "PySide6.QtQml", "PySide6.QtQuick", "PySide6.QtQuickWidgets",
              "PySide6.QtSql", "PySide6.QtTest", "PySide6.QtDesigner", "PySide6.QtUiTools",
              "matplotlib", "IPython", "pytest", "hypothesis"],
    noarchive=False,
)
pyz = PYZ(a.pure)  # noqa: F821
exe = EXE(  # noqa: F821
    pyz,
    a.scripts,
    [],
    exclude_binaries=True,
    name="stickanimator",
    console=True,  # the command line (export, inspect, render) prints to the terminal
    strip=False,
    upx=False,
)
coll = COLLECT(  # noqa: F821
    exe,
    a.binaries,
    a.datas,
    strip=False,
    upx=False,
    name="StickAnimator",
)
