#!/usr/bin/env bash
# Try the bundle built by packaging/build-bundle.sh the way a user would: from a copy outside
# the checkout, --version, `export` of its example project, the app opened and closed on a
# virtual X screen (pytest-xvfb), and its desktop-entry installer. Needs the test venv (.venv).
#
#     packaging/check-bundle.sh [BUNDLE_FOLDER]      (default dist/StickAnimator)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bundle=$(cd "${1:-$root/dist/StickAnimator}" && pwd)
cd "$root"
STICKANIMATOR_BUNDLE=$bundle .venv/bin/python -m pytest -q -p no:cacheprovider \
  tests/packaging/test_bundle.py
