#!/usr/bin/python3
"""Figures of one `adp run` result folder.

Usage: /usr/bin/python3 tools/python/plot.py DIR
       /usr/bin/python3 tools/python/plot.py --scale SCALE_JSON [TRAINER_JSON] OUT.png

DIR is the folder `adp run` writes; this script reads report.json
(required), verify.json, sil.json, trajectory.csv (with the columns adp
writes after the contract's: utility, critic_value, cost_to_go),
dead_zone.json and coverage.json, and computes nothing that adp computes:
no blob layout, no dead-zone, no utility, no critic, no coverage. Each
figure is one PNG in DIR with a fixed name (FIGURES below). A figure whose
input is missing or unusable is skipped and the reason printed; a missing DIR
or a missing or malformed report.json is an error (one line on stderr, exit
status 1). Output is deterministic: the same inputs give the same files.

The figures follow the seed paper: value iteration V^i(x0) (Figs 2, 5), the
state trajectory (Figs 3, 7), the cost-to-go and control along it (Figs 4, 6),
the dead-zone command and output (Figs 8, 9), plus the identified dead-zone
against the true one, the learned policy against the optimal first control on
the verification grid, the grid's optimality gap (states outside the region
the data log covers hatched) and the coverage itself (coverage.png: the log's
states, the covered cells, the training and fault envelopes, the verify grid).

With --scale, one figure of the scale study instead (fig_scale_study): the
target's instruction counts against the number of weights from SCALE_JSON
(build/<target>/reports/scale.json) and, with TRAINER_JSON
(build/host/reports/trainer_scale.json), the host trainer's seconds per
iteration against the hidden size, written to OUT.png.
"""

import csv
import json
import math
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.colors as mcolors  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.ticker as mticker  # noqa: E402
import numpy as np  # noqa: E402

DPI = 110
# Fixed metadata: no software version or date in the PNG, so reruns are byte-identical.
PNG_METADATA = {"Software": None}
STYLE = {
    "font.size": 10,
    "axes.titlesize": 11,
    "axes.labelsize": 10,
    "legend.fontsize": 9,
    "axes.grid": True,
    "grid.alpha": 0.3,
}

FIGURES = (
    "value_iterations.png",
    "states.png",
    "value_control.png",
    "dead_zone_io.png",
    "dead_zone_identified.png",
    "policy_slice.png",
    "gap_grid.png",
    "coverage.png",
)

# Discounted tails shorter than this fraction of the first term are not drawn
# (the cost-to-go of the last steps of a finite trajectory is truncated).
TAIL_WEIGHT = 1e-3


class FatalError(Exception):
    """The run folder cannot be plotted at all."""


class InputError(Exception):
    """An optional input is missing or unusable; the figures needing it are skipped."""


class Skip(Exception):
    """A figure cannot be drawn from the inputs at hand."""


# ----------------------------------------------------------------- inputs


def load_json(path):
    """The parsed JSON object in path; InputError if absent, unreadable or not an object."""
    if not path.is_file():
        raise InputError(f"{path.name} is missing")
    try:
        with open(path, encoding="utf-8") as f:
            data = json.load(f)
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise InputError(f"{path.name} is unreadable: {e}") from e
    if not isinstance(data, dict):
        raise InputError(f"{path.name} is not a JSON object")
    return data


def number(value, what):
    """value as a finite float; InputError naming what otherwise."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(f"{what} is not a finite number ({value!r})")
    return float(value)


def optional_number(value):
    """value as a float, or NaN where it is null or not a finite number."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        return math.nan
    return float(value)


def vector(value, what, size=None):
    """value as a 1-D float array, optionally of a given size."""
    if not isinstance(value, list) or not value:
        raise InputError(f"{what} is not a non-empty list")
    out = np.array([number(v, f"{what}[{i}]") for i, v in enumerate(value)])
    if size is not None and out.size != size:
        raise InputError(f"{what} has {out.size} entries, expected {size}")
    return out


def field(obj, key, what):
    if not isinstance(obj, dict) or key not in obj:
        raise InputError(f"{what} has no '{key}'")
    return obj[key]


def load_trajectory(path):
    """trajectory.csv as {'k', 'x' (N x n), 'v' (N x m), 'u' (N x m), 'extra'}."""
    if not path.is_file():
        raise InputError(f"{path.name} is missing")
    try:
        with open(path, newline="", encoding="utf-8") as f:
            # Lines starting with "#" (adp's provenance line) are comments.
            rows = list(csv.reader(line for line in f if not line.startswith("#")))
    except (OSError, UnicodeDecodeError, csv.Error) as e:
        raise InputError(f"{path.name} is unreadable: {e}") from e
    if len(rows) < 2:
        raise InputError(f"{path.name} has no data rows")
    header = [h.strip() for h in rows[0]]
    col = {h: i for i, h in enumerate(header)}
    n = 0
    while f"x{n + 1}" in col:
        n += 1
    if "k" not in col or n == 0:
        raise InputError(f"{path.name}: header {','.join(header)} lacks k,x1,...")
    if "v" in col and "u" in col:
        v_names, u_names = ["v"], ["u"]
    else:
        m = 0
        while f"v{m + 1}" in col and f"u{m + 1}" in col:
            m += 1
        if m == 0:
            raise InputError(f"{path.name}: header {','.join(header)} lacks v,u or v1..vm,u1..um")
        v_names = [f"v{j + 1}" for j in range(m)]
        u_names = [f"u{j + 1}" for j in range(m)]
    body = [r for r in rows[1:] if r]
    for line, r in enumerate(body, start=2):
        if len(r) != len(header):
            raise InputError(f"{path.name}:{line}: {len(r)} fields, the header has {len(header)}")
    try:
        data = np.array([[float(c) for c in r] for r in body], dtype=float)
    except ValueError as e:
        raise InputError(f"{path.name}: {e}") from e
    if not np.all(np.isfinite(data)):
        raise InputError(f"{path.name} holds non-finite values")
    known = {"k", *v_names, *u_names, *(f"x{i + 1}" for i in range(n))}
    return {
        "k": data[:, col["k"]],
        "x": data[:, [col[f"x{i + 1}"] for i in range(n)]],
        "v": data[:, [col[c] for c in v_names]],
        "u": data[:, [col[c] for c in u_names]],
        "extra": {h: data[:, i] for h, i in col.items() if h not in known},
    }


