"""Hostile clients against the real binaries on 127.0.0.1, with bearer
tokens on: what the metrics and health ports reveal, a flood of
concurrent Predicts on one connection, and many connections that send
half a handshake and then nothing. (Wrong roles and robots acting for
others are in tests/integration/auth_integration_test.cc.) Needs
AC_BUILD_DIR (ctest sets it)."""
import os
import socket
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
    codes = {}
    for c in calls:
        try:
            c.result()
            code = "OK"
        except grpc.RpcError as e:
            code = e.code().name
        codes[code] = codes.get(code, 0) + 1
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
