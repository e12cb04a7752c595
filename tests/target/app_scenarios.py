#!/usr/bin/python3
"""The real-time application under QEMU (tests/target/app_image.cpp): one
scenario per call, each a CTest test. UART0 goes to a file (or a Unix
socket for `socket`), the host tools decode it (adp monitor) and compare
with the simulator (adp sil). Each scenario writes its figures to
<reports>/app/<scenario>.json; `report` gathers them into <reports>/app.json.

  blobs       (fixture) example1 (A), example1-g095 (B, same shape, other
              gamma) and example1-wide (W, another shape) through
              collect, identify, train and export; kept while the configs
              and the CLI are the same
  pil         A in closed loop for 200 ticks: telemetry x, v against adp sil
              to 1e-4; every record arrives; no deadline miss
  budget      the stress mode (10 kHz) for 10^5 ticks at the budget's
              telemetry rate (the smallest decimation the link carries):
              frames dropped, deadline misses, the headroom
  update      A running, B sent over the link at tick 100 (one frame per
              main-loop pass): switched, no tick missed, records contiguous;
              before the switch the trajectory is SIL(A)'s, after it SIL(B)'s
              from the switch's state (no tick ran a mix)
  link        3000 bytes of garbage at tick 50, W (another shape) at 200:
              refused, link errors counted, the whole run is SIL(A)'s
  watchdog_main, watchdog_isr, watchdog_nvic
              the main loop hangs, the tick's sensor read hangs, the tick's
              interrupt is disabled in the NVIC: the watchdog resets the
              part, which boots from its flash with A
  power_cut   a sample of cut points of update B (the guest cuts at its Nth
              flash operation and resets): A or B boots, never a mix or none;
              the counts go into the host's power_loss.json
  bitflip     B committed, one bit of its slot flipped, reset: A boots, the
              fallback reported
  socket      no parameters at boot; 2000 bytes of garbage through the UART,
              then adp update sends A (provisioning) and B over a Unix
              socket, adp monitor reads 50 records, adp update W is refused
              with a one-line error
  report      app.json from the scenarios' files

Standard library only. Exit 0 on success, 1 with the reason otherwise."""

import argparse
import csv
import hashlib
import json
import math
import os
import shutil
import socket
import struct
import subprocess
import sys
import time

DEAD_ZONE_KEYS = ("b_l", "b_r", "s_l", "a_l", "c_l", "s_r", "a_r", "c_r")
INSTRUCTIONS_PER_COUNT = 40  # -icount shift=0: 1 ns an instruction, the 25 MHz clock counts every 40 ns
PART_HZ = 25e6
BLOBS = {"A": "example1", "B": "example1-g095", "W": "example1-wide"}
TOLERANCE = 1e-4


class Failure(Exception):
    pass


def run(cmd, cwd, timeout=600, check=True, what=None):
    print("$ " + " ".join(cmd), flush=True)
    try:
        p = subprocess.run(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=timeout)
    except subprocess.TimeoutExpired:
        raise Failure(f"{what or cmd[0]} did not finish within {timeout} s")
    out, err = p.stdout.decode(errors="replace"), p.stderr.decode(errors="replace")
    if out:
        sys.stdout.write(out if out.endswith("\n") else out + "\n")
    if err:
        sys.stdout.write(err if err.endswith("\n") else err + "\n")
    if check and p.returncode != 0:
        raise Failure(f"{what or cmd[0]} exited with code {p.returncode}")
    return p.returncode, out, err


def key_values(line):
    return {k: v for k, v in (w.split("=", 1) for w in line.split()[1:] if "=" in w)}


def numbers(d):
    out = {}
    for k, v in d.items():
        try:
            out[k] = int(v)
        except ValueError:
            try:
                out[k] = float(v)
            except ValueError:
                out[k] = v
    return out


def qemu_arg(text):
    if any(c.isspace() for c in text):
        raise Failure(f"argument '{text}' contains white space, which semihosting argv cannot carry")
    return text.replace(",", ",,")