class Inputs:
    """Every input of the run folder; optional ones are None, with the reason in missing."""

    def __init__(self, run_dir):
        self.dir = run_dir
        self.missing = {}
        try:
            self.report = load_json(run_dir / "report.json")
        except InputError as e:
            raise FatalError(str(e)) from e
        scenario = self.report.get("scenario")
        train = self.report.get("train")
        if not isinstance(scenario, str) or not scenario:
            raise FatalError("report.json is malformed: no scenario name")
        if not isinstance(train, dict) or not isinstance(train.get("history"), list):
            raise FatalError("report.json is malformed: no train.history list")
        self.scenario = scenario
        self.verify = self._optional("verify.json", load_json)
        self.sil = self._optional("sil.json", load_json)
        self.dead_zone = self._optional("dead_zone.json", load_json)
        self.coverage = self._optional("coverage.json", load_json)
        self.trajectory = self._optional("trajectory.csv", load_trajectory)

    def _optional(self, name, loader):
        try:
            return loader(self.dir / name)
        except InputError as e:
            self.missing[name] = str(e)
            return None

    def need(self, name):
        value = {
            "verify.json": self.verify,
            "sil.json": self.sil,
            "dead_zone.json": self.dead_zone,
            "coverage.json": self.coverage,
            "trajectory.csv": self.trajectory,
        }[name]
        if value is None:
            raise Skip(self.missing[name])
        return value


# ----------------------------------------------------------------- what adp wrote


def dead_zone_channels(inputs, m=None):
    """The channels of dead_zone.json (one per input), each checked for the fields the figures draw."""
    channels = field(inputs.need("dead_zone.json"), "channels", "dead_zone.json")
    if not isinstance(channels, list) or not channels or (m is not None and len(channels) != m):
        raise Skip(f"dead_zone.json has {len(channels) if isinstance(channels, list) else 'no'} channels"
                   + (f", expected {m}" if m is not None else ""))
    out = []
    try:
        for j, ch in enumerate(channels):
            what = f"dead_zone.json channels[{j}]"
            true, ident = field(ch, "true", what), field(ch, "identified", what)
            table = field(ident, "table", what + ".identified")
            sides = {}
            for side in ("positive", "negative"):
                t = field(table, side, what + ".identified.table")
                sides[side] = {k: vector(field(t, k, f"{what} {side} side"), f"{side}.{k}") for k in ("v", "u", "true_u")}
            out.append({
                "command": (number(field(ch, "command_min", what), "command_min"),
                            number(field(ch, "command_max", what), "command_max")),
                "true_b": (number(field(true, "b_l", what), "b_l"), number(field(true, "b_r", what), "b_r")),
                "true_v": vector(field(true, "v", what), "true.v"),
                "true_u": vector(field(true, "u", what), "true.u"),
                "b": (number(field(ident, "b_l", what), "b_l"), number(field(ident, "b_r", what), "b_r")),
                "brackets": [tuple(vector(field(ident, k, what), k, 2)) for k in ("b_l_bracket", "b_r_bracket")],
                "sides": sides,
            })
    except InputError as e:
        raise Skip(str(e)) from e
    return out


def trajectory_column(t, name):
    """One of the columns adp writes after the contract's; Skip if the file predates it."""
    if name not in t["extra"]:
        raise Skip(f"trajectory.csv has no {name} column")
    return t["extra"][name]


def scenario_gamma(inputs):
    for source in (inputs.sil, inputs.verify):
        if source is not None:
            g = optional_number(source.get("gamma"))
            if math.isfinite(g):
                return g
    raise Skip("no gamma in sil.json or verify.json")


def fmt_vec(v):
    return "[" + ", ".join(f"{x:g}" for x in v) + "]"


def channel_label(symbol, j, m):
    return symbol if m == 1 else f"{symbol}{j + 1}"


# ----------------------------------------------------------------- figures


