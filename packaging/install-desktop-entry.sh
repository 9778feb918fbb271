#!/usr/bin/env sh
# Put StickAnimator in the desktop's application menu (for a pip or source install):
# the desktop entry, the AppStream metainfo, the .stick file type and the icon, under
# $PREFIX/share (default: ~/.local/share, the current user only).
set -eu
here=$(cd "$(dirname "$0")" && pwd)
share=${PREFIX:-${XDG_DATA_HOME:-$HOME/.local/share}}
[ -n "${PREFIX:-}" ] && share=$PREFIX/share
id=org.stickanimator.StickAnimator

install -Dm644 "$here/$id.desktop" "$share/applications/$id.desktop"
install -Dm644 "$here/$id.metainfo.xml" "$share/metainfo/$id.metainfo.xml"
install -Dm644 "$here/stickanimator-mime.xml" "$share/mime/packages/$id.xml"
install -Dm644 "$here/../resources/icons/stickanimator.svg" "$share/icons/hicolor/scalable/apps/$id.svg"

command -v update-mime-database >/dev/null && update-mime-database "$share/mime" || true
command -v update-desktop-database >/dev/null && update-desktop-database "$share/applications" || true
echo "installed the StickAnimator desktop entry under $share"
