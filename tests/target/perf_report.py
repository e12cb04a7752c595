#!/usr/bin/env python3
"""Timing and footprint reports of the target images, checked against budgets.

  perf_report.py capture --out FILE -- CMD...
      runs CMD (a QEMU command line), writes its standard output to FILE
  perf_report.py timing --target T --budgets B --out J --image ELF -- CMD...
      runs the timing image (tests/target/timing.cpp), writes J
      (reports/timing.json) and fails if a count exceeds T's budget
  perf_report.py footprint --target T --budgets B --out J --image ELF ...
      sizes of the minimal image from `size -A`, the worst-case stack of the
      tick from the compiler's call graph, writes J (reports/footprint.json)
      and fails over budget
  perf_report.py scale --target T --out J -- CMD...
      runs the scale-study image (tests/target/timing_scale.cpp), fits the
      counts against the network sizes (multiply-adds and activations;
      weights alone, over all cases and per n; weights, activations and
      states), writes J (reports/scale.json)
  perf_report.py symbols --nm NM ELF...
      fails if a linked image defines or references heap, exception, double
      arithmetic or libm symbols

Exit status: 0 within budget, 1 over budget or a failed check, 2 on a usage
or tool error (one line on stderr).
"""

import argparse
import json
import os
import re
import subprocess
import sys


class Failure(Exception):
    """A check that did not pass (exit 1)."""


def run(cmd, timeout=300, merge=False):
    """Runs cmd; with merge, the semihosting console (QEMU writes it to
    stderr) and stdout come back as one text."""
    proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT if merge else subprocess.PIPE,
                          text=True, timeout=timeout)
    return proc.returncode, proc.stdout, proc.stderr or ""


def write_json(path, data):
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with open(path, "w", encoding="utf-8") as f:
        json.dump(data, f, indent=2, sort_keys=True)
        f.write("\n")


def load_budgets(path, target):
    with open(path, encoding="utf-8") as f:
        budgets = json.load(f)
    if target not in budgets:
        raise RuntimeError(f"{path}: no budgets for target {target}")
    return budgets[target]


def key_values(line):
    return dict(kv.split("=", 1) for kv in line.split()[1:] if "=" in kv)


def cmd_capture(args):
    code, out, err = run(args.command, merge=True)
    if code != 0 or not out.strip():
        raise RuntimeError(f"capture: {' '.join(args.command[:1])} exited {code}: {err.strip() or out.strip()}")
    with open(args.out, "w", encoding="utf-8") as f:
        f.write(out)
    return 0


BUILD_TIMING_KEYS = ("fixed_network_instructions", "fixed_policy_tick_instructions", "fixed_full_tick_instructions",
                     "adaptive_full_tick_instructions", "adaptive_fixed_full_tick_instructions")
# The real-time application's tick interrupt (tests/target/app_timing.cpp).
APP_TIMING_KEYS = ("isr_instructions", "irq_to_command_instructions")


def app_timing(command):
    """isr and irq_to_command {min, max} from the application timing image."""
    code, out, err = run(command, merge=True)
    sys.stdout.write(out)
    if code != 0 or "DONE" not in out:
        raise Failure(f"application timing image exited {code}: {err.strip()}")
    lines = {}
    for line in out.splitlines():
        words = line.split()
        if words and words[0] in ("isr", "irq_to_command", "app_isr"):
            lines[words[0]] = key_values(line)
    return {"isr_instructions": {"min": int(lines["isr"]["min"]), "max": int(lines["isr"]["max"])},
            "irq_to_command_instructions": {"min": int(lines["irq_to_command"]["min"]),
                                            "max": int(lines["irq_to_command"]["max"])},
            "states": int(lines["app_isr"]["states"])}