def fig_value_iterations(inputs):
    history = inputs.report["train"]["history"]
    if not history:
        raise Skip("report.json train.history is empty")
    try:
        value = np.array([number(field(h, "value_x0", "history entry"), "value_x0") for h in history])
        residual = np.array([optional_number(field(h, "bellman_residual", "history entry")) for h in history])
        change = np.array([optional_number(field(h, "policy_change", "history entry")) for h in history])
        decreasing = np.array([h.get("nondecreasing") is False for h in history])
    except InputError as e:
        raise Skip(f"report.json train.history: {e}") from e
    # History entry i holds V^{i+1}(x0), fitted after iteration i; V^0 = 0.
    i_value = np.arange(len(history) + 1)
    v_curve = np.concatenate([[0.0], value])
    i_iter = np.arange(1, len(history) + 1)

    v_star, x0 = None, None
    if inputs.verify is not None:
        points = inputs.verify.get("points")
        if isinstance(points, list) and points and isinstance(points[0], dict):
            v_star = optional_number(points[0].get("optimal_cost"))
            if isinstance(points[0].get("x0"), list):
                x0 = points[0]["x0"]
    if x0 is None and inputs.trajectory is not None:
        x0 = inputs.trajectory["x"][0]

    fig, (ax, bx) = plt.subplots(2, 1, figsize=(8, 7), sharex=True, gridspec_kw={"height_ratios": [3, 2]})
    where = f" at $x_0$ = {fmt_vec(x0)}" if x0 is not None else ""
    ax.set_title(f"{inputs.scenario}: iterative value function $V^i(x_0)${where}")
    ax.plot(i_value, v_curve, "o-", ms=3, color="tab:blue", label="$V^i(x_0)$, critic after iteration $i$")
    if decreasing.any():
        ax.plot(i_iter[decreasing], value[decreasing], "x", color="tab:red", ms=7,
                label=f"$V^i(x_0) < V^{{i-1}}(x_0)$ ({int(decreasing.sum())} iterations)")
    if v_star is not None and math.isfinite(v_star):
        ax.axhline(v_star, color="k", ls="--", lw=1.2, label=f"$V^*(x_0)$ = {v_star:.5g} (trajectory optimisation)")
    else:
        ax.text(0.98, 0.04, "$V^*(x_0)$ unavailable (no verify.json)", transform=ax.transAxes, ha="right", fontsize=9)
    ax.set_ylabel("$V^i(x_0)$")
    ax.legend(loc="lower right")

    bx.set_title("per-iteration diagnostics on held-out states")
    ok = np.isfinite(residual) & (residual > 0)
    l1 = bx.semilogy(i_iter[ok], residual[ok], "o-", ms=3, color="tab:purple", label="Bellman residual (RMS)")
    bx.set_ylabel("Bellman residual (RMS)", color="tab:purple")
    bx.set_xlabel("iteration $i$")
    cx = bx.twinx()
    ok = np.isfinite(change) & (change > 0)
    l2 = cx.semilogy(i_iter[ok], change[ok], "s-", ms=3, color="tab:orange", label="policy change (RMS of u)")
    cx.set_ylabel("policy change (RMS of u)", color="tab:orange")
    for axis in (bx, cx):
        axis.yaxis.set_minor_formatter(mticker.LogFormatterSciNotation(labelOnlyBase=False, minor_thresholds=(2, 0.5)))
    cx.grid(False)
    bx.legend(l1 + l2, [h.get_label() for h in l1 + l2], loc="upper right")
    fig.tight_layout()
    return fig


def fig_states(inputs):
    t = inputs.need("trajectory.csv")
    k, x = t["k"], t["x"]
    fig, ax = plt.subplots(figsize=(8, 4.5))
    ax.set_title(f"{inputs.scenario}: state trajectory from x0 = {fmt_vec(x[0])} ({k.size} SIL steps)")
    for i in range(x.shape[1]):
        ax.plot(k, x[:, i], lw=1.5, label=f"x{i + 1}")
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel("time step k")
    ax.set_ylabel("state")
    ax.legend(loc="best")
    fig.tight_layout()
    return fig


def fig_value_control(inputs):
    t = inputs.need("trajectory.csv")
    k, u = t["k"], t["u"]
    m = u.shape[1]
    notes = []
    fig, (ax, bx) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)

    try:
        gamma = scenario_gamma(inputs)
        cost_to_go = trajectory_column(t, "cost_to_go")
    except Skip as e:
        gamma = None
        notes.append(f"cost-to-go not drawn: {e}")
    if gamma is not None:
        utility_what = ("$U_k = x_k^T Q x_k + W(u_k)$ with the true dead-zone's $W(u) = 2R\\int_0^u \\Phi^{-1}(s)ds$ "
                        "(trajectory.csv, written by adp)")
        # The last steps' cost-to-go lacks the part after the recorded trajectory.
        cut = math.ceil(math.log(TAIL_WEIGHT) / math.log(gamma)) if 0 < gamma < 1 else k.size
        shown = k.size - cut if cut < k.size // 2 else k.size
        notes.append(utility_what)
        if shown < k.size:
            notes.append(f"cost-to-go drawn to k = {int(k[shown - 1])}: later sums lack the unrecorded tail")
        else:
            notes.append("cost-to-go is truncated at the end of the recorded trajectory")
        label = f"cost-to-go $J_k = \\sum_{{t \\geq k}} \\gamma^{{t-k}} U_t$, $J_0$ = {cost_to_go[0]:.6g}"
        sil_cost = optional_number(inputs.sil.get("discounted_cost")) if inputs.sil is not None else math.nan
        if math.isfinite(sil_cost):
            label += f" (sil.json: {sil_cost:.6g})"
            print(f"value_control: J_0 from the trajectory {cost_to_go[0]:.10g}, "
                  f"sil.json discounted_cost {sil_cost:.10g}")
        ax.plot(k[:shown], cost_to_go[:shown], lw=1.8, color="tab:blue", label=label)
        ax.set_title(f"{inputs.scenario}: value along the trajectory ($\\gamma$ = {gamma:g})")
    else:
        ax.set_title(f"{inputs.scenario}: value along the trajectory")

    try:
        critic = trajectory_column(t, "critic_value")
        ax.plot(k, critic, lw=1.2, ls="--", color="tab:red",
                label=f"critic $\\hat V(x_k)$ (trajectory.csv), $\\hat V(x_0)$ = {critic[0]:.6g}")
    except Skip as e:
        notes.append(f"critic not drawn: {e}")
    ax.set_ylabel("value")
    if ax.lines:
        ax.legend(loc="upper right")
    else:
        ax.text(0.5, 0.5, "no value to draw (see the notes below)", transform=ax.transAxes, ha="center")

    bx.set_title("control applied to the plant (dead-zone output)")
    for j in range(m):
        bx.plot(k, u[:, j], lw=1.5, label=channel_label("u", j, m))
    bx.axhline(0.0, color="k", lw=0.6)
    bx.set_xlabel("time step k")
    bx.set_ylabel("u")
    bx.legend(loc="best")
    caption = "\n".join(notes)
    fig.text(0.01, 0.005, caption, fontsize=8, va="bottom", ha="left", color="0.25")
    fig.tight_layout(rect=(0, 0.02 + 0.018 * caption.count("\n"), 1, 1))
    return fig


