"""`import-video`'s answers that do not need the video extra: bad input is one sentence and
exit status 2, and without the extra it says how to install it."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest
from PIL import Image

from stickanimator.cli import main

HAS_EXTRA = importlib.util.find_spec("mediapipe") is not None


def run(capsys, *argv: str) -> tuple[int, str]:
    code = main(["import-video", *argv])
    return code, capsys.readouterr().err.strip()


@pytest.mark.skipif(HAS_EXTRA, reason="the video extra is installed here")
def test_without_the_extra_it_says_how_to_install_it(tmp_path, capsys):
    photo = tmp_path / "photo.png"
    Image.new("RGB", (64, 48)).save(photo)
    code, err = run(capsys, str(photo), "-o", str(tmp_path / "p.stick"))
    assert code == 2
    assert err.count("\n") == 0 and "pip install 'stickanimator[video]'" in err
    assert not (tmp_path / "p.stick").exists()


def test_bad_input_is_one_sentence_and_exit_2(tmp_path: Path, capsys):
    out = str(tmp_path / "p.stick")
    cases = {
        (str(tmp_path / "missing.mp4"), "-o", out): "does not exist",
        (str(tmp_path), "-o", out): "is not a file",
        (str(tmp_path / "x.mp4"), "-o", str(tmp_path / "p.txt")): "give -o a .stick file",
        (str(tmp_path / "x.mp4"), "-o", str(tmp_path / "no" / "p.stick")): "does not exist",
        (str(tmp_path / "x.mp4"), "-o", out, "--every", "zero"): "--every must be a whole number",
        (str(tmp_path / "x.mp4"), "-o", out, "--fps", "0"): "--fps must be from 1 to 240",
    }
    for argv, words in cases.items():
        code, err = run(capsys, *argv)
        assert code == 2, argv
        assert words in err and "\n" not in err and "Traceback" not in err, (argv, err)
    assert not Path(out).exists()
