"""Distributed ISM on a Dask LocalCluster against the CLI's own parallel run
on the same cores (BENCHMARKS.md, "Python / Dask").

    python benches/dask_ism.py --case 2 --samples 21 --repeat 5 --quiet-dask
    python benches/dask_ism.py --case 9 --samples 7 --repeat 1 --quiet-dask

Needs the package (`pip install ./python`, with dask and distributed) and
the release CLI (`cargo build --release -p dualrub`, or DUALRUB_CLI). Both
runs do the whole job: nominal sweep, surrogate (collocation sweeps), the
samples^n ISM sweeps, η, ism.json, with no plots and a fresh checkpoint
(the CLI with --no-checkpoint would skip the per-sample fsync: it keeps
its default checkpoint here as the distributed run does). The cluster
(2 worker processes x 1 thread, TCP on loopback) is started before the
clock starts (the workers have not run anything of dualrub yet: the
distributed run's clock includes loading the extension in the workers, as
the CLI's includes its own start-up); the wall time of each run is the
median of --repeat runs. The two runs alternate which goes first (drifting
load from other processes then biases neither), and the load average is
printed at the start and the end.
"""

import argparse
import os
import resource
import shutil
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

# Dask's housekeeping at lower rates: an idle LocalCluster(2) then costs
# 0.21 instead of 0.80 CPU-s per 10 s (client + 2 workers, measured).
QUIET_DASK = {
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.admin.tick.interval": "200ms",
    "distributed.worker.memory.monitor-interval": "1s",
    "distributed.worker.profile.enabled": False,
}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--case", type=int, default=2)
    ap.add_argument("--samples", type=int, default=21)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument(
        "--quiet-dask",
        action="store_true",
        help="slower Dask housekeeping (README, Python section): system monitor 5 s, "
        "tick 200 ms, memory monitor 1 s, no worker profiler",
    )
    a = ap.parse_args()
    cli = os.environ.get("DUALRUB_CLI", str(REPO / "target" / "release" / "dualrub"))

    import dask

    import dualrub
    import dualrub.distributed as dd

    if a.quiet_dask:
        dask.config.set(QUIET_DASK)
    from distributed import Client, LocalCluster

    t_cli, t_dask, c_cli, c_dask = [], [], [], []

    def children_cpu():
        u = resource.getrusage(resource.RUSAGE_CHILDREN)
        return u.ru_utime + u.ru_stime

    def cluster_cpu(client):
        # This process (client and the LocalCluster's scheduler) plus every
        # worker process.
        return time.process_time() + sum(client.run(time.process_time).values())

    with LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None) as cluster, Client(cluster) as client:
        load0 = os.getloadavg()
        for k in range(a.repeat):
            d = Path(tempfile.mkdtemp())

            def run_cli():
                c0 = children_cpu()
                t = time.perf_counter()
                subprocess.run([cli, "ism", "--case", str(a.case), "--samples", str(a.samples), "--no-plots", "--out", str(d / "cli")], check=True, capture_output=True)
                t_cli.append(time.perf_counter() - t)
                c_cli.append(children_cpu() - c0)

            def run_dask():
                c0 = cluster_cpu(client)
                t = time.perf_counter()
                r = dd.ism(dualrub.Rotor.reference(), case=a.case, samples=a.samples, client=client, out=d / "dask", plots=False)
                t_dask.append(time.perf_counter() - t)
                c_dask.append(cluster_cpu(client) - c0)
                assert r.info["computed"] == r.info["total_samples"]

            for run in (run_cli, run_dask) if k % 2 == 0 else (run_dask, run_cli):
                run()
            shutil.rmtree(d)
    mc, md = statistics.median(t_cli), statistics.median(t_dask)
    print(f"case {a.case}, {a.samples} samples per variable, {a.repeat} runs, quiet dask: {a.quiet_dask}")
    print(f"CLI (rayon, {os.cpu_count()} cores): " + ", ".join(f"{x:.2f}" for x in t_cli) + f" s; median {mc:.2f} s")
    print(f"Dask LocalCluster({a.workers}):     " + ", ".join(f"{x:.2f}" for x in t_dask) + f" s; median {md:.2f} s")
    print(f"overhead (wall, medians): {100 * (md / mc - 1):+.1f} %")
    cc, cd = statistics.median(c_cli), statistics.median(c_dask)
    print(f"CPU time (user+sys, all processes): CLI " + ", ".join(f"{x:.2f}" for x in c_cli) + f" s; Dask " + ", ".join(f"{x:.2f}" for x in c_dask) + " s")
    print(f"overhead (CPU, medians): {100 * (cd / cc - 1):+.1f} %")
    print(f"load average at the start: {load0}, at the end: {os.getloadavg()}")


if __name__ == "__main__":
    main()