def fig_dead_zone_io(inputs):
    t = inputs.need("trajectory.csv")
    k, v, u = t["k"], t["v"], t["u"]
    m = v.shape[1]
    try:
        zones = dead_zone_channels(inputs, m)
    except Skip:
        zones = None
    fig, (ax, bx) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    ax.set_title(f"{inputs.scenario}: dead-zone input (command v)")
    for j in range(m):
        line, = ax.plot(k, v[:, j], lw=1.5, label=channel_label("v", j, m))
        if zones is not None:
            b_l, b_r = zones[j]["true_b"]
            for b in (b_l, b_r):
                ax.axhline(b, color=line.get_color(), ls=":", lw=1)
            ax.plot([], [], color=line.get_color(), ls=":", lw=1,
                    label=f"true dead band of {channel_label('v', j, m)} [{b_l:g}, {b_r:g}]")
    ax.set_ylabel("v")
    ax.legend(loc="best")
    bx.set_title(f"{inputs.scenario}: dead-zone output (u = Phi(v), applied to the plant)")
    for j in range(m):
        bx.plot(k, u[:, j], lw=1.5, label=channel_label("u", j, m))
    bx.axhline(0.0, color="k", lw=0.6)
    bx.set_xlabel("time step k")
    bx.set_ylabel("u")
    bx.legend(loc="best")
    fig.tight_layout()
    return fig


def fig_dead_zone_identified(inputs):
    channels = dead_zone_channels(inputs)
    m = len(channels)
    fig, axes = plt.subplots(2, m, figsize=(7 * m, 7.5), squeeze=False, gridspec_kw={"height_ratios": [3, 1.4]})
    for j, ch in enumerate(channels):
        ax, bx = axes[0, j], axes[1, j]
        lo, hi = ch["command"]
        pos, neg = ch["sides"]["positive"], ch["sides"]["negative"]
        name = "" if m == 1 else f" (input {j + 1})"
        ax.set_title(f"{inputs.scenario}: identified vs true dead-zone{name}")
        ax.plot(ch["true_v"], ch["true_u"], color="k", lw=2.2, alpha=0.45, label="true Phi(v)")
        v_id = np.concatenate([neg["v"][::-1], pos["v"]])
        u_id = np.concatenate([neg["u"][::-1], pos["u"]])
        ax.plot(v_id, u_id, color="tab:blue", lw=1.2, label="identified (inverse table, u nodes vs v nodes)")
        ax.plot(pos["v"], pos["u"], ".", color="tab:blue", ms=4)
        ax.plot(neg["v"], neg["u"], ".", color="tab:blue", ms=4)
        b_l, b_r = ch["b"]
        for b in (b_l, b_r):
            ax.axvline(b, color="tab:blue", ls="--", lw=1)
        ax.plot([], [], color="tab:blue", ls="--", lw=1, label=f"identified b_l = {b_l:.4g}, b_r = {b_r:.4g}")
        for a, b in ch["brackets"]:
            ax.axvspan(a, b, color="tab:blue", alpha=0.15, lw=0)
        ax.fill_between([], [], color="tab:blue", alpha=0.15, lw=0, label="breakpoint brackets from the data")
        t_l, t_r = ch["true_b"]
        for b in (t_l, t_r):
            ax.axvline(b, color="tab:red", ls=":", lw=1.4)
        ax.plot([], [], color="tab:red", ls=":", lw=1.4, label=f"true b_l = {t_l:.4g}, b_r = {t_r:.4g}")
        ax.set_xlim(lo, hi)
        ax.set_xlabel(f"command {channel_label('v', j, m)}")
        ax.set_ylabel(f"output {channel_label('u', j, m)} = Phi(v)")
        ax.legend(loc="upper left")

        bx.set_title("identified minus true output at the table nodes")
        err_pos, err_neg = pos["u"] - pos["true_u"], neg["u"] - neg["true_u"]
        bx.plot(pos["v"], err_pos, ".-", color="tab:green", ms=3, label="positive side")
        bx.plot(neg["v"], err_neg, ".-", color="tab:olive", ms=3, label="negative side")
        bx.axhline(0.0, color="k", lw=0.6)
        worst = max(np.max(np.abs(err_pos)), np.max(np.abs(err_neg)))
        bx.legend(loc="upper left", title=f"max |error| = {worst:.3g}", title_fontsize=9)
        bx.set_xlim(lo, hi)
        bx.set_xlabel(f"command {channel_label('v', j, m)}")
        bx.set_ylabel("u_id - Phi(v)")
    fig.tight_layout()
    return fig


