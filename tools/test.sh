#!/usr/bin/env bash
# Run every test suite: core and add-on, under Python 3.13 (numpy 2.x, bpy 5.3)
# and Python 3.11 (numpy 1.26, bpy 4.5 LTS). Exit non-zero if any suite fails.
set -uo pipefail
cd "$(dirname "$0")/.."
tools/venv.sh 313 || exit 1
tools/venv.sh 311 || exit 1
status=0
run() {  # run VENV SUITE: any non-zero exit fails, 5 (no tests collected) included
  local venv=$1 suite=$2
  echo "== $venv: pytest $suite"
  "$venv/bin/python" -m pytest -q -p no:cacheprovider "$suite"
  local rc=$?
  if [ $rc -eq 5 ]; then echo "   (no tests collected in $suite: a failure)"; fi
  [ $rc -eq 0 ] || status=1
}
run .venv tests/core
run .venv311 tests/core
run .venv tests/addon
run .venv311 tests/addon
if [ $status -eq 0 ]; then echo "ALL SUITES PASSED"; else echo "SOME SUITES FAILED"; fi
exit $status
