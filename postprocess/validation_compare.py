#!/usr/bin/env python3
"""A/B comparison of a validation sweep (issue 16 item 3): one setting against another over
several seeds, per angle (cases/validation/*.toml).

    python validation_compare.py SWEEP_DIR --key numerics.relaxation_time [--out OUT.md]

For each angle and each value of KEY, over the seeds: the erosion rate of each seed with its
95 % interval, the mean rate, the interval of the mean (the seeds' intervals combined,
sqrt(sum ci^2)/n) and the seed-to-seed standard deviation; the mean restitution and peak
force per impact, the steps per impact, removed particles and wall time. Then per angle the
difference of the mean rates against the combined interval sqrt(ci_A^2 + ci_B^2) of the two
means, and the relative differences of mean restitution and peak force (criterion: 2 %).
Impact 1 is the same in both settings up to the end of its contact, so its restitution and
peak force must agree exactly where the setting only acts after the contact.

Only completed cases count; pending ones are listed as such.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from collections import defaultdict
from pathlib import Path


def case_rows(sweep_dir: Path):
    with open(sweep_dir / "sweep.csv", newline="") as f:
        yield from csv.DictReader(f)


def impacts(case_dir: Path):
    with open(case_dir / "impacts.csv", newline="") as f:
        return list(csv.DictReader(f))


def angle_key(a: str) -> float:
    try:
        return float(a)
    except ValueError:
        return math.inf


def case_angle(case_dir: Path) -> str:
    """erodent.angle_deg of a case folder's resolved case.toml ("?" without one)."""
    import tomllib

    try:
        with open(case_dir / "case.toml", "rb") as f:
            return f"{tomllib.load(f)['erodent']['angle_deg']:g}"
    except (OSError, KeyError, ValueError):
        return "?"


def mean(v):
    v = list(v)
    return sum(v) / len(v) if v else float("nan")


