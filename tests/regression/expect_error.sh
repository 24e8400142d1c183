#!/usr/bin/env bash
# Runs a command that must fail on bad input: exit status EXPECTED, stderr one line matching
# PATTERN (grep -E), and no traceback. Usage: expect_error.sh EXPECTED PATTERN cmd args...
set -u
expected=$1; pattern=$2; shift 2
err=$(mktemp)
"$@" >/dev/null 2>"$err"
status=$?
lines=$(grep -c . "$err")
ok=1
[ "$status" -eq "$expected" ] || { echo "exit status $status, expected $expected"; ok=0; }
grep -Eq -- "$pattern" "$err" || { echo "stderr does not match '$pattern'"; ok=0; }
[ "$lines" -le 2 ] || { echo "stderr has $lines lines (expected one clear line)"; ok=0; }
grep -q "PETSC ERROR" "$err" && { echo "stderr shows a PETSc traceback"; ok=0; }
cat "$err"
rm -f "$err"
[ $ok -eq 1 ] && echo "1 passed, 0 failed" || { echo "0 passed, 1 failed"; exit 1; }
