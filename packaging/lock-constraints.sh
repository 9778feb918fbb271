#!/usr/bin/env bash
# Write packaging/constraints.txt: the exact versions of every dependency (runtime, test and
# bundle extras) as pip resolves pyproject.toml's ranges today, from a fresh virtual
# environment. README's commands and CI install with `-c packaging/constraints.txt`, so a
# fresh machine gets the versions the suite passed with. Regenerate after changing the
# dependencies in pyproject.toml, run the suite, and commit the file:
#
#     packaging/lock-constraints.sh            (uses python3; PYTHON=python3.12 to choose)
#     packaging/lock-constraints.sh video      the video extra's own environment (numpy < 2):
#                                              packaging/constraints-video.txt
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
python=${PYTHON:-python3}
extras="test,bundle"; out="$root/packaging/constraints.txt"
if [ "${1:-}" = "video" ]; then
  extras="test,video"; out="$root/packaging/constraints-video.txt"
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

"$python" -m venv "$work/venv"
# a copy of the sources, so the lock does not depend on (or write into) the checkout
src=$work/src
mkdir "$src"
(cd "$root" && git ls-files -z --cached --others --exclude-standard | xargs -0 cp --parents -t "$src/")
"$work/venv/bin/pip" install --quiet --upgrade pip
"$work/venv/bin/pip" install --quiet "$src[$extras]"
{
  echo "# The versions the suite is tested with ($extras): written by packaging/lock-constraints.sh"
  echo "# on $(date -u +%Y-%m-%d) with $("$work/venv/bin/python" -V), do not edit by hand."
  echo "# pyproject.toml keeps the loose ranges for installs from the wheel."
  "$work/venv/bin/pip" list --format=freeze --exclude pip --exclude stickanimator \
    | grep -v -i -E '^(setuptools|wheel)==' | LC_ALL=C sort -f
} > "$out"
echo "wrote $out ($(grep -vc '^#' "$out") packages)"
