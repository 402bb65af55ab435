#!/usr/bin/python3
"""Writes the reproduction report (Markdown) of the two sweeps of the study.

    tools/reproduction_report.py --friction out/sweep_friction --rolling out/sweep_rolling \
        --figures docs/figures --report docs/reproduction.md --wall-time 1234 [--fit-tool build/tools/swell-fit]

For each sweep: the figures (made by tools/plot_sweep.py beforehand, in --figures), a table of
the fitted parameters per run, and the measured answers to the study's questions: does e at a
given p d/k1 grow with the swept coefficient, do the curves for large coefficients collapse,
does the influence shrink at high pressure, and where is the soft wave (the crossover between
the two fitted regimes) relative to p d/k1 = phi_f.
"""
import argparse
import glob
import json
import os
import subprocess
import sys

import h5py
import numpy as np

PROBES = [1e-4, 1e-3, 1e-2, 1e-1]  # p d/k1 at which e is compared


def swept(f, parameter):
    section, key = parameter.split(".", 1)
    return float(f["parameters"][section].attrs["mu_static" if key == "mu" else key])


def load(path, parameter):
    with h5py.File(path, "r") as f:
        s = f["series"]
        g = s["phase"][()] == 1
        run = {
            "path": path,
            "name": os.path.splitext(os.path.basename(path))[0],
            "value": swept(f, parameter),
            "pd": s["pressure_dimensionless"][()][g],
            "p": s["pressure"][()][g],
            "e": s["void_ratio"][()][g],
            "phi_f": float(f["parameters"]["normal"].attrs["phi_f"]),
            "run_id": f.attrs["run_id"],  # shared by a run's copies (swell sweep copies a shared case)
            "wall": float(f["summary"].attrs["wall_time"]),
            # processor time; absent from files of builds before it was recorded
            "cpu": float(f["summary"].attrs["cpu_time"]) if "cpu_time" in f["summary"].attrs else float("nan"),
            "steps": int(f["summary"].attrs["steps"]),
            "final_p": float(f["summary"].attrs["pressure"]),
            "final_z": float(f["summary"].attrs["coordination"]),
        }
    return run


def e_at(run, probe):
    """e at p d/k1 = probe: the mean of the samples within a factor 10^0.05 of it (noise)."""
    pd, e = run["pd"], run["e"]
    m = (pd > probe / 10**0.05) & (pd < probe * 10**0.05)
    return float(np.mean(e[m])) if m.any() else float("nan")


def dimensionless(run, p):
    """p d/k1 for a pressure p, with d = 2a of the sample whose pressure is nearest."""
    k = int(np.argmin(np.abs(run["p"] - p)))
    return p * run["pd"][k] / run["p"][k] if run["p"][k] != 0 else float("nan")


def soft_wave(run, fit):
    """The pressure where the two fitted regimes take over from each other: the two terms of
    -de/dp = (c1/h1) exp(-p/h1) + (c2/h2) exp(-p/h2) are equal there (h1 < h2)."""
    if not fit:
        return float("nan")
    q = fit["two_exponentials"]
    c1, h1, c2, h2 = (q[k]["value"] for k in ("c1", "h1", "c2", "h2"))
    if not (c1 > 0 and c2 > 0 and h2 > h1):
        return float("nan")
    p = np.log((c1 * h2) / (c2 * h1)) / (1.0 / h1 - 1.0 / h2)
    return dimensionless(run, p) if p > 0 else float("nan")


def fits(tool, paths):
    out = subprocess.run([tool, "--json", *paths], capture_output=True, text=True)
    if out.stderr:
        print(out.stderr.strip(), file=sys.stderr)
    try:
        rows = json.loads(out.stdout)
    except json.JSONDecodeError:
        rows = []
    return {os.path.splitext(os.path.basename(r["file"]))[0]: r for r in rows}


def trend(values):
    d = np.diff([v for v in values if np.isfinite(v)])
    if len(d) == 0:
        return "not measurable"
    if np.all(d > 0):
        return "rises at every step"
    if np.all(d < 0):
        return "falls at every step"
    return f"rises in {int(np.sum(d > 0))} of {len(d)} steps"