class Env:
    def __init__(self, a):
        self.a = a
        self.adp = os.path.join(a.host_build_dir, "tools", "adp")
        self.scratch = os.path.abspath(os.path.join(a.scratch, a.scenario))
        self.blobs = os.path.abspath(a.blobs)
        self.reports = os.path.abspath(a.reports)

    def config(self, name):
        return os.path.join(self.a.source_dir, "configs", name + ".toml")

    def blob(self, key):
        return os.path.join(self.blobs, key + ".bin")

    def fresh(self):
        shutil.rmtree(self.scratch, ignore_errors=True)
        os.makedirs(self.scratch)

    def world_args(self):
        with open(os.path.join(self.blobs, "sil.json")) as f:
            sil = json.load(f)
        dz = ",".join(repr(float(sil["dead_zone"][0][k])) for k in DEAD_ZONE_KEYS)
        return ["plant=" + sil["plant"], "dz=" + dz, "x0=1.0,-1.0"]

    def qemu(self, args, serial, timeout=300, check=True):
        """Runs the image with `args` (blob paths relative to the scratch
        folder); returns the parsed report lines."""
        for key in ("A", "B", "W"):
            dst = os.path.join(self.scratch, key + ".bin")
            if not os.path.exists(dst):
                shutil.copyfile(self.blob(key), dst)
        semihosting = "enable=on,target=native," + ",".join(
            "arg=" + qemu_arg(s) for s in ["app_image"] + args)
        cmd = [self.a.qemu, "-M", self.a.machine, "-nographic", "-monitor", "none", "-icount", "shift=0,sleep=off",
               "-serial", serial, "-semihosting-config", semihosting, "-kernel", os.path.abspath(self.a.image)]
        t0 = time.monotonic()
        code, out, err = run(cmd, self.scratch, timeout=timeout, check=False, what="app_image under QEMU")
        self.seconds = time.monotonic() - t0
        if check and code != 0:
            raise Failure(f"app_image exited with code {code}")
        return parse_reports(out + "\n" + err)

    def monitor(self, source, csv_name=None, count=None):
        cmd = [self.adp, "monitor", "--connect", source, "--json", os.path.join(self.scratch, "monitor.json")]
        if csv_name:
            cmd += ["--csv", os.path.join(self.scratch, csv_name)]
        if count:
            cmd += ["--count", str(count)]
        run(cmd, self.scratch, what="adp monitor")
        with open(os.path.join(self.scratch, "monitor.json")) as f:
            return json.load(f)

    def sil(self, config, blob, x0, steps, name):
        path = os.path.join(self.scratch, name)
        run([self.adp, "sil", "--config", self.config(config), "--params", blob, "--x0", x0, "--steps",
             str(steps), "--csv", path], self.scratch, what="adp sil")
        with open(path, newline="") as f:
            return list(csv.DictReader(line for line in f if not line.startswith("#")))  # adp's provenance line

    def write(self, name, data):
        os.makedirs(os.path.join(self.reports, "app"), exist_ok=True)
        path = os.path.join(self.reports, "app", name + ".json")
        with open(path, "w") as f:
            json.dump(data, f, indent=2, sort_keys=True)
            f.write("\n")
        print(f"app_scenarios: wrote {path}")


def parse_reports(out):
    reports = {}
    for line in out.splitlines():
        words = line.split()
        if not words:
            continue
        if words[0] in ("app_summary", "app_provisioned", "app_flipped", "app_provision_failed", "app_switch"):
            reports[words[0]] = numbers(key_values(line))
        elif words[0].startswith("app_boot"):
            reports["app_boot"] = numbers(key_values("app_boot " + line[len("app_boot"):]))
    return reports


def last_episode(csv_path):
    with open(csv_path, newline="") as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))  # adp's provenance line
    if not rows:
        raise Failure(f"{csv_path}: no telemetry records")
    last = rows[-1]["episode"]
    return [r for r in rows if r["episode"] == last]


