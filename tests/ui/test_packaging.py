"""The desktop entry, AppStream metainfo and MIME type agree with each other and the app."""

from __future__ import annotations

import configparser
import os
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

PACKAGING = Path(__file__).resolve().parents[2] / "packaging"
APP_ID = "org.stickanimator.StickAnimator"


def test_desktop_entry():
    entry = configparser.ConfigParser(interpolation=None)
    entry.optionxform = str
    entry.read(PACKAGING / f"{APP_ID}.desktop", encoding="utf-8")
    desktop = entry["Desktop Entry"]
    assert desktop["Type"] == "Application"
    assert desktop["Exec"].split()[0] == "stickanimator"
    assert desktop["Icon"] == APP_ID
    assert "application/x-stickanimator" in desktop["MimeType"]
    assert desktop["Categories"].endswith(";")


def test_metainfo_and_mime_type():
    root = ET.parse(PACKAGING / f"{APP_ID}.metainfo.xml").getroot()
    assert root.get("type") == "desktop-application"
    assert root.findtext("id") == APP_ID
    assert root.findtext("launchable") == f"{APP_ID}.desktop"
    mime = ET.parse(PACKAGING / "stickanimator-mime.xml").getroot()
    ns = {"m": "http://www.freedesktop.org/standards/shared-mime-info"}
    assert mime.find("m:mime-type/m:glob", ns).get("pattern") == "*.stick"


def test_install_script(tmp_path):
    done = subprocess.run(
        ["sh", str(PACKAGING / "install-desktop-entry.sh")],
        env=dict(os.environ, XDG_DATA_HOME=str(tmp_path)),
        capture_output=True,
        text=True,
        check=True,
    )
    assert "installed" in done.stdout
    assert (tmp_path / "applications" / f"{APP_ID}.desktop").exists()
    assert (tmp_path / "icons/hicolor/scalable/apps" / f"{APP_ID}.svg").exists()
