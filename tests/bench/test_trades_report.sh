#!/usr/bin/env bash
# Runs trades_report_test.py with a Python that has matplotlib (Debian's, else the first on PATH);
# 77 (skipped) without one.
here=$(cd "$(dirname "$0")" && pwd)
for py in /usr/bin/python3 python3; do
  if "$py" -c "import matplotlib" 2>/dev/null; then exec "$py" "$here/trades_report_test.py"; fi
done
echo "no python3 with matplotlib: skipped"; exit 77
