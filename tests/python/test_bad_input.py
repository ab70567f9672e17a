"""The bad-input table (bad_input_cases.py) against the real binaries on
127.0.0.1: every case gets its documented status code, and nothing it
sends reaches the model (policy_server's encode count, from /metrics) or
the store (cache_service's durable writes and counters). Needs
AC_BUILD_DIR (ctest sets it)."""
import os
import re
import sys
import time
import urllib.request

import grpc
import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bad_input_cases as table  # noqa: E402
from local_services import (free_port, start_cache_service,  # noqa: E402
                            start_policy_server)

BUILD = os.environ.get("AC_BUILD_DIR", "")
pytestmark = pytest.mark.skipif(not BUILD, reason="AC_BUILD_DIR not set")


class Services:
    def __init__(self, d):
        from actioncache.v1 import (cache_service_pb2, cache_service_pb2_grpc,
                                    policy_service_pb2, policy_service_pb2_grpc,
                                    tensor_pb2)
        self.ctx = table.Ctx(cache_service_pb2, policy_service_pb2, tensor_pb2)
        self.metrics = {"cache": free_port(), "policy": free_port()}
        cache, cache_port = start_cache_service(
            BUILD, d, f"--metrics_listen=127.0.0.1:{self.metrics['cache']}")
        self.procs = [cache]
        policy, policy_target = start_policy_server(
            BUILD, d, f"--cache=127.0.0.1:{cache_port}", "--cache_namespace=bad-input",
            "--max_queue_delay_us=0",
            f"--metrics_listen=127.0.0.1:{self.metrics['policy']}")
        self.procs.append(policy)
        opts = [("grpc.max_send_message_length", 64 << 20)]
        self.cache = cache_service_pb2_grpc.CacheServiceStub(
            grpc.insecure_channel(f"127.0.0.1:{cache_port}", options=opts))
        self.policy = policy_service_pb2_grpc.PolicyServiceStub(
            grpc.insecure_channel(policy_target, options=opts))
        self._wait_until_serving()
        self._set_up_state()

    def _wait_until_serving(self):
        p = self.ctx.p
        for _ in range(200):  # at most 20 s
            try:
                self.policy.GetPolicyInfo(p.GetPolicyInfoRequest(), timeout=2)
                return
            except grpc.RpcError:
                time.sleep(0.1)
        raise RuntimeError("policy_server did not come up")

    def _set_up_state(self):
        x, c, p = self.ctx, self.ctx.c, self.ctx.p
        self.cache.CreateNamespace(c.CreateNamespaceRequest(name=x.ns, config=x.config()))
        self.cache.OpenEpisode(x.open(episode="ep-open"))
        self.cache.Stage(x.stage(entries=[x.entry(step=0)]))
        self.cache.OpenEpisode(x.open(episode="ep-done"))
        self.cache.Stage(x.stage(episode="ep-done", entries=[x.entry(step=0)]))
        self.cache.Commit(c.CommitRequest(namespace_name=x.ns, episode_id="ep-done",
                                          robot_id="arm-1", request_id="r-done"))
        self.policy.StartEpisode(p.StartEpisodeRequest(episode_id="pe-open", robot_id="arm-1"))
        self.policy.Predict(x.predict())  # the model has run once

    def scrape(self, service):
        url = f"http://127.0.0.1:{self.metrics[service]}/metrics"
        return urllib.request.urlopen(url, timeout=5).read().decode()

    def model_calls(self):
        m = re.search(r'^actioncache_predict_stage_seconds_count\{stage="encode"\} (\S+)$',
                      self.scrape("policy"), re.MULTILINE)
        return float(m.group(1)) if m else 0.0

    def store_state(self):
        """Durable writes so far, and every namespace's counters."""
        text = self.scrape("cache")
        writes = sum(float(v) for v in re.findall(
            r"^actioncache_store_write_seconds_count\{[^}]*\} (\S+)$", text, re.MULTILINE))
        stats = self.cache.GetStats(self.ctx.c.GetStatsRequest(namespace_name=self.ctx.ns))
        return writes, stats.SerializeToString()

    def close(self):
        for proc in reversed(self.procs):
            proc.terminate()
            proc.wait(timeout=20)


@pytest.fixture(scope="module")
def services(tmp_path_factory):
    s = Services(tmp_path_factory.mktemp("bad-input"))
    try:
        yield s
    finally:
        s.close()


def _id(case):
    return f"{case.service}-{case.rpc}-{case.what}".replace(" ", "_")


@pytest.mark.parametrize("case", table.cases(), ids=_id)
def test_bad_input_gets_its_code_and_reaches_nothing(services, case):
    stub = services.cache if case.service == "cache" else services.policy
    request = case.request(services.ctx)
    model_before, store_before = services.model_calls(), services.store_state()
    try:
        answer = getattr(stub, case.rpc)(request, timeout=10)
        if case.streaming:
            stream, answer = answer, next(answer)
            stream.cancel()
        code = "OK"
    except grpc.RpcError as e:
        answer, code = None, e.code().name
        assert e.code() != grpc.StatusCode.INTERNAL, e.details()
    assert code == case.code, (answer if answer is not None else "")
    if case.check:
        assert case.check(answer), answer
    assert services.store_state() == store_before
    if not case.reaches_model:
        assert services.model_calls() == model_before


def test_the_services_survive_the_whole_table(services):
    for proc in services.procs:
        assert proc.poll() is None
    x = services.ctx
    answer = services.policy.Predict(x.predict(), timeout=10)
    assert answer.cache.nfe > 0
    assert services.cache.Lookup(x.lookup(), timeout=10).entry_id > 0


def test_the_docs_list_the_table():
    current, _ = table.doc_table()
    assert current == table.render(), (
        "docs/RELIABILITY.md differs: run tests/python/bad_input_cases.py --write")
