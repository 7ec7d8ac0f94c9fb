#!/usr/bin/env python3
"""Markdown tables from `track --eval` reports, for the README's "Measured".

    python3 scripts/report_tables.py runs/task1/track/report.json [more reports...]

One table per report: a row per case, a column per controller, each cell the
success rate in % with its 95 % Wilson interval (as `track` computed it) and
the runs that collided (c), timed out (t) or that the controller refused (r: no path, blocked start). Standard library only, so it runs
wherever `track` does. It reads what the report says and computes nothing
but the formatting.
"""

import json
import sys


def cell(c):
    """`54 [40–67] 1c 22t`: success % [95 % Wilson interval], then the runs
    that collided (c), timed out (t) or were refused (r)."""
    lo, hi = c["success_ci95"]
    fails = []
    for key, tag in (("collisions", "c"), ("timeouts", "t"), ("refused", "r")):
        if c.get(key):
            fails.append(f"{c[key]}{tag}")
    tail = " " + " ".join(fails) if fails else ""
    return f"{100 * c['success_rate']:.0f} [{100 * lo:.0f}–{100 * hi:.0f}]{tail}"


def table(report):
    controllers = []
    for case in report["cases"]:
        for c in case["controllers"]:
            if c["controller"] not in controllers:
                controllers.append(c["controller"])
    suite = report["suite"]
    noise = suite.get("sensor_noise", {})
    lines = [
        f"**{report['map']}**: {suite['runs']} runs per case, seed {suite['seed']}, "
        f"range noise {noise.get('model', 'off')}, odometry slip σ {suite.get('odom_slip_sigma', 0)}",
        "",
        "| case | " + " | ".join(controllers) + " |",
        "|---|" + "---|" * len(controllers),
    ]
    for case in report["cases"]:
        by = {c["controller"]: c for c in case["controllers"]}
        cells = [cell(by[n]) if n in by else "—" for n in controllers]
        lines.append(f"| {case['case']} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(paths):
    if not paths:
        sys.exit("usage: report_tables.py REPORT.json [REPORT.json ...]")
    out = []
    for p in paths:
        try:
            with open(p) as f:
                out.append(table(json.load(f)))
        except (OSError, ValueError, KeyError) as e:
            sys.exit(f"{p}: not a readable track --eval report ({e!r})")
    print("\n\n".join(out))


if __name__ == "__main__":
    main(sys.argv[1:])
