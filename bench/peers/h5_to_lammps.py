#!/usr/bin/python3
"""Convert a swell HDF5 final state into a LAMMPS data file plus a LAMMPS variable file.

    h5_to_lammps.py STATE.h5 [-o OUT.data] [--vars OUT.vars]

OUT.data (atom_style sphere): box [0, L)^3, one atom type, "Atoms # sphere" lines
    id type diameter density x y z
(density = m_i / (4/3 pi a_i^3), so LAMMPS recomputes exactly swell's mass), and a Velocities
section "id vx vy vz wx wy wz". Ids are swell ids + 1 (LAMMPS ids start at 1). Positions are
/final/particles/position (already wrapped into [0, L)); a coordinate that rounds to L is put at 0.

OUT.vars: LAMMPS "variable ... equal/string" lines with the parameters that in.swell needs,
taken from /parameters of the same file and from the state's radius, so that the LAMMPS run uses
the same numbers as swell (see README.md for the mapping, parameter by parameter):
    n_atoms, box, radius (largest), diam0, t_state, growth_rate, dt (D3 at the current radius),
    skin, k_n, gamma_n, k_t, xgamma_t, mu_t, k_roll, gamma_roll, mu_roll,
    k_twist, gamma_twist, mu_twist, gamma_b, plus some informational ones (nu, contacts).

The numbers are code units of swell (time 1 us, length 10 mm, mass 1 mg); LAMMPS runs them with
"units lj", i.e. as plain numbers, which is consistent for any self-consistent unit set.
"""
import argparse
import math
import sys

import h5py
import numpy as np


