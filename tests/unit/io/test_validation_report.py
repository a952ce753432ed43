#!/usr/bin/python3
"""CTest test_validation_report: tools/validation_report.py's reading of the lines the
validation tests print (`VALIDATION case=… error=… wall_s=… [k=v …]`): plain fields, and a
double-quoted message with spaces and '=' signs kept as one field (docs/validation.md once cut
the watchdog rows' messages at their first space).

usage: test_validation_report.py TOOLS_DIR"""
import sys

sys.dont_write_bytecode = True
sys.path.insert(0, sys.argv[1])
import validation_report as vr  # noqa: E402

failures = []
got = vr.parse_validation_line('case=a error=1e-3 wall_s=2 flux_error=0.001 steps=615')
want = {"case": "a", "error": "1e-3", "wall_s": "2", "flux_error": "0.001", "steps": "615"}
if got != want:
    failures.append(f"plain fields: {got}")
msg = "fluid unstable at step 50: node (i, j, k) = (8, 8, 0) at x = 0.0005"
got = vr.parse_validation_line(f'case=watchdog error=0 wall_s=0.03 message="{msg}" n=3')
want = {"case": "watchdog", "error": "0", "wall_s": "0.03", "message": msg, "n": "3"}
if got != want:
    failures.append(f"quoted message: {got}")
for f in failures:
    print("FAIL:", f)
print(f"test_validation_report: {len(failures)} failure(s)")
sys.exit(1 if failures else 0)