def cmd_timing(args):
    budgets = load_budgets(args.budgets, args.target)
    code, out, err = run(args.command, merge=True)
    sys.stdout.write(out)
    if code != 0 or "DONE" not in out:
        raise Failure(f"timing image exited {code}: {err.strip()}")
    lines = {}
    classes = {}
    for line in out.splitlines():
        words = line.split()
        if not words:
            continue
        if words[0] == "full_tick_class":
            classes[words[1]] = {k: int(v) for k, v in key_values(" ".join(words[1:])).items()}
        elif words[0] == "calibration":
            lines.setdefault("calibration", {}).update(key_values(line))
        else:
            lines[words[0]] = key_values(line)

    def rng(name):
        return {"min": int(lines[name]["min"]), "max": int(lines[name]["max"])}

    cal = lines["calibration"]
    bound = int(lines["lower_bound"]["network"])
    network = rng("network")
    report = {
        "target": args.target,
        "image": os.path.relpath(args.image, os.path.dirname(os.path.dirname(os.path.abspath(args.out)))),
        "network_instructions": network,
        "policy_tick_instructions": rng("policy_tick"),
        "full_tick_instructions": rng("full_tick"),
        "full_tick_by_state_class": classes,
        "network_lower_bound": {
            "instructions": bound,
            "multiply_adds": int(lines["lower_bound"]["multiply_adds"]),
            "activations": int(lines["lower_bound"]["activations"]),
            "instructions_per_activation": int(lines["lower_bound"]["activation_instructions"]),
            "ratio": round(network["max"] / bound, 3),
        },
        "fast_tanh_instructions": int(lines["fast_tanh"]["instructions"]),
        "states": {"count": int(lines["states"]["count"]), "seed": int(lines["states"]["seed"]),
                   "classes": lines["states"]["classes"].split(",")},
        "calibration": {
            "method": "windows between two SysTick steps under QEMU -icount shift=0, each end read to the "
                      "instruction by spin loops of known length; the harness cancelled by an empty "
                      "function; one call per measurement (tests/target/timing.cpp)",
            "known_loop_instructions": int(cal["known_loop_instructions"]),
            "known_loop_systick_steps": int(cal["systick_steps"]),
            "instructions_per_systick_step": int(cal["instructions_per_step"]),
            "exact": cal["exact"] == "true",
            "empty_window_min": int(cal["empty_window_min"]),
            "empty_window_max": int(cal["empty_window_max"]),
            "resolution_instructions": 1,
        },
        "budgets": {k: budgets[k] for k in ("policy_tick_instructions", "full_tick_instructions",
                                            "network_over_lower_bound", "constant_time") + BUILD_TIMING_KEYS
                    if k in budgets},
    }
    if args.app_run:
        app = app_timing(args.app_run.split("|"))
        for key in APP_TIMING_KEYS:
            report[key] = app[key]
        report["isr_states"] = app["states"]
        report["isr_method"] = ("the control timer's handler raised by a write to NVIC_ISPR inside the window, less "
                                "the same window around a handler of one bx lr (whole ISR) or of a call to a "
                                "clock-reading stamp (to the command: the stamp follows the command store); "
                                "tests/target/app_timing.cpp")
    for key in APP_TIMING_KEYS:
        if key in budgets:
            report["budgets"][key] = budgets[key]
    # The fixed-point network backend (Armv6-M) and the adaptive controller, where the image measures them.
    for key in BUILD_TIMING_KEYS:
        line = key[:-len("_instructions")]
        if line in lines:
            report[key] = rng(line)
    write_json(args.out, report)
    print(f"timing: wrote {args.out}")
    over = []
    for key in BUILD_TIMING_KEYS:
        if key in budgets and key not in report:
            over.append(f"{key}: budgeted but not measured by the image")
    for key in APP_TIMING_KEYS:
        if key in budgets and key not in report:
            over.append(f"{key}: budgeted but not measured (no --app-run)")
    for key in ("policy_tick_instructions", "full_tick_instructions") + BUILD_TIMING_KEYS + APP_TIMING_KEYS:
        if key not in report:
            continue
        if key in budgets and report[key]["max"] > budgets[key]:
            over.append(f"{key} max {report[key]['max']} > {budgets[key]}")
    # The counts this target's budgets say are constant-time: min must equal max.
    for key in budgets.get("constant_time", []):
        if key not in report:
            over.append(f"{key}: budgeted as constant-time but not measured by the image")
        elif report[key]["min"] != report[key]["max"]:
            over.append(f"{key} is not constant-time: {report[key]['min']}-{report[key]['max']}")
    if "network_over_lower_bound" in budgets and report["network_lower_bound"]["ratio"] > budgets["network_over_lower_bound"]:
        over.append(f"network {network['max']} over lower bound {bound}: ratio "
                    f"{report['network_lower_bound']['ratio']} > {budgets['network_over_lower_bound']}")
    for o in over:
        print(f"OVER BUDGET: {o}")
    if over:
        raise Failure("timing over budget")
    print("timing: within budget")
    return 0


def size_sections(size_tool, image):
    code, out, err = run([size_tool, "-A", image])
    if code != 0:
        raise RuntimeError(f"{size_tool} -A {image}: {err.strip()}")
    sections = {}
    for line in out.splitlines():
        m = re.match(r"^(\.\S+)\s+(\d+)\s+(\d+)\s*$", line)
        if m:
            sections[m.group(1)] = (int(m.group(2)), int(m.group(3)))
    return sections


def symbol_sizes(nm, image):
    code, out, err = run([nm, "-S", "--size-sort", image])
    if code != 0:
        raise RuntimeError(f"{nm} -S {image}: {err.strip()}")
    sizes = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 4:
            sizes[parts[3]] = int(parts[1], 16)
    return sizes