def attr(group, key):
    v = group.attrs[key]
    if isinstance(v, bytes):
        v = v.decode()
    if isinstance(v, np.generic):
        v = v.item()
    return v


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("state", help="swell HDF5 file with a /final group")
    ap.add_argument("-o", "--output", help="LAMMPS data file (default: STATE with .data)")
    ap.add_argument("--vars", help="LAMMPS variable file (default: STATE with .vars)")
    args = ap.parse_args()
    stem = args.state[:-3] if args.state.endswith(".h5") else args.state
    out_data = args.output or stem + ".data"
    out_vars = args.vars or stem + ".vars"

    with h5py.File(args.state, "r") as f:
        if "final" not in f:
            sys.exit(f"h5_to_lammps.py: {args.state} has no /final group (run cut off?)")
        fin = f["final"]
        p = fin["particles"]
        ids = p["id"][...].astype(np.int64)
        x = p["position"][...]
        a = p["radius"][...]
        m = p["mass"][...]
        v = p["velocity"][...]
        w = p["angular_velocity"][...]
        t_state = float(fin.attrs["time"])
        step_state = int(fin.attrs["step"])
        n_contacts = int(fin["contacts/pair"].shape[0]) if "contacts/pair" in fin else -1
        P = f["parameters"]
        L = float(attr(P["system"], "box_length"))
        g_r = float(attr(P["growth"], "rate"))
        nu_max = float(attr(P["growth"], "target_volume_fraction"))
        k = float(attr(P["normal"], "k"))
        k1 = float(attr(P["normal"], "k1"))
        kc = float(attr(P["normal"], "kc"))
        gamma_n = float(attr(P["normal"], "gamma"))
        k_t = float(attr(P["sliding"], "k"))
        gamma_t = float(attr(P["sliding"], "gamma"))
        mu_s = float(attr(P["sliding"], "mu_static"))
        mu_d = float(attr(P["sliding"], "mu_dynamic"))
        k_r = float(attr(P["rolling"], "k"))
        gamma_r = float(attr(P["rolling"], "gamma"))
        mu_r = float(attr(P["rolling"], "mu_static"))
        mu_rd = float(attr(P["rolling"], "mu_dynamic"))
        k_o = float(attr(P["torsion"], "k"))
        gamma_o = float(attr(P["torsion"], "gamma"))
        mu_o = float(attr(P["torsion"], "mu_static"))
        mu_od = float(attr(P["torsion"], "mu_dynamic"))
        gamma_b = float(attr(P["damping"], "background"))
        gamma_br = float(attr(P["damping"], "background_rotational"))
        n_c = float(attr(P["time"], "steps_per_contact"))
        dt_fixed = float(attr(P["time"], "dt"))
        skin_factor = float(attr(P["neighbor"], "skin"))
        lever = attr(P["contact"], "lever")

    n = len(ids)
    for name, lhs, rhs in (("sliding", mu_s, mu_d), ("rolling", mu_r, mu_rd), ("torsion", mu_o, mu_od)):
        if lhs != rhs:
            print(f"h5_to_lammps.py: warning: {name} mu_static {lhs} != mu_dynamic {rhs}; LAMMPS has one "
                  f"coefficient, using the static one", file=sys.stderr)
    if abs(a.max() - a.min()) > 1e-12 * a.max():
        print("h5_to_lammps.py: warning: radii differ; the equal-style growth variable and the twisting "
              "coefficients assume equal spheres (the largest radius is used)", file=sys.stderr)
    a_max = float(a.max())

    # D3: t_c of the linear spring-dashpot (D1) with k2_hat and the current reduced mass of a pair
    # of the lightest spheres (m_ij = m/2; all spheres are equal here), dt = t_c / n_c; or the
    # fixed dt of the config.
    m_ij = 0.5 * float(m.min())
    eta = gamma_n / (2.0 * m_ij)
    w0 = math.sqrt(k / m_ij - eta * eta)
    t_c = math.pi / w0
    dt = dt_fixed if dt_fixed > 0 else t_c / n_c

    # Lever of rolling/torsion. swell: L = d_ij = 2 a_i a_j/(a_i + a_j) (= a for equal spheres) by
    # default; LAMMPS rolling sds uses R_eff = a_i a_j/(a_i + a_j) = L/2 in both the rolling
    # velocity and the torque, so with L = d_ij the LAMMPS coefficients are 4 k_r, 4 gamma_r, 2 mu_r
    # (torque = k L^2 angle, gamma L^2 omega, mu F_N L in swell). With half_effective_diameter the
    # two agree (factors 1).
    if lever == "effective_diameter":
        fk, fmu = 4.0, 2.0
        L_lever = a_max  # d_ij for equal spheres
    elif lever == "half_effective_diameter":
        fk, fmu = 1.0, 1.0
        L_lever = 0.5 * a_max
    else:
        sys.exit(f"h5_to_lammps.py: unknown contact.lever '{lever}'")
    # Twisting sds works with an angle and a torque: torque = -k_tw theta - gamma_tw Omega, limit
    # mu_tw F_N; swell's torsion is f_o = -k_o xi_o - gamma_o v_o with xi_o = L theta, v_o = L Omega
    # and torque L f_o, limit mu_o F_N L. Hence k_tw = k_o L^2, gamma_tw = gamma_o L^2, mu_tw = mu_o L
    # (at the state's radius; constant during the LAMMPS run, while swell's L grows with a).

    xw = np.where(x >= L, x - L, x)
    xw = np.where(xw < 0, xw + L, xw)
    diam = 2.0 * a
    dens = m / (4.0 / 3.0 * math.pi * a ** 3)
    nu = float(np.sum(4.0 / 3.0 * math.pi * a ** 3) / L ** 3)

    order = np.argsort(ids)
    with open(out_data, "w") as g:
        g.write(f"LAMMPS data file from swell state {args.state} (t = {t_state:.9g}, step {step_state}, "
                f"nu = {nu:.6f}); code units: time 1 us, length 10 mm, mass 1 mg\n\n")
        g.write(f"{n} atoms\n1 atom types\n\n")
        g.write(f"0 {L!r} xlo xhi\n0 {L!r} ylo yhi\n0 {L!r} zlo zhi\n\n")
        g.write("Atoms # sphere\n\n")
        for i in order:
            g.write(f"{ids[i] + 1} 1 {diam[i]!r} {dens[i]!r} {xw[i, 0]!r} {xw[i, 1]!r} {xw[i, 2]!r}\n")
        g.write("\nVelocities\n\n")
        for i in order:
            g.write(f"{ids[i] + 1} {v[i, 0]!r} {v[i, 1]!r} {v[i, 2]!r} {w[i, 0]!r} {w[i, 1]!r} {w[i, 2]!r}\n")

    vars_ = [
        ("n_atoms", n, "particles"),
        ("box", L, "box side L"),
        ("radius", a_max, "radius a of the state (largest)"),
        ("diam0", 2.0 * a_max, "diameter at LAMMPS time 0 (= the state's)"),
        ("t_state", t_state, "swell time of the state (us)"),
        ("nu_state", nu, "volume fraction of the state"),
        ("contacts_state", n_contacts, "touching pairs in swell's state"),
        ("growth_rate", g_r, "g_r, da/dt = g_r a"),
        ("nu_max", nu_max, "target volume fraction of swell's run that produced the state"),
        ("dt", dt, "time step: D3, t_c(k2_hat, m_ij = m/2)/n_c at the state's radius"),
        ("t_c", t_c, "contact duration D1"),
        ("skin", skin_factor * a_max, "neighbour skin = neighbor.skin * largest radius"),
        ("k_n", k, "hooke k_n = k2_hat (swell: hysteretic k1..k2_hat, not available in LAMMPS)"),
        ("k1", k1, "swell's plastic loading stiffness (informational)"),
        ("kc", kc, "swell's adhesion stiffness (informational, no LAMMPS equivalent used)"),
        ("gamma_n", gamma_n, "eta_n0 with 'damping velocity' (mass/time)"),
        ("k_t", k_t, "linear_history k_t"),
        ("xgamma_t", gamma_t / gamma_n, "LAMMPS x_gamma_t = gamma_t/gamma_n (multiplier of eta_n)"),
        ("mu_t", mu_s, "sliding Coulomb coefficient"),
        ("k_roll", fk * k_r, f"rolling sds k = {fk:g} k_r (lever R_eff vs swell's {lever})"),
        ("gamma_roll", fk * gamma_r, f"rolling sds gamma = {fk:g} gamma_r"),
        ("mu_roll", fmu * mu_r, f"rolling sds mu = {fmu:g} mu_r"),
        ("k_twist", k_o * L_lever ** 2, "twisting sds k = k_o L^2 (L at the state's radius)"),
        ("gamma_twist", gamma_o * L_lever ** 2, "twisting sds gamma = gamma_o L^2"),
        ("mu_twist", mu_o * L_lever, "twisting sds mu = mu_o L"),
        ("gamma_b", gamma_b, "fix viscous gamma = background damping gamma_b"),
        ("gamma_br", gamma_br, "swell's rotational background damping (informational: none in LAMMPS)"),
    ]
    with open(out_vars, "w") as g:
        g.write(f"# LAMMPS variables for the swell state {args.state}, written by h5_to_lammps.py\n")
        for name, val, doc in vars_:
            sval = repr(float(val)) if isinstance(val, float) else str(val)
            g.write(f"variable {name:<15} equal {sval:<24} # {doc}\n")
    print(f"h5_to_lammps.py: {out_data} ({n} atoms, nu = {nu:.5f}, a = {a_max:.6g}, "
          f"{n_contacts} contacts in swell), {out_vars} (dt = {dt:.6g})")


if __name__ == "__main__":
    main()
