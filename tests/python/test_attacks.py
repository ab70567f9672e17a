"""Hostile clients against the real binaries on 127.0.0.1, with bearer
tokens on: what the metrics and health ports reveal, a flood of
concurrent Predicts on one connection, many connections that send half a
handshake and then nothing, and calls whose request body trickles in. (Wrong roles and robots acting for
others are in tests/integration/auth_integration_test.cc.) Needs
AC_BUILD_DIR (ctest sets it)."""
import os
import re
import socket
import threading
import time
import urllib.request

import grpc
import numpy as np
import pytest

from actioncache.client import ActionCacheError, PolicyClient
from local_services import (free_port, start_cache_service, start_policy_server,
                            wait_until_answering)

BUILD = os.environ.get("AC_BUILD_DIR", "")
pytestmark = pytest.mark.skipif(not BUILD, reason="AC_BUILD_DIR not set")
ROBOT_TOKEN = "robot-token-7c1d0f5e2b9a"
SERVER_TOKEN = "server-token-4e8a2c6f0d3b"
ROBOT, EPISODE = "arm-secret-42", "episode-secret-17"
INSTRUCTION = "open the drawer marked confidential"


@pytest.fixture(scope="module")
def stack(tmp_path_factory):
    d = tmp_path_factory.mktemp("attacks")
    tokens = d / "tokens"
    tokens.write_text(f"{ROBOT_TOKEN} {ROBOT} robot\n"
                      f"{SERVER_TOKEN} policy-0 policy_server\n")
    (d / "server.token").write_text(SERVER_TOKEN + "\n")
    ports = {"cache_metrics": free_port(), "policy_metrics": free_port(),
             "health": free_port()}
    cache, cache_port = start_cache_service(
        BUILD, d, f"--token_file={tokens}",
        f"--metrics_listen=127.0.0.1:{ports['cache_metrics']}")
    procs = [cache]
    try:
        policy, target = start_policy_server(
            BUILD, d, f"--cache=127.0.0.1:{cache_port}", "--cache_namespace=attacks",
            f"--cache_bearer_token_file={d}/server.token", f"--token_file={tokens}",
            "--max_queue=64", "--max_queue_delay_us=0",
            f"--metrics_listen=127.0.0.1:{ports['policy_metrics']}",
            f"--health_listen=127.0.0.1:{ports['health']}")
        procs.append(policy)
        client = PolicyClient(target, token=ROBOT_TOKEN)
        wait_until_answering(client)
        yield target, ports, procs, d
    finally:
        for p in procs:
            p.terminate()
            p.wait(timeout=20)


class TrickleProxy:
    """TCP on loopback to `upstream` that passes what the client sends
    `chunk` bytes every `every_s` (a slow sender); replies pass at once."""

    def __init__(self, upstream, chunk=64, every_s=0.05):
        self.upstream, self.chunk, self.every_s = upstream, chunk, every_s
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(128)
        self.port = self.sock.getsockname()[1]
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self):
        while True:
            try:
                client, _ = self.sock.accept()
                server = socket.create_connection(("127.0.0.1", self.upstream), 5)
            except OSError:
                return
            threading.Thread(target=self._pump, args=(client, server, self.chunk),
                             daemon=True).start()
            threading.Thread(target=self._pump, args=(server, client, 65536),
                             daemon=True).start()

    def _pump(self, src, dst, chunk):
        try:
            while True:
                data = src.recv(chunk)
                if not data:
                    break
                dst.sendall(data)
                if chunk == self.chunk:
                    time.sleep(self.every_s)
        except OSError:
            pass
        for sock in (src, dst):
            try:
                sock.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass

    def close(self):
        self.sock.close()


def proc_counts(pid):
    """(threads, open descriptors) of a process."""
    status = open(f"/proc/{pid}/status").read()
    return (int(re.search(r"^Threads:\s+(\d+)", status, re.MULTILINE).group(1)),
            len(os.listdir(f"/proc/{pid}/fd")))