# -fcallgraph-info=su: VCG files with one node per function (title, label
# with "N bytes (static|dynamic...)") and one edge per call.
NODE_RE = re.compile(r'node:\s*\{\s*title:\s*"([^"]+)"\s*label:\s*"([^"]*)"')
EDGE_RE = re.compile(r'edge:\s*\{\s*sourcename:\s*"([^"]+)"\s*targetname:\s*"([^"]+)"')


def read_call_graph(object_dir):
    frames, edges, dynamic = {}, {}, set()
    found = False
    for root, _, files in os.walk(object_dir):
        for name in files:
            if not name.endswith(".ci"):
                continue
            found = True
            with open(os.path.join(root, name), encoding="utf-8", errors="replace") as f:
                text = f.read()
            for title, label in NODE_RE.findall(text):
                m = re.search(r"(\d+) bytes \((\w+)", label.replace("\\n", "\n"))
                if m:
                    frames[title] = int(m.group(1))
                    if m.group(2) != "static":
                        dynamic.add(title)
                else:
                    frames.setdefault(title, None)  # external: frame from a .su file
            for src, dst in EDGE_RE.findall(text):
                edges.setdefault(src, set()).add(dst)
    if not found:
        raise RuntimeError(f"no .ci call-graph files under {object_dir} (-fcallgraph-info=su)")
    return frames, edges, dynamic


def qualified(name):
    """adp::x::f from 'static std::uint32_t adp::x::f()' or 'adp::x::f(int)'."""
    head = name.split("(", 1)[0].strip()
    return head.split()[-1] if head else head


def read_su(dirs):
    """Frame sizes of library functions from -fstack-usage .su files, by
    qualified name (file:line:col:function<TAB>bytes<TAB>kind)."""
    frames = {}
    for d in dirs:
        for root, _, files in os.walk(d):
            for name in files:
                if not name.endswith(".su"):
                    continue
                with open(os.path.join(root, name), encoding="utf-8", errors="replace") as f:
                    for line in f:
                        parts = line.rstrip("\n").split("\t")
                        if len(parts) >= 3 and parts[0].count(":") >= 3:
                            fn = qualified(parts[0].split(":", 3)[3])
                            frames[fn] = max(frames.get(fn, 0), int(parts[1]))
    return frames


def demangle(filt, names):
    if not names:
        return {}
    code, out, err = run([filt] + list(names))
    if code != 0:
        raise RuntimeError(f"{filt}: {err.strip()}")
    return dict(zip(names, out.splitlines()))


def register_list(operands):
    """The text between the braces of a push/vpush operand: "{r4, r5, lr}" -> "r4, r5, lr"."""
    return operands[operands.index("{") + 1:operands.index("}")]


def register_count(operands):
    """Registers named in a push/vpush list, ranges such as d8-d11 counted in full."""
    count = 0
    for r in register_list(operands).split(","):
        r = r.strip()
        if "-" in r:
            lo, hi = (int(x.strip()[1:]) for x in r.split("-"))
            count += hi - lo + 1
        elif r:
            count += 1
    return count


def library_frames(tool, image):
    """Stack depths of C library routines in the image, which have no .su
    file: each function's frame from its prologues (push, vpush, sub sp),
    plus the deepest of the functions it calls (bl to a symbol) or
    tail-calls (b to another function's start), as on Armv6-M where the
    soft-float routines call __clzsi2 and each other. A function with an
    indirect call, or in a cycle, is left out (None). tool: the toolchain's
    prefix (arm-none-eabi-), for its objdump and nm."""
    code, out, err = run([tool + "objdump", "-d", image])
    if code != 0:
        raise RuntimeError(f"{tool}objdump -d {image}: {err.strip()}")
    # objdump heads a line with every symbol at its address, absolute ones
    # too (__adp_stack_size = 0x4000 lands inside whatever code is there):
    # those start no function.
    code, syms, err = run([tool + "nm", image])
    if code != 0:
        raise RuntimeError(f"{tool}nm {image}: {err.strip()}")
    absolute = {f[2] for f in (l.split() for l in syms.splitlines()) if len(f) == 3 and f[1] in "Aa"}
    own, callees, indirect = {}, {}, set()
    current, size = None, 0
    for line in out.splitlines() + [""]:
        m = re.match(r"^[0-9a-f]+ <([^>]+)>:$", line)
        if m and m.group(1) in absolute:
            continue
        if m or not line.strip():
            if current is not None:
                own[current] = size
            current, size = (m.group(1), 0) if m else (None, 0)
            if current is not None:
                callees.setdefault(current, set())
            continue
        if current is None:
            continue
        ins = line.split("\t")
        if len(ins) < 3:
            continue
        op, operands = ins[2].strip(), ins[3].strip() if len(ins) > 3 else ""
        if op in ("push", "push.w", "stmdb") and "{" in operands:
            size += 4 * register_count(operands)
        elif op == "vpush" and "{" in operands:
            width = 8 if register_list(operands).strip().startswith("d") else 4
            size += width * register_count(operands)
        elif op.startswith("sub") and operands.startswith("sp, ") and "#" in operands:
            size += int(operands.split("#")[1].split()[0], 0)
        elif op in ("bl", "blx", "b", "b.n", "b.w"):
            target = re.search(r"<([^>+]+)>", operands)
            if target and target.group(1) != current:
                callees[current].add(target.group(1))
            elif op in ("bl", "blx") and not target:
                indirect.add(current)

    memo = {}

    def depth(fn, seen):
        if fn in memo:
            return memo[fn]
        if fn not in own or fn in indirect or fn in seen:
            return None
        deepest = 0
        for callee in callees[fn]:
            d = depth(callee, seen | {fn})
            if d is None:
                memo[fn] = None
                return None
            deepest = max(deepest, d)
        memo[fn] = own[fn] + deepest
        return memo[fn]

    return {fn: depth(fn, frozenset()) for fn in own}


