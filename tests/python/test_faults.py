"""Faults between the services while a fleet runs, against the real
binaries on 127.0.0.1: robots run episodes through a policy_server whose
cache_service is stopped past the lookup deadline (SIGSTOP), slowed (a
delaying proxy on loopback) and killed and restarted (SIGKILL). Every
Predict must be answered, at full NFE with cache.fallback while the cache
is away and from hits again once it is back, with no policy_server
restart; every episode ends committed whole or not at all. A second test
drains a policy_server with SIGTERM while Predicts are in flight.
Needs AC_BUILD_DIR (ctest sets it). AC_FAULTS_REPORT=FILE writes the
figures as JSON."""
import json
import os
import signal
import socket
import threading
import time

import grpc
import numpy as np
import pytest

from actioncache.client import ActionCacheError, PolicyClient
from local_services import (free_port, start, start_policy_server,
                            wait_until_answering)

BUILD = os.environ.get("AC_BUILD_DIR", "")
pytestmark = pytest.mark.skipif(not BUILD, reason="AC_BUILD_DIR not set")
N = 10  # the test policy's full NFE


class DelayProxy:
    """TCP on loopback to `upstream`, each chunk held `delay_s` first."""

    def __init__(self, upstream):
        self.upstream, self.delay_s = upstream, 0.0
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(64)
        self.port = self.sock.getsockname()[1]
        self.closed = False
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self):
        while not self.closed:
            try:
                client, _ = self.sock.accept()
            except OSError:
                return
            try:
                server = socket.create_connection(("127.0.0.1", self.upstream), 1)
            except OSError:
                client.close()
                continue
            for a, b in ((client, server), (server, client)):
                threading.Thread(target=self._pump, args=(a, b), daemon=True).start()

    def _pump(self, src, dst):
        try:
            while True:
                data = src.recv(65536)
                if not data:
                    break
                if self.delay_s:
                    time.sleep(self.delay_s)
                dst.sendall(data)
        except OSError:
            pass
        for s in (src, dst):
            try:
                s.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass

    def close(self):
        self.closed = True
        self.sock.close()


def scene(i):
    rng = np.random.default_rng(i)
    return {"state": rng.standard_normal(4).astype(np.float32),
            "camera": rng.integers(0, 256, (8, 8, 3), dtype=np.uint8)}


class Fleet:
    """K robot threads running 6-step episodes over 3 scenes until stopped."""

    def __init__(self, target, robots=6):
        self.client = PolicyClient(target, timeout_s=3.0, retries=8)
        self.stop = threading.Event()
        self.lock = threading.Lock()
        self.predicts = []   # (time, ok, code, hit, fallback, nfe, seconds)
        self.episodes = []   # (episode_id, staged steps, result or error code)
        self.threads = [threading.Thread(target=self._robot, args=(f"arm-{i}",))
                        for i in range(robots)]

    def _robot(self, robot):
        n = 0
        while not self.stop.is_set():
            n += 1
            ep = self.client.episode(robot, "press", episode_id=f"{robot}-{n}")
            for step in range(6):
                t0 = time.monotonic()
                try:
                    p = ep.predict(scene(step % 3), "press", step=step)
                    row = (t0, True, "OK", p.hit, p.fallback, p.nfe)
                except ActionCacheError as e:
                    row = (t0, False, e.code, False, False, 0)
                with self.lock:
                    self.predicts.append(row + (time.monotonic() - t0,))
            try:
                result = ep.end(success=True)
            except ActionCacheError as e:
                result = e.code
            with self.lock:
                self.episodes.append((ep.episode_id, list(ep.staged_steps), result))

    def run(self):
        for t in self.threads:
            t.start()

    def join(self):
        self.stop.set()
        for t in self.threads:
            t.join(timeout=60)

    def first_hit_after(self, t, limit_s=30.0):
        """Seconds from `t` to the first hit sent after it; waits up to limit_s."""
        deadline = time.monotonic() + limit_s
        while time.monotonic() < deadline:
            with self.lock:
                hits = [r[0] for r in self.predicts if r[0] >= t and r[3]]
            if hits:
                return min(hits) - t
            time.sleep(0.05)
        return None


@pytest.fixture
def stack(tmp_path):
    cache_port = free_port()
    cache_args = [f"{BUILD}/cache_service/cache_service",
                  f"--listen=127.0.0.1:{cache_port}", f"--db_path={tmp_path}/c.db",
                  "--pending_ttl_s=5"]
    procs = {"cache": start(cache_args, tmp_path / "cache-1.log")}
    proxy = DelayProxy(cache_port)
    procs["policy"], target = start_policy_server(
        BUILD, tmp_path, f"--cache=127.0.0.1:{proxy.port}", "--cache_namespace=faults",
        # Every lookup through the delaying proxy: the faults below are
        # the remote path's (a near cache's are near_cache_integration_test's).
        "--cache_mode=remote",
        "--t_hit=0.999", "--lookup_timeout_ms=50", "--max_queue_delay_us=0")
    client = PolicyClient(target)
    wait_until_answering(client)

    def restart_cache(n):
        procs["cache"] = start(cache_args, tmp_path / f"cache-{n}.log")

    try:
        yield target, procs, proxy, restart_cache, cache_port
    finally:
        proxy.close()
        for p in procs.values():
            if p.poll() is None:
                p.send_signal(signal.SIGCONT)
                p.terminate()
                p.wait(timeout=20)


def cache_episode(cache_port, episode_id):
    from actioncache.v1 import cache_service_pb2 as c, cache_service_pb2_grpc as cg
    stub = cg.CacheServiceStub(grpc.insecure_channel(f"127.0.0.1:{cache_port}"))
    try:
        return stub.GetEpisode(c.GetEpisodeRequest(
            namespace_name="faults", episode_id=episode_id), timeout=5)
    except grpc.RpcError as e:
        return e.code().name


