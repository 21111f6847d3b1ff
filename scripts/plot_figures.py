#!/usr/bin/python3
"""Draw the report's pictures from the figure CSVs that `cairn report` writes.

Usage: python3 scripts/plot_figures.py SUITE/report/figures
       python3 scripts/plot_figures.py --check     (can this interpreter draw? prints the versions)

One PNG per figure, named like its CSV (fig_<name>.png), written atomically. The data
never depends on this script: it only reads the CSVs (columns in stats/REPORT.md). Each
PNG records the report's command line and the cairn version (PNG text chunks Source and
Software, from the environment variables CAIRN_COMMAND_LINE and CAIRN_VERSION that
`cairn report` sets).
Exit status: 0 all drawn (or --check passed), 1 some figure failed (named on stderr),
2 matplotlib or numpy missing.
"""
import csv
import math
import os
import sys
from collections import defaultdict

try:  # the modules this script needs (`--check` reports them)
    import numpy
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError as e:
    print("%s cannot draw: %s (Debian: apt-get install python3-matplotlib)" % (sys.executable, e), file=sys.stderr)
    sys.exit(2)


def read(figdir, name):
    path = os.path.join(figdir, name)
    if not os.path.exists(path):
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def num(s):
    if s is None or s == "":
        return math.nan
    return float(s)


def save(fig, figdir, stem):
    final = os.path.join(figdir, stem + ".png")
    tmp = os.path.join(figdir, "." + stem + ".png.tmp")
    fig.savefig(tmp, dpi=110, bbox_inches="tight", format="png", metadata=png_metadata())
    plt.close(fig)
    os.replace(tmp, final)


def png_metadata():
    """Who made the picture: the report's command line and the cairn version, when given."""
    meta = {"Software": os.environ.get("CAIRN_VERSION") or "cairn scripts/plot_figures.py"}
    if os.environ.get("CAIRN_COMMAND_LINE"):
        meta["Source"] = os.environ["CAIRN_COMMAND_LINE"]
    return meta


def no_data(ax, what="no data"):
    ax.text(0.5, 0.5, what, ha="center", va="center", transform=ax.transAxes, color="gray")


def legend_or_note(ax, has_data, fontsize, note="no data"):
    if has_data:
        ax.legend(fontsize=fontsize)
    else:
        no_data(ax, note)


def axis_labels(ax, xlabel, ylabel):
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)


def points_by(rows, label, x, y):
    """The rows' (x, y) points per label(row), each list sorted."""
    groups = defaultdict(list)
    for r in rows:
        groups[label(r)].append((num(r[x]), num(r[y])))
    for pts in groups.values():
        pts.sort()
    return groups


def step_curves(ax, groups, where, first=None):
    """One step curve per group, in label order; `first`: an (x, y) point drawn before each."""
    for label, pts in sorted(groups.items()):
        pts = ([first] if first else []) + pts
        ax.step([p[0] for p in pts], [p[1] for p in pts], where=where, label=label)


def step_figure(d, name, label, x, y, where, first=None):
    """A figure with one step curve per label(row) of the CSV `name`: (fig, ax, groups)."""
    fig, ax = plt.subplots(figsize=(6, 4))
    groups = points_by(read(d, name), label, x, y)
    step_curves(ax, groups, where, first)
    return fig, ax, groups


def group_label(r, keys):
    # Scene keys the report added because they differ between runs ("section.key") are
    # part of the group: a curve never mixes two values of a key.
    extra = [k for k in r if "." in k and k not in keys]
    return ", ".join("%s=%s" % (k, r[k]) for k in list(keys) + extra)


def published(quantity):
    """A value of data/paper/headline_numbers.csv (beside this script's folder), or None."""
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "data", "paper", "headline_numbers.csv")
    if not os.path.exists(path):
        return None
    with open(path, newline="") as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    for r in rows:
        if r.get("quantity") == quantity:
            return num(r.get("value"))
    return None


CONTACT_KEYS = ["suite", "f", "eps_n", "mu_s"]


