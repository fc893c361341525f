"""The worked example's numbers (run.sh calls it; Python's standard library only).

  numbers.py prepare [RUN PROFILES] shell assignments FROM (fraction of the peak), PEAK (N)
                                   (default RUN = bpm, PROFILES = bpm_profiles.json)
  numbers.py scene SCENE CAL.json  SCENE with the calibrated law and E (TOML on stdout)
  numbers.py summary               worked_example.json: what each system says at the peak
  numbers.py figures PAGE DIR      the inline SVG figures of a page, as DIR/figure_N.svg
"""
import csv
import json
import math
import re
import sys


def load(path):
    with open(path) as f:
        return json.load(f)


def peak_load(summary):
    p = summary["peak"]
    return (p.get("interpolated") or {}).get("load_N") or p["load_N"]


def noise_floor(path="dic/still.csv"):
    """From two images of the unloaded specimen: the measured σ of one displacement component
    (mm; the RMS about the mean of u and v, pooled), fpz dic's predicted σ (the RMS of its std
    column, mm) and the number of points."""
    u, v, s = [], [], []
    with open(path) as f:
        for row in csv.DictReader(f):
            if row["status"] == "ok":
                u.append(float(row["u_mm"]))
                v.append(float(row["v_mm"]))
                s.append(float(row["std_mm"]))
    def var(a):
        m = sum(a) / len(a)
        return sum((x - m) ** 2 for x in a) / (len(a) - 1)
    predicted = math.sqrt(sum(x * x for x in s) / len(s))
    return math.sqrt(0.5 * (var(u) + var(v))), predicted, len(u)


def prepare(run="bpm", profiles="bpm_profiles.json"):
    states = load(profiles)
    peak = peak_load(load(f"{run}/summary.json"))
    print(f"FROM={states['from']['load_n'] / peak:.6f}")
    print(f"PEAK={peak:.3f}")


def best_fit(cal):
    b = cal["best"]
    return next(f for f in cal["fits"] if f["law"] == b["law"])


def scene(scene_path, cal_path):
    fit = best_fit(load(cal_path))
    text = open(scene_path).read()
    law = (f'law = {{ type = "{fit["law"]}", ft = "{fit["ft_MPa"]:.6f} MPa", '
           f'gf = "{fit["gf_N_per_m"]:.6f} N/m" }}')
    text, n = re.subn(r"^law = .*$", law, text, count=1, flags=re.M)
    assert n == 1, "no law line"
    e = 7000.0 * fit.get("young_factor", 1.0)
    text, n = re.subn(r'^E = "7 GPa".*$', f'E = "{e:.3f} MPa"', text, count=1, flags=re.M)
    assert n == 1, "no E line"
    sys.stdout.write(text)


def crack(summary):
    p = summary["peak"]
    keys = ["load_N", "cmod_mm", "traction_free_length_mm", "process_zone_length_mm",
            "cohesionless_crack"]
    out = {k: p.get(k) for k in keys}
    out["interpolated"] = p.get("interpolated")
    return out


def calibration(path):
    cal = load(path)
    fit = best_fit(cal)
    out = {"law": fit["law"], "ft_MPa": fit["ft_MPa"], "gf_N_per_m": fit["gf_N_per_m"],
           "E_MPa": 7000.0 * fit.get("young_factor", 1.0), "peak": fit["peak"],
           "model_runs": cal["model_runs"], "assumption": cal["assumption"]}
    fields = fit.get("fields")
    if fields:
        u = fields["uncertainty"]
        out["uncertainty"] = u
        out["misfit"] = [{k: s[k] for k in ("label", "points", "rms_dux_mm", "rms_duy_mm",
                                             "chi_square")} for s in fields["sources"]]
        out["fixed"] = fields["fixed"]
    return out