def worst_stack(root, frames, edges, su, leaves, names, unresolved):
    """Largest sum of frames along a call path from root (the graph is acyclic)."""
    memo = {}

    def frame(fn):
        f = frames.get(fn)
        if f is not None:
            return f
        q = qualified(names.get(fn, fn))
        if q in su:
            return su[q]
        # A call the image links with --wrap=fn (the Armv6-M float fast
        # path, hal/cortex-m/src/armv6m_float.S) reaches __wrap_fn.
        for name in ("__wrap_" + fn, fn):
            if leaves.get(name) is not None:
                return leaves[name]
        unresolved.add(fn)
        return 0

    def visit(fn, stack):
        if fn in memo:
            return memo[fn]
        if fn in stack:
            raise Failure(f"recursion through {fn}: the stack has no static bound")
        best, best_path = 0, []
        for callee in sorted(edges.get(fn, ())):
            depth, path = visit(callee, stack | {fn})
            if depth > best:
                best, best_path = depth, path
        memo[fn] = (frame(fn) + best, [fn] + best_path)
        return memo[fn]

    return visit(root, frozenset())


def map_components(map_path, app_object):
    """Bytes per component from the linker map, by input object: flash
    (.text, .rodata, .vectors, .init_array, .data load) and RAM (.data,
    .bss). Components: controller (the application object, i.e. the
    controller's templates, and libadp_firmware.a), hal (libadp_hal_cortexm.a,
    startup, runtime entry), libc (toolchain libraries); the blob is the
    input section .rodata.adp_footprint_blob."""
    with open(map_path, encoding="utf-8", errors="replace") as f:
        text = f.read()
    start = text.find("Linker script and memory map")
    if start < 0:
        raise RuntimeError(f"{map_path}: not a GNU ld map file")
    lines = text[start:].splitlines()
    entry = re.compile(r"^ (\.[A-Za-z_][^\s]*)(?:\s+(0x[0-9a-f]+)\s+(0x[0-9a-f]+)\s+(\S.*))?$")
    cont = re.compile(r"^\s+(0x[0-9a-f]+)\s+(0x[0-9a-f]+)\s+(\S.*)$")
    flash = {"controller": 0, "hal": 0, "libc": 0, "blob": 0}
    ram = {"controller": 0, "hal": 0, "libc": 0}
    i = 0
    while i < len(lines):
        m = entry.match(lines[i])
        if not m:
            i += 1
            continue
        section, size, obj = m.group(1), m.group(3), m.group(4)
        if size is None and i + 1 < len(lines):
            c = cont.match(lines[i + 1])
            if c:
                size, obj = c.group(2), c.group(3)
                i += 1
        i += 1
        if size is None or obj is None:
            continue
        nbytes = int(size, 16)
        if nbytes == 0:
            continue
        if app_object in obj or "libadp_firmware.a" in obj:
            component = "controller"
        elif "libadp_hal_cortexm.a" in obj or "hal/cortex-m" in obj:
            component = "hal"
        else:
            component = "libc"
        kind = section.split(".")[1]
        if section.startswith(".rodata.adp_footprint_blob"):
            flash["blob"] += nbytes
        elif kind in ("text", "rodata", "vectors", "init_array", "ARM"):
            flash[component] += nbytes
        elif kind == "data":
            flash[component] += nbytes
            ram[component] += nbytes
        elif kind == "bss" or section.startswith("COMMON"):
            ram[component] += nbytes
    return flash, ram


