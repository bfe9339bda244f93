#!/usr/bin/env python3
"""Runs pycachesim (tools/fetch_pycachesim.sh installs it) on a Dinero IV din trace for
each geometry given, and prints one JSON object per geometry, one a line:

    tools/pycachesim_check.py TRACE.din SIZE:WAYS:LINE:POLICY ...

SIZE and LINE in bytes, POLICY LRU or FIFO; e.g. 16384:4:256:LRU. Every din record is a
load of one byte (labels 0 read and 2 instruction fetch; a write is an error: the texel
traces have none). With `--time` it also prints the seconds the simulations took (the
trace read once, outside the timing). Errors are one line naming the file.
Used by crates/tex_cli/tests/pycachesim.rs (docs/ARCHITECTURE.md 12, "Against pycachesim").
"""
import json
import sys
import time


def die(msg):
    sys.exit(f"pycachesim_check.py: {msg}")


def read_din(path):
    addrs = []
    try:
        with open(path) as f:
            for n, line in enumerate(f, 1):
                parts = line.split()
                if not parts:
                    continue
                if len(parts) < 2 or parts[0] not in ("0", "2"):
                    die(f"{path}:{n}: expected a din load record 'LABEL HEXADDR' (label 0 or 2)")
                try:
                    addrs.append(int(parts[1], 16))
                except ValueError:
                    die(f"{path}:{n}: bad hex address {parts[1]!r}")
    except OSError as e:
        die(f"{path}: {e.strerror}")
    return addrs


def parse_geometry(spec):
    try:
        size, ways, line, policy = spec.split(":")
        size, ways, line = int(size), int(ways), int(line)
    except ValueError:
        die(f"geometry {spec!r}: expected SIZE:WAYS:LINE:POLICY, e.g. 16384:4:256:LRU")
    sets = size // (ways * line) if ways > 0 and line > 0 else 0
    if policy not in ("LRU", "FIFO"):
        die(f"geometry {spec!r}: policy must be LRU or FIFO")
    if sets == 0 or sets * ways * line != size or sets & (sets - 1) or line & (line - 1):
        die(f"geometry {spec!r}: not a power-of-two number of {ways}-way sets of {line}-byte lines")
    return size, ways, line, policy, sets


def simulate(cachesim, addrs, size, ways, line, policy, sets):
    mem = cachesim.MainMemory()
    cache = cachesim.Cache("L1", sets, ways, line, policy)
    mem.load_to(cache)
    mem.store_from(cache)
    sim = cachesim.CacheSimulator(cache, mem)
    sim.load(addrs)  # an iterable: the C backend walks it
    s = cache.stats()
    return {"size": size, "ways": ways, "line": line, "policy": policy,
            "refs": s["LOAD_count"], "hits": s["HIT_count"], "misses": s["MISS_count"]}


def main(argv):
    timing = "--time" in argv
    args = [a for a in argv if a != "--time"]
    if len(args) < 2:
        die("usage: pycachesim_check.py [--time] TRACE.din SIZE:WAYS:LINE:POLICY ...")
    try:
        import cachesim
    except ImportError:
        die("pycachesim not installed: run tools/fetch_pycachesim.sh (and this script with data/pycachesim/bin/python)")
    geometries = [parse_geometry(g) for g in args[1:]]
    addrs = read_din(args[0])
    t0 = time.perf_counter()
    for g in geometries:
        print(json.dumps(simulate(cachesim, addrs, *g)))
    if timing:
        print(json.dumps({"seconds": time.perf_counter() - t0}))


if __name__ == "__main__":
    main(sys.argv[1:])