def settled_counts(pid):
    """proc_counts once two samples 0.25 s apart agree (10 s at most), so
    connections an earlier test closed are gone from the baseline."""
    last = proc_counts(pid)
    for _ in range(40):
        time.sleep(0.25)
        now = proc_counts(pid)
        if now == last:
            break
        last = now
    return last


def encodes(port):
    page = urllib.request.urlopen(f"http://127.0.0.1:{port}/metrics", timeout=5).read().decode()
    m = re.search(r'^actioncache_predict_stage_seconds_count\{stage="encode"\} (\S+)$',
                  page, re.MULTILINE)
    return float(m.group(1)) if m else 0.0


def outcomes(calls):
    """How many of the call futures ended with each status code."""
    codes = {}
    for c in calls:
        try:
            c.result()
            code = "OK"
        except grpc.RpcError as e:
            code = e.code().name
        codes[code] = codes.get(code, 0) + 1
    return codes


def scene():
    return {"state": np.ones(4, np.float32), "camera": np.zeros((8, 8, 3), np.uint8)}


def test_metrics_logs_and_health_reveal_no_ids_instructions_or_tokens(stack):
    target, ports, _, d = stack
    client = PolicyClient(target, token=ROBOT_TOKEN)
    with client.episode(ROBOT, "press", episode_id=EPISODE) as ep:
        ep.predict(scene(), INSTRUCTION)
        ep.end(success=True)
    with pytest.raises(ActionCacheError) as refused:
        PolicyClient(target, token="not-" + ROBOT_TOKEN).policy_info()
    assert refused.value.code == "UNAUTHENTICATED"
    pages = [urllib.request.urlopen(f"http://127.0.0.1:{ports[k]}/metrics",
                                    timeout=5).read().decode()
             for k in ("cache_metrics", "policy_metrics")]
    assert all("actioncache_rpc_requests_total" in p for p in pages)
    for page in pages:
        for secret in (ROBOT_TOKEN, SERVER_TOKEN, ROBOT, EPISODE, INSTRUCTION):
            assert secret not in page, secret
    # Tokens never reach the logs either, not even a refused one.
    for log in ("cache.log", "policy.log"):
        text = (d / log).read_text()
        assert ROBOT_TOKEN not in text and SERVER_TOKEN not in text, log
    # The health-only port answers the health service and nothing else.
    from actioncache.v1 import policy_service_pb2 as pb, policy_service_pb2_grpc as pg
    stub = pg.PolicyServiceStub(grpc.insecure_channel(f"127.0.0.1:{ports['health']}"))
    with pytest.raises(grpc.RpcError) as other:
        stub.GetPolicyInfo(pb.GetPolicyInfoRequest(), timeout=5)
    assert other.value.code() == grpc.StatusCode.UNIMPLEMENTED


def test_a_flood_of_concurrent_predicts_is_refused_not_queued_forever(stack):
    target, _, procs, _ = stack
    from actioncache.v1 import policy_service_pb2 as pb, policy_service_pb2_grpc as pg
    channel = grpc.insecure_channel(target)  # one connection, many streams
    stub = pg.PolicyServiceStub(channel)
    obs = PolicyClient(target).observation(scene(), "press")
    meta = (("authorization", f"Bearer {ROBOT_TOKEN}"),)
    calls = [stub.Predict.future(pb.PredictRequest(
        episode_id=f"flood-{i}", robot_id=ROBOT, step=0, observation=obs),
        timeout=30, metadata=meta) for i in range(2000)]
    codes = outcomes(calls)
    print(f"flood: 2000 concurrent Predicts on one connection: {codes}")
    assert set(codes) <= {"OK", "RESOURCE_EXHAUSTED"}, codes
    assert codes.get("OK", 0) > 0
    assert all(p.poll() is None for p in procs)
    # Served as usual right after.
    p = PolicyClient(target, token=ROBOT_TOKEN).predict("after-flood", ROBOT, 0, scene())
    assert p.nfe > 0