def fig_growth(d):
    rows = read(d, "fig_growth_largest.csv")
    fig, ax = plt.subplots(figsize=(6, 4))
    runs = points_by(rows, lambda r: (r["run"], r["f"]), "time_s", "largest_mass_fraction")
    fs = sorted({float(f) for _, f in runs}) or [0.0]
    cmap = plt.get_cmap("viridis")
    for (run, f), pts in sorted(runs.items()):
        c = cmap((float(f) - fs[0]) / ((fs[-1] - fs[0]) or 1.0))
        ax.plot([p[0] / 86400.0 for p in pts], [p[1] for p in pts], color=c, lw=1)
    for f in fs if runs else []:
        ax.plot([], [], color=cmap((f - fs[0]) / ((fs[-1] - fs[0]) or 1.0)), label="f = %g" % f)
    legend_or_note(ax, runs, 7, "no growth.csv in the catalogues")
    axis_labels(ax, "time (days)", "largest body mass / M_cloud")
    return fig


def fig_size(d):
    # N(>= D_k) holds on (D_{k-1}, D_k]: the value belongs to the left of its point.
    fig, ax, groups = step_figure(d, "fig_size_distribution.csv", lambda r: group_label(r, CONTACT_KEYS),
                                  "diameter_km", "n_at_least", "pre")
    if groups:
        ax.set_xscale("log")
        ax.set_yscale("log")
    legend_or_note(ax, groups, 6)
    axis_labels(ax, "diameter D (km)", "N(> D), summed over runs")
    return fig


def plot_mf(ax, pts, label, color):
    """pts: (threshold, MF, HMF[, MF_low, MF_high, HMF_low, HMF_high]). MF(>= x_k) holds on
    (x_{k-1}, x_k] (cumulative from the right), so the steps are drawn "pre"; the Wilson
    bands from the CSV bounds are shaded the same way."""
    pts.sort()
    x = [p[0] for p in pts]
    ax.step(x, [p[1] for p in pts], where="pre", color=color, label=label + " MF")
    ax.step(x, [p[2] for p in pts], where="pre", color=color, ls="--", label=label + " HMF")
    if pts and len(pts[0]) >= 7:
        ax.fill_between(x, [p[3] for p in pts], [p[4] for p in pts], step="pre", color=color, alpha=0.15, lw=0)
        ax.fill_between(x, [p[5] for p in pts], [p[6] for p in pts], step="pre", color=color, alpha=0.08, lw=0)


def fig_mf_per_f(d):
    rows = read(d, "fig_mf_hmf_per_f.csv")
    fig, ax = plt.subplots(figsize=(6, 4))
    groups = defaultdict(list)
    for r in rows:
        groups[group_label(r, CONTACT_KEYS)].append(
            (num(r["primary_mass_fraction_min"]), num(r["MF"]), num(r["HMF"]), num(r["MF_low"]), num(r["MF_high"]),
             num(r["HMF_low"]), num(r["HMF_high"])))
    colors = plt.get_cmap("tab10")
    for i, (label, pts) in enumerate(sorted(groups.items())):
        plot_mf(ax, pts, label, colors(i % 10))
    if groups:
        ax.set_xscale("log")
        ax.legend(fontsize=5)
    else:
        no_data(ax)
    axis_labels(ax, "m_primary / M_cloud (systems at or above)", "cumulative fraction")
    ax.set_ylim(-0.02, 1.02)
    return fig


def fig_mf_per_cut(d):
    rows = read(d, "fig_mf_hmf_per_mass_cut.csv")
    cuts = sorted({int(r["mass_cut_particles"]) for r in rows}) or [10]
    fig, axes = plt.subplots(1, len(cuts), figsize=(3.2 * len(cuts), 3.2), squeeze=False, sharey=True)
    for ax, cut in zip(axes[0], cuts):
        pts = [(num(r["primary_mass_fraction_min"]), num(r["MF"]), num(r["HMF"]), num(r["MF_low"]),
                num(r["MF_high"]), num(r["HMF_low"]), num(r["HMF_high"]))
               for r in rows if int(r["mass_cut_particles"]) == cut]
        if pts:
            plot_mf(ax, pts, "", "C0")
            ax.set_xscale("log")
        else:
            no_data(ax)
        ax.set_title(">= %d particles" % cut, fontsize=9)
        ax.set_xlabel("m_primary / M_cloud")
    axes[0][0].set_ylabel("MF (solid), HMF (dashed)")
    return fig


def scatter_by(ax, rows, x, y, key, mm_key="most_massive"):
    values = sorted({r[key] for r in rows})
    colors = plt.get_cmap("viridis")
    for i, v in enumerate(values):
        sel = [r for r in rows if r[key] == v]
        c = colors(i / max(1, len(values) - 1))
        ax.scatter([num(r[x]) for r in sel], [num(r[y]) for r in sel], s=14, color=c, label="%s = %s" % (key, v))
        mm = [r for r in sel if r.get(mm_key) == "1"]
        ax.scatter([num(r[x]) for r in mm], [num(r[y]) for r in mm], s=60, facecolors="none", edgecolors="red")
    legend_or_note(ax, rows, 6)