def verify_points(verify):
    """The grid's points if verify.json has a grid, else its x0 points; and whether it is a grid."""
    grid = verify.get("grid")
    if isinstance(grid, dict) and isinstance(grid.get("points"), list) and grid["points"]:
        return grid["points"], True
    points = verify.get("points")
    if isinstance(points, list) and points:
        return points, False
    raise Skip("verify.json has no points")


def fig_policy_slice(inputs):
    points, is_grid = verify_points(inputs.need("verify.json"))
    try:
        x0 = np.array([vector(field(p, "x0", "verify point"), "x0") for p in points])
        opt = np.array([vector(field(p, "optimal_first_control", "verify point"), "optimal_first_control")
                        for p in points])
        pol = np.array([vector(field(p, "policy_first_control", "verify point"), "policy_first_control")
                        for p in points])
    except (InputError, ValueError) as e:
        raise Skip(f"verify.json points: {e}") from e
    m = opt.shape[1]
    idx = np.arange(len(points))
    fig, axes = plt.subplots(m, 2, figsize=(12, 4.2 * m), squeeze=False, gridspec_kw={"width_ratios": [2.2, 1]})
    where = f"{len(points)}-point verification grid" if is_grid else "verification initial state(s)"
    for j in range(m):
        ax, bx = axes[j, 0], axes[j, 1]
        uj = channel_label("u", j, m)
        ax.set_title(f"{inputs.scenario}: first control {uj}(x0) over the {where}")
        # Grid points run over x2 for each x1: one line segment per block of constant x1.
        starts = [i for i in idx if i == 0 or x0[i, 0] != x0[i - 1, 0]] if is_grid else [0]
        for b, (s, e) in enumerate(zip(starts, starts[1:] + [idx.size])):
            ax.plot(idx[s:e], opt[s:e, j], "o-", ms=4, lw=1, color="k",
                    label="optimal (trajectory optimisation)" if b == 0 else None)
            ax.plot(idx[s:e], pol[s:e, j], "s--", ms=4, lw=1, color="tab:red",
                    label="learned policy (SIL, after dead-zone)" if b == 0 else None)
            if s > 0:
                ax.axvline(s - 0.5, color="0.6", lw=0.8)
        if is_grid and x0.shape[1] >= 2:
            ends = starts[1:] + [idx.size]
            ax.set_xticks([0.5 * (s + e - 1) for s, e in zip(starts, ends)])
            ax.set_xticklabels([f"x1 = {x0[s, 0]:g}" for s in starts], fontsize=8)
            ax.set_xlabel("grid point (blocks of constant x1; x2 increases within a block)")
        else:
            ax.set_xticks(idx)
            ax.set_xticklabels([fmt_vec(p) for p in x0], fontsize=8)
            ax.set_xlabel("initial state x0")
        ax.set_ylabel(f"first control {uj}")
        ax.margins(x=0.05, y=0.1)
        lo, hi = ax.get_ylim()
        ax.set_ylim(lo, hi + 0.25 * (hi - lo))
        ax.legend(loc="upper center", ncol=2)

        bx.set_title("policy against optimal")
        lo = min(opt[:, j].min(), pol[:, j].min())
        hi = max(opt[:, j].max(), pol[:, j].max())
        pad = 0.05 * (hi - lo) if hi > lo else 0.1
        bx.plot([lo - pad, hi + pad], [lo - pad, hi + pad], color="0.5", lw=1, label="equal")
        bx.plot(opt[:, j], pol[:, j], "o", ms=4, color="tab:red")
        rms = float(np.sqrt(np.mean((pol[:, j] - opt[:, j]) ** 2)))
        bx.set_xlabel(f"optimal {uj}")
        bx.set_ylabel(f"policy {uj}")
        bx.legend(loc="best", title=f"RMS difference {rms:.3g}", title_fontsize=9)
        bx.set_aspect("equal", adjustable="datalim")
    fig.tight_layout()
    return fig


