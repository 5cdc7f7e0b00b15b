"""A client process for the client-kill test: its own LocalCluster
(2 worker processes, TCP on loopback), one distributed ISM of case 2."""

import sys

if __name__ == "__main__":
    import dualrub
    import dualrub.distributed as dd
    from conftest import ISM_SAMPLES
    from distributed import Client, LocalCluster

    out = sys.argv[1]
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None) as cluster, Client(cluster) as client:
        r = dd.ism(dualrub.Rotor.reference(), case=2, samples=ISM_SAMPLES, client=client, out=out, plots=False, batch_size=1)
        print("computed", r.info["computed"], "resumed", r.info["resumed"])