def fig_accretion(d):
    rows = read(d, "fig_accretion_vs_mass_ratio.csv")
    fig, ax = plt.subplots(figsize=(6, 4))
    scatter_by(ax, rows, "m2_over_m1", "accretion_efficiency", "f")
    if rows:
        ax.set_xscale("log")
        ax.set_yscale("log")
    axis_labels(ax, "m2 / m1", "(m1 + m2) / M_cloud  (red: most massive per run)")
    return fig


def fig_orbits(d):
    rows = read(d, "fig_orbits_vs_a_over_rhill.csv")
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.6))
    scatter_by(a1, rows, "a_over_RHill", "e", "f")
    scatter_by(a2, rows, "a_over_RHill", "i_deg", "f")
    for ax in (a1, a2):
        if rows:
            ax.set_xscale("log")
        ax.set_xlabel("a / R_Hill")
    a1.set_ylabel("e")
    a2.set_ylabel("i (deg)")
    return fig


def fig_radius_ratio(d):
    fig, ax, groups = step_figure(d, "fig_radius_ratio_cdf.csv", lambda r: "suite %s, f = %s" % (r["suite"], r["f"]),
                                  "r2_over_r1", "cdf", "post", first=(0.0, 0.0))
    legend_or_note(ax, groups, 7, "no binaries")
    axis_labels(ax, "r2 / r1", "cumulative fraction")
    return fig


def fig_inclination(d):
    fig, ax, groups = step_figure(d, "fig_inclination_cdf.csv", lambda r: r["sample"], "i_deg", "fraction_above",
                                  "post", first=(0.0, 1.0))
    retro = published("retrograde_fraction_all_binaries")
    if retro is not None and not math.isnan(retro):  # the paper: ~25 % of all binaries retrograde (Sec. 3.5)
        ax.plot([90.0], [retro], "k*", ms=9, label="paper: retrograde fraction of all binaries")
    legend_or_note(ax, groups, 7, "no binaries")
    ax.set_xlim(0, 180)
    axis_labels(ax, "inclination i (deg)", "fraction with inclination > i")
    return fig


def fig_period_largest(d):
    rows = read(d, "fig_period_vs_accretion_largest.csv")
    fig, ax = plt.subplots(figsize=(6, 4))
    scatter_by(ax, [r for r in rows if r["period_h"]], "m1_over_Mcloud", "period_h", "f")
    axis_labels(ax, "m1 / M_cloud of the largest body", "rotation period (h)")
    return fig


def fig_spin(d):
    rows = read(d, "fig_spin_vs_diameter.csv")
    ma = read(d, "fig_spin_moving_average.csv")
    fig, ax = plt.subplots(figsize=(6, 4))
    if rows:
        ax.scatter([num(r["diameter_km"]) for r in rows], [num(r["spin_rev_per_day"]) for r in rows], s=10,
                   facecolors="none", edgecolors="k", label="planetesimals")
        pts = sorted((num(r["diameter_km"]), num(r["mean_spin_rev_per_day"])) for r in ma)
        ax.plot([p[0] for p in pts], [p[1] for p in pts], color="red",
                label="moving average (sigma = %s)" % (ma[0]["sigma"] if ma else "?"))
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.legend(fontsize=7)
    else:
        no_data(ax)
    axis_labels(ax, "diameter (km)", "spin rate (rev / day)")
    return fig


def fig_period_distribution(d):
    rows = read(d, "fig_period_distribution.csv")
    fig, ax = plt.subplots(figsize=(6, 4))
    for pop, color in (("binary_member", "tab:blue"), ("single", "tab:red")):
        sel = [r for r in rows if r["population"] == pop and r["fraction"] != ""]
        if sel:
            ax.step([num(r["period_min_h"]) for r in sel] + [num(sel[-1]["period_max_h"])],
                    [num(r["fraction"]) for r in sel] + [num(sel[-1]["fraction"])], where="post", color=color,
                    label="%s (n = %s)" % (pop, sel[0]["n_below_max"]))
    legend_or_note(ax, rows, 7)
    axis_labels(ax, "rotation period (h)", "fraction")
    return fig


