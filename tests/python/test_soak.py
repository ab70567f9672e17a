"""A bounded soak against the real binaries on 127.0.0.1: many robots run
short episodes through a policy_server and its cache_service, ending them
as successes (commits), failures (aborts) or not at all (expiries), with
a capacity small enough that commits evict. Every few seconds it samples
both processes' resident memory, open descriptors and threads, and the
Predict latency percentiles; after the warm-up none of them may grow
beyond noise. Needs AC_BUILD_DIR (ctest sets it).

  AC_SOAK_SECONDS=600 AC_SOAK_ROBOTS=64 AC_SOAK_REPORT=soak.json \\
    python3 -m pytest -s tests/python/test_soak.py     # the long one

CI runs it for AC_SOAK_SECONDS=40 (the default)."""
import json
import os
import random
import threading
import time

import grpc
import numpy as np
import pytest

from actioncache.client import ActionCacheError, PolicyClient
from local_services import (start_cache_service, start_policy_server,
                            wait_until_answering)

BUILD = os.environ.get("AC_BUILD_DIR", "")
SECONDS = float(os.environ.get("AC_SOAK_SECONDS", "40"))
ROBOTS = int(os.environ.get("AC_SOAK_ROBOTS", "64"))
pytestmark = pytest.mark.skipif(not BUILD, reason="AC_BUILD_DIR not set")

SCENES = []
for i in range(24):
    rng = np.random.default_rng(i)
    SCENES.append({"state": rng.standard_normal(4).astype(np.float32),
                   "camera": rng.integers(0, 256, (8, 8, 3), dtype=np.uint8)})


def proc_sample(pid):
    """Resident memory (MiB), open descriptors and threads of `pid`."""
    status = open(f"/proc/{pid}/status").read().split("\n")
    fields = dict(line.split(":", 1) for line in status if ":" in line)
    return (int(fields["VmRSS"].split()[0]) / 1024.0,
            len(os.listdir(f"/proc/{pid}/fd")), int(fields["Threads"]))


def percentile(values, q):
    return float(np.percentile(values, q)) * 1e3 if values else None


class Robots:
    def __init__(self, target):
        self.client = PolicyClient(target, timeout_s=5.0, retries=4)
        self.stop = threading.Event()
        self.lock = threading.Lock()
        self.latencies, self.errors = [], []
        self.ends = {"success": 0, "failure": 0, "abandoned": 0}

    def robot(self, i):
        rng, n = random.Random(i), 0
        while not self.stop.is_set():
            n += 1
            try:
                ep = self.client.episode(f"arm-{i}", "press", f"arm-{i}-{n}")
                for step in range(4):
                    t0 = time.monotonic()
                    ep.predict(SCENES[rng.randrange(len(SCENES))], "press", step=step)
                    with self.lock:
                        self.latencies.append(time.monotonic() - t0)
                roll = rng.random()
                end = "success" if roll < 0.7 else "failure" if roll < 0.9 else "abandoned"
                if end != "abandoned":
                    ep.end(success=end == "success")
                with self.lock:
                    self.ends[end] += 1
            except ActionCacheError as e:
                with self.lock:
                    self.errors.append(e.code)

    def take_latencies(self):
        with self.lock:
            out, self.latencies = self.latencies, []
        return out


def cache_stats(cache_port):
    from actioncache.v1 import cache_service_pb2 as c, cache_service_pb2_grpc as cg
    stub = cg.CacheServiceStub(grpc.insecure_channel(f"127.0.0.1:{cache_port}"))
    return stub.GetStats(c.GetStatsRequest(namespace_name="soak"), timeout=5)


def test_a_soak_grows_nothing_but_the_cache(tmp_path):
    cache, cache_port = start_cache_service(
        BUILD, tmp_path, "--sync=normal", "--pending_ttl_s=2",
        # Outcomes (kept for idempotent replays) are the one thing that
        # grows with the episodes served; a short retention lets the soak
        # see them level off.
        "--outcome_retention_s=5")
    procs = [cache]
    try:
        policy, target = start_policy_server(
            BUILD, tmp_path, f"--cache=127.0.0.1:{cache_port}",
            "--cache_namespace=soak", "--t_hit=0.999", "--capacity=60",
            "--max_queue_delay_us=2000")
        procs.append(policy)
        robots = Robots(target)
        wait_until_answering(robots.client)
        threads = [threading.Thread(target=robots.robot, args=(i,)) for i in range(ROBOTS)]
        for t in threads:
            t.start()
        samples, every = [], max(2.0, SECONDS / 20)
        t_end = time.monotonic() + SECONDS
        while time.monotonic() < t_end:
            time.sleep(every)
            lat = robots.take_latencies()
            samples.append({"t_s": round(SECONDS - (t_end - time.monotonic()), 1),
                            "predicts": len(lat),
                            "p50_ms": percentile(lat, 50), "p99_ms": percentile(lat, 99),
                            "cache": proc_sample(cache.pid),
                            "policy": proc_sample(policy.pid),
                            "db_mib": round(sum(
                                os.path.getsize(f"{tmp_path}/cache.db{x}")
                                for x in ("", "-wal")
                                if os.path.exists(f"{tmp_path}/cache.db{x}")) / 2**20, 2)})
        robots.stop.set()
        for t in threads:
            t.join(timeout=30)
        time.sleep(3)  # past the pending TTL: abandoned episodes expire
        stats = cache_stats(cache_port)
    finally:
        for p in procs:
            p.terminate()
            p.wait(timeout=20)
    steady = samples[len(samples) // 4:]  # after the warm-up
    half = len(steady) // 2
    report = {"seconds": SECONDS, "robots": ROBOTS,
              "predicts": sum(s["predicts"] for s in samples),
              "errors": len(robots.errors), "episodes": robots.ends,
              "cache": {"entries": stats.entries, "capacity": stats.capacity,
                        "commits": stats.commits, "aborts": stats.aborts,
                        "expired": stats.expired, "evictions": stats.evictions},
              "samples": samples}
    for name in ("cache", "policy"):
        first = [s[name] for s in steady[:half]]
        last = [s[name] for s in steady[half:]]
        report[f"{name}_growth"] = {
            "rss_mib": round(np.mean([x[0] for x in last]) - np.mean([x[0] for x in first]), 2),
            "fds": max(x[1] for x in last) - max(x[1] for x in first),
            "threads": max(x[2] for x in last) - max(x[2] for x in first)}
    print("soak:", json.dumps({k: v for k, v in report.items() if k != "samples"}))
    for s in samples:
        print("soak sample:", json.dumps(s))
    if os.environ.get("AC_SOAK_REPORT"):
        with open(os.environ["AC_SOAK_REPORT"], "w") as f:
            json.dump(report, f, indent=1)
    assert not robots.errors, robots.errors[:5]
    assert stats.commits > 0 and stats.aborts > 0
    assert stats.evictions > 0 and stats.expired > 0
    assert stats.entries <= stats.capacity
    for name in ("cache", "policy"):
        g = report[f"{name}_growth"]
        assert g["rss_mib"] < 8.0, (name, g)
        assert g["fds"] <= 2 and g["threads"] <= 4, (name, g)
