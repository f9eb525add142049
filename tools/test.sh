#!/usr/bin/env bash
# Install hobm-doe with its test extras, the headless Chromium the report test
# drives, run the whole test suite, then the fast subset of the mutation check
# (tools/mutants.py --fast: each fault must be caught). This is the README's
# test command and exactly what CI runs (.ci/run). Arguments go to pytest;
# with arguments (a partial run) the mutation check is left out. The suite runs on
# two pytest-xdist workers, a module to a worker (--dist loadscope: a module's
# fixtures are built once); pass -n 0 to run it in this process.
set -euo pipefail
cd "$(dirname "$0")/.."
python -m pip install --quiet -e ".[test]"
if ! command -v chromium >/dev/null 2>&1; then
    # Debian's chromium renders report.html in tests/report; needs root or sudo.
    if [ "$(id -u)" = 0 ]; then SUDO=""; else SUDO="sudo"; fi
    $SUDO apt-get update -qq && $SUDO apt-get install -y -qq chromium >/dev/null
fi
# byte-compile the project once (an editable install does not, and PYTHONDONTWRITEBYTECODE may be set):
# each test worker and each `doe` the tests start then loads the modules instead of compiling them
python -m compileall -q -j 0 doe surrogate sim_backend >/dev/null
python -m pytest -n 2 --dist loadscope "$@"
if [ "$#" -eq 0 ]; then
    # the suite has just passed on this tree: no need for the check's own baseline run
    python tools/mutants.py --fast --skip-baseline
    python tools/mutants.py --stale  # every fault of the list still applies (a refactor can stale one)
fi