SHAPES = ["spherical", "oblate", "flattened", "top-shaped", "egg-shaped", "prolate"]


def fig_shape_frequency(d, name, keys):
    rows = read(d, name)
    fig, ax = plt.subplots(figsize=(7, 4))
    groups = sorted({tuple(r[k] for k in keys) for r in rows})
    shapes = SHAPES + sorted({r["shape"] for r in rows} - set(SHAPES))
    for j, shape in enumerate(shapes):
        xs, ys, lo, hi = [], [], [], []
        for i, g in enumerate(groups):
            sel = [r for r in rows if tuple(r[k] for k in keys) == g and r["shape"] == shape]
            if sel:
                xs.append(i + 0.08 * (j - len(shapes) / 2))
                ys.append(num(sel[0]["fraction"]))
                lo.append(ys[-1] - num(sel[0]["fraction_low"]))
                hi.append(num(sel[0]["fraction_high"]) - ys[-1])
        if xs:
            ax.errorbar(xs, ys, yerr=[lo, hi], fmt="o", ms=4, capsize=2, label=shape)
    if groups:
        ax.set_xticks(range(len(groups)))
        ax.set_xticklabels(["\n".join("%s=%s" % (k, v) for k, v in zip(keys, g)) for g in groups], fontsize=6)
        ax.legend(fontsize=7)
    else:
        no_data(ax, "no classified bodies")
    ax.set_ylabel("fraction of bodies (1 sigma Wilson)")
    return fig


def fig_beta_gamma(d):
    rows = read(d, "fig_beta_gamma_by_shape.csv")
    shapes = SHAPES + sorted({r["shape_class"] for r in rows} - set(SHAPES))
    fig, axes = plt.subplots(2, 3, figsize=(9, 6), sharex=True, sharey=True)
    for ax, shape in zip(axes.flat, shapes):
        sel = [r for r in rows if r["shape_class"] == shape]
        ax.plot([0, 1], [0, 1], color="gray", lw=0.5)
        if sel:
            ax.scatter([num(r["beta"]) for r in sel], [num(r["gamma"]) for r in sel], s=10)
        else:
            no_data(ax)
        ax.set_title("%s (%d)" % (shape, len(sel)), fontsize=9)
    for ax in axes[1]:
        ax.set_xlabel("beta = 1 - b/a")
    for ax in axes[:, 0]:
        ax.set_ylabel("gamma = 1 - c/a")
    return fig


def fig_phi(d):
    bodies = read(d, "fig_phi_bodies.csv")
    panels = []
    for v in ("0.1", "0.3", "0.5"):
        panels.append(("phi_grid_omega_gamma_beta%s.csv" % v, "gamma", "beta", float(v)))
        panels.append(("phi_grid_omega_beta_gamma%s.csv" % v, "beta", "gamma", float(v)))
    fig, axes = plt.subplots(3, 2, figsize=(9, 10))
    for ax, (name, yname, fixed_name, fixed) in zip(axes.flat, panels):
        grid = read(d, name)
        if grid:
            pts = [(num(r["Omega"]), num(r[yname]), num(r["phi_min_deg"])) for r in grid]
            xs = sorted({p[0] for p in pts})
            ys = sorted({p[1] for p in pts})
            z = [[math.nan] * len(xs) for _ in ys]
            ix = {x: i for i, x in enumerate(xs)}
            iy = {y: i for i, y in enumerate(ys)}
            for x, y, v in pts:
                z[iy[y]][ix[x]] = v
            cs = ax.contour(xs, ys, z, levels=[0, 5, 10, 15, 20, 30, 40, 50], cmap="viridis")
            ax.clabel(cs, fontsize=6)
        else:
            no_data(ax, "no grid")
        # Bodies within +-0.1 of the fixed shape parameter, as in the paper's panels.
        sel = [r for r in bodies if r[fixed_name] and abs(num(r[fixed_name]) - fixed) < 0.1 and r["Omega"]]
        ax.scatter([num(r["Omega"]) for r in sel], [num(r[yname]) for r in sel], s=12, color="red")
        ax.set_title("%s = %.1f (bodies with |%s - %.1f| < 0.1: %d)" % (fixed_name, fixed, fixed_name, fixed, len(sel)),
                     fontsize=8)
        axis_labels(ax, "Omega = omega / omega_d", yname)
    return fig