def section(title, symbol, parameter, directory, figures, tool):
    paths = sorted(glob.glob(os.path.join(directory, "*.h5")))
    runs = sorted((load(p, parameter) for p in paths), key=lambda r: r["value"])
    if not runs:
        return f"## {title}\n\nNo runs in `{directory}`.\n", []
    fitted = fits(tool, [r["path"] for r in runs])
    prefix = os.path.basename(directory.rstrip("/"))
    rel = os.path.relpath(figures, os.path.dirname(os.path.abspath(ARGS.report)))
    lines = [f"## {title}", ""]
    for fig, what in [("e_vs_p", "e against p d/k1"), ("coordination", "Z and Z* against nu"),
                      ("kinetic", "kinetic energy against t")]:
        lines.append(f"![{what}]({rel}/{prefix}_{fig}.png)")
    lines += ["", f"Fits e = c1 exp(-p/h1) + c2 exp(-p/h2) (p in 1e8 Pa, growth phase, p above 1e-3 of the final "
                  "pressure; standard errors from the Jacobian) and the one-exponential fit for comparison:", "",
              f"| {symbol} | points | c1 | h1 | c2 | h2 | RMS | R^2 | one exp: c | h | RMS |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in runs:
        f = fitted.get(r["name"])
        if not f:
            lines.append(f"| {r['value']:g} | fit failed | | | | | | | | | |")
            continue
        q, o = f["two_exponentials"], f["one_exponential"]
        pm = lambda x: f"{x['value']:.4g} ± {x['error']:.2g}"  # noqa: E731
        lines.append(f"| {r['value']:g} | {f['points']} | {pm(q['c1'])} | {pm(q['h1'])} | {pm(q['c2'])} | {pm(q['h2'])} | "
                     f"{q['rms']:.3g} | {q['r_squared']:.4f} | {o['c']['value']:.4g} | {o['h']['value']:.4g} | {o['rms']:.3g} |")
    lines += ["", f"e at fixed dimensionless pressure (mean of the samples within ±0.05 decades):", "",
              f"| {symbol} | " + " | ".join(f"p d/k1 = {p:g}" for p in PROBES) +
              " | h1 d/k1 | h2 d/k1 | crossover p d/k1 | final p | final Z |",
              "|---|" + "---|" * (len(PROBES) + 5)]
    for r in runs:
        f = fitted.get(r["name"])
        h = [dimensionless(r, f["two_exponentials"][k]["value"]) if f else float("nan") for k in ("h1", "h2")]
        lines.append(f"| {r['value']:g} | " + " | ".join(f"{e_at(r, p):.4f}" for p in PROBES) +
                     f" | {h[0]:.3g} | {h[1]:.3g} | {soft_wave(r, f):.3g} | {r['final_p']:.4g} | {r['final_z']:.3f} |")
    # The study's questions, measured.
    answers = []
    for p in PROBES:
        answers.append(f"- e at p d/k1 = {p:g} {trend([e_at(r, p) for r in runs])} as {symbol} grows.")
    def spread(p):
        values = [v for v in (e_at(r, p) for r in runs) if np.isfinite(v)]
        return max(values) - min(values) if len(values) >= 2 else float("nan")

    spreads = [spread(p) for p in PROBES]
    text = ", ".join(f"{s:.4f} at {p:g}" if np.isfinite(s) else f"n/a at {p:g}" for s, p in zip(spreads, PROBES))
    finite = [s for s in spreads if np.isfinite(s)]
    if len(finite) >= 2:
        verdict = " — it shrinks towards high pressure." if finite[-1] < max(finite[:-1]) else \
            " — it does not shrink towards high pressure."
    else:
        verdict = "."
    answers.append("- spread of e across the sweep (max - min): " + text + verdict)
    if len(runs) >= 3:
        top = runs[-3:]
        gap = max(abs(e_at(a, 1e-2) - e_at(b, 1e-2)) for a in top for b in top)
        names = ", ".join("%g" % r["value"] for r in top)
        answers.append(f"- the three largest values ({names}) differ by at most "
                       f"{gap:.4f} in e at p d/k1 = 0.01 (the whole sweep: {spreads[2]:.4f}).")
    waves = [soft_wave(r, fitted.get(r["name"])) for r in runs]
    answers.append("- soft wave (where the two fitted regimes take over from each other): p d/k1 = " +
                   ", ".join(f"{w:.3g}" for w in waves) + f" (phi_f = {runs[0]['phi_f']:g}).")
    lines += ["", "Measured answers:", ""] + answers + [""]
    return "\n".join(lines), runs


def main():
    global ARGS
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--friction", required=True)
    ap.add_argument("--rolling", required=True)
    ap.add_argument("--figures", required=True)
    ap.add_argument("--report", required=True)
    ap.add_argument("--wall-time", type=float, default=float("nan"), help="seconds the whole reproduction took")
    ap.add_argument("--sweep-log", default="", help="what swell sweep printed (its line 'N at a time on P cores')")
    ap.add_argument("--fit-tool", default=os.path.join(os.path.dirname(__file__), "..", "build", "tools", "swell-fit"))
    ap.add_argument("--notes", default="", help="a Markdown file with the discussion, appended verbatim")
    ARGS = ap.parse_args()
    friction, fr = section("Friction sweep (mu, at mu_r = mu_o = 0.1)", "mu", "sliding.mu", ARGS.friction, ARGS.figures,
                           ARGS.fit_tool)
    rolling, rr = section("Rolling and torsion sweep (mu_r = mu_o, at mu = 1)", "mu_r", "rolling.mu", ARGS.rolling,
                          ARGS.figures, ARGS.fit_tool)
    runs = list({r["run_id"]: r for r in fr + rr}.values())  # a case in both sweeps ran once
    copies = len(fr) + len(rr) - len(runs)
    wall = sum(r["wall"] for r in runs)
    cpu = [r["cpu"] for r in runs]
    pool = ""
    if ARGS.sweep_log and os.path.exists(ARGS.sweep_log):
        for line in open(ARGS.sweep_log):
            if " at a time on " in line:
                pool = line.split(": ", 1)[1].strip().split(", ", 1)[1]  # "3 at a time on 2 cores"
    if all(np.isfinite(cpu)) and runs:
        times = (f"The {len(runs)} runs took {sum(cpu):.0f} s of processor time ({min(cpu):.1f}-{max(cpu):.1f} s "
                 f"each, one thread each; {sum(r['steps'] for r in runs)} steps); their wall times add up to "
                 f"{wall:.0f} s" + (f" (the sweep ran {pool}, sharing the cores)" if pool else ""))
    else:
        times = (f"The {len(runs)} runs' own wall times add up to {wall:.0f} s "
                 f"({sum(r['steps'] for r in runs)} steps" + (f"; the sweep ran {pool}" if pool else "") + ")")
    text = ["# Reproduction of the swelling study", "",
            "Made by `tools/reproduce.sh`: both sweeps (`examples/sweep_friction.toml`, `examples/sweep_rolling.toml`), "
            "the fit of every run (`swell-fit`), every figure (`tools/plot_sweep.py`) and this report "
            "(`tools/reproduction_report.py`).", "",
            f"Wall time of this invocation of `tools/reproduce.sh`: **{ARGS.wall_time:.0f} s** (runs whose complete "
            f"output existed were skipped). " + times +
            (f"; {copies} output{'s are copies' if copies > 1 else ' is a copy'} of the same case in the other sweep"
             if copies else "") + ".", "",
            friction, rolling]
    if ARGS.notes and os.path.exists(ARGS.notes):
        text += [open(ARGS.notes).read()]
    os.makedirs(os.path.dirname(os.path.abspath(ARGS.report)), exist_ok=True)
    with open(ARGS.report, "w") as out:
        out.write("\n".join(text) + "\n")
    print(ARGS.report)


if __name__ == "__main__":
    main()
