"""Draw the model-family checks' figures (docs/models.md) from the CSV files the tests
write with ADSM_FIGURES set:

    ADSM_FIGURES=$PWD/docs/figures cargo test --release --test model_limits --test model_checks
    python3 docs/figures/limits.py          # needs matplotlib

Writes limits-kv-c0.svg, limits-stiff.svg, limits-slip.svg and slip-orbit.svg next to
this file.
"""

import csv
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
plt.rcParams.update({"font.size": 9, "svg.hashsalt": "adsm", "svg.fonttype": "none"})


def read(name):
    with open(os.path.join(HERE, name), newline="") as f:
        rows = list(csv.DictReader(f))
    return {k: [float(r[k]) for r in rows] for k in rows[0]}


def mesh_axis(ax, n):
    """A log axis of interval counts labelled at the meshes' N."""
    from matplotlib.ticker import NullFormatter

    ax.set_xticks(n)
    ax.set_xticklabels([str(int(x)) for x in n])
    ax.xaxis.set_minor_formatter(NullFormatter())


def save(fig, name):
    fig.tight_layout()
    fig.savefig(os.path.join(HERE, name), metadata={"Date": None})
    plt.close(fig)


def kv_c0():
    d = read("limits_kv_c0_vgrf.csv")
    fig, ax = plt.subplots(figsize=(5, 3.2))
    ax.plot(d["stance_pct"], d["adsm"], "k-", lw=2.5, label="adsm")
    ax.plot(d["stance_pct"], d["kelvin_voigt_toe_off_at_rest"], "C1--", lw=1.2,
            label="kelvin-voigt, toe-off rate fixed at 0")
    ax.plot(d["stance_pct"], d["kelvin_voigt"], "C0-", lw=1.2,
            label="kelvin-voigt (toe-off rate free)")
    ax.set_xlabel("stance (%)")
    ax.set_ylabel("vertical GRF (BW)")
    ax.set_title("c = 0, k = 2e4 N/m, alpha = 2.2e-4, 1.25 m/s", fontsize=9)
    ax.legend(frameon=False, fontsize=8)
    save(fig, "limits-kv-c0.svg")


def stiff():
    d = read("limits_stiff.csv")
    k = d["k"]
    fig, (a, b) = plt.subplots(1, 2, figsize=(7.5, 3.2))
    a.loglog(k, [abs(v) for v in d["adsm_j_rel"]], "ko-", label="adsm")
    a.loglog(k, [abs(v) for v in d["free_j_rel"]], "C0s-",
             label="same law, contact rates free")
    a.loglog(k, [0.1 * 1e5 / v for v in k], "k:", lw=0.8, label="slope -1")
    a.set_xlabel("k (N/m)")
    a.set_ylabel("|J - J_biped| / J_biped")
    a.legend(frameon=False, fontsize=8)
    b.loglog(k, d["adsm_vgrf_err_bw"], "ko-", label="adsm")
    b.loglog(k, d["free_vgrf_err_bw"], "C0s-", label="same law, contact rates free")
    b.set_xlabel("k (N/m)")
    b.set_ylabel("max |vGRF - vGRF_biped| (BW)")
    fig.suptitle("c = 0, alpha = 2.2e-4, 1.25 m/s, mesh (20, 40): the stiff limit and the "
                 "minimal biped", fontsize=9)
    save(fig, "limits-stiff.svg")


def slip():
    d = read("limits_slip.csv")
    v = read("limits_slip_vgrf.csv")
    n = [a + b for a, b in zip(d["n_ds"], d["n_ss"])]
    fig, (a, b) = plt.subplots(1, 2, figsize=(7.5, 3.2))
    a.plot(v["stance_pct"], v["slip"], "k-", lw=2.5, label="slip")
    a.plot(v["stance_pct"], v["adsm_alpha0"], "C3--", lw=1.2, label="adsm, c = 0, alpha = 0")
    a.set_xlabel("stance (%)")
    a.set_ylabel("vertical GRF (BW)")
    a.set_title("mesh (40, 80)", fontsize=9)
    a.legend(frameon=False, fontsize=8)
    ok = [i for i, x in enumerate(d["adsm_j_w"]) if x == x]
    b.loglog(n, d["map_j_w"], "ks-", label="J_w of the slip gait as adsm (J)")
    b.loglog([n[i] for i in ok], [d["adsm_j_w"][i] for i in ok], "C3o-",
             label="J_w of the adsm optimum (J)")
    b.loglog([n[i] for i in ok], [d["adsm_vgrf_err_bw"][i] for i in ok], "C0^-",
             label="adsm vGRF - slip vGRF (BW)")
    b.set_xlabel("intervals N")
    mesh_axis(b, n)
    b.legend(frameon=False, fontsize=8)
    fig.suptitle("k = 2e4 N/m, 1.25 m/s: the adsm with an idle actuator and the slip",
                 fontsize=9)
    save(fig, "limits-slip.svg")


def orbit():
    d = read("slip_orbit_errors.csv")
    v = read("slip_orbit_vgrf.csv")
    n = [a + b for a, b in zip(d["n_ds"], d["n_ss"])]
    fig, (a, b) = plt.subplots(1, 2, figsize=(7.5, 3.2))
    a.plot(v["stance_pct"], v["exact"], "k-", lw=2.5, label="exact periodic orbit")
    for key, style in [("mesh_10_20", "C0--"), ("mesh_20_40", "C1:")]:
        a.plot(v["stance_pct"], v[key], style, lw=1.2, label=key.replace("mesh_", "mesh ")
               .replace("_", ", "))
    a.set_xlabel("stance (%)")
    a.set_ylabel("vertical GRF (BW)")
    a.legend(frameon=False, fontsize=8)
    for key, style, label in [("t_ds_err_s", "ko-", "T_DS (s)"),
                              ("position_err_m", "C0s-", "CoM position (m)"),
                              ("velocity_err_mps", "C1^-", "CoM velocity (m/s)"),
                              ("vgrf_err_bw", "C3v-", "vGRF (BW)")]:
        b.loglog(n, d[key], style, label=label)
    b.loglog(n, [d["vgrf_err_bw"][0] * (n[0] / x) ** 2 for x in n], "k:", lw=0.8,
             label="order 2")
    b.set_xlabel("intervals N")
    mesh_axis(b, n)
    b.set_ylabel("collocation - exact")
    b.legend(frameon=False, fontsize=8)
    fig.suptitle("slip, k = 2e4 N/m, 1.25 m/s: collocation against the exact orbit "
                 "(shooting)", fontsize=9)
    save(fig, "slip-orbit.svg")


if __name__ == "__main__":
    kv_c0()
    stiff()
    slip()
    orbit()