def fig_convergence(d):
    """Top row: one panel per headline outcome against the ladder axis (mean +- seed sd per
    point), one line per suite label, and a last panel with the wall time per run. Bottom
    row: the same outcomes against the wall time each point cost (outcome against cost)."""
    rows = read(d, "fig_convergence.csv")
    outcomes = sorted({r["outcome"] for r in rows})
    fig, axes = plt.subplots(2, len(outcomes) + 1, figsize=(3.2 * (len(outcomes) + 1), 6.4), squeeze=False)
    if not rows:
        for ax in axes.flat:
            no_data(ax, "no ladder in this suite")
        return fig
    suites = sorted({(r["suite"], r["axis"]) for r in rows})
    for k, outcome in enumerate(outcomes):
        for suite, axis in suites:
            pts = sorted((num(r["x"]), num(r["mean"]), num(r["sd"]), num(r["wall_s_mean"])) for r in rows
                         if r["outcome"] == outcome and r["suite"] == suite)
            yerr = [0.0 if math.isnan(p[2]) else p[2] for p in pts]
            label = "%s (%s)" % (suite, axis)
            axes[0][k].errorbar([p[0] for p in pts], [p[1] for p in pts], yerr=yerr, marker="o", capsize=3,
                                label=label)
            axes[1][k].errorbar([p[3] for p in pts], [p[1] for p in pts], yerr=yerr, marker="o", capsize=3,
                                label=label)
        for row in (0, 1):
            axes[row][k].set_xscale("log")
            axes[row][k].set_title(outcome, fontsize=8)
        axes[0][k].set_xlabel("ladder value (N, steps/collision or theta)", fontsize=7)
        axes[1][k].set_xlabel("wall time per run (s)", fontsize=7)
    wall = axes[0][-1]
    for suite, axis in suites:
        pts = sorted({(num(r["x"]), num(r["wall_s_mean"])) for r in rows if r["suite"] == suite})
        wall.plot([p[0] for p in pts], [p[1] for p in pts], marker="s", label="%s (%s)" % (suite, axis))
    wall.set_xscale("log")
    wall.set_yscale("log")
    wall.set_title("wall time per run (s)", fontsize=8)
    wall.set_xlabel("ladder value (N, steps/collision or theta)", fontsize=7)
    wall.legend(fontsize=7)
    axes[1][-1].axis("off")
    fig.tight_layout()
    return fig


FIGURES = [
    ("fig_growth_largest", fig_growth),
    ("fig_size_distribution", fig_size),
    ("fig_mf_hmf_per_f", fig_mf_per_f),
    ("fig_mf_hmf_per_mass_cut", fig_mf_per_cut),
    ("fig_accretion_vs_mass_ratio", fig_accretion),
    ("fig_orbits_vs_a_over_rhill", fig_orbits),
    ("fig_radius_ratio_cdf", fig_radius_ratio),
    ("fig_inclination_cdf", fig_inclination),
    ("fig_period_vs_accretion_largest", fig_period_largest),
    ("fig_spin_vs_diameter", fig_spin),
    ("fig_period_distribution", fig_period_distribution),
    ("fig_shape_frequency_per_f", lambda d: fig_shape_frequency(d, "fig_shape_frequency_per_f.csv", ["suite", "f"])),
    ("fig_shape_frequency_per_contact",
     lambda d: fig_shape_frequency(d, "fig_shape_frequency_per_contact.csv", ["suite", "f", "eps_n", "mu_s"])),
    ("fig_beta_gamma_by_shape", fig_beta_gamma),
    ("fig_phi_contours", fig_phi),
    ("fig_convergence", fig_convergence),
]


def main(argv):
    if len(argv) == 2 and argv[1] == "--check":
        print("Python %s, matplotlib %s, numpy %s" % (sys.version.split()[0], matplotlib.__version__,
                                                       numpy.__version__))
        return 0
    if len(argv) != 2 or not os.path.isdir(argv[1]):
        print("usage: plot_figures.py SUITE/report/figures", file=sys.stderr)
        return 1
    figdir = argv[1]
    failed = []
    for stem, draw in FIGURES:
        try:
            save(draw(figdir), figdir, stem)
        except Exception as e:  # one bad figure must not stop the others
            failed.append("%s: %s" % (stem, e))
            plt.close("all")
    for f in failed:
        print("plot_figures.py: " + f, file=sys.stderr)
    if failed:
        print("plot_figures.py: %d of %d figures failed" % (len(failed), len(FIGURES)), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
