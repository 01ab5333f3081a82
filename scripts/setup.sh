# setup.sh - sourced by demo.sh and test.sh: a project venv with the package installed
# Needs only Python >= 3.10 with pip and venv; everything else comes from PyPI.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
PY="${PYTHON:-python3}"
VENV="${AUVDOCK_VENV:-$ROOT/.venv}"
if [ ! -x "$VENV/bin/python" ]; then
  "$PY" -m venv "$VENV"
fi
# A regular (not editable) install: the tests and the demo use exactly what a user gets.
"$VENV/bin/python" -m pip install --quiet --disable-pip-version-check "$ROOT[test]"
export PATH="$VENV/bin:$PATH"
cd "$ROOT"