def cmd_footprint(args):
    # --budget-prefix fixed_, adaptive_, adaptive_fixed_: those images' own budgets (fixed_core_flash_bytes, ...)
    budgets = {k[len(args.budget_prefix):]: v for k, v in load_budgets(args.budgets, args.target).items()
               if k.startswith(args.budget_prefix) and
               (args.budget_prefix or not k.startswith(("fixed_", "adaptive_")))}
    code, out, err = run(args.run_command.split("|"), timeout=60, merge=True)
    if code != 0:
        raise Failure(f"the footprint image exited {code} (blob refused or fault): {err.strip() or out.strip()}")
    code, out, err = run(args.sizes_command.split("|"), timeout=60, merge=True)
    m = re.search(r"params_bytes=(\d+) controller_bytes=(\d+) blob_bytes=(\d+)", out)
    if code != 0 or not m:
        raise RuntimeError(f"sizes: exited {code}: {err.strip() or out.strip()}")
    params_bytes, controller_bytes, blob_bytes = (int(g) for g in m.groups())

    sections = size_sections(args.size_tool, args.image)
    flash_sections = [s for s in (".text", ".rodata", ".ARM.exidx", ".ARM.extab", ".init_array", ".vectors",
                                  ".isr_vector") if s in sections]
    text = sum(sections[s][0] for s in sections if s in flash_sections)
    data = sections.get(".data", (0, 0))[0]
    bss = sections.get(".bss", (0, 0))[0]
    noinit = {s: sections[s][0] for s in sections if s in (".stack", ".heap", ".noinit")}
    flash = text + data
    ram = data + bss

    syms = symbol_sizes(args.nm, args.image)
    blob_symbol = syms.get("adp_footprint_blob")
    if blob_symbol != blob_bytes:
        raise Failure(f"the blob in flash is {blob_symbol} bytes, the layout says {blob_bytes}")

    map_path = os.path.splitext(args.image)[0] + ".map"
    comp_flash, comp_ram = map_components(map_path, os.path.basename(args.image).replace(".elf", "") + ".dir/")
    core_flash = comp_flash["controller"]
    core_ram = comp_ram["controller"] - params_bytes

    frames, edges, dynamic = read_call_graph(args.object_dir)
    roots = [t for t in frames if re.sub(r"\(.*$", "", t) == args.root or t == args.root]
    if not roots:
        raise RuntimeError(f"{args.root} not in the call graph under {args.object_dir}")
    unresolved = set()
    tool = args.nm[:-2] if args.nm.endswith("nm") else "arm-none-eabi-"
    names = demangle(tool + "c++filt", sorted(set(frames) | {c for cs in edges.values() for c in cs}))
    leaves = library_frames(tool, args.image)
    stack, path = worst_stack(roots[0], frames, edges, read_su(args.su_dir), leaves, names, unresolved)
    if unresolved:
        raise Failure(f"no frame size for {sorted(unresolved)}: the stack bound would be incomplete")
    dyn = sorted(set(path) & dynamic)
    if dyn:
        raise Failure(f"dynamic stack frames on the tick path: {dyn}")

    report = {
        "target": args.target,
        "image": os.path.relpath(args.image, os.path.dirname(os.path.dirname(os.path.abspath(args.out)))),
        "flash_bytes": flash,
        "ram_bytes": ram,
        "stack_bytes": stack,
        "sections": {s: sections[s][0] for s in sorted(sections) if sections[s][1] != 0 or s in noinit},
        "text_bytes": text,
        "data_bytes": data,
        "bss_bytes": bss,
        "blob_bytes": blob_bytes,
        "params_bytes": params_bytes,
        "controller_object_bytes": controller_bytes,
        "image_flash_bytes_without_blob": flash - blob_bytes,
        "image_ram_bytes_without_params": ram - params_bytes,
        "core_flash_bytes": core_flash,
        "core_ram_bytes": core_ram,
        "components_flash_bytes": comp_flash,
        "components_ram_bytes": comp_ram,
        "core_definition": "controller core: the controller's code and data (the application object, which "
                           "instantiates Controller, and libadp_firmware.a) from the linker map, without the "
                           "blob (flash) and without the parameters the controller holds (RAM); startup, HAL "
                           "and C library are listed apart",
        "stack_path": [names.get(p, p) for p in path],
        "stack_method": "worst path from the tick over the call graph of -fcallgraph-info=su (static frames; "
                        "library functions from their -fstack-usage .su files, C library routines from "
                        "their prologues in the image and those of the routines they call); the SysTick interrupt runs on the handler stack "
                        "and is not included",
        "budgets": {k: budgets[k] for k in ("core_flash_bytes", "core_ram_bytes", "tick_stack_bytes") if k in budgets},
    }
    write_json(args.out, report)
    print(json.dumps({k: report[k] for k in ("flash_bytes", "ram_bytes", "stack_bytes", "core_flash_bytes",
                                             "core_ram_bytes", "blob_bytes", "params_bytes",
                                             "components_flash_bytes", "components_ram_bytes")}))
    print("stack path: " + " -> ".join(names.get(p, p) for p in path))
    over = []
    for key, value in (("core_flash_bytes", report["core_flash_bytes"]), ("core_ram_bytes", report["core_ram_bytes"]),
                       ("tick_stack_bytes", stack)):
        if key in budgets and value > budgets[key]:
            over.append(f"{key} {value} > {budgets[key]}")
    for o in over:
        print(f"OVER BUDGET: {o}")
    if over:
        raise Failure("footprint over budget")
    print(f"footprint: wrote {args.out}; within budget")
    return 0