def test_predicts_survive_cache_faults_and_hits_come_back(stack):
    target, procs, proxy, restart_cache, cache_port = stack
    fleet = Fleet(target)
    fleet.run()
    back, phases = {}, []

    def phase(name, fault, seconds, undo):
        t0 = time.monotonic()
        fault()
        time.sleep(seconds)
        undo()
        t1 = time.monotonic()
        back[name] = fleet.first_hit_after(t1)
        phases.append((name, t0, t1))

    def restart():
        procs["cache"].wait()
        restart_cache(2)
    try:
        t_start = time.monotonic()
        assert fleet.first_hit_after(t_start - 60) is not None, "no hits at all"
        time.sleep(1.0)
        phases.append(("before", t_start, time.monotonic()))
        # Stopped past the lookup deadline, then resumed.
        phase("sigstop_1.5s", lambda: procs["cache"].send_signal(signal.SIGSTOP),
              1.5, lambda: procs["cache"].send_signal(signal.SIGCONT))
        # Slowed: every chunk on the cache's connection held 100 ms.
        phase("slow_100ms_1.5s", lambda: setattr(proxy, "delay_s", 0.1), 1.5,
              lambda: setattr(proxy, "delay_s", 0.0))
        # Killed, and restarted 1 s later on the same port and file.
        phase("sigkill_restart_1s", procs["cache"].kill, 1.0, restart)
        t_after = time.monotonic()
        time.sleep(1.0)
        phases.append(("after", t_after, time.monotonic()))
    finally:
        fleet.join()
    rows = fleet.predicts
    failed = [r for r in rows if not r[1]]
    fallbacks = [r for r in rows if r[1] and r[4]]
    figures = {"predicts_sent": len(rows), "answered": len(rows) - len(failed),
               "failed": len(failed),
               "fallback_share": round(len(fallbacks) / max(1, len(rows)), 3),
               "hit_share": round(sum(r[3] for r in rows) / max(1, len(rows)), 3),
               "slowest_predict_s": round(max(r[6] for r in rows), 3),
               "seconds_back_to_hits": {k: None if v is None else round(v, 2)
                                        for k, v in back.items()},
               "fallback_share_by_phase": {
                   name: round(sum(r[4] for r in rows if t0 <= r[0] < t1) /
                               max(1, sum(1 for r in rows if t0 <= r[0] < t1)), 3)
                   for name, t0, t1 in phases},
               "episodes": len(fleet.episodes)}
    print("faults:", json.dumps(figures))
    if os.environ.get("AC_FAULTS_REPORT"):
        with open(os.environ["AC_FAULTS_REPORT"], "w") as f:
            json.dump(figures, f, indent=1)
    assert not failed, failed[:5]
    assert fallbacks, "the outages never showed as cache.fallback"
    assert all(r[5] == N for r in fallbacks)
    assert all(v is not None for v in back.values()), back
    assert procs["policy"].poll() is None  # never restarted
    # Every episode ended whole or not at all: what its robot was told
    # committed is committed, and nothing is committed in part.
    committed = 0
    for episode_id, staged, result in fleet.episodes:
        state = cache_episode(cache_port, episode_id)
        told = not isinstance(result, str) and result.cache_entries > 0
        whole = not isinstance(state, str) and state.state == state.STATE_COMMITTED
        if told:
            committed += 1
            assert whole and result.cache_entries == len(staged), (episode_id, state)
        if whole:
            assert state.entries == len(staged), (episode_id, result, state)
    assert committed > 0


def test_sigterm_drains_the_predicts_in_flight(tmp_path):
    policy, target = start_policy_server(
        BUILD, tmp_path, "--cache=none", "--max_queue_delay_us=200000",
        "--drain_grace_ms=3000")
    client = PolicyClient(target, timeout_s=5.0, retries=0)
    wait_until_answering(client)
    results, lock, stop = [], threading.Lock(), threading.Event()

    def robot(i):
        n = 0
        while not stop.is_set():
            # A new episode each call: the batcher expects more robots than
            # come and holds each batch for --max_queue_delay_us.
            n += 1
            t0 = time.monotonic()
            try:
                client.predict(f"ep-{i}-{n}", f"arm-{i}", 0, scene(i))
                code = "OK"
            except ActionCacheError as e:
                code = e.code
            with lock:
                results.append((t0, time.monotonic(), code))
            if code != "OK":
                return
    threads = [threading.Thread(target=robot, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    time.sleep(1.0)
    sent = time.monotonic()
    policy.send_signal(signal.SIGTERM)
    rc = policy.wait(timeout=15)
    exited = time.monotonic() - sent
    stop.set()
    for t in threads:
        t.join(timeout=10)
    codes = {r[2] for r in results}
    # Sent well before the signal and answered after it: held by the server
    # (batching waits up to 200 ms) when the drain began.
    in_flight = [r for r in results if r[0] < sent - 0.05 and r[1] > sent]
    print(f"drain: {len(results)} Predicts, {len(in_flight)} in flight at SIGTERM, "
          f"exit {rc} after {exited:.2f} s, codes {sorted(codes)}")
    assert rc == 0
    # --drain_grace_ms bounds it (idle client connections hold the
    # shutdown until then).
    assert exited < 3.0 + 2.0
    assert codes <= {"OK", "UNAVAILABLE"}, [
        (round(r[0] - sent, 3), round(r[1] - sent, 3), r[2]) for r in results if r[2] != "OK"]
    assert in_flight and all(r[2] == "OK" for r in in_flight), in_flight
