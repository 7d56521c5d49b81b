#!/bin/bash
# Runs a Python test with the project's venv (scripts/setup makes .venv), never the system
# Python; fails, saying so, when the venv is not there.
#   run_venv.sh VENV_PYTHON SCRIPT [ARGS...]
python=$1
shift
[ -x "$python" ] || { echo "FAIL: no $python: run scripts/setup (it makes .venv with the Python module lcm)"; exit 1; }
exec "$python" "$@"