def fig_gap_grid(inputs):
    verify = inputs.need("verify.json")
    grid = verify.get("grid")
    fig, ax = plt.subplots(figsize=(7.5, 6.2))
    points = grid.get("points") if isinstance(grid, dict) else None
    if not isinstance(points, list) or not points:
        ax.set_title(f"{inputs.scenario}: optimality gap over the grid")
        ax.text(0.5, 0.5, "verify.json has no grid (run.grid <= 1):\nno gap map to draw",
                transform=ax.transAxes, ha="center", va="center", fontsize=12)
        ax.set_axis_off()
        return fig
    try:
        x0 = np.array([vector(field(p, "x0", "grid point"), "x0") for p in points])
    except (InputError, ValueError) as e:
        raise Skip(f"verify.json grid points: {e}") from e
    if x0.shape[1] < 2:
        raise Skip("grid states have fewer than two components")
    gap = np.array([optional_number(p.get("gap")) for p in points])
    x1s, x2s = np.unique(x0[:, 0]), np.unique(x0[:, 1])
    values = np.full((x2s.size, x1s.size), np.nan)
    for (a, b), g in zip(x0[:, :2], gap):
        values[np.searchsorted(x2s, b), np.searchsorted(x1s, a)] = g
    known = np.isfinite(values)
    eta = optional_number(grid.get("eta", verify.get("eta")))
    mean_gap = optional_number(grid.get("mean_gap", verify.get("mean_gap")))
    eta_text = f"eta = {eta:.5f}" if math.isfinite(eta) else "eta n/a"
    gap_text = f"mean gap = {mean_gap:.3g}" if math.isfinite(mean_gap) else "mean gap n/a"
    ax.set_title(f"{inputs.scenario}: optimality gap $J_\\pi(x_0)/V^*(x_0) - 1$ over the grid\n{eta_text}, {gap_text}")

    finite = values[known]
    # Gaps are >= 0 up to the optimiser's accuracy and span decades: a log scale
    # unless some are negative. Exact zeros (the origin, by definition) are grey.
    log_scale = finite.size > 0 and np.all(finite >= 0) and np.any(finite > 0)
    if log_scale:
        positive = finite[finite > 0]
        norm = mcolors.LogNorm(vmin=positive.min(), vmax=max(positive.max(), positive.min() * 1.0001))
        cmap, scale = plt.get_cmap("viridis").copy(), "log colour scale"
        shown = np.where(values > 0, values, np.nan)
    else:
        bound = float(np.max(np.abs(finite))) if finite.size and np.max(np.abs(finite)) > 0 else 1.0
        norm = mcolors.Normalize(vmin=-bound, vmax=bound)
        cmap, scale = plt.get_cmap("RdBu_r").copy(), "linear colour scale"
        shown = values
    cmap.set_bad("0.85")

    def edges(c):
        if c.size == 1:
            return np.array([c[0] - 0.5, c[0] + 0.5])
        mid = 0.5 * (c[1:] + c[:-1])
        return np.concatenate([[2 * c[0] - mid[0]], mid, [2 * c[-1] - mid[-1]]])

    ax.grid(False)
    mesh = ax.pcolormesh(edges(x1s), edges(x2s), np.ma.masked_invalid(shown), cmap=cmap, norm=norm,
                         shading="flat")
    for (r, c), g in np.ndenumerate(values):
        if np.isfinite(shown[r, c]):
            red, green, blue, _ = cmap(norm(g))
            dark = 0.299 * red + 0.587 * green + 0.114 * blue < 0.5
            ax.text(x1s[c], x2s[r], f"{g:.1e}", ha="center", va="center", fontsize=7, color="w" if dark else "k")
        else:
            ax.text(x1s[c], x2s[r], "n/a" if not np.isfinite(g) else "0", ha="center", va="center", fontsize=7)
    # States outside the region the log covers: hatched, with their count.
    outside = [(a, b) for (a, b), p in zip(x0[:, :2], points) if p.get("covered") is False]
    dx = float(np.diff(edges(x1s)).min()) if x1s.size else 1.0
    dy = float(np.diff(edges(x2s)).min()) if x2s.size else 1.0
    for a, b in outside:
        ax.add_patch(plt.Rectangle((a - 0.5 * dx, b - 0.5 * dy), dx, dy, fill=False, hatch="///", edgecolor="0.35",
                                   lw=0))
    if outside:
        ax.text(0.0, -0.17, f"hatched: {len(outside)} of {len(points)} states outside the region the log covers",
                transform=ax.transAxes, fontsize=8)
    bar = fig.colorbar(mesh, ax=ax)
    bar.set_label(f"gap $J_\\pi/V^* - 1$ ({scale})")
    ax.set_xlabel("$x_1(0)$")
    ax.set_ylabel("$x_2(0)$")
    if x0.shape[1] > 2:
        ax.text(0.0, -0.13, "other states start at their grid value (0)", transform=ax.transAxes, fontsize=8)
    if not known.all():
        ax.text(1.0, -0.13, f"n/a: gap undefined at {int((~known).sum())} point(s)", transform=ax.transAxes,
                ha="right", fontsize=8)
    fig.tight_layout()
    return fig


