#!/usr/bin/env bash
# The whole test suite, through the real FMUs (fmpy), after setting up the venv.
source "$(dirname "$0")/setup.sh"
python -m pytest "$@"
