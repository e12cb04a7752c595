#!/usr/bin/python3
"""Runs the QEMU facts image (qemu_facts.cpp) with UART0 on a file and
checks every fact it prints, its exit code and what reached the UART.

  qemu_facts.py --qemu Q --machine M --image ELF --scratch DIR

Standard library only. Exit 0 when every fact holds, 1 otherwise."""

import argparse
import os
import subprocess
import sys


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--qemu", required=True)
    ap.add_argument("--machine", required=True)
    ap.add_argument("--image", required=True)
    ap.add_argument("--scratch", required=True)
    a = ap.parse_args()
    os.makedirs(a.scratch, exist_ok=True)
    uart = os.path.join(a.scratch, "uart0.bin")
    if os.path.exists(uart):
        os.remove(uart)
    cmd = [a.qemu, "-M", a.machine, "-nographic", "-monitor", "none", "-icount", "shift=0,sleep=off",
           "-serial", "file:" + uart,
           "-semihosting-config", "enable=on,target=native,arg=qemu_facts", "-kernel", a.image]
    print("$ " + " ".join(cmd), flush=True)
    proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=120)
    out = proc.stdout.decode(errors="replace")
    sys.stdout.write(out)
    quirks = [line for line in out.splitlines() if line.startswith("quirk ")]
    facts = [line.split()[1:3] for line in out.splitlines() if line.startswith("fact ")]
    failed = [name for name, verdict in facts if verdict != "ok"]
    with open(uart, "rb") as f:
        sent = f.read()
    ok_uart = sent == b"ADP UART0 OK\n"
    print(f"fact uart0_transmits_to_chardev {'ok' if ok_uart else 'FAIL'} bytes={sent!r}")
    expected = 28  # facts the image checks over its four boots
    if proc.returncode != 0 or failed or not ok_uart or len(facts) != expected:
        print(f"qemu_facts: FAILED (exit {proc.returncode}, {len(facts)} of {expected} facts printed, "
              f"failed: {', '.join(failed) or 'none'})", file=sys.stderr)
        return 1
    print(f"qemu_facts: all {len(facts) + 1} facts hold; quirks: " +
          "; ".join(" ".join(q.split()[1:3]) for q in quirks))
    return 0


if __name__ == "__main__":
    sys.exit(main())