def fig_coverage(inputs):
    """The log's states over the training envelope, the cells the log covers
    (coverage.json: at least min_samples transitions starting in the cell),
    the training box, the fault envelope and the verify grid (open where
    covered, crosses where not; red where the policy costs more than zero
    control)."""
    cov = inputs.need("coverage.json")
    try:
        grid = field(cov, "coverage", "coverage.json")
        lo = vector(field(grid, "box_min", "coverage"), "box_min")
        hi = vector(field(grid, "box_max", "coverage"), "box_max")
        cells = int(field(grid, "cells_per_state", "coverage"))
        minimum = int(field(grid, "min_samples", "coverage"))
        counts = np.array(field(grid, "counts", "coverage"), dtype=float)
        states = np.array(field(cov, "states", "coverage.json"), dtype=float)
        fmin = vector(field(cov, "fault_min", "coverage.json"), "fault_min")
        fmax = vector(field(cov, "fault_max", "coverage.json"), "fault_max")
    except (InputError, ValueError, TypeError) as e:
        raise Skip(f"coverage.json: {e}") from e
    n = len(lo)
    if n < 2:
        raise Skip("the coverage figure needs at least two states")
    if counts.size != cells ** n:
        raise Skip("coverage.json: cell counts do not match the grid")
    # Cells over (x1, x2); for n > 2 a column counts as covered where any of its cells is.
    covered = (counts.reshape([cells] * n, order="F") >= minimum)
    if n > 2:
        covered = covered.any(axis=tuple(range(2, n)))
    share = float(grid.get("share", float("nan")))
    fig, ax = plt.subplots(figsize=(7.5, 6.5))
    ax.set_title(f"{inputs.scenario}: where the data log covers the envelope\n"
                 f"{100 * share:.1f}% of {cells ** n} cells hold at least {minimum} transitions")
    ax.grid(False)
    xe = np.linspace(lo[0], hi[0], cells + 1)
    ye = np.linspace(lo[1], hi[1], cells + 1)
    ax.pcolormesh(xe, ye, np.where(covered.T, 1.0, np.nan), cmap=mcolors.ListedColormap(["#cfe8cf"]),
                  shading="flat", zorder=0)
    if states.ndim == 2 and states.shape[0] > 0 and states.shape[1] >= 2:
        ax.plot(states[:, 0], states[:, 1], ".", ms=1.5, color="tab:blue", alpha=0.5, zorder=1,
                label=f"log states ({states.shape[0]} shown)")
    ax.add_patch(plt.Rectangle((lo[0], lo[1]), hi[0] - lo[0], hi[1] - lo[1], fill=False, lw=1.5, edgecolor="k",
                               zorder=2, label="training envelope"))
    ax.add_patch(plt.Rectangle((fmin[0], fmin[1]), fmax[0] - fmin[0], fmax[1] - fmin[1], fill=False, lw=1,
                               ls="--", edgecolor="0.4", zorder=2, label="fault envelope"))
    ax.add_patch(plt.Rectangle((0, 0), 0, 0, facecolor="#cfe8cf", edgecolor="none", label="covered cells"))
    pts = cov.get("verify_grid") or []
    inside = [p for p in pts if p.get("covered")]
    outside = [p for p in pts if p.get("covered") is False]
    for group, marker, label in ((inside, "o", "verify grid, covered"), (outside, "x", "verify grid, not covered")):
        if group:
            xy = np.array([p["x0"][:2] for p in group], dtype=float)
            ax.plot(xy[:, 0], xy[:, 1], marker, ms=6, mfc="none", mec="k", color="k", ls="none", zorder=3, label=label)
    worse = [p for p in pts if p.get("worse_than_zero_control")]
    if worse:
        xy = np.array([p["x0"][:2] for p in worse], dtype=float)
        ax.plot(xy[:, 0], xy[:, 1], "s", ms=11, mfc="none", mec="tab:red", ls="none", zorder=3,
                label="policy worse than zero control")
    pad = 0.05 * max(fmax[0] - fmin[0], fmax[1] - fmin[1])
    ax.set_xlim(min(fmin[0], lo[0]) - pad, max(fmax[0], hi[0]) + pad)
    ax.set_ylim(min(fmin[1], lo[1]) - pad, max(fmax[1], hi[1]) + pad)
    ax.set_xlabel("$x_1$")
    ax.set_ylabel("$x_2$")
    ax.legend(loc="upper right", fontsize=8, framealpha=0.9)
    if n > 2:
        ax.text(0.0, -0.12, "projection on (x1, x2): a cell is shaded where any cell above it is covered",
                transform=ax.transAxes, fontsize=8)
    fig.tight_layout()
    return fig


DRAWERS = {
    "value_iterations.png": fig_value_iterations,
    "states.png": fig_states,
    "value_control.png": fig_value_control,
    "dead_zone_io.png": fig_dead_zone_io,
    "dead_zone_identified.png": fig_dead_zone_identified,
    "policy_slice.png": fig_policy_slice,
    "gap_grid.png": fig_gap_grid,
    "coverage.png": fig_coverage,
}


# ----------------------------------------------------------------- main


