"""Markdown tables of the filter study: run in the directory of scripts/filter_study.py's JSON files
(out/study), `python ../../scripts/filter_study_table.py lunar|lunar2|sparse`. Cells: derived h_tol (cm) / safe
identified % / FN % / h_tol / g (the reference rock's gain g = (mu + lift) / H) / the operating curve's best safe
identified % at FN <= 0.01 %."""
import json, sys
H = 0.304; R = H / 0.65 / 2; LIFT = H * R * R / (2 * 1.5 ** 2)

def rows(s):
    out = {}
    for suf in ("", "-b"):
        try:
            for r in json.load(open(f"{s}{suf}.json"))["rows"]:
                out[(r["N"], r["beta"])] = r
        except FileNotFoundError:
            pass
    return out

def cell(r):
    g = (r["ref_peak_m"] + LIFT) / H
    return "%.1f / %.2f / %.4f / %.3f / %.1f" % (100 * r["h_tol_used_m"], r["safe_identified_pct"],
                                                r["false_negative_pct"], r["h_tol_used_m"] / g, r["curve_best_safe_pct"])

def table(names, labels):
    data = [rows(s) for s in names]
    keys = sorted(set().union(*[d.keys() for d in data]), key=lambda k: (k[1] != 1.0, k[1], k[0]))
    print("| N, beta | " + " | ".join(labels) + " |")
    print("|---|" + "---|" * len(names))
    for k in keys:
        cells = [cell(d[k]) if k in d else "" for d in data]
        lab = "%d, %.1f" % k
        if k == (6, 1.0):
            lab = "**6, 1.0 (flight)**"
        print(f"| {lab} | " + " | ".join(cells) + " |")
    # argmax lines
    for d, lab in zip(data, labels):
        kb = max(d, key=lambda k: d[k]["safe_identified_pct"])
        kc = max(d, key=lambda k: d[k]["h_tol_used_m"] / ((d[k]["ref_peak_m"] + LIFT) / H))
        print(f"<!-- {lab}: best safe at {kb} {d[kb]['safe_identified_pct']:.2f}; max h/g at {kc} safe {d[kc]['safe_identified_pct']:.2f}; flight {d[(6,1.0)]['safe_identified_pct']:.2f} -->")

if __name__ == "__main__":
    fam = sys.argv[1]
    if fam == "lunar":
        table(["lunar-seed1-s1", "lunar-seed2-s1", "lunar-seed3-s1"], ["lunar seed 1", "lunar seed 2", "lunar seed 3"])
    elif fam == "lunar2":
        table(["lunar2-seed1-s1", "lunar2-seed2-s1", "lunar2-seed3-s1"], ["family B seed 1", "family B seed 2", "family B seed 3"])
    else:
        table(["lunar-seed1-s5", "lunar2-seed1-s5", "lunar-seed2-s5"], ["lunar seed 1, every 5th frame", "family B seed 1, every 4th frame", "lunar seed 2, every 5th frame"])
