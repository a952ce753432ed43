#!/usr/bin/python3
"""A stand-in for lbdem used by test_fuzz_classifier: `keys` prints a one-table schema,
`check` and `run` behave like a healthy lbdem unless a --set asks for a defect:

  fake.crash=1      SIGSEGV              fake.hang=1     sleeps forever
  fake.nan=1        NaN in series.csv    fake.asan=1     an AddressSanitizer report, exit 1
  fake.escape=1     writes ../../escape.txt beside --out
  fake.clobber=1    an HDF5 signature written over run.json
  fake.running=1    run.json says "running", exit 0      fake.badalloc=1  std::bad_alloc, exit 1
  fake.tau=X        X < 0: refused, exit 2, naming fake.tau; X = 0: exit 2 with no message
Any defect applies to the command named by fake.on (check or run; default run).
"""
import json
import os
import signal
import sys
import time
from pathlib import Path

KEYS = """## `[fake]`

| key | type | unit | default | range | meaning |
|---|---|---|---|---|---|
| `tau` | number | - | `0.8` | (0, 20] | a number |
| `crash` | integer | - | `0` | [0, 1] | defect switch |
| `steps` | integer | - | (unset) | ≥ 1 | steps |
"""


def main():
    argv = sys.argv[1:]
    if argv and argv[0] == "keys":
        print(KEYS)
        return 0
    cmd = argv[0]
    sets, out = {}, None
    i = 2
    while i < len(argv):
        if argv[i] == "--set":
            k, _, v = argv[i + 1].partition("=")
            sets[k] = v
            i += 2
        elif argv[i] in ("--out", "--threads", "--restart"):
            if argv[i] == "--out":
                out = Path(argv[i + 1])
            i += 2
        else:
            i += 1
    if "fake.tau" in sets and float(sets["fake.tau"]) < 0:
        print(f"lbdem: deck.toml: fake.tau = {sets['fake.tau']} out of range (0, 20]",
              file=sys.stderr)
        return 2
    if sets.get("fake.tau") == "0":
        return 2
    active = sets.get("fake.on", "run") == cmd
    if active and sets.get("fake.crash") == "1":
        os.kill(os.getpid(), signal.SIGSEGV)
    if active and sets.get("fake.hang") == "1":
        time.sleep(3600)
    if active and sets.get("fake.asan") == "1":
        print("==123==ERROR: AddressSanitizer: heap-buffer-overflow on address 0x1", file=sys.stderr)
        return 1
    if active and sets.get("fake.badalloc") == "1":
        print("lbdem: std::bad_alloc", file=sys.stderr)
        return 1
    if cmd == "check":
        print("tau 0.8, dx 1e-5 m, memory 1 MB")
        return 0
    out.mkdir(parents=True, exist_ok=True)
    value = "nan" if active and sets.get("fake.nan") == "1" else "1.5"
    (out / "series.csv").write_text(f"step,time,mass\n0,0,1\n3,0.1,{value}\n")
    status = "running" if active and sets.get("fake.running") == "1" else "completed"
    (out / "run.json").write_text(json.dumps({"status": status}))
    if active and sets.get("fake.escape") == "1":
        (out / "../../escape.txt").write_text("escaped\n")
    if active and sets.get("fake.clobber") == "1":
        (out / "run.json").write_bytes(b"\x89HDF\r\n\x1a\n" + bytes(64))
    return 0


if __name__ == "__main__":
    sys.exit(main())