def symbol_addresses(nm, image):
    code, out, err = run([nm, image])
    if code != 0:
        raise RuntimeError(f"{nm} {image}: {err.strip()}")
    found = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 3:
            found[parts[2]] = int(parts[0], 16)
    return found


def load_segments(objdump, image):
    """(address, size in memory) of each PT_LOAD program header."""
    code, out, err = run([objdump, "-p", image])
    if code != 0:
        raise RuntimeError(f"{objdump} -p {image}: {err.strip()}")
    lines = out.splitlines()
    segments = []
    for i, line in enumerate(lines):
        words = line.split()
        if words[:1] == ["LOAD"] and i + 1 < len(lines):
            vaddr = int(words[words.index("vaddr") + 1], 16)
            nxt = lines[i + 1].split()
            memsz = int(nxt[nxt.index("memsz") + 1], 16)
            segments.append((vaddr, memsz))
    return segments


def cmd_app_footprint(args):
    """The real-time application image (app_footprint.cpp): flash and RAM
    from `size -A`, the worst stack of each interrupt handler and of the
    main loop from the call graph, and the handler stack they need nested
    (tick, UART, NMI at three priorities, each with an extended exception
    frame of 26 words: the FPU context)."""
    budgets = load_budgets(args.budgets, args.target)
    sections = size_sections(args.size_tool, args.image)
    flash_sections = [s for s in (".isr_vector", ".text", ".rodata", ".ARM.exidx", ".ARM.extab", ".init_array",
                                  ".preinit_array", ".fini_array") if s in sections]
    data = sections.get(".data", (0, 0))[0]
    bss = sections.get(".bss", (0, 0))[0]
    flash = sum(sections[s][0] for s in flash_sections) + data
    ram = data + bss
    stacks = sections.get(".stacks", (0, 0))[0]

    frames, edges, dynamic = read_call_graph(args.object_dir)
    tool = args.nm[:-2] if args.nm.endswith("nm") else "arm-none-eabi-"
    names = demangle(tool + "c++filt", sorted(set(frames) | {c for cs in edges.values() for c in cs}))
    leaves = library_frames(tool, args.image)
    su = read_su(args.su_dir)
    depth = {}
    paths = {}
    for root in ("adp_irq_handler_8", "adp_irq_handler_0", "adp_irq_handler_1", "NMI_Handler", "main"):
        found = [t for t in frames if re.sub(r"\(.*$", "", t) == root or t == root]
        if not found:
            raise RuntimeError(f"{root} not in the call graph under {args.object_dir}")
        unresolved = set()
        d, path = worst_stack(found[0], frames, edges, su, leaves, names, unresolved)
        if unresolved:
            raise Failure(f"no frame size for {sorted(unresolved)} under {root}")
        dyn = sorted(set(path) & dynamic)
        if dyn:
            raise Failure(f"dynamic stack frames under {root}: {dyn}")
        depth[root] = d
        paths[root] = [names.get(p, p) for p in path]
    # The RETAINED region (emulated flash, reset record) must lie outside
    # every loaded segment: QEMU copies those again on a reset.
    syms = symbol_addresses(args.nm, args.image)
    lo, hi = syms["__adp_param_flash_start"], syms["__adp_reset_record_start"] + syms["__adp_reset_record_size"]
    segments = load_segments(tool + "objdump", args.image)
    overlapping = [f"0x{a:08x}+{n}" for a, n in segments if a < hi and lo < a + n]
    frame = 26 * 4
    handler_bound = depth["adp_irq_handler_8"] + max(depth["adp_irq_handler_0"], depth["adp_irq_handler_1"]) + \
        depth["NMI_Handler"] + 3 * frame
    report = {
        "target": args.target,
        "image": os.path.relpath(args.image, os.path.dirname(os.path.dirname(os.path.abspath(args.out)))),
        "flash_bytes": flash,
        "ram_bytes": ram,
        "data_bytes": data,
        "bss_bytes": bss,
        "stacks_reserved_bytes": stacks,
        "isr_stack_bytes": depth["adp_irq_handler_8"],
        "uart_isr_stack_bytes": max(depth["adp_irq_handler_0"], depth["adp_irq_handler_1"]),
        "nmi_stack_bytes": depth["NMI_Handler"],
        "main_stack_bytes": depth["main"],
        "handler_stack_bound_bytes": handler_bound,
        "stack_paths": paths,
        "retained_region": {"start": lo, "end": hi, "loaded_segments": [f"0x{a:08x}+{n}" for a, n in segments],
                            "overlapping_segments": overlapping},
        "definition": "the minimal application image: startup, the MPS2 board, the Application (controller, "
                      "staging parameters, telemetry and byte rings, link, slot store, update receiver) and its "
                      "vectors, a two-word sensor and actuator, no blob in flash (parameters come from the "
                      "slot store); RAM is .data + .bss, the stacks are reserved apart; the handler stack bound "
                      "nests the tick, the UART and the NMI, each with a 104-byte exception frame",
        "budgets": {k: budgets[k] for k in ("app_flash_bytes", "app_ram_bytes", "app_isr_stack_bytes",
                                            "app_main_stack_bytes") if k in budgets},
    }
    write_json(args.out, report)
    print(json.dumps({k: report[k] for k in ("flash_bytes", "ram_bytes", "isr_stack_bytes", "main_stack_bytes",
                                             "handler_stack_bound_bytes", "stacks_reserved_bytes")}))
    over = []
    for key, value in (("app_flash_bytes", flash), ("app_ram_bytes", ram), ("app_isr_stack_bytes",
                                                                           depth["adp_irq_handler_8"]),
                       ("app_main_stack_bytes", depth["main"])):
        if key in budgets and value > budgets[key]:
            over.append(f"{key} {value} > {budgets[key]}")
    for key in ("app_flash_bytes", "app_ram_bytes", "app_isr_stack_bytes", "app_main_stack_bytes"):
        if key not in budgets:
            over.append(f"{key}: no budget for {args.target}")
    if overlapping:
        over.append(f"loaded segments {overlapping} overlap the retained region 0x{lo:08x}-0x{hi:08x}")
    if handler_bound > 2048:
        over.append(f"the nested handlers need {handler_bound} B of the 2048 B handler stack")
    code, out, err = run(args.run_command.split("|"))
    if code != 0:
        over.append(f"the image exited {code}: {(out + err).strip()}")
    for o in over:
        print(f"OVER BUDGET: {o}")
    if over:
        raise Failure("application footprint over budget")
    print(f"app footprint: wrote {args.out}; within budget")
    return 0


