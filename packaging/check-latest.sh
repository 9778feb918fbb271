#!/usr/bin/env bash
# The scheduled check (weekly, say; not part of CI's main path): do the newest releases that
# pyproject.toml's ranges allow still pass the suite? Installs them into a fresh venv with no
# constraints, runs the whole suite on a copy of the sources, and reports which packages are
# newer than packaging/constraints.txt and how the suite did. Exit status: the suite's.
#
#     packaging/check-latest.sh [REPORT]     (default build/latest-report.txt)
#
# On a pass, packaging/lock-constraints.sh moves the lock to those versions; on a failure the
# report names the packages to look at, while users keep the locked versions.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
report=${1:-$root/build/latest-report.txt}
mkdir -p "$(dirname "$report")"
python=${PYTHON:-python3}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

(cd "$root" && git ls-files -z --cached --others --exclude-standard | xargs -0 cp --parents -t "$work/")
"$python" -m venv "$work/.venv"
"$work/.venv/bin/pip" install --quiet --upgrade pip
"$work/.venv/bin/pip" install --quiet --upgrade -e "$work[test]"
"$work/.venv/bin/pip" list --format=freeze --exclude pip --exclude stickanimator \
  | grep -v -i -E '^(setuptools|wheel)==' | LC_ALL=C sort -f > "$work/latest.txt"
# the shared rigs and clips next to the checkout, as the suite there finds them
assets=${STICKANIMATOR_ASSETS:-$root/../shared/assets}
status=0
(cd "$work" && STICKANIMATOR_ASSETS=$assets .venv/bin/python -m pytest -q -p no:cacheprovider) \
  > "$work/pytest.txt" 2>&1 || status=$?
{
  echo "StickAnimator: the newest releases, $(date -u '+%Y-%m-%d %H:%M UTC'), $("$work/.venv/bin/python" -V)"
  echo
  echo "Newer than packaging/constraints.txt (locked -> latest):"
  python3 - "$root/packaging/constraints.txt" "$work/latest.txt" <<'PY'
import sys

def read(path):
    pins = {}
    for line in open(path, encoding="utf-8"):
        line = line.split("#", 1)[0].strip()
        if "==" in line:
            name, version = line.split("==", 1)
            pins[name.lower().replace("_", "-")] = version
    return pins

locked, latest = read(sys.argv[1]), read(sys.argv[2])
changed = [f"  {n} {locked.get(n, '(not locked)')} -> {v}" for n, v in sorted(latest.items())
           if locked.get(n) != v]
print("\n".join(changed) or "  none")
PY
  echo
  if [ "$status" -eq 0 ]; then echo "Suite: PASSED"; else echo "Suite: FAILED (exit $status)"; fi
  tail -n 30 "$work/pytest.txt"
} | tee "$report"
exit "$status"
