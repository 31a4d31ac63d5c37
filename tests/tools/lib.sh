# Shared helpers for the tool tests: BIN, DATA and SCRATCH come from the test's arguments.
set -euo pipefail
BIN=$1 DATA=$2 SCRATCH=$3
rm -rf "$SCRATCH" && mkdir -p "$SCRATCH"
SOURCE=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
failures=0
pass() { echo "ok: $*"; }
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
check() { local what=$1; shift; if "$@"; then pass "$what"; else fail "$what"; fi; }
# expect_error WHAT PATTERN CMD...: exit status 1 and exactly one stderr line matching PATTERN.
expect_error() {
  local what=$1 pattern=$2; shift 2
  local err="$SCRATCH/stderr.txt" rc=0
  "$@" > /dev/null 2> "$err" || rc=$?
  if [ "$rc" -ne 1 ]; then fail "$what: exit status $rc, expected 1"; cat "$err"; return; fi
  if [ "$(wc -l < "$err")" -ne 1 ]; then fail "$what: stderr has $(wc -l < "$err") lines"; cat "$err"; return; fi
  if ! grep -q -- "$pattern" "$err"; then fail "$what: stderr lacks '$pattern'"; cat "$err"; return; fi
  pass "$what"
}
# No temporary files may be left in a folder after a failure.
no_temp_files() { ! ls -A "$1" | grep -q '\.tmp'; }
finish() {
  if [ "$failures" -ne 0 ]; then echo "$failures check(s) failed"; exit 1; fi
  echo "all checks passed"
}
