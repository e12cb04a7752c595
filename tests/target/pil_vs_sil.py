#!/usr/bin/python3
"""PIL against SIL: the same blob, plant, dead-zone and initial state, run
once on the host (adp sil) and once on the target under QEMU (pil_loop);
every x, v and u of the two trajectories must agree to a tolerance.

Steps, all inside a scratch folder of the build tree:
  1. adp run --config <config> --out <scratch>/<name>       -> params.bin
  2. adp sil --config <config> --params .../params.bin --x0 .. --steps ..
             --csv <scratch>/sil.csv --json <scratch>/sil.json
  3. plant and dead-zone from sil.json, then pil_loop under QEMU
  4. compare the two CSV files row by row.
With --adapt the config gets `[adapt] enabled = true` (a copy in the
scratch folder) and the image is pil_loop_adaptive; with --drift the SIL
and the PIL run on an actuator whose dead-zone differs from the one the blob
was trained on (a config copy with those dead_zone keys), and the adaptive
controller's final estimates must agree too and have moved.

Standard library only. Exit code 0 on agreement, 1 otherwise.
"""

import argparse
import csv
import re
import json
import math
import os
import shutil
import subprocess
import sys

DEAD_ZONE_KEYS = ("b_l", "b_r", "s_l", "a_l", "c_l", "s_r", "a_r", "c_r")


class Failure(Exception):
    pass


def run(cmd, cwd, timeout, what, keep_stderr=False):
    print("$ " + " ".join(cmd), flush=True)
    try:
        proc = subprocess.run(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              timeout=timeout, check=False)
    except subprocess.TimeoutExpired:
        raise Failure(f"{what} did not finish within {timeout} s")
    err = proc.stderr.decode(errors="replace")
    if err:
        sys.stdout.write(err if err.endswith("\n") else err + "\n")
    if proc.returncode != 0:
        raise Failure(f"{what} exited with code {proc.returncode}")
    out = proc.stdout.decode(errors="replace")
    return (out, err) if keep_stderr else out


def read_trajectory(path_or_text, n, m, what, is_text=False):
    """Rows of (k, [x...], [v...], [u...]) from a k,x..,v..,u.. CSV; columns after those are ignored."""
    lines = path_or_text.splitlines() if is_text else open(path_or_text, newline="").read().splitlines()
    lines = [line for line in lines if not line.startswith("#")]  # adp's provenance line
    reader = csv.reader(lines)
    try:
        header = next(reader)
    except StopIteration:
        raise Failure(f"{what}: empty trajectory")
    header = [h.strip() for h in header]
    width = 1 + n + 2 * m
    if len(header) < width or header[0] != "k" or header[1:1 + n] != [f"x{i + 1}" for i in range(n)]:
        raise Failure(f"{what}: header {','.join(header)} is not k,x1..x{n}, {m} v and {m} u columns")
    rows = []
    for lineno, fields in enumerate(reader, start=2):
        if not fields:
            continue
        if len(fields) != len(header):
            raise Failure(f"{what}: line {lineno} has {len(fields)} fields, the header {len(header)}")
        try:
            values = [float(f) for f in fields[:width]]
        except ValueError:
            raise Failure(f"{what}: line {lineno} is not numeric: {','.join(fields)}")
        rows.append((int(values[0]), values[1:1 + n], values[1 + n:1 + n + m], values[1 + n + m:]))
    return header[:width], rows


def qemu_arg(text):
    # -semihosting-config is a QEMU option list: a comma inside a value is ",,".
    if any(c.isspace() for c in text):
        raise Failure(f"argument '{text}' contains white space, which semihosting argv cannot carry")
    return text.replace(",", ",,")


def number(x):
    return repr(float(x))


