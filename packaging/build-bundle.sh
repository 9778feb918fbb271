#!/usr/bin/env bash
# Build the one-folder bundle dist/StickAnimator/ (PyInstaller, packaging/stickanimator.spec):
# a folder to copy anywhere and run as dist/StickAnimator/stickanimator, no Python needed.
# The build venv (build/bundle-venv) gets the package and PyInstaller at the versions of
# packaging/constraints.txt. The folder also carries the desktop-entry installer and its files
# (share/), README and licence text. Then run packaging/check-bundle.sh to try it.
#
#     packaging/build-bundle.sh          (PYTHON=python3.12 to choose the interpreter)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
python=${PYTHON:-python3}
venv=build/bundle-venv
[ -x "$venv/bin/python" ] || "$python" -m venv "$venv"
"$venv/bin/pip" install --quiet -c packaging/constraints.txt ".[bundle]"
rm -rf build/pyinstaller dist/StickAnimator
"$venv/bin/pyinstaller" --noconfirm --log-level WARN --distpath dist \
  --workpath build/pyinstaller packaging/stickanimator.spec
out=dist/StickAnimator
mkdir -p "$out/share/icons/png"
cp packaging/install-desktop-entry.sh packaging/org.stickanimator.StickAnimator.desktop \
  packaging/org.stickanimator.StickAnimator.metainfo.xml packaging/stickanimator-mime.xml "$out/share/"
cp resources/icons/stickanimator.svg "$out/share/icons/"
cp resources/icons/png/*.png "$out/share/icons/png/"
cp README.md "$out/"
echo "built $out: $(du -sh "$out" | cut -f1) ($(find "$out" -type f | wc -l) files)"