def compare(records, sil_rows, first_tick, what, band=None):
    """Largest |telemetry - sil| over x and v, records ticks first_tick.. against
    SIL rows 0..; fails over TOLERANCE. With band = (b_l, b_r), a tick whose
    two commands are not on the same side of the dead band (below it, in it,
    above it: the desired output within rounding of 0, where the inverse
    jumps) is counted apart and its command not compared, as the project's
    CommandAgreement does; the state is compared on every tick."""
    worst = 0.0
    compared = across = 0
    for r in records:
        k = int(r["tick"]) - first_tick
        if k < 0 or k >= len(sil_rows):
            continue
        s = sil_rows[k]
        va, vb = float(r["v1"]), float(s["v"])
        side = lambda v: 0 if band is None or band[0] < v < band[1] else (1 if v >= band[1] else -1)
        opposite = band is not None and side(va) != side(vb)
        across += opposite
        for tele, simu in (("x1", "x1"), ("x2", "x2"), ("v1", "v")):
            if tele == "v1" and opposite:
                continue
            a, b = float(r[tele]), float(s[simu])
            d = abs(a - b) if math.isfinite(a) and math.isfinite(b) else math.inf
            if d > worst:
                worst = d
            if d > TOLERANCE:
                raise Failure(f"{what}: tick {r['tick']} {tele}: target {a!r}, sil {b!r} (difference {d:.3g})")
        compared += 1
    if compared == 0:
        raise Failure(f"{what}: no records compared")
    print(f"{what}: {compared} ticks, max |target - sil| over x and v {worst:.3e} (tolerance {TOLERANCE:g})"
          + (f", {across} ticks with the commands across the dead band" if band is not None else ""))
    out = {"ticks_compared": compared, "max_difference": worst}
    if band is not None:
        out["ticks_across_band"] = across
    return out


def expect(cond, message):
    if not cond:
        raise Failure(message)


def headroom(firmware_instructions_per_tick, rate_hz):
    load = firmware_instructions_per_tick * rate_hz / PART_HZ
    return {"instructions_per_tick": round(firmware_instructions_per_tick, 1), "rate_hz": rate_hz,
            "load_lower_bound": round(load, 5), "headroom_upper_bound": round(1.0 - load, 5)}


def isr_instructions(env):
    try:
        with open(os.path.join(env.reports, "timing.json")) as f:
            return json.load(f)["isr_instructions"]["max"], "timing.json isr_instructions (exact)"
    except (OSError, KeyError, ValueError):
        return None, None


def firmware_per_tick(env, summary):
    """Instructions of the firmware per tick: the tick's interrupt (exact,
    from timing.json when the timing test ran, else its clock counts) and
    the main loop's awake time with the UART interrupts in it (clock
    counts, 40 instructions each, averaged over the run)."""
    isr, source = isr_instructions(env)
    if isr is None:
        isr, source = summary["max_isr_counts"] * INSTRUCTIONS_PER_COUNT, "max_isr_counts x 40"
    main = summary["busy_counts"] * INSTRUCTIONS_PER_COUNT / max(summary["ticks"], 1)
    return isr + main, {"isr_instructions": isr, "isr_source": source,
                        "main_loop_instructions_per_tick": round(main, 1)}


# ---------------------------------------------------------------- scenarios

def blobs_key(env):
    """What the blobs are made from: the configs and the CLI, by content."""
    h = hashlib.sha256()
    for name in sorted(BLOBS.values()):
        with open(env.config(name), "rb") as f:
            h.update(f.read())
    with open(env.adp, "rb") as f:
        h.update(f.read())
    return h.hexdigest()