def sem(v):
    """Standard error of the mean of the samples v."""
    if len(v) < 2:
        return float("nan")
    m = mean(v)
    return math.sqrt(sum((x - m) ** 2 for x in v) / (len(v) - 1) / len(v))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("sweep_dir", type=Path)
    ap.add_argument("--key", required=True, help="the axis compared (e.g. numerics.relaxation_time)")
    ap.add_argument("--baseline", help="the value of KEY the others are compared with (default: the first in sweep.csv)")
    ap.add_argument("--out", type=Path, help="write the tables as Markdown here too")
    a = ap.parse_args(argv)
    groups = defaultdict(list)  # (angle, value) -> [case info]
    order = []  # values of KEY in order of first appearance
    pending = []
    for r in case_rows(a.sweep_dir):
        if a.key not in r:
            print(f"{a.sweep_dir / 'sweep.csv'}: no column {a.key}", file=sys.stderr)
            return 2
        value = r[a.key]
        if value not in order:
            order.append(value)
        d = a.sweep_dir / r["case"]
        angle = r.get("erodent.angle_deg") or case_angle(d)
        # The case folder's own summary is newer than the table of a sweep still running.
        s = json.loads((d / "summary.json").read_text()) if (d / "summary.json").is_file() else {}
        status = s.get("status", r["status"])
        if status != "completed":
            pending.append(f"{r['case']} ({status})")
            continue
        rows = impacts(d)
        groups[(angle, value)].append(
            dict(
                seed=r.get("erodent.seed", "?"),
                rate=float(s["erosion_rate_mg_per_g"]),
                ci=float(s["erosion_rate_ci95_mg_per_g"]),
                steady=str(s["steady"]).lower(),
                e=mean(float(x["restitution"]) for x in rows),
                f=mean(float(x["max_normal_force_N"]) for x in rows),
                e_all=[float(x["restitution"]) for x in rows],
                f_all=[float(x["max_normal_force_N"]) for x in rows],
                e_early=[float(x["restitution"]) for x in rows[:5]],
                f_early=[float(x["max_normal_force_N"]) for x in rows[:5]],
                e1=float(rows[0]["restitution"]),
                f1=float(rows[0]["max_normal_force_N"]),
                steps=s["steps"] / len(rows),
                removed=sum(int(x["failed_particles"]) for x in rows),
                wall=s["wall_time_s"],
                n=len(rows),
            )
        )
    out = []
    out.append(f"| angle | {a.key} | seed | impacts | rate (mg/g) | steady | mean e | mean F_max (N) | steps/impact | removed | wall (s) |")
    out.append("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    summary = {}
    rank = {v: k for k, v in enumerate(order)}
    for (angle, value), cases in sorted(groups.items(), key=lambda kv: (angle_key(kv[0][0]), rank[kv[0][1]])):
        for c in sorted(cases, key=lambda c: c["seed"]):
            out.append(
                f"| {angle} | {value} | {c['seed']} | {c['n']} | {c['rate']:.2f} ± {c['ci']:.2f} | {c['steady']} | "
                f"{c['e']:.4f} | {c['f']:.4f} | {c['steps']:.0f} | {c['removed']} | {c['wall']:.0f} |"
            )
        rates = [c["rate"] for c in cases]
        m = mean(rates)
        ci_m = math.sqrt(sum(c["ci"] ** 2 for c in cases)) / len(cases)
        sd = math.sqrt(sum((r - m) ** 2 for r in rates) / (len(rates) - 1)) if len(rates) > 1 else float("nan")
        summary[(angle, value)] = dict(
            m=m, ci=ci_m, sd=sd, k=len(cases), e=mean(c["e"] for c in cases), f=mean(c["f"] for c in cases),
            steps=mean(c["steps"] for c in cases), wall=mean(c["wall"] for c in cases),
            e1={c["seed"]: c["e1"] for c in cases}, f1={c["seed"]: c["f1"] for c in cases},
            e_se=sem([v for c in cases for v in c["e_all"]]), f_se=sem([v for c in cases for v in c["f_all"]]),
            early={c["seed"]: (c["e_early"], c["f_early"]) for c in cases},
        )
    out.append("")
    out.append(f"| angle | {a.key} | seeds | mean rate (mg/g) ± interval of the mean | seed sd | mean e | mean F_max (N) | steps/impact | wall/run (s) |")
    out.append("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for (angle, value), g in sorted(summary.items(), key=lambda kv: (angle_key(kv[0][0]), rank[kv[0][1]])):
        out.append(
            f"| {angle} | {value} | {g['k']} | {g['m']:.2f} ± {g['ci']:.2f} | {g['sd']:.2f} | {g['e']:.4f} | "
            f"{g['f']:.4f} | {g['steps']:.0f} | {g['wall']:.0f} |"
        )
    out.append("")
    angles = sorted({k[0] for k in summary}, key=angle_key)
    for angle in angles:
        vals = sorted((v for (an, v) in summary if an == angle), key=lambda v: rank[v])
        if a.baseline is not None:
            if a.baseline not in vals:
                continue
            vals.remove(a.baseline)
            vals.insert(0, a.baseline)
        for i in range(1, len(vals)):
            A, B = summary[(angle, vals[0])], summary[(angle, vals[i])]
            diff = B["m"] - A["m"]
            comb = math.hypot(A["ci"], B["ci"])
            de = (B["e"] - A["e"]) / A["e"]
            df = (B["f"] - A["f"]) / A["f"]
            ze = (B["e"] - A["e"]) / math.hypot(A["e_se"], B["e_se"])
            zf = (B["f"] - A["f"]) / math.hypot(A["f_se"], B["f_se"])
            same1 = [s for s in A["e1"] if s in B["e1"]]
            early = []
            for s in same1:
                (ea, fa), (eb, fb) = A["early"][s], B["early"][s]
                early += [f"{(y - x) / x:+.1%}" for x, y in zip(ea, eb)]
                early += [f"F {(y - x) / x:+.1%}" for x, y in zip(fa, fb)]
            first = all(A["e1"][s] == B["e1"][s] and A["f1"][s] == B["f1"][s] for s in same1)
            out.append(
                f"- {angle}°: {a.key} {vals[i]} vs {vals[0]} ({B['k']} vs {A['k']} seeds): rate difference "
                f"{diff:+.2f} mg/g against the combined interval ± {comb:.2f} "
                f"({'within' if abs(diff) <= comb else 'OUTSIDE'}); mean restitution {de:+.2%}, mean peak force "
                f"{df:+.2%} ({'within' if abs(de) <= 0.02 and abs(df) <= 0.02 else 'OUTSIDE'} 2 %); steps per impact "
                f"×{B['steps'] / A['steps']:.3f}, wall time per run ×{B['wall'] / A['wall']:.3f}; impact 1 "
                f"{'identical' if first else 'differs'} in the {len(same1)} common seeds"
            )
            out.append(
                f"  - the mean differences in standard errors of the means over all impacts: restitution "
                f"{ze:+.2f}, peak force {zf:+.2f} (|z| < 1.96: within the scatter of the impacts)"
            )
            out.append(f"  - impacts 1-5 per common seed, restitution then peak force: {', '.join(early)}")
    if pending:
        out.append("")
        out.append("Not completed: " + "; ".join(pending))
    text = "\n".join(out)
    print(text)
    if a.out:
        a.out.write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
