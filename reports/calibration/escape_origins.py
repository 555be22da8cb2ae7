#!/usr/bin/env python3
"""Where a calibration's ejected particles come from: reads every run folder's escapes.csv and
summary.json under the folders given (a calibrate --out, a sweep, single runs) and prints, per
drop size, α and We_p, the runs, the ejected particles, and how many of them
  late       left in the last 0.5 t0 of the run (the rule cannot yet tell whether they come back),
  squeezed   started inside the drop (not surface at the start) and left earlier,
  surface    started on the surface and left earlier,
and, over all of them, how many had no bridge when last seen in the drop and their median speed.
  python3 reports/calibration/escape_origins.py reports/calibration/runs/d2.0-one [...]"""
import csv, json, os, statistics, sys
from collections import defaultdict

LATE_T0 = 0.5
rows = defaultdict(lambda: defaultdict(list))
seen = set()
for top in sys.argv[1:]:
    for d, _, files in os.walk(top):
        if "escapes.csv" not in files or "summary.json" not in files:
            continue
        s = json.load(open(os.path.join(d, "summary.json")))
        scene = json.load(open(os.path.join(d, "scene.json"))) if "scene.json" in files else {}
        alpha = scene.get("capillary", {}).get("alpha", float("nan"))
        diameter_mm = round(scene.get("drop", {}).get("diameter_m", float("nan")) * 1e3, 2)
        end = s["duration_s"] / s["t0_s"]
        key = (diameter_mm, round(alpha, 2), round(s["particle_weber"] or 0, 2))
        # The same case run by two calibrations (same α, We_p, seed, settings) counts once.
        case = (key, s["seed"], json.dumps(scene, sort_keys=True))
        if case in seen:
            continue
        seen.add(case)
        esc = list(csv.DictReader(open(os.path.join(d, "escapes.csv"))))
        rows[key]["runs"].append(len(esc))
        for e in esc:
            rows[key]["all"].append(e)
            left = float(e["left_t0"])
            kind = "late" if left > end - LATE_T0 - 1e-9 else ("squeezed" if e["surface_at_start"] == "false" else "surface")
            rows[key][kind].append(e)
print("drop (mm) | alpha | We_p | runs | ejected per run | late | squeezed | surface | no bridge when last in drop | median speed / U0")
print("---|---|---|---|---|---|---|---|---|---")
for (n, a, we), r in sorted(rows.items()):
    allp = r["all"]
    speed = statistics.median(float(e["speed_over_u0"]) for e in allp) if allp else float("nan")
    unb = sum(e["bridges_when_last_in_drop"] == "0" for e in allp)
    print(f"{n} | {a:g} | {we:g} | {len(r['runs'])} | {', '.join(map(str, r['runs']))} | {len(r['late'])} | "
          f"{len(r['squeezed'])} | {len(r['surface'])} | {unb} | {speed:.2f}")

# The floor: runs that eject 1 to FLOOR particles (below the 1 % rule's threshold at 2,873),
# pooled per folder given: where the single escapes that decide the one-particle rule come from.
FLOOR = 28
print()
print(f"folder | runs with 1-{FLOOR} ejected | their particles | late | squeezed | surface | no bridge when last in drop | median speed / U0 | median left (t0)")
print("---|---|---|---|---|---|---|---|---")
for top in sys.argv[1:]:
    runs, esc, kinds = 0, [], defaultdict(int)
    done = set()
    for d, _, files in os.walk(top):
        if "escapes.csv" not in files or "summary.json" not in files:
            continue
        s = json.load(open(os.path.join(d, "summary.json")))
        scene = open(os.path.join(d, "scene.json")).read() if "scene.json" in files else d
        if scene in done:
            continue
        done.add(scene)
        e = list(csv.DictReader(open(os.path.join(d, "escapes.csv"))))
        if not 1 <= len(e) <= FLOOR:
            continue
        runs += 1
        end = s["duration_s"] / s["t0_s"]
        for x in e:
            esc.append(x)
            left = float(x["left_t0"])
            kinds["late" if left > end - LATE_T0 - 1e-9 else ("squeezed" if x["surface_at_start"] == "false" else "surface")] += 1
    med = lambda k: statistics.median(float(x[k]) for x in esc) if esc else float("nan")
    unb = sum(x["bridges_when_last_in_drop"] == "0" for x in esc)
    print(f"{top} | {runs} | {len(esc)} | {kinds['late']} | {kinds['squeezed']} | {kinds['surface']} | {unb} | "
          f"{med('speed_over_u0'):.2f} | {med('left_t0'):.1f}")