def scenario_blobs(env):
    # Made once per configs and CLI (the presets share them: they live in
    # the host build), in a folder renamed into place whole.
    made_from = blobs_key(env)
    try:
        with open(os.path.join(env.blobs, "blobs.json")) as f:
            if json.load(f).get("key") == made_from and all(os.path.exists(env.blob(k)) for k in BLOBS):
                print(f"app_scenarios: blobs in {env.blobs} are current")
                return
    except (OSError, ValueError):
        pass
    final = env.blobs
    env.blobs = os.path.join(env.scratch, "blobs")
    os.makedirs(env.blobs, exist_ok=True)
    # The three pipelines side by side (argument vectors, no shell), each
    # collect, identify, train, export in its own folder.
    steps = lambda c: [
        [env.adp, "collect", "--config", c, "--out", "log.csv"],
        [env.adp, "identify", "--config", c, "--log", "log.csv", "--out", "identified.json"],
        [env.adp, "train", "--config", c, "--log", "log.csv", "--identified", "identified.json", "--out",
         "trained.json"],
        [env.adp, "export", "--config", c, "--identified", "identified.json", "--trained", "trained.json", "--out",
         "params.bin"]]
    jobs = {}
    for key, name in BLOBS.items():
        d = os.path.join(env.scratch, name)
        os.makedirs(d, exist_ok=True)
        jobs[key] = (d, steps(env.config(name)))
    running = {}
    while jobs or running:
        for key in list(jobs):
            if key not in running:
                d, todo = jobs[key]
                print("$ " + " ".join(todo[0]), flush=True)
                running[key] = subprocess.Popen(todo[0], cwd=d, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        time.sleep(0.05)
        for key, p in list(running.items()):
            if p.poll() is None:
                continue
            out = p.stdout.read().decode(errors="replace")
            sys.stdout.write(out)
            d, todo = jobs[key]
            if p.returncode != 0:
                raise Failure(f"{' '.join(todo[0][1:2])} for {BLOBS[key]} exited with code {p.returncode}")
            del running[key]
            todo.pop(0)
            if not todo:
                shutil.copyfile(os.path.join(d, "params.bin"), env.blob(key))
                del jobs[key]
    # The world's plant and dead-zone, as adp sil reports them.
    run([env.adp, "sil", "--config", env.config("example1"), "--params", env.blob("A"), "--steps", "1", "--json",
         os.path.join(env.blobs, "sil.json")], env.scratch)
    with open(os.path.join(env.blobs, "blobs.json"), "w") as f:
        json.dump({"configs": {k: v + ".toml" for k, v in BLOBS.items()}, "key": made_from}, f, indent=2)
    old = final + ".old"
    shutil.rmtree(old, ignore_errors=True)
    if os.path.exists(final):
        os.rename(final, old)
    os.makedirs(os.path.dirname(final), exist_ok=True)
    os.rename(env.blobs, final)
    shutil.rmtree(old, ignore_errors=True)
    env.blobs = final


def scenario_pil(env):
    ticks = 200
    r = env.qemu(["blob=A.bin", f"ticks={ticks}"] + env.world_args(), "file:uart.bin")
    s = r["app_summary"]
    m = env.monitor(os.path.join(env.scratch, "uart.bin"), "telemetry.csv")
    records = last_episode(os.path.join(env.scratch, "telemetry.csv"))
    expect(s["ticks"] == ticks and s["frames_sent"] == ticks, f"{s['frames_sent']} frames for {s['ticks']} ticks")
    expect(len(records) == ticks and m["sequence_gaps"] == 0, f"{len(records)} records decoded of {ticks}")
    expect(s["deadline_misses"] == 0, f"{s['deadline_misses']} deadline misses")
    sil = env.sil("example1", env.blob("A"), "1,-1", ticks, "sil.csv")
    agreement = compare(records, sil, 0, "pil")
    per_tick, parts = firmware_per_tick(env, s)
    rate = 25e6 / s["period_counts"]
    env.write("pil", {"ticks": s["ticks"], "frames_sent": s["frames_sent"], "frames_dropped": s["frames_dropped"],
                      "deadline_misses": s["deadline_misses"], "max_isr_counts": s["max_isr_counts"],
                      "agreement": agreement, "headroom_at_control_rate": {**headroom(per_tick, rate), **parts},
                      "seconds": round(env.seconds, 2)})


def scenario_budget(env):
    ticks = 100000
    r = env.qemu(["blob=A.bin", f"ticks={ticks}", "stress=10000"] + env.world_args(), "file:uart.bin")
    s = r["app_summary"]
    m = env.monitor(os.path.join(env.scratch, "uart.bin"))
    rate = 25e6 / s["period_counts"]
    frame_bytes = 3 + m["hello"]["record_bytes"] + 2
    wire = frame_bytes + frame_bytes // 254 + 2
    bytes_per_s = rate / s["decimation"] * wire
    expect(s["ticks"] == ticks, f"ran {s['ticks']} ticks")
    expect(s["frames_dropped"] == 0, f"{s['frames_dropped']} frames dropped over {ticks} ticks")
    expect(s["deadline_misses"] == 0, f"{s['deadline_misses']} deadline misses")
    expect(m["telemetry_records"] >= s["frames_sent"] and m["sequence_gaps"] == 0,
           f"{m['telemetry_records']} records decoded, {s['frames_sent']} sent, {m['sequence_gaps']} lost")
    per_tick, parts = firmware_per_tick(env, s)
    env.write("budget", {"ticks": s["ticks"], "rate_hz": rate, "decimation": s["decimation"],
                         "telemetry_bytes_per_second": round(bytes_per_s, 1),
                         "line_bytes_per_second": 115200 / 10,
                         "frames_sent": s["frames_sent"], "frames_dropped": s["frames_dropped"],
                         "frames_received": m["telemetry_records"], "deadline_misses": s["deadline_misses"],
                         "late_ticks": s["late_ticks"], "overruns": s["overruns"],
                         "max_isr_counts": s["max_isr_counts"], "max_period_error_counts": s["max_period_error_counts"],
                         "headroom_stress": {**headroom(per_tick, rate), **parts},
                         "seconds": round(env.seconds, 2)})


def switch_tick(records):
    """The first record after the switch: its running cost restarted (it is
    that tick's utility alone)."""
    for r in records[1:]:
        if float(r["running_cost"]) == float(r["utility"]) and int(r["tick"]) > 0:
            return int(r["tick"])
    raise Failure("no switch found in the records (no restart of the running cost)")


def scenario_update(env):
    ticks = 400
    r = env.qemu(["blob=A.bin", f"ticks={ticks}", "update=B.bin@100"] + env.world_args(), "file:uart.bin")
    s = r["app_summary"]
    m = env.monitor(os.path.join(env.scratch, "uart.bin"), "telemetry.csv")
    records = last_episode(os.path.join(env.scratch, "telemetry.csv"))
    expect(s["updates"] == 1 and s["active_sequence"] == 2, f"updates {s['updates']}, sequence {s['active_sequence']}")
    expect(s["ticks_missed_during_update"] == 0 and s["deadline_misses"] == 0,
           f"{s['ticks_missed_during_update']} ticks missed during the update, {s['deadline_misses']} deadline misses")
    expect(len(records) == ticks and m["tick_steps_uneven"] == 0 and m["sequence_gaps"] == 0,
           f"{len(records)} records, {m['tick_steps_uneven']} tick gaps, {m['sequence_gaps']} frames lost")
    expect(all(int(x["fault"]) == 0 for x in records), "a fault was latched during the run")
    k = switch_tick(records)
    before = compare([x for x in records if int(x["tick"]) < k], env.sil("example1", env.blob("A"), "1,-1", k, "a.csv"),
                     0, f"update: ticks 0..{k - 1} against SIL(A)")
    # SIL(B) from the world's state at the switch's tick, exactly (the
    # image prints its bits).
    sw = r.get("app_switch")
    expect(sw is not None and sw["tick"] == k, f"the image's switch tick ({sw}) and the records' ({k}) differ")
    x0 = ",".join(repr(struct.unpack(">d", bytes.fromhex(sw[f"x{i}_bits"].replace("0x", "")))[0]) for i in (1, 2))
    # Strictly, command too, over the 80 ticks after the switch, where a
    # tick that ran a mix of the two sets would stand out (later, near rest
    # in the dead band, the host's and the target's float rounding put
    # some commands on opposite sides of the band: the loop dithers there).
    window = min(80, ticks - k)
    after = compare([x for x in records if k <= int(x["tick"]) < k + window],
                    env.sil("example1-g095", env.blob("B"), x0, window, "b.csv"), k,
                    f"update: ticks {k}..{k + window - 1} against SIL(B) from the switch's state")
    env.write("update", {"ticks": s["ticks"], "updates": s["updates"], "switch_tick": k,
                         "flash_operations": s["update_ops"],
                         "ticks_missed_during_update": s["ticks_missed_during_update"],
                         "deadline_misses": s["deadline_misses"], "max_isr_counts": s["max_isr_counts"],
                         "before_switch": before, "after_switch": after, "seconds": round(env.seconds, 2)})


def scenario_link(env):
    ticks = 400
    r = env.qemu(["blob=A.bin", f"ticks={ticks}", "garbage=3000@50", "update=W.bin@200"] + env.world_args(),
                 "file:uart.bin")
    s = r["app_summary"]
    env.monitor(os.path.join(env.scratch, "uart.bin"), "telemetry.csv")
    records = last_episode(os.path.join(env.scratch, "telemetry.csv"))
    expect(s["link_errors"] > 0, "the garbage made no link error")
    expect(s["updates"] == 0 and s["updates_refused"] == 1 and s["active_sequence"] == 1,
           f"updates {s['updates']}, refused {s['updates_refused']}, sequence {s['active_sequence']}")
    expect(s["deadline_misses"] == 0, f"{s['deadline_misses']} deadline misses")
    agreement = compare(records, env.sil("example1", env.blob("A"), "1,-1", ticks, "sil.csv"), 0,
                        "link: the whole run against SIL(A)")
    env.write("link", {"ticks": s["ticks"], "garbage_bytes": 3000, "link_errors": s["link_errors"],
                       "updates_refused": s["updates_refused"], "deadline_misses": s["deadline_misses"],
                       "agreement": agreement, "seconds": round(env.seconds, 2)})


def scenario_watchdog(env, how):
    r = env.qemu(["blob=A.bin", "ticks=400", f"hang={how}@50"] + env.world_args(), "file:uart.bin")
    b = r.get("app_boot")
    expect(b is not None, "no boot after the hang: the watchdog did not reset the part")
    expect(b["reset_cause"] == 1 and b["watchdog_resets"] == 1 and b["nmi_count"] == 1,
           f"reset cause {b['reset_cause']}, watchdog resets {b['watchdog_resets']}, NMIs {b['nmi_count']}")
    expect(b["running"] == 1 and b["armed"] == 1, f"after the reset: running {b['running']}, armed {b['armed']}")
    env.write("watchdog_" + how, {"hang": how, "at_tick": 50, "watchdog_resets_expected": 1,
                                   "watchdog_resets_seen": b["watchdog_resets"], "nmi_count": b["nmi_count"],
                                   "boots": b["boots"], "armed_after": b["armed"], "seconds": round(env.seconds, 2)})


def merge_power_loss(env, target):
    path = os.path.join(env.a.host_build_dir, "reports", "power_loss.json")
    data = {}
    if os.path.exists(path):
        with open(path) as f:
            data = json.load(f)
    data.update(target)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path + ".tmp", "w") as f:
        json.dump(data, f, indent=2, sort_keys=True)
        f.write("\n")
    os.replace(path + ".tmp", path)
    print(f"app_scenarios: target counts into {path}")