def test_silent_and_half_open_connections_do_not_starve_robots(stack):
    target, _, procs, _ = stack
    host, port = target.split(":")
    held = []
    try:
        for i in range(200):
            s = socket.create_connection((host, int(port)), timeout=5)
            if i % 2:  # half of them send half the HTTP/2 preface, then stall
                s.sendall(b"PRI * HTTP/2.0\r\n")
            held.append(s)
        client = PolicyClient(target, token=ROBOT_TOKEN, timeout_s=5.0, retries=0)
        for step in range(5):
            assert client.predict("among-stalls", ROBOT, step, scene()).nfe > 0
    finally:
        for s in held:
            s.close()
    assert all(p.poll() is None for p in procs)


def test_request_bodies_that_trickle_in_hold_no_robot_back(stack):
    """32 calls whose 12 KB body arrives at 1.3 KB/s, past their 2 s
    deadline: each ends DEADLINE_EXCEEDED, none reaches the model, robots
    on their own connections are served meanwhile, and the server's
    threads and descriptors come back once the slow senders leave."""
    target, ports, procs, _ = stack
    policy = procs[1]
    host, port = target.split(":")
    from actioncache.v1 import policy_service_pb2 as pb, policy_service_pb2_grpc as pg
    robot = PolicyClient(target, token=ROBOT_TOKEN, timeout_s=5.0, retries=0)
    robot.predict("before-trickle", ROBOT, 0, scene())
    threads0, fds0 = settled_counts(policy.pid)
    proxy = TrickleProxy(int(port))
    big = {"state": np.ones(4, np.float32),
           "camera": np.random.default_rng(3).integers(0, 255, (64, 64, 3), np.uint8)}
    obs = PolicyClient(target).observation(big, "press")
    meta = (("authorization", f"Bearer {ROBOT_TOKEN}"),)
    channels, calls = [], []
    for i in range(32):  # one connection each
        channels.append(grpc.insecure_channel(f"127.0.0.1:{proxy.port}", options=[
            ("grpc.use_local_subchannel_pool", 1)]))
        calls.append(pg.PolicyServiceStub(channels[-1]).Predict.future(pb.PredictRequest(
            episode_id=f"trickle-{i}", robot_id=ROBOT, step=0, observation=obs),
            timeout=2.0, metadata=meta))
    model_before = encodes(ports["policy_metrics"])
    latencies = []
    try:
        for step in range(10):
            t0 = time.perf_counter()
            assert robot.predict("among-tricklers", ROBOT, step, scene()).nfe > 0
            latencies.append(time.perf_counter() - t0)
        held = proc_counts(policy.pid)
        codes = outcomes(calls)
    finally:
        for ch in channels:
            ch.close()
        proxy.close()
    model_calls = encodes(ports["policy_metrics"]) - model_before
    print(f"trickle: 32 slow senders: {codes}; robot Predicts p50 "
          f"{1e3 * float(np.median(latencies)):.1f} ms, max {1e3 * max(latencies):.1f} ms; "
          f"model calls {model_calls:.0f} for 10 robot Predicts")
    assert codes == {"DEADLINE_EXCEEDED": 32}, codes
    assert model_calls == 10  # the robot's, none of the slow senders'
    for _ in range(100):  # bounded: 10 s for the server to drop the connections
        threads, fds = proc_counts(policy.pid)
        if threads <= threads0 + 4 and fds <= fds0 + 2:
            break
        time.sleep(0.1)
    print(f"trickle: policy_server threads {threads0}, {held[0]} during, {threads} after; "
          f"descriptors {fds0}, {held[1]} during, {fds} after")
    assert threads <= threads0 + 4 and fds <= fds0 + 2, (threads0, threads, fds0, fds)
    assert all(p.poll() is None for p in procs)
