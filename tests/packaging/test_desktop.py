"""StickAnimator as a desktop citizen: the desktop entry, AppStream metainfo, MIME type and
icons agree with each other and the app, pass the freedesktop validators, and the install
script makes a double-clicked .stick file open in StickAnimator."""

from __future__ import annotations

import configparser
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

import stickanimator
from stickanimator.resources import resource_path

PACKAGING = Path(__file__).resolve().parents[2] / "packaging"
INSTALL = PACKAGING / "install-desktop-entry.sh"
APP_ID = "org.stickanimator.StickAnimator"
MIME = "application/x-stickanimator"
ICON_SIZES = (16, 22, 24, 32, 48, 64, 128, 256, 512)


def _desktop_entry(path: Path) -> configparser.SectionProxy:
    entry = configparser.ConfigParser(interpolation=None)
    entry.optionxform = str  # type: ignore[assignment]
    entry.read(path, encoding="utf-8")
    return entry["Desktop Entry"]


def test_desktop_entry():
    desktop = _desktop_entry(PACKAGING / f"{APP_ID}.desktop")
    assert desktop["Type"] == "Application"
    assert desktop["Exec"] == "stickanimator %f"
    assert desktop["Icon"] == APP_ID
    assert MIME in desktop["MimeType"].split(";")
    assert desktop["Categories"].endswith(";")


def test_metainfo_and_mime_type():
    root = ET.parse(PACKAGING / f"{APP_ID}.metainfo.xml").getroot()
    assert root.get("type") == "desktop-application"
    assert root.findtext("id") == APP_ID
    assert root.findtext("launchable") == f"{APP_ID}.desktop"
    assert root.findtext("provides/mediatype") == MIME
    mime = ET.parse(PACKAGING / "stickanimator-mime.xml").getroot()
    ns = {"m": "http://www.freedesktop.org/standards/shared-mime-info"}
    assert mime.find("m:mime-type", ns).get("type") == MIME
    assert mime.find("m:mime-type/m:glob", ns).get("pattern") == "*.stick"


def test_the_newest_release_in_the_metainfo_is_the_package_version():
    root = ET.parse(PACKAGING / f"{APP_ID}.metainfo.xml").getroot()
    assert root.find("releases/release").get("version") == stickanimator.__version__


@pytest.mark.skipif(shutil.which("desktop-file-validate") is None, reason="desktop-file-utils")
def test_desktop_entry_passes_desktop_file_validate():
    done = subprocess.run(
        ["desktop-file-validate", str(PACKAGING / f"{APP_ID}.desktop")],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0 and not done.stdout.strip(), done.stdout + done.stderr


@pytest.mark.skipif(shutil.which("appstreamcli") is None, reason="appstream is not installed")
def test_metainfo_passes_appstreamcli_validate():
    done = subprocess.run(
        ["appstreamcli", "validate", "--no-net", str(PACKAGING / f"{APP_ID}.metainfo.xml")],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stdout + done.stderr


def test_icon_set_is_the_svg_and_pngs_from_16_to_512_pixels():
    from PIL import Image

    svg = ET.parse(resource_path("icons", "stickanimator.svg")).getroot()
    assert svg.tag.endswith("svg")
    for size in ICON_SIZES:
        with Image.open(resource_path("icons", "png", f"stickanimator-{size}.png")) as png:
            assert png.format == "PNG" and png.size == (size, size)
            assert png.mode == "RGBA" and png.getextrema()[3][0] == 0  # transparent corners


def _home_env(home: Path) -> dict[str, str]:
    """A user whose home is `home`, with the XDG folders at their defaults inside it."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("XDG_")}
    env["HOME"] = str(home)
    return env


def _install(env: dict[str, str], *args: str) -> subprocess.CompletedProcess:
    done = subprocess.run(["sh", str(INSTALL), *args], env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return done


def _mime_of(file_name: str, env: dict[str, str]) -> str:
    """The MIME type Qt's file dialogs (and the freedesktop database) give a file name."""
    code = (
        "import sys; from PySide6.QtCore import QMimeDatabase as D; "
        "print(D().mimeTypeForFile(sys.argv[1], D.MatchMode.MatchExtension).name())"
    )
    done = subprocess.run(
        [sys.executable, "-c", code, file_name], env=env, capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


@pytest.mark.skipif(shutil.which("xdg-mime") is None, reason="xdg-utils is not installed")
def test_after_the_install_script_a_stick_file_opens_in_stickanimator(tmp_path):
    env = _home_env(tmp_path)
    program = tmp_path / "app" / "stickanimator"
    assert _mime_of("walk.stick", env) != MIME
    done = _install(env, "--exec", str(program))
    assert "installed" in done.stdout
    share = tmp_path / ".local" / "share"
    query = subprocess.run(
        ["xdg-mime", "query", "default", MIME], env=env, capture_output=True, text=True
    )
    assert query.stdout.strip() == f"{APP_ID}.desktop", query.stderr
    assert _mime_of("walk.stick", env) == MIME
    entry = _desktop_entry(share / "applications" / f"{APP_ID}.desktop")
    assert entry["Exec"] == f"{program} %f" and entry["TryExec"] == str(program)
    assert (share / "metainfo" / f"{APP_ID}.metainfo.xml").is_file()
    assert (share / "icons/hicolor/scalable/apps" / f"{APP_ID}.svg").is_file()
    for size in ICON_SIZES:
        assert (share / f"icons/hicolor/{size}x{size}/apps/{APP_ID}.png").is_file()

    _install(env, "--uninstall")
    assert not (share / "applications" / f"{APP_ID}.desktop").exists()
    assert not list(share.glob(f"icons/hicolor/*/apps/{APP_ID}.*"))
    assert _mime_of("walk.stick", env) != MIME


def test_install_script_honours_prefix_and_xdg_data_home(tmp_path):
    env = _home_env(tmp_path / "home")
    _install(dict(env, XDG_DATA_HOME=str(tmp_path / "data")), "--exec", "stickanimator")
    assert (tmp_path / "data" / "applications" / f"{APP_ID}.desktop").is_file()
    _install(dict(env, PREFIX=str(tmp_path / "prefix")), "--exec", "stickanimator")
    assert (tmp_path / "prefix/share/mime/packages" / f"{APP_ID}.xml").is_file()
    assert not (tmp_path / "home" / ".local" / "share" / "applications").exists()


def test_install_script_refuses_a_program_path_it_cannot_write_into_exec(tmp_path):
    env = _home_env(tmp_path)
    done = subprocess.run(
        ["sh", str(INSTALL), "--exec", "/opt/my apps/stickanimator"],
        env=env,
        capture_output=True,
        text=True,
    )
    assert done.returncode == 2 and "spaces" in done.stderr
    assert not (tmp_path / ".local").exists()