def scenario_power_cut(env):
    base = ["blob=A.bin", "ticks=400", "update=B.bin@100"] + env.world_args()
    r = env.qemu(base, "file:uart.bin")
    ops = r["app_summary"]["update_ops"]
    expect(ops >= 8, f"the update took {ops} flash operations")
    partial, complete = 7, 4294967295
    # Erases, payload pages, header, commit word: a partial tear at each
    # kind, and the last two operations also completed.
    sample = [(0, partial), (1, partial), (3, partial), (4, partial), (4 + (ops - 6) // 2, partial),
              (ops - 3, partial), (ops - 2, partial), (ops - 2, complete), (ops - 1, partial), (ops - 1, complete)]
    counts = {"armed_old": 0, "armed_new": 0, "armed_mixed": 0, "disarmed": 0}
    points = []
    seconds = env.seconds
    for op, tear in sample:
        r = env.qemu(base + [f"cut={op}:{tear}"], "file:uart.bin")
        seconds += env.seconds
        b = r.get("app_boot")
        expect(b is not None and b["reset_cause"] == 3, f"cut {op}:{tear}: no boot after a power cut")
        running = {1: "armed_old", 2: "armed_new", 3: "armed_mixed", 0: "disarmed"}[b["running"]]
        counts[running] += 1
        want = "armed_new" if (op, tear) == (ops - 1, complete) else "armed_old"
        points.append({"operation": op, "tear": tear, "boots": running, "expected": want})
        expect(running == want, f"cut at operation {op} (tear {tear}): {running}, expected {want}")
    merge_power_loss(env, {"target_cut_points": len(sample), "target_armed_old": counts["armed_old"],
                           "target_armed_new": counts["armed_new"], "target_armed_mixed": counts["armed_mixed"],
                           "target_disarmed": counts["disarmed"], "target_machine": env.a.machine,
                           "target_update_operations": ops})
    env.write("power_cut", {"update_operations": ops, "cut_points": len(sample), **counts, "points": points,
                            "seconds": round(seconds, 2)})


def scenario_bitflip(env):
    r = env.qemu(["blob=A.bin", "ticks=400", "update=B.bin@100", "flip=700"] + env.world_args(), "file:uart.bin")
    b = r.get("app_boot")
    expect(b is not None, "no boot after the flip")
    expect(b["running"] == 1 and b["fell_back"] == 1 and b["slot1"] == 2,
           f"after the flip: running {b['running']}, fell back {b['fell_back']}, slot 1 state {b['slot1']}")
    env.write("bitflip", {"running": "old", "fell_back": True, "corrupt_slot": 1, "seconds": round(env.seconds, 2)})


def scenario_socket(env):
    sock = os.path.join(env.scratch, "link.sock")
    semihosting = "enable=on,target=native," + ",".join(
        "arg=" + qemu_arg(s) for s in ["app_image", "blob=A.bin", "no-provision", "until_updates=3",
                                       "ticks=1000000"] + env.world_args())
    for key in ("A", "B", "W"):
        shutil.copyfile(env.blob(key), os.path.join(env.scratch, key + ".bin"))
    # sleep=on: while the guest waits for the host, its virtual time follows
    # the host's wall time. With sleep=off it races ahead of a host that is
    # a little slow (a loaded machine), and the firmware's 80 s update
    # timeout becomes a fraction of a second of host time. This scenario
    # checks outcomes, which do not depend on the timing.
    cmd = [env.a.qemu, "-M", env.a.machine, "-nographic", "-monitor", "none", "-icount", "shift=0,sleep=on",
           "-serial", f"unix:{sock},server=on,wait=on", "-semihosting-config", semihosting,
           "-kernel", os.path.abspath(env.a.image)]
    print("$ " + " ".join(cmd), flush=True)
    t0 = time.monotonic()
    q = subprocess.Popen(cmd, cwd=env.scratch, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    try:
        for _ in range(200):
            if os.path.exists(sock):
                break
            time.sleep(0.05)
        expect(os.path.exists(sock), "QEMU made no socket")
        # A burst of garbage through the UART itself (QEMU starts the guest
        # at this first connection), then the real updates.
        garbage = bytes((i * 1103515245 + 12345) >> 16 & 0xFF for i in range(2000))
        with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as c:
            c.connect(sock)
            c.sendall(garbage)
            time.sleep(0.2)
        run([env.adp, "update", "--connect", sock, "A.bin"], env.scratch, timeout=120, what="adp update A")
        run([env.adp, "update", "--connect", sock, "B.bin"], env.scratch, timeout=120, what="adp update B")
        m = env.monitor(sock, count=50)
        expect(m["telemetry_records"] > 0 and m["status"] is not None and m["status"]["armed"]
               and m["status"]["active_sequence"] == 2, f"monitor over the socket: {m['status']}")
        code, _, err = run([env.adp, "update", "--connect", sock, "W.bin"], env.scratch, timeout=120, check=False)
        expect(code != 0 and "network shapes do not match" in err and err.count("\n") == 1,
               f"adp update W: exit {code}, stderr {err!r}")
        out, _ = q.communicate(timeout=120)
    finally:
        if q.poll() is None:
            q.kill()
            q.wait()
    seconds = time.monotonic() - t0
    out = out.decode(errors="replace")
    sys.stdout.write(out)
    s = parse_reports(out).get("app_summary")
    expect(q.returncode == 0 and s is not None, f"app_image exited {q.returncode} without a summary")
    expect(s["link_errors"] > 0, "the garbage through the UART made no link error")
    # With sleep=on QEMU sleeps in host time while the guest waits, and
    # wakes late: the timer's interrupts come up to milliseconds off their
    # period (docs/qemu.md), and the deadline checks rightly say so. Their
    # counts here are reported, not held to 0 (the deterministic scenarios
    # hold them).
    expect(s["updates"] == 2 and s["updates_refused"] == 1,
           f"updates {s['updates']}, refused {s['updates_refused']}")
    env.write("socket", {"updates": s["updates"], "updates_refused": s["updates_refused"],
                         "sleep_on_ticks_missed_during_update": s["ticks_missed_during_update"],
                         "sleep_on_deadline_misses": s["deadline_misses"], "ticks": s["ticks"],
                         "garbage_bytes_through_uart": len(garbage), "link_errors": s["link_errors"],
                         "monitor_records": m["telemetry_records"], "seconds": round(seconds, 2)})


def scenario_report(env):
    wanted = env.a.expect.split(",")
    got = {}
    for name in wanted:
        path = os.path.join(env.reports, "app", name + ".json")
        expect(os.path.exists(path), f"{path} is missing: did scenario {name} run?")
        with open(path) as f:
            got[name] = json.load(f)
    budget = got.get("budget", got.get("pil"))
    updates = [got[n] for n in ("update", "socket") if n in got]
    timed = [got[n] for n in ("update",) if n in got]
    dogs = [got[n] for n in got if n.startswith("watchdog_")]
    report = {"target": env.a.target, "machine": env.a.machine,
              "ticks": budget["ticks"], "frames_sent": budget["frames_sent"],
              "frames_dropped": budget["frames_dropped"],
              "deadline_misses": sum(g.get("deadline_misses", 0) for g in got.values()),
              "updates": sum(u["updates"] for u in updates),
              "ticks_missed_during_update": sum(u["ticks_missed_during_update"] for u in timed),
              "watchdog_resets_expected": sum(d["watchdog_resets_expected"] for d in dogs),
              "watchdog_resets_seen": sum(d["watchdog_resets_seen"] for d in dogs),
              "ticks_source": "budget" if "budget" in got else "pil",
              "note": "deadline misses and ticks missed during updates from the scenarios under -icount "
                      "sleep=off (deterministic); the socket scenario runs with sleep=on (its clock follows the "
                      "host's) and reports its counts apart",
              "scenarios": got}
    path = os.path.join(env.reports, "app.json")
    with open(path, "w") as f:
        json.dump(report, f, indent=2, sort_keys=True)
        f.write("\n")
    print(json.dumps({k: v for k, v in report.items() if k != "scenarios"}))
    expect(report["frames_dropped"] == 0 and report["deadline_misses"] == 0 and
           report["ticks_missed_during_update"] == 0 and
           report["watchdog_resets_seen"] == report["watchdog_resets_expected"],
           "app.json: a target missed (see the figures above)")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    for opt in ("--source-dir", "--host-build-dir", "--scratch", "--blobs", "--reports", "--scenario"):
        ap.add_argument(opt, required=True)
    ap.add_argument("--qemu", default="")
    ap.add_argument("--machine", default="")
    ap.add_argument("--image", default="")
    ap.add_argument("--target", default="")
    ap.add_argument("--expect", default="", help="report: the scenarios app.json gathers, comma-separated")
    a = ap.parse_args()
    env = Env(a)
    if not (os.path.isfile(env.adp) and os.access(env.adp, os.X_OK)):
        raise Failure(f"host CLI not found at {env.adp}; build the host preset first")
    env.fresh()
    scenarios = {"blobs": scenario_blobs, "pil": scenario_pil, "budget": scenario_budget, "update": scenario_update,
                 "link": scenario_link, "power_cut": scenario_power_cut, "bitflip": scenario_bitflip,
                 "socket": scenario_socket, "report": scenario_report,
                 "watchdog_main": lambda e: scenario_watchdog(e, "main"),
                 "watchdog_isr": lambda e: scenario_watchdog(e, "isr"),
                 "watchdog_nvic": lambda e: scenario_watchdog(e, "nvic")}
    if a.scenario not in scenarios:
        raise Failure(f"unknown scenario '{a.scenario}' (one of {', '.join(sorted(scenarios))})")
    scenarios[a.scenario](env)
    print(f"app_scenarios: {a.scenario} passed")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except Failure as e:
        print(f"app_scenarios: FAILED: {e}", file=sys.stderr)
        sys.exit(1)
