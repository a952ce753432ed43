#!/usr/bin/python3
"""tools/fuzz_decks.py's classifier against a fake lbdem (fake_lbdem_fuzz.py): a healthy run is
`ran`, a clear refusal `refused`, and it detects a crash (a signal, a sanitizer report,
std::bad_alloc), a hang, a NaN in series.csv, a file written outside --out, a run file
overwritten, run.json lying about the status, and a refusal without a message. Also: the same
seed gives the same mutants.

    test_fuzz_classifier.py REPO_ROOT WORKDIR
"""
import shutil
import sys
from pathlib import Path

ROOT, WORK = Path(sys.argv[1]), Path(sys.argv[2])
sys.path.insert(0, str(ROOT / "tools"))
import fuzz_decks as fz  # noqa: E402

FAKE = str(Path(__file__).resolve().parent / "fake_lbdem_fuzz.py")
DECK = ROOT / "inputs/poiseuille_2d.toml"
shutil.rmtree(WORK, ignore_errors=True)
WORK.mkdir(parents=True)
keys = fz.load_keys(FAKE)
failures = []

assert "fake.tau" in keys and keys["fake.tau"]["lo"] == 0 and keys["fake.tau"]["hi"] == 20, keys

CASES = [  # (--set strings, expected class)
    ([], "ran"),
    (["fake.tau=-1"], "refused"),
    (["fake.tau=0"], "unclear"),
    (["fake.crash=1"], "crashed"),
    (["fake.crash=1", "fake.on=check"], "crashed"),
    (["fake.asan=1"], "crashed"),
    (["fake.badalloc=1"], "crashed"),
    (["fake.hang=1"], "hung"),
    (["fake.hang=1", "fake.on=check"], "hung"),
    (["fake.nan=1"], "silent"),
    (["fake.escape=1"], "overwrite"),
    (["fake.clobber=1"], "overwrite"),
    (["fake.running=1"], "lied"),
]
for i, (sets, want) in enumerate(CASES):
    m = fz.plain_mutant(DECK, sets, index=i)
    r = fz.run_mutant(m, FAKE, WORK, timeout=3, mem=None, keys=keys, keep=False)
    got = r["class"]
    notes = "; ".join(f"{p['phase']}: {p['class']} {p['note']}" for p in r["phases"])
    print(f"[{'ok' if got == want else 'FAIL'}] {sets}: {got} (want {want}) {notes}")
    if got != want:
        failures.append(sets)

# the checkpoint named after a file of the run
m = fz.plain_mutant(DECK, ['output.checkpoint_file="run.json"'], index=50)
m["keys"] = ["output.checkpoint_file"]
r = fz.run_mutant(m, FAKE, WORK, timeout=3, mem=None, keys=keys, keep=False)
print(f"[{'ok' if r['class'] == 'overwrite' else 'FAIL'}] checkpoint_file=run.json: {r['class']}")
if r["class"] != "overwrite":
    failures.append("checkpoint_file")

# determinism: the same seed and index give the same mutant, another seed another set
decks = fz.shipped_decks()
real_keys = fz.load_keys("/nonexistent")  # falls back to docs/deck.md
a = [fz.make_mutant(7, i, decks, real_keys, False) for i in range(50)]
b = [fz.make_mutant(7, i, decks, real_keys, False) for i in range(50)]
c = [fz.make_mutant(8, i, decks, real_keys, False) for i in range(50)]
if a != b or a == c:
    failures.append("determinism")
print(f"[{'ok' if a == b and a != c else 'FAIL'}] mutants are a function of (seed, index)")
if len(real_keys) < 100:
    failures.append(f"only {len(real_keys)} keys parsed from docs/deck.md")

print(f"{len(failures)} failed")
sys.exit(1 if failures else 0)
