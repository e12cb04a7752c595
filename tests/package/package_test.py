#!/usr/bin/env python3
"""The firmware as another project consumes it, built both ways for one part.

  1. a parameter blob and its header from the shipped Example 1 config, made
     small (adp collect, identify, train, export: params_example1.hpp);
  2. cmake --install of this target build into a fresh prefix;
  3. tests/package/consumer configured with this build's toolchain file and
     built against the installed package (find_package(adp)), then through
     add_subdirectory of the source tree;
  4. each image run under QEMU: it must arm, keep every command inside the
     blob's limits and bring the plant towards the origin (exit code 0);
  5. a project built with the host compiler is refused by the package.

Every command gets an argument vector (no shell). Prints the seconds of each
step; exits 1 with one line saying what failed.
"""
import argparse
import os
import shutil
import subprocess
import sys
import time


class Failure(Exception):
    pass


def run(cmd, cwd, what, timeout=600):
    t0 = time.monotonic()
    proc = subprocess.run(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=timeout)
    text = proc.stdout.decode(errors="replace")
    if proc.returncode != 0:
        sys.stdout.write(text)
        raise Failure(f"{what} exited with code {proc.returncode}")
    print(f"{what}: {time.monotonic() - t0:.1f} s")
    return text


def edit(text, old, new):
    if text.count(old) != 1:
        raise Failure(f"configs/example1.toml no longer holds {old!r} once")
    return text.replace(old, new)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--source-dir", required=True)
    p.add_argument("--host-build-dir", required=True, help="host build whose tools/adp makes the blob")
    p.add_argument("--build-dir", required=True, help="this target build, installed into the prefix")
    p.add_argument("--toolchain", required=True)
    p.add_argument("--scratch", required=True)
    p.add_argument("--cmake", required=True)
    p.add_argument("--qemu", required=True)
    p.add_argument("--machine", required=True)
    p.add_argument("--launcher", default="", help="compiler launcher of this build (ccache), passed on")
    a = p.parse_args()

    adp = os.path.join(a.host_build_dir, "tools", "adp")
    if not os.access(adp, os.X_OK):
        raise Failure(f"{adp} not found: build the host preset first (cmake --build --preset host)")
    if os.path.exists(a.scratch):
        shutil.rmtree(a.scratch)
    params = os.path.join(a.scratch, "params")
    os.makedirs(params)

    config = open(os.path.join(a.source_dir, "configs", "example1.toml")).read()
    config = edit(config, "[collect]\nsamples = 4000", "[collect]\nsamples = 1500")
    config = edit(config, "iterations = 50\nsamples = 1000", "iterations = 5\nsamples = 300")
    with open(os.path.join(params, "example1.toml"), "w") as f:
        f.write(config)
    for verb in (["collect", "--config", "example1.toml", "--out", "log.csv"],
                 ["identify", "--config", "example1.toml", "--log", "log.csv", "--out", "identified.json"],
                 ["train", "--config", "example1.toml", "--log", "log.csv", "--identified", "identified.json",
                  "--out", "trained.json"],
                 ["export", "--config", "example1.toml", "--identified", "identified.json", "--trained",
                  "trained.json", "--out", "params.bin"]):
        run([adp] + verb, params, "adp " + verb[0])
    if not os.path.isfile(os.path.join(params, "params_example1.hpp")):
        raise Failure("adp export wrote no params_example1.hpp")

    prefix = os.path.join(a.scratch, "prefix")
    run([a.cmake, "--install", a.build_dir, "--prefix", prefix], a.scratch, "cmake --install")
    for f in ("lib/cmake/adp/adpConfig.cmake", "lib/libadp_firmware.a", "include/adp/controller.hpp",
              "include/adp/hal/interfaces.hpp"):
        if not os.path.isfile(os.path.join(prefix, f)):
            raise Failure(f"the install holds no {f}")

    consumer = os.path.join(a.source_dir, "tests", "package", "consumer")
    ways = {"package": ["-DCMAKE_PREFIX_PATH=" + prefix],
            "subdirectory": ["-DADP_SOURCE_DIR=" + a.source_dir]}
    for way, extra in ways.items():
        build = os.path.join(a.scratch, "consumer-" + way)
        configure = [a.cmake, "-S", consumer, "-B", build, "-DCMAKE_TOOLCHAIN_FILE=" + a.toolchain,
                     "-DCMAKE_BUILD_TYPE=Release", "-DADP_CONSUME=" + way, "-DADP_PARAMS_DIR=" + params] + extra
        if a.launcher:
            configure += ["-DCMAKE_C_COMPILER_LAUNCHER=" + a.launcher, "-DCMAKE_CXX_COMPILER_LAUNCHER=" + a.launcher]
        run(configure, a.scratch, f"configure ({way})")
        run([a.cmake, "--build", build, "-j2"], a.scratch, f"build ({way})")
        image = os.path.join(build, "controller.elf")
        out = run([a.qemu, "-M", a.machine, "-nographic", "-monitor", "none", "-icount", "shift=0,sleep=off",
                   "-semihosting-config", "enable=on,target=native,arg=controller", "-kernel", image],
                  a.scratch, f"run under QEMU ({way})", timeout=60)
        line = next((l for l in out.splitlines() if l.startswith("consumer:")), None)
        if line is None:
            raise Failure(f"the {way} image printed no result: {out.strip()!r}")
        print(f"{way}: {line}")

    # The package refuses a project built without the part's flags (here the
    # host compiler), by name, at configure time.
    host = os.path.join(a.scratch, "consumer-host")
    proc = subprocess.run([a.cmake, "-S", consumer, "-B", host, "-DADP_CONSUME=package", "-DADP_PARAMS_DIR=" + params,
                           "-DCMAKE_PREFIX_PATH=" + prefix], cwd=a.scratch, stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, timeout=600)
    text = proc.stdout.decode(errors="replace")
    if proc.returncode == 0 or "this adp package is built for" not in text:
        sys.stdout.write(text)
        raise Failure("a host project found the target package without an error naming the part")
    print("host project: refused, " + next(l.strip() for l in text.splitlines() if "this adp package" in l))
    print("package: both ways build and run")


if __name__ == "__main__":
    try:
        main()
    except (Failure, OSError, subprocess.TimeoutExpired) as e:
        print(f"package_test.py: error: {e}", file=sys.stderr)
        sys.exit(1)
