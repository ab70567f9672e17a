"""actioncache.client against the real binaries on 127.0.0.1: a
cache_service and a policy_server serving the Python test policy
(tests/models/make_python_policy.py). Needs AC_BUILD_DIR (ctest sets it)."""
import os

import numpy as np
import pytest

from actioncache.client import ActionCacheError, PolicyClient
from local_services import (start_cache_service, start_policy_server,
                            wait_until_answering)

BUILD = os.environ.get("AC_BUILD_DIR", "")
pytestmark = pytest.mark.skipif(not BUILD, reason="AC_BUILD_DIR not set")


@pytest.fixture(scope="module")
def target(tmp_path_factory):
    d = tmp_path_factory.mktemp("services")
    cache, cache_port = start_cache_service(BUILD, d)
    procs = [cache]
    try:
        policy, address = start_policy_server(
            BUILD, d, f"--cache=127.0.0.1:{cache_port}",
            "--cache_namespace=python-client", "--t_hit=0.9999",
            "--max_queue_delay_us=0")
        procs.append(policy)
        client = PolicyClient(address)
        wait_until_answering(client)
        yield address
    finally:
        for p in procs:
            p.terminate()
            p.wait(timeout=20)


def scene(seed):
    rng = np.random.default_rng(seed)
    return {"state": rng.standard_normal(4).astype(np.float32),
            "camera": rng.integers(0, 256, (8, 8, 3), dtype=np.uint8)}


def test_policy_info_describes_the_model(target):
    info = PolicyClient(target).policy_info()
    assert info.model_name == "python-test-policy"
    assert [s.name for s in info.observation_spec] == ["state", "camera"]


def test_an_episode_commits_on_success_and_then_hits(target):
    client = PolicyClient(target)
    with client.episode("arm-1", "press") as ep:
        first = [ep.predict(scene(s), "press the red button") for s in range(3)]
        end = ep.end(success=True)
    assert all(not p.hit and p.staged and p.nfe == 10 for p in first)
    assert first[0].actions.shape == (4, 2)
    assert first[0].actions.dtype == np.float32
    assert end.cache_entries == 3
    with client.episode("arm-2", "press") as ep:
        again = ep.predict(scene(1), "press the red button")
        ep.end(success=False)
    assert again.hit and again.nfe == 1 and again.similarity > 0.9999
    assert again.timing["total_us"] > 0


def test_an_exception_aborts_the_episode(target):
    client = PolicyClient(target)
    with pytest.raises(RuntimeError):
        with client.episode("arm-3") as ep:
            ep.predict(scene(10), "open the drawer")
            raise RuntimeError("the arm stalled")
    assert ep.ended is not None and ep.ended.cache_entries == 1  # discarded


def test_images_may_travel_as_jpeg(target):
    client = PolicyClient(target, jpeg_quality=95)
    with client.episode("arm-4") as ep:
        p = ep.predict(scene(20), "press the red button")
        ep.end(success=False)
    assert p.actions.shape == (4, 2) and not p.hit


def test_errors_name_their_status_code(target):
    client = PolicyClient(target)
    with client.episode("arm-5") as ep:
        bad = scene(30)
        bad["state"] = bad["state"][:3]
        with pytest.raises(ActionCacheError) as e:
            ep.predict(bad, "press")
        assert e.value.code == "INVALID_ARGUMENT"
        with pytest.raises(ActionCacheError) as e:
            client.end_episode(ep.episode_id, "arm-6", 1)
        assert e.value.code == "PERMISSION_DENIED"
        ep.end(success=False)
    with pytest.raises(ActionCacheError) as e:
        PolicyClient("127.0.0.1:1", timeout_s=0.5, retries=1).policy_info()
    assert e.value.code in ("UNAVAILABLE", "DEADLINE_EXCEEDED")
