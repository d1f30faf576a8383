"""First use: how long the first reach, batch, overt reach and map chunk take in a new process.

Each case runs in a fresh Python process, with an empty kernel cache (``NUMBA_CACHE_DIR`` pointed
at a new temporary folder) and with a filled one; printed per case, all from this run:
  - setup: ``import pmp_schema``, ``BodySchema(icub(), effectors=["r_hand"])`` (s);
  - first: the first call (s, wall and this process's CPU), whatever serves it: the kernels' Python
    path while the background compiler works, or the compiled kernels; and what served it (kernel
    signatures served by extensions built ahead of time, by numba's dispatchers, still pending);
  - compiled: the same call again once the compiled kernels are loaded (``pmp_schema.jit.wait``);
  - the baseline, numba compiling in the calling process (``PMP_SCHEMA_KERNELS=compiled``, the
    behaviour before the background compiler), for the first reach, and the ratio.
With an empty cache, the first case also prints how long the background compiler took until the
compiled kernels were loaded. Run:
    python benchmarks/bench_first_use.py [--cases reach,batch,overt,map,pool] [--no-baseline]
("pool" is the map of "map" on two local worker processes: their start and schemas included.)
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CASE = r"""
import json, sys, time
t0 = time.perf_counter()
import numpy as np
import pmp_schema as pmp
from pmp_schema import jit
from pmp_schema.jit import background
schema = pmp.BodySchema(pmp.robots.icub(), effectors=["r_hand"])
setup = time.perf_counter() - t0
rng = np.random.default_rng(0)
target = {"r_hand": [-0.30, 0.12, -0.02]}
batch = np.array([-0.28, 0.12, 0.0]) + 0.06 * rng.standard_normal((50, 3))
batch[:2] = [[0.5, 0.5, 0.5], [-0.6, 0.4, 0.3]]  # out of reach: the retries run too
calls = {
    "reach": lambda: schema.reach(target),
    "batch": lambda: schema.reach_many(batch),
    "overt": lambda: schema.reach(target, mode="overt"),
    "map": lambda: pmp.maps.reachability(schema, "r_hand", bounds=((-0.36, -0.2), (0.04, 0.2), (-0.08, 0.08)),
                                         resolution=0.04),
    "pool": lambda: pmp.maps.reachability(schema, "r_hand", bounds=((-0.36, -0.2), (0.04, 0.2), (-0.08, 0.08)),
                                          resolution=0.04, workers=2),
}
call = calls[sys.argv[1]]
t, c = time.perf_counter(), time.process_time(); call(); first, cpu = time.perf_counter() - t, time.process_time() - c
served = jit.status()  # what served the first call: extensions (built), numba's dispatchers (loaded), Python
t = time.perf_counter(); ready = jit.wait(timeout=None if sys.argv[2] == "wait" else 0.0)
waited = time.perf_counter() - t
compiled = None
if ready:
    call()  # any signature the first call did not need yet
    jit.wait()
    t = time.perf_counter(); call(); compiled = time.perf_counter() - t
background.stop()
print(json.dumps({"setup": setup, "first": first, "cpu": cpu, "waited": waited, "compiled": compiled,
                  "built": served.built, "loaded": served.loaded, "pending": served.pending, "numba": served.numba}))
"""


def _settle(cache: Path, *, stop: bool) -> None:
    """Wait for, or stop, a compiler still at work on ``cache`` (started by a case's map workers)."""
    pid_file = cache / "pmp_schema-requests" / "compiler.pid"
    while pid_file.exists():
        pid = int(pid_file.read_text())
        try:
            alive = str(cache) in Path(f"/proc/{pid}/cmdline").read_text()
        except OSError:
            return
        if not alive:
            return
        if stop:
            os.kill(pid, signal.SIGTERM)
            return
        time.sleep(0.5)


def run(case: str, cache: Path, *, wait: bool, mode: str = "auto") -> dict:
    """One case in a fresh process with the kernel cache in ``cache``; no compiler at work afterwards."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache), PMP_SCHEMA_KERNELS=mode,
               PYTHONPATH=os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH")) if p))
    out = subprocess.run([sys.executable, "-c", CASE, case, "wait" if wait else "nowait"], env=env, check=True,
                         capture_output=True, text=True, timeout=3600)
    _settle(cache, stop=not wait)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _row(label: str, r: dict) -> str:
    compiled = "        -" if r["compiled"] is None else f"{r['compiled'] * 1e3:9.1f} ms"
    served = f"{r['built']} built, {r['loaded']} loaded, {r['pending']} pending{', numba' if r['numba'] else ''}"
    return (f"{label:<28} setup {r['setup']:5.2f} s   first {r['first']:7.3f} s (CPU {r['cpu']:6.3f} s)   "
            f"compiled {compiled}   [{served}]")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", default="reach,batch,overt,map,pool")
    parser.add_argument("--no-baseline", action="store_true")
    args = parser.parse_args()
    cases = args.cases.split(",")
    with tempfile.TemporaryDirectory() as tmp:
        filled = Path(tmp) / "filled"
        print(f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f}")
        print("empty cache (a new folder per case):")
        empty = {}
        for i, case in enumerate(cases):
            r = empty[case] = run(case, filled if i == 0 else Path(tmp) / f"empty-{case}", wait=i == 0)
            print(_row(case, r) + (f"   compiled kernels loaded {r['waited']:.0f} s later" if i == 0 else ""))
        for case in cases:  # fill the cache with what every case needs
            run(case, filled, wait=True)
        print("filled cache:")
        full = {}
        for case in cases:
            r = full[case] = run(case, filled, wait=True)
            print(_row(case, r))
        if args.no_baseline or "reach" not in cases:
            return
        print("baseline: numba compiling in the calling process, first reach")
        for label, folder, auto in (("empty", Path(tmp) / "baseline", empty), ("filled", filled, full)):
            r = run("reach", folder, wait=False, mode="compiled")
            ratio = r["first"] / auto["reach"]["first"]
            print(_row(f"compiled, {label} cache", r) + f"   first reach {ratio:.0f}x the auto mode's")


if __name__ == "__main__":
    main()
