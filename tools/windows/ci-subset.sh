#!/usr/bin/env bash
# CI's Windows check: the fast subset of tools/windows/check.sh (every module imports, the
# command-line cases, monitor/send on a Wine COM port) under Wine.  Where the check cannot run
# at all (no Wine and no apt-get to install it, no network for the downloads) it says so and
# passes: that is the machine's limit, not the program's.  A failing case fails CI.
#   .ci/run:  bash tools/windows/ci-subset.sh
cd "$(dirname "$0")/../.." || exit 1
bash tools/windows/check.sh --ci "$@"
code=$?
if [ "$code" = 3 ]; then
    echo "Windows check skipped: it cannot run on this machine (see above); the full check is tools/windows/check.sh"
    exit 0
fi
exit "$code"