def compare_estimates(summary, pil_err, tolerance, drifted):
    """The adaptive run's final estimates: adp sil's (sil.json) against the
    ones pil_loop_adaptive prints; on a drifted actuator they must have moved."""
    if not summary.get("adaptive"):
        raise Failure("adp sil did not run the adaptive controller (sil.json: adaptive false)")
    sil = summary["adaptation"]["final_estimates"][0]
    found = re.search(r"final estimates gain_l=(\S+) gain_r=(\S+) b_l=(\S+) b_r=(\S+) "
                      r"\(table b_l=(\S+) b_r=(\S+)\)", pil_err)
    if not found:
        raise Failure("pil_loop printed no final estimates (is the image pil_loop_adaptive?)")
    keys = ("gain_l", "gain_r", "b_l", "b_r")
    pil = dict(zip(keys + ("table_b_l", "table_b_r"), (float(v) for v in found.groups())))
    worst = max(abs(sil[k] - pil[k]) for k in keys)
    print("  final estimates (gain_l, gain_r, b_l, b_r): sil " + ", ".join(f"{sil[k]:.6g}" for k in keys) +
          "; pil " + ", ".join(f"{pil[k]:.6g}" for k in keys) + f"; max difference {worst:.3e}")
    if worst > tolerance:
        raise Failure(f"final estimates differ by {worst:.3e} > {tolerance:g}")
    moved = max(abs(pil["gain_l"] - 1.0), abs(pil["gain_r"] - 1.0), abs(pil["b_l"] - pil["table_b_l"]),
                abs(pil["b_r"] - pil["table_b_r"]))
    print(f"  the estimates moved by up to {moved:.3e} from the blob's dead-zone")
    if drifted and moved < 1e-3:
        raise Failure("the estimates did not move on the drifted actuator: nothing adapted")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--source-dir", required=True)
    ap.add_argument("--host-build-dir", required=True)
    ap.add_argument("--scratch", required=True)
    ap.add_argument("--qemu", required=True)
    ap.add_argument("--machine", required=True)
    ap.add_argument("--image", required=True)
    ap.add_argument("--config", default="configs/example1.toml", help="relative to the source dir")
    ap.add_argument("--x0", default="1,-1")
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--tolerance", type=float, default=1e-4)
    ap.add_argument("--timeout", type=int, default=300, help="seconds per command")
    ap.add_argument("--adapt", action="store_true", help="[adapt] enabled = true (the image is pil_loop_adaptive)")
    ap.add_argument("--drift", default="", help="dead_zone keys of the true actuator, e.g. b_l=-0.13,b_r=0.13")
    a = ap.parse_args()

    adp = os.path.join(a.host_build_dir, "tools", "adp")
    if not (os.path.isfile(adp) and os.access(adp, os.X_OK)):
        raise Failure(f"host CLI not found at {adp}; build it first with "
                      "`cmake --preset host && cmake --build --preset host`")
    if not a.qemu or not shutil.which(a.qemu):
        raise Failure("qemu-system-arm not found (apt-get install qemu-system-arm)")
    config = os.path.join(a.source_dir, a.config)
    name = os.path.splitext(os.path.basename(config))[0]
    n, m = 2, 1  # the shape pil_loop is built for (adp::PaperShape)

    scratch = os.path.abspath(a.scratch)
    shutil.rmtree(scratch, ignore_errors=True)
    os.makedirs(scratch)
    out_dir = os.path.join(scratch, name)
    params = os.path.join(out_dir, "params.bin")
    sil_csv = os.path.join(scratch, "sil.csv")
    sil_json = os.path.join(scratch, "sil.json")

    with open(config) as f:
        text = f.read()
    if a.adapt:
        text += "\n[adapt]\nenabled = true\n"
        config = os.path.join(scratch, name + ".toml")
        with open(config, "w") as f:
            f.write(text)
    run([adp, "run", "--config", config, "--out", out_dir], scratch, a.timeout, "adp run")
    if not os.path.isfile(params):
        raise Failure(f"adp run left no {params}")
    sil_config, force = config, []
    if a.drift:
        keys = [kv.split("=") for kv in a.drift.split(",")]
        if any(len(kv) != 2 or kv[0] not in DEAD_ZONE_KEYS for kv in keys):
            raise Failure(f"--drift '{a.drift}' is not key=value pairs of {', '.join(DEAD_ZONE_KEYS)}")
        extra = "".join(f", {k} = {number(v)}" for k, v in keys)
        drifted, count = re.subn(r'(dead_zone = \[\{ preset = "[a-z-]+")', lambda mt: mt.group(1) + extra, text)
        if count != 1:
            raise Failure(f"{config}: no single `dead_zone = [{{ preset = ... }}]` line to drift")
        os.makedirs(os.path.join(scratch, "drift"))
        sil_config = os.path.join(scratch, "drift", name + ".toml")
        with open(sil_config, "w") as f:
            f.write(drifted)
        force = ["--force"]  # the blob was exported from the nominal actuator's settings
    run([adp, "sil", "--config", sil_config, "--params", params, "--x0", a.x0, "--steps", str(a.steps),
         "--csv", sil_csv, "--json", sil_json] + force, scratch, a.timeout, "adp sil")

    with open(sil_json) as f:
        summary = json.load(f)
    for key in ("plant", "dead_zone"):
        if key not in summary:
            raise Failure(f"{sil_json} has no '{key}'")
    plant = summary["plant"]
    zones = summary["dead_zone"]
    if not isinstance(zones, list) or len(zones) != m:
        raise Failure(f"{sil_json}: dead_zone must list {m} channel(s), got {zones!r}")
    missing = [k for k in DEAD_ZONE_KEYS if k not in zones[0]]
    if missing:
        raise Failure(f"{sil_json}: dead_zone[0] lacks {', '.join(missing)}")
    dead_zone = ",".join(number(zones[0][k]) for k in DEAD_ZONE_KEYS)
    x0 = ",".join(number(v) for v in a.x0.split(","))

    # QEMU runs in the scratch folder: the blob path is relative to it.
    image_name = os.path.splitext(os.path.basename(a.image))[0]
    pil_args = [image_name, os.path.relpath(params, scratch), plant, dead_zone, x0, str(a.steps)]
    semihosting = "enable=on,target=native," + ",".join("arg=" + qemu_arg(s) for s in pil_args)
    qemu = [a.qemu, "-M", a.machine, "-nographic", "-monitor", "none", "-icount", "shift=0,sleep=off",
            "-semihosting-config", semihosting, "-kernel", os.path.abspath(a.image)]
    pil_text, pil_err = run(qemu, scratch, a.timeout, "pil_loop under QEMU", keep_stderr=True)
    with open(os.path.join(scratch, "pil.csv"), "w") as f:
        f.write(pil_text)

    sil_header, sil = read_trajectory(sil_csv, n, m, "sil.csv")
    _, pil = read_trajectory(pil_text, n, m, "pil_loop output", is_text=True)
    if len(sil) != a.steps:
        raise Failure(f"sil.csv has {len(sil)} rows, want {a.steps} (k = 0 .. {a.steps - 1})")
    if len(pil) != len(sil):
        raise Failure(f"pil_loop printed {len(pil)} rows, sil.csv has {len(sil)}")

    labels = sil_header[1:]
    worst = [0.0] * len(labels)
    worst_k = [0] * len(labels)
    first_bad = None
    for (ks, xs, vs, us), (kp, xp, vp, up) in zip(sil, pil):
        if ks != kp:
            raise Failure(f"row order differs: sil k={ks}, pil k={kp}")
        for c, (s, p) in enumerate(zip(xs + vs + us, xp + vp + up)):
            d = abs(s - p) if math.isfinite(s) and math.isfinite(p) else (0.0 if s == p else math.inf)
            if d > worst[c]:
                worst[c], worst_k[c] = d, ks
            if d > a.tolerance and first_bad is None:
                first_bad = (ks, labels[c], s, p)

    print(f"compared {len(sil)} rows of {','.join(sil_header)} (plant {plant}, dead-zone {dead_zone})")
    for label, d, k in zip(labels, worst, worst_k):
        print(f"  max |sil - pil| {label:>3}: {d:.3e} (k = {k})")
    print(f"  max over all: {max(worst):.3e}, tolerance {a.tolerance:g}")
    if first_bad is not None:
        k, label, s, p = first_bad
        raise Failure(f"trajectories differ first at k = {k}, {label}: sil {s!r}, pil {p!r}")
    if a.adapt:
        compare_estimates(summary, pil_err, a.tolerance, bool(a.drift))
    print("PIL and SIL agree")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except Failure as e:
        print(f"pil_vs_sil: FAILED: {e}", file=sys.stderr)
        sys.exit(1)
