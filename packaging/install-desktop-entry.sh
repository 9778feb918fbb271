#!/usr/bin/env sh
# Make StickAnimator a desktop application for the current user: the application menu entry,
# the AppStream metainfo (software centres), the .stick file type (application/x-stickanimator)
# with StickAnimator as the application that opens it (double-click in a file manager), and
# the icon (SVG and PNG 16-512 px) in the hicolor theme.
#
#   packaging/install-desktop-entry.sh [--exec COMMAND] [--uninstall]
#
# Files go under $PREFIX/share when PREFIX is set, else $XDG_DATA_HOME (default
# ~/.local/share); the default-application choice goes to $XDG_CONFIG_HOME/mimeapps.list
# (default ~/.config). --exec names the program the entry starts: default the bundle's when
# run from a bundle's share/, else the `stickanimator` found on PATH, else plain `stickanimator`.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
id=org.stickanimator.StickAnimator
mime=application/x-stickanimator
share=${XDG_DATA_HOME:-$HOME/.local/share}
[ -n "${PREFIX:-}" ] && share=$PREFIX/share
# the files: packaging/ of a source tree, or share/ inside the bundle's folder
icons=$here/../resources/icons
[ -d "$icons" ] || icons=$here/icons
exec_cmd=""
uninstall=0
while [ $# -gt 0 ]; do
  case $1 in
    --exec) exec_cmd=$2; shift 2 ;;
    --exec=*) exec_cmd=${1#--exec=}; shift ;;
    --uninstall) uninstall=1; shift ;;
    -h|--help) sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "install-desktop-entry.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
  esac
done

refresh() {
  if command -v update-mime-database >/dev/null; then update-mime-database "$share/mime"; fi
  if command -v update-desktop-database >/dev/null; then update-desktop-database "$share/applications"; fi
  if command -v gtk-update-icon-cache >/dev/null && [ -f "$share/icons/hicolor/index.theme" ]; then
    gtk-update-icon-cache -q -t "$share/icons/hicolor" || true
  fi
}

if [ "$uninstall" = 1 ]; then
  rm -f "$share/applications/$id.desktop" "$share/metainfo/$id.metainfo.xml" \
    "$share/mime/packages/$id.xml" "$share/icons/hicolor/scalable/apps/$id.svg" \
    "$share"/icons/hicolor/*x*/apps/"$id.png"
  refresh
  echo "removed the StickAnimator desktop entry from $share"
  exit 0
fi

if [ -z "$exec_cmd" ]; then
  if [ -x "$here/../stickanimator" ] && [ -d "$here/../_internal" ]; then
    exec_cmd=$(cd "$here/.." && pwd)/stickanimator  # run from the bundle's share/
  elif command -v stickanimator >/dev/null; then exec_cmd=$(command -v stickanimator)
  else exec_cmd=stickanimator
  fi
fi
case $exec_cmd in
  *[[:space:]\"\'\\\`\$]*) echo "install-desktop-entry.sh: the program path must not contain spaces or quotes: $exec_cmd" >&2; exit 2 ;;
esac

install -d "$share/applications" "$share/metainfo" "$share/mime/packages" \
  "$share/icons/hicolor/scalable/apps"
sed -e "s|^Exec=stickanimator |Exec=$exec_cmd |" -e "s|^TryExec=stickanimator\$|TryExec=$exec_cmd|" \
  "$here/$id.desktop" > "$share/applications/$id.desktop"
chmod 644 "$share/applications/$id.desktop"
install -m644 "$here/$id.metainfo.xml" "$share/metainfo/$id.metainfo.xml"
install -m644 "$here/stickanimator-mime.xml" "$share/mime/packages/$id.xml"
install -m644 "$icons/stickanimator.svg" "$share/icons/hicolor/scalable/apps/$id.svg"
for png in "$icons"/png/stickanimator-*.png; do
  size=${png##*-}; size=${size%.png}
  install -Dm644 "$png" "$share/icons/hicolor/${size}x${size}/apps/$id.png"
done
refresh
# the application that opens .stick files (what a double-click in a file manager does)
if command -v xdg-mime >/dev/null; then
  xdg-mime default "$id.desktop" "$mime"
else
  echo "install-desktop-entry.sh: xdg-mime (xdg-utils) not found: .stick files are not associated" >&2
fi
echo "installed the StickAnimator desktop entry under $share (it runs $exec_cmd)"