def summary():
    sigma, predicted, n_still = noise_floor()
    compare = load("compare/compare.json")
    lines = []
    for src in compare["sources"]:
        for ln in src["lines"]:
            m = ln["measured"]
            lines.append({"source": src["label"], "y_mm": ln["y_mm"],
                          "rms_dux_mm": ln["rms_dux_mm"],
                          "measured_jump_mm": m.get("jump_dux_mm"),
                          "measured_jump_se_mm": m.get("jump_std_error_mm"),
                          "measured_class": m.get("class"),
                          "fe_jump_mm": ln["model"].get("jump_dux_mm"),
                          "fe_class": ln["model"].get("class")})
    truth = {}
    for c in ("cal_fields", "cal_fields_peak"):
        fit = calibration(f"fe_truth/{c}/calibration.json")
        u = fit.get("uncertainty", {})
        truth[c] = {"ft_MPa": fit["ft_MPa"], "gf_N_per_m": fit["gf_N_per_m"],
                    "ft_error": fit["ft_MPa"] / 2.3 - 1, "gf_error": fit["gf_N_per_m"] / 60 - 1,
                    "relative_standard_error": u.get("relative_standard_error"),
                    "correlation": u.get("correlation"),
                    "reduced_chi_square": u.get("reduced_chi_square")}
    out = {
        "fe_truth (f_t 2.3 MPa, G_F 60 N/m)": truth,
        "specimen (BPM)": crack(load("bpm/summary.json")),
        "dic_noise_still_pair": {"measured_mm": sigma, "predicted_mm": predicted,
                                  "points": n_still},
        "states": load("bpm_profiles.json")["from"] | {"to": load("bpm_profiles.json")["to"]},
        "calibration_peak_only": calibration("cal_peak/calibration.json"),
        "calibration_fields_and_peak": calibration("cal_fields/calibration.json"),
        "fe_peak_only": crack(load("fe_peak/summary.json")),
        "fe_fields_and_peak": crack(load("fe_fields/summary.json")),
        "compare_fe_fields_against_dic_and_bpm": lines,
    }
    for c in ("peak", "fields"):
        out[f"systems_fe_{c}"] = systems(f"systems_{c}/comparison.json")
    json.dump(out, sys.stdout, indent=1)
    print()


def systems(path):
    """The verdicts and, per line, each system's jump ± s and class, and the RMS differences."""
    c = load(path)
    verdicts = {}
    for name, sysm in c["systems"].items():
        for k, v in sysm.items():
            if k.startswith("verdict"):
                verdicts[f"{name} {k}"] = {x: v.get(x) for x in
                                           ("cohesionless", "sure", "z", "wording")}
    lines = []
    for ln in c["lines"]:
        row = {"y_mm": ln["y_mm"]}
        for name in ("FE", "BPM", "DIC"):
            s = ln[name]
            row[name] = {"jump_mm": s.get("jump_dux_mm"), "se_mm": s.get("jump_std_error_mm"),
                         "class": s.get("class") or [s.get("class_vs_fe_law"),
                                                     s.get("class_vs_bpm_bond")]}
        for k in ("fe_minus_dic", "bpm_minus_dic"):
            row[k + "_rms_dux_mm"] = (ln.get(k) or {}).get("rms_dux_mm")
        lines.append(row)
    return {"verdicts": verdicts, "lines": lines}


def figures(page, out_dir):
    import os
    os.makedirs(out_dir, exist_ok=True)
    text = open(page).read()
    for k, m in enumerate(re.finditer(r"<svg.*?</svg>", text, flags=re.S)):
        svg = m.group(0)
        if "xmlns=" not in svg[:200]:  # inline in HTML it needs none; a file does
            svg = svg.replace("<svg", '<svg xmlns="http://www.w3.org/2000/svg"', 1)
        with open(os.path.join(out_dir, f"figure_{k}.svg"), "w") as f:
            f.write(svg)


if __name__ == "__main__":
    {"prepare": lambda: prepare(*sys.argv[2:4]), "scene": lambda: scene(sys.argv[2], sys.argv[3]),
     "summary": summary, "figures": lambda: figures(sys.argv[2], sys.argv[3])}[sys.argv[1]]()
