#!/usr/bin/env python3
"""The table of what moves α at We_p* = 14 (README.md and factors.csv) from the fits in runs/
(run-factors.sh) and the shipped fit at the paper's scale (run-4.7mm/).
  python3 reports/calibration/factor_table.py > reports/calibration/factors.csv

α's interval carries the fresh seeds' 95 % onset interval [lo, hi] at the fitted α through
We_p* ∝ α (a force balance): [α · 14 / hi, α · 14 / lo]. A fit whose bracket did not hold the
target (no α in alpha_range reaches 14) has no α; its log says where the ends were."""
import csv, json, os, re, sys

here = os.path.dirname(os.path.abspath(__file__))
TARGET = 14.0
rows = []
fits = [(n[:-5], os.path.join(here, "factors", n), os.path.join(here, "runs", n[:-5]))
        for n in sorted(os.listdir(os.path.join(here, "factors")))]
fits.append(("d4.7-frac1 (shipped)", os.path.join(here, "..", "..", "data", "calibration", "p2-water-alpha-4.7mm.toml"),
             os.path.join(here, "run-4.7mm")))
for name, toml, run in fits:
    text = open(toml).read()
    what = re.search(r"^# What moves α at We_p\* = 14: (.*)\.$", text, re.M)
    what = what.group(1) if what else "2,873 particles (4.7 mm), splash = at least 1 % ejected (the shipped calibration)"
    seeds = int(re.search(r"seeds = \{ first = 1, count = (\d+) \}", text).group(1))
    row = {"fit": name, "setting": what, "seeds": seeds}
    cal = os.path.join(run, "calibration.json")
    if os.path.exists(cal):
        c = json.load(open(cal))
        t = c["targets"][0]
        g = lambda *keys: next(t[k] for k in keys if k in t)
        onset, lo, hi = g("onset_particle_weber", "onset_we_p"), g("onset_particle_weber_low", "onset_we_p_low"), g(
            "onset_particle_weber_high", "onset_we_p_high")
        a = c["alpha"]
        row.update(alpha=f"{a:.1f}", alpha_low=f"{a * TARGET / hi:.1f}" if hi > 0 else "0",
                   alpha_high=f"{a * TARGET / lo:.1f}" if lo > 0 else "inf",
                   fresh_onset=f"{onset:.1f}", fresh_onset_low=f"{lo:.1f}", fresh_onset_high=f"{hi:.1f}",
                   status=c["status"], evaluations=c["evaluations"], runs=c["simulations"],
                   wall_time_s=f"{c['wall_time_s']:.0f}")
    else:
        if not os.path.exists(run + ".log"):
            row.update(alpha="not run", status="not run")
            rows.append(row)
            continue
        log = open(run + ".log").read()
        m = re.search(r"We_p\* = ([\d.]+) \((\w+)\) at α = ([\d.]+) and ([\d.]+) \((\w+)\) at α = ([\d.]+)", log)
        row.update(alpha="none in range", status="bracket_failed" + (
            f": onset {m.group(1)} at α = {m.group(3)}, {m.group(4)} at α = {m.group(6)}" if m else ""))
    rows.append(row)
cols = ["fit", "setting", "seeds", "alpha", "alpha_low", "alpha_high", "fresh_onset", "fresh_onset_low",
        "fresh_onset_high", "status", "evaluations", "runs", "wall_time_s"]
w = csv.DictWriter(sys.stdout, cols, lineterminator="\n")
w.writeheader()
for r in rows:
    w.writerow(r)