def least_squares(rows, ys):
    """Coefficients c minimising sum (rows . c - y)^2 (normal equations)."""
    k = len(rows[0])
    a = [[sum(r[i] * r[j] for r in rows) for j in range(k)] for i in range(k)]
    b = [sum(r[i] * y for r, y in zip(rows, ys)) for i in range(k)]
    for col in range(k):  # Gauss-Jordan with partial pivoting
        piv = max(range(col, k), key=lambda r: abs(a[r][col]))
        a[col], a[piv], b[col], b[piv] = a[piv], a[col], b[piv], b[col]
        for r in range(k):
            if r != col and a[col][col] != 0.0:
                f = a[r][col] / a[col][col]
                a[r] = [x - f * y for x, y in zip(a[r], a[col])]
                b[r] -= f * b[col]
    return [b[i] / a[i][i] for i in range(k)]


def fit(rows, ys, names):
    c = least_squares(rows, ys)
    pred = [sum(ci * ri for ci, ri in zip(c, r)) for r in rows]
    worst = max(abs(p - y) / y for p, y in zip(pred, ys))
    return {"model": " + ".join(f"{v:.3f} {n}" if n else f"{v:.1f}" for v, n in zip(c, names)),
            "coefficients": dict(zip([n or "constant" for n in names], c)),
            "max_relative_residual": round(worst, 4)}


