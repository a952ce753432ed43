#!/usr/bin/python3
"""The seed paper's decks (inputs/paper/, written by tools/paper_decks.py): current with the
generator, accepted by `lbdem check`, and their dimensionless groups in the paper's definitions
equal to Table 2's (physics.md §1.3, §1.6):
- λ = E*/(ρ_p U²) to 1e-4 (the quick decks: λ/100); Table 2 prints 5 digits, and E* = 6.5 MPa
  reproduces all three velocities to 3e-5;
- φ = γ/(ρ_p U² R*) to 1e-9 (γ is derived from φ with the same U);
- Re with 2R_cyl = 0.9722 × the label (U = 3.8889 mm/s × label, physics.md §1.6 item 2) to 1e-4.

    test_paper_decks.py LBDEM REPO_ROOT
"""
import re
import subprocess
import sys
from pathlib import Path

LBDEM, ROOT = Path(sys.argv[1]), Path(sys.argv[2])
TABLE2 = {  # case: (Re label, phi, lambda)
    "A": (0.75, 2.9387e8), "B": (1.0, 1.65306e8), "C": (1.5, 7.34695e7), "D.1": (0.75, 2.9387e8),
    "D.2": (1.5, 7.34695e7)}
PHI = {"1": 15.0, "2": 150.0, "3": 1500.0, "4": 15000.0}
failures = []

gen = subprocess.run(["/usr/bin/python3", ROOT / "tools/paper_decks.py", "--check"],
                     capture_output=True, text=True)
if gen.returncode != 0:
    failures.append("generator: " + gen.stdout + gen.stderr)


def value(text, label):
    m = re.search(re.escape(label) + r"\s+(\S+)", text)
    if not m:
        raise AssertionError(f"'{label}' not printed")
    return float(m.group(1))


decks = sorted((ROOT / "inputs/paper").glob("*.toml")) + sorted(
    (ROOT / "inputs/paper/quick").glob("*.toml"))
if len(decks) != 36:
    failures.append(f"expected 36 decks (18 cases, full and quick), found {len(decks)}")
for deck in decks:
    name = deck.relative_to(ROOT)
    p = subprocess.run([str(LBDEM), "check", str(deck)], capture_output=True, text=True,
                       timeout=120)
    if p.returncode != 0:
        failures.append(f"{name}: check exit {p.returncode}: {p.stderr[-800:]}")
        continue
    case = re.search(r'paper_case = "(\S+)"', deck.read_text()).group(1)
    key = case if case.startswith("D") else case[0]
    re_label, lam = TABLE2[key]
    phi = 15000.0 if case.startswith("D") else PHI[case[2]]
    quick = deck.parent.name == "quick"
    try:
        got_lam = value(p.stdout, "paper λ = E*/(ρ_p U²)")
        want_lam = lam / (100 if quick else 1)
        if abs(got_lam / want_lam - 1) > 1e-4:
            failures.append(f"{name}: λ = {got_lam:.6g}, Table 2 {want_lam:.6g}")
        got_phi = value(p.stdout, "paper φ = γ/(ρ_p U² R), R = R* = r/2")
        if abs(got_phi / phi - 1) > 1e-9:
            failures.append(f"{name}: φ = {got_phi:.9g}, Table 2 {phi:g}")
        got_re = value(p.stdout, "paper Re with 2R_cyl (H in 2D)")
        if abs(got_re / (0.97223 * re_label) - 1) > 1e-4:
            failures.append(f"{name}: Re(2R) = {got_re:.6g}, expected 0.9722 × {re_label}")
    except AssertionError as e:
        failures.append(f"{name}: {e}")

for f in failures:
    print("[FAIL]", f)
print(f"{len(decks)} paper decks checked, {len(failures)} failures")
sys.exit(1 if failures else 0)
