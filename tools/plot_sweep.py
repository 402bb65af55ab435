#!/usr/bin/python3
"""Figures of a swelling sweep from the runs' HDF5 files.

    tools/plot_sweep.py --parameter sliding.mu --prefix friction --output-dir docs/figures out/sweep_friction/*.h5

writes, for the runs given (one curve per run, legend = the swept value):
  PREFIX_e_vs_p.png         void ratio e against p d/k1 (logarithmic axis), the compression
                            branch of the growth phase (after p last fell below 1e-5 of its end)
  PREFIX_coordination.png   Z and Z* against the solid fraction nu
  PREFIX_kinetic.png        translational and rotational kinetic energy against time
  PREFIX_fit_CASE.png       e against p for each run with its two-exponential fit (swell-fit)
(.pdf as well with --pdf). Run with Debian's /usr/bin/python3 (numpy, h5py, matplotlib).
"""
import argparse
import json
import os
import subprocess
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

SYMBOLS = {"sliding.mu": r"$\mu$", "rolling.mu": r"$\mu_r = \mu_o$", "torsion.mu": r"$\mu_o$"}


def swept_value(f, parameter):
    section, key = parameter.split(".", 1)
    attrs = f["parameters"][section].attrs
    if key == "mu":
        key = "mu_static"
    return attrs[key]


def load(path, parameter):
    with h5py.File(path, "r") as f:
        s = f["series"]
        run = {name: s[name][()] for name in ("time", "phase", "volume_fraction", "void_ratio", "pressure",
                                               "pressure_dimensionless", "coordination", "coordination_nonrattler",
                                               "kinetic_energy", "rotational_energy")}
        run["value"] = swept_value(f, parameter)
        run["path"] = path
        run["name"] = os.path.splitext(os.path.basename(path))[0]
        run["status"] = f["summary"].attrs["status"]
        if isinstance(run["status"], bytes):
            run["status"] = run["status"].decode()
    return run


def save(fig, base, pdf):
    fig.savefig(base + ".png", dpi=130)
    if pdf:
        fig.savefig(base + ".pdf")
    plt.close(fig)
    return base + ".png"


def label(parameter, value):
    return f"{SYMBOLS.get(parameter, parameter)} = {value:g}"


def fit(tool, path, threshold):
    out = subprocess.run([tool, "--json", "--threshold", str(threshold), path], capture_output=True, text=True)
    if out.returncode != 0:
        print(f"plot_sweep: no fit for {path}: {out.stderr.strip()}", file=sys.stderr)
        return None
    return json.loads(out.stdout)[0]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("files", nargs="+", help="HDF5 files of swell runs")
    ap.add_argument("--parameter", required=True, help="the swept key, e.g. sliding.mu (legend)")
    ap.add_argument("--prefix", default="sweep", help="file name prefix of the figures")
    ap.add_argument("--output-dir", default=".", help="where the figures go")
    ap.add_argument("--pdf", action="store_true", help="also write PDF files")
    ap.add_argument("--fit-tool", default=os.path.join(os.path.dirname(__file__), "..", "build", "tools", "swell-fit"))
    ap.add_argument("--threshold", type=float, default=1e-3, help="fit range: p above this fraction of the final p")
    args = ap.parse_args()

    runs = sorted((load(p, args.parameter) for p in args.files), key=lambda r: r["value"])
    if not runs:
        sys.exit("plot_sweep: no runs")
    os.makedirs(args.output_dir, exist_ok=True)
    base = os.path.join(args.output_dir, args.prefix)
    written = []
    colors = plt.cm.viridis(np.linspace(0, 0.9, len(runs)))

    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    for run, c in zip(runs, colors):
        # The compression branch only: the growth samples after the last one whose pressure was
        # below 1e-5 of the final pressure (before that: the gas stage, p fluctuating near 0).
        pd = run["pressure_dimensionless"]
        growth = np.flatnonzero(run["phase"] == 1)
        low = growth[pd[growth] < 1e-5 * pd[growth[-1]]]
        g = np.zeros(len(pd), bool)
        g[growth[growth > (low[-1] if len(low) else -1)]] = True
        ax.semilogx(run["pressure_dimensionless"][g], run["void_ratio"][g], color=c, label=label(args.parameter, run["value"]))
    ax.set_xlabel(r"dimensionless pressure $p\,d/k_1$")
    ax.set_ylabel(r"void ratio $e = 1/\nu - 1$")
    ax.set_title("compression during swelling")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    written.append(save(fig, base + "_e_vs_p", args.pdf))

    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2), sharey=True)
    for run, c in zip(runs, colors):
        axes[0].plot(run["volume_fraction"], run["coordination"], color=c, label=label(args.parameter, run["value"]))
        axes[1].plot(run["volume_fraction"], run["coordination_nonrattler"], color=c)
    axes[0].set_ylabel("coordination number")
    axes[0].set_title(r"$Z = 2 N_c / N$")
    axes[1].set_title(r"$Z^* = 2 N_c^* / N^*$ (without rattlers)")
    for a in axes:
        a.set_xlabel(r"solid fraction $\nu$")
        a.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8)
    written.append(save(fig, base + "_coordination", args.pdf))

    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    for run, c in zip(runs, colors):
        ax.semilogy(run["time"], np.maximum(run["kinetic_energy"], 1e-300), color=c, label=label(args.parameter, run["value"]))
        ax.semilogy(run["time"], np.maximum(run["rotational_energy"], 1e-300), color=c, ls=":")
    ax.set_xlabel(r"time $t$ ($\mu$s)")
    ax.set_ylabel(r"kinetic energy ($10^2$ J): translation —, rotation ···")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    written.append(save(fig, base + "_kinetic", args.pdf))

    for run in runs:
        result = fit(args.fit_tool, run["path"], args.threshold)
        if result is None:
            continue
        g = run["phase"] == 1
        p, e = run["pressure"][g], run["void_ratio"][g]
        keep = p > result["threshold"]
        q = result["two_exponentials"]
        pp = np.geomspace(result["p_min"], result["p_max"], 300)
        model = q["c1"]["value"] * np.exp(-pp / q["h1"]["value"]) + q["c2"]["value"] * np.exp(-pp / q["h2"]["value"])
        one = result["one_exponential"]
        model1 = one["c"]["value"] * np.exp(-pp / one["h"]["value"])
        fig, ax = plt.subplots(figsize=(6.4, 4.6))
        ax.semilogx(p[keep], e[keep], ".", ms=3, color="0.4", label="samples (fit range)")
        ax.semilogx(pp, model, "C3", label=(f"$c_1 e^{{-p/h_1}} + c_2 e^{{-p/h_2}}$: $h_1$ = {q['h1']['value']:.3g}, "
                                             f"$h_2$ = {q['h2']['value']:.3g}"))
        ax.semilogx(pp, model1, "C0--", lw=1, label=f"one exponential: $h$ = {one['h']['value']:.3g}")
        ax.set_xlabel(r"pressure $p$ ($10^8$ Pa)")
        ax.set_ylabel(r"void ratio $e$")
        ax.set_title(f"{label(args.parameter, run['value'])}: RMS residual {q['rms']:.2g}, $R^2$ = {q['r_squared']:.4f}")
        ax.legend(fontsize=8)
        ax.grid(True, which="both", alpha=0.3)
        written.append(save(fig, f"{base}_fit_{run['name']}", args.pdf))

    for w in written:
        print(w)


if __name__ == "__main__":
    main()