def cmd_scale(args):
    code, out, err = run(args.command, merge=True)
    sys.stdout.write(out)
    if code != 0 or "DONE" not in out:
        raise Failure(f"scale image exited {code}")
    cases = []
    for line in out.splitlines():
        if line.startswith("scale "):
            kv = {k: int(v) for k, v in key_values(line).items()}
            n, h = kv["n"], kv["hidden"]
            kv["action_multiply_adds"] = n * h + h            # m = 1
            kv["action_activations"] = h + 1
            kv["tick_multiply_adds"] = kv["action_multiply_adds"] + (n + 1) * h + h * n + n * n
            kv["tick_activations"] = h + 1 + h
            cases.append(kv)
    net = fit([[1, c["action_multiply_adds"], c["action_activations"]] for c in cases],
              [c["network_max"] for c in cases], ["", "multiply_adds", "activations"])
    tick = fit([[1, c["tick_multiply_adds"], c["tick_activations"]] for c in cases],
               [c["tick_max"] for c in cases], ["", "multiply_adds", "activations"])
    net_w = fit([[1, c["action_weights"]] for c in cases], [c["network_max"] for c in cases], ["", "weights"])
    tick_w = fit([[1, c["action_weights"] + c["model_weights"]] for c in cases], [c["tick_max"] for c in cases],
                 ["", "weights"])
    # The tick also does work per state (normalisation, envelope, monitors):
    # with n as a term, and per n against the weights alone.
    tick_wan = fit([[1, c["action_weights"] + c["model_weights"], c["tick_activations"], c["n"]] for c in cases],
                   [c["tick_max"] for c in cases], ["", "weights", "activations", "states"])
    per_n = {"network": {}, "tick": {}}
    for n in sorted({c["n"] for c in cases}):
        rows = [c for c in cases if c["n"] == n]
        per_n["network"][str(n)] = fit([[1, c["action_weights"]] for c in rows], [c["network_max"] for c in rows],
                                       ["", "weights"])
        per_n["tick"][str(n)] = fit([[1, c["action_weights"] + c["model_weights"]] for c in rows],
                                    [c["tick_max"] for c in rows], ["", "weights"])
    report = {"target": args.target, "cases": cases,
              "network_fit": net, "tick_fit": tick,
              "network_fit_weights_only": net_w, "tick_fit_weights_only": tick_w,
              "tick_fit_weights_activations_states": tick_wan,
              "network_fit_weights_per_n": per_n["network"], "tick_fit_weights_per_n": per_n["tick"],
              "note": "m = 1; action, critic and model networks all `hidden` wide; 64 nominal states per case; "
                      "multiply-adds of the tick: action and model networks and x'Qx (n^2); activations: "
                      "tanh units of the action and model networks"}
    write_json(args.out, report)
    for name in ("network_fit", "tick_fit", "network_fit_weights_only", "tick_fit_weights_only",
                 "tick_fit_weights_activations_states"):
        print(f"{name}: {report[name]['model']}  (max relative residual {report[name]['max_relative_residual']})")
    print(f"scale: wrote {args.out}")
    return 0


FORBIDDEN = [
    r"malloc", r"free", r"calloc", r"realloc", r"_malloc_r", r"_free_r", r"_calloc_r", r"_realloc_r",
    r"_Znw.*", r"_Zna.*", r"_Zdl.*", r"_Zda.*",
    r"__cxa_throw", r"__cxa_allocate_exception", r"__cxa_begin_catch", r"__gxx_personality.*", r"_Unwind_.*",
    r"__aeabi_d.*", r"__aeabi_.*2d", r"__aeabi_unwind_cpp_pr[0-9]",
    r"tanhf?", r"expf?", r"logf?",
]


def cmd_symbols(args):
    pattern = re.compile("^(" + "|".join(FORBIDDEN) + ")$")
    bad = []
    for image in args.images:
        code, out, err = run([args.nm, image])
        if code != 0:
            raise RuntimeError(f"{args.nm} {image}: {err.strip()}")
        names = sorted({line.split()[-1] for line in out.splitlines() if line.split()})
        hits = [n for n in names if pattern.match(n)]
        print(f"symbols: {image}: {len(names)} symbols, {len(hits)} forbidden")
        bad += [f"{os.path.basename(image)}: {h}" for h in hits]
    for b in bad:
        print(f"FORBIDDEN: {b}")
    if bad:
        raise Failure("forbidden symbols in a linked image")
    return 0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("capture")
    c.add_argument("--out", required=True)
    c.add_argument("command", nargs="+")
    t = sub.add_parser("timing")
    t.add_argument("--app-run", default="", help="the application timing image's QEMU command, '|'-separated")
    for a in ("--target", "--budgets", "--out", "--image"):
        t.add_argument(a, required=True)
    t.add_argument("command", nargs="+")
    f = sub.add_parser("footprint")
    for a in ("--target", "--budgets", "--out", "--image", "--size-tool", "--nm", "--object-dir", "--root",
              "--sizes-command", "--run-command"):
        f.add_argument(a, required=True)
    f.add_argument("--su-dir", action="append", default=[])
    f.add_argument("--budget-prefix", default="")
    af = sub.add_parser("app-footprint")
    for a in ("--target", "--budgets", "--out", "--image", "--size-tool", "--nm", "--object-dir", "--run-command"):
        af.add_argument(a, required=True)
    af.add_argument("--su-dir", action="append", default=[])
    sc = sub.add_parser("scale")
    sc.add_argument("--target", required=True)
    sc.add_argument("--out", required=True)
    sc.add_argument("command", nargs="+")
    s = sub.add_parser("symbols")
    s.add_argument("--nm", required=True)
    s.add_argument("images", nargs="+")
    args = ap.parse_args()
    try:
        return {"capture": cmd_capture, "timing": cmd_timing, "footprint": cmd_footprint,
                "symbols": cmd_symbols, "scale": cmd_scale, "app-footprint": cmd_app_footprint}[args.cmd](args)
    except Failure as e:
        print(f"perf_report: {e}", file=sys.stderr)
        return 1
    except (RuntimeError, OSError, subprocess.SubprocessError, KeyError, ValueError) as e:
        print(f"perf_report: {type(e).__name__}: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