def fig_scale_study(scale_path, trainer_path=None):
    """The scale study: exact Cortex-M instruction counts of the action
    network and of the full tick against the number of weights they evaluate
    (action; action + model), for n = 2, 4, 8 states and hidden sizes 8, 16,
    32 (reports/scale.json of a target build, written by the CTest
    target_timing_scale), with the linear fit per n; and, given the trainer's
    report (reports/trainer_scale.json of the host build, written by
    tests/bench/adp_bench_trainer), CPU seconds per HDP iteration and per
    model-identification LM step against the hidden size, log-log."""
    report = load_json(scale_path)
    cases = field(report, "cases", str(scale_path))
    if not isinstance(cases, list) or not cases:
        raise FatalError(f"{scale_path}: no cases")
    trainer = load_json(trainer_path) if trainer_path is not None else None
    fig, axes = plt.subplots(1, 3 if trainer else 2, figsize=(16 if trainer else 11, 4.6))
    weights_of = {"network": lambda c: number(c["action_weights"], "action_weights"),
                  "tick": lambda c: number(c["action_weights"], "action_weights") + number(c["model_weights"],
                                                                                          "model_weights")}
    for ax, kind, title, xlabel in ((axes[0], "network", "action network", "action weights"),
                                    (axes[1], "tick", "full tick", "action + model weights")):
        fitted = field(report, f"{kind}_fit_weights_only", str(scale_path))
        per_n = field(report, f"{kind}_fit_weights_per_n", str(scale_path))
        for n in sorted({int(number(c["n"], "n")) for c in cases}):
            rows = sorted((c for c in cases if int(c["n"]) == n), key=lambda c: c["hidden"])
            weights = [weights_of[kind](c) for c in rows]
            lo = [number(c[f"{kind}_min"], "min") for c in rows]
            hi = [number(c[f"{kind}_max"], "max") for c in rows]
            coef = field(field(per_n, str(n), f"{kind}_fit_weights_per_n"), "coefficients", f"fit for n = {n}")
            line = ax.plot(weights, hi, "o", label=f"n = {n}: fit {coef['constant']:.0f} + {coef['weights']:.2f} w")[0]
            ax.vlines(weights, lo, hi, color=line.get_color())
            span = np.linspace(0.0, max(weights) * 1.05, 20)
            ax.plot(span, coef["constant"] + coef["weights"] * span, "--", color=line.get_color(), linewidth=1)
            for w, h, c in zip(weights, hi, rows):
                ax.annotate(f"h={int(c['hidden'])}", (w, h), textcoords="offset points", xytext=(4, -10), fontsize=8)
        ax.set_xlim(left=0)
        ax.set_ylim(bottom=0)
        ax.set_xlabel(xlabel)
        ax.set_ylabel("instructions")
        ax.set_title(f"{title}; all n: {fitted['model']}\n(max relative residual {fitted['max_relative_residual']}); "
                     "dashed: per n", fontsize=9)
        ax.legend(fontsize=8)
    if trainer:
        ax = axes[2]
        tcases = field(trainer, "cases", str(trainer_path))
        exps = field(trainer, "exponents", str(trainer_path))
        if not isinstance(tcases, list) or not tcases:
            raise FatalError(f"{trainer_path}: no cases")
        for n in sorted({int(number(c["n"], "n")) for c in tcases}):
            rows = sorted((c for c in tcases if int(c["n"]) == n), key=lambda c: c["hidden"])
            hidden = [number(c["hidden"], "hidden") for c in rows]
            hdp = [number(c["hdp_seconds_per_iteration"], "hdp_seconds_per_iteration") for c in rows]
            ident = [number(c["identify_seconds_per_lm_step"], "identify_seconds_per_lm_step") for c in rows]
            p_hdp = number(field(exps, "hdp_vs_hidden", "exponents")[f"n={n}"], "exponent")
            line = ax.plot(hidden, hdp, "o-", label=f"n = {n}: HDP s/iteration (~h^{p_hdp:.2f})")[0]
            ax.plot(hidden, ident, "s--", mfc="none", color=line.get_color(), linewidth=1,
                    label=f"n = {n}: identification s/LM step")
        ax.set_xscale("log", base=2)
        ax.set_yscale("log")
        ax.set_xticks(sorted({number(c["hidden"], "hidden") for c in tcases}))
        ax.xaxis.set_major_formatter(mticker.ScalarFormatter())
        ax.set_xlabel("hidden units (critic, action, model)")
        ax.set_ylabel("CPU seconds")
        ax.set_title("host trainer: HDP s/iteration ~ (critic + action weights)^"
                     f"{number(exps['hdp_vs_weights'], 'exponent'):.2f},\nidentification s/LM step ~ "
                     f"(model weights)^{number(exps['identify_vs_weights'], 'exponent'):.2f}", fontsize=9)
        ax.legend(fontsize=7)
    fig.suptitle(f"{report.get('target', 'target')}: instruction counts against network size"
                 + ("; host trainer time" if trainer else ""))
    fig.tight_layout()
    return fig


def run(argv):
    if len(argv) in (4, 5) and argv[1] == "--scale":
        plt.rcParams.update(STYLE)
        fig = fig_scale_study(pathlib.Path(argv[2]), pathlib.Path(argv[3]) if len(argv) == 5 else None)
        fig.savefig(argv[-1], dpi=DPI, metadata=PNG_METADATA)
        plt.close(fig)
        print(f"wrote {argv[-1]}")
        return
    if len(argv) != 2:
        raise FatalError("usage: plot.py DIR | plot.py --scale SCALE_JSON [TRAINER_JSON] OUT.png")
    run_dir = pathlib.Path(argv[1])
    if not run_dir.is_dir():
        raise FatalError(f"{run_dir}: no such directory")
    inputs = Inputs(run_dir)
    for name, reason in sorted(inputs.missing.items()):
        print(f"input {name}: {reason}")
    plt.rcParams.update(STYLE)
    made, skipped = [], []
    for name in FIGURES:
        try:
            fig = DRAWERS[name](inputs)
        except Skip as e:
            skipped.append(name)
            print(f"skipped {name}: {e}")
            continue
        fig.savefig(run_dir / name, dpi=DPI, metadata=PNG_METADATA)
        plt.close(fig)
        made.append(name)
        print(f"wrote {name}")
    print(f"{len(made)} figures written, {len(skipped)} skipped")


def main():
    try:
        run(sys.argv)
    except FatalError as e:
        print(f"plot.py: error: {e}", file=sys.stderr)
        return 1
    except Exception as e:  # noqa: BLE001 - every failure is one line, as the tools' convention
        print(f"plot.py: error: {type(e).__name__}: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
