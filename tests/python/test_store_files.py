"""cache_service on damaged store files, against the real binary on
127.0.0.1: a truncated file, a block of garbage inside it, one flipped bit
in a value, a WAL cut short after a SIGKILL, and a file that is no
database at all. Each either
refuses to start with a message that names the file, or recovers to the
last good commit and serves only what was committed, whole episodes only.
Needs AC_BUILD_DIR (ctest sets it)."""
import os
import signal

import grpc
import numpy as np
import pytest

from local_services import start, wait_for_port

BUILD = os.environ.get("AC_BUILD_DIR", "")
pytestmark = pytest.mark.skipif(not BUILD, reason="AC_BUILD_DIR not set")
DIM, EPISODES, STEPS = 16, 60, 3


def stubs():
    from actioncache.v1 import cache_service_pb2 as c, cache_service_pb2_grpc as cg
    from actioncache.v1 import tensor_pb2 as t
    return c, cg, t


def tensor(t, a):
    a = np.asarray(a, np.float32)
    return t.Tensor(shape=list(a.shape), dtype=t.DTYPE_FLOAT32, data=a.tobytes())


def key(e, s):
    return np.random.default_rng(e * 100 + s).standard_normal(DIM).astype(np.float32)


def serve(db, log):
    port_file = f"{db}.port"
    if os.path.exists(port_file):
        os.remove(port_file)
    proc = start([f"{BUILD}/cache_service/cache_service", "--listen=127.0.0.1:0",
                  f"--port_file={port_file}", f"--db_path={db}"], log)
    return proc, port_file


def connect(port_file, proc):
    c, cg, _ = stubs()
    stub = cg.CacheServiceStub(grpc.insecure_channel(
        f"127.0.0.1:{wait_for_port(port_file, proc)}"))
    for _ in range(100):  # recovery runs after the port opens
        try:
            stub.ListNamespaces(c.ListNamespacesRequest(), timeout=2)
            return stub
        except grpc.RpcError as e:
            if e.code() != grpc.StatusCode.UNAVAILABLE or proc.poll() is not None:
                raise
    raise RuntimeError("never served")


def fill(tmp_path, stop_signal):
    """A store of EPISODES committed episodes; the server is then stopped."""
    c, _, t = stubs()
    db = str(tmp_path / "cache.db")
    proc, port_file = serve(db, tmp_path / "fill.log")
    stub = connect(port_file, proc)
    stub.CreateNamespace(c.CreateNamespaceRequest(name="ns", config=c.NamespaceConfig(
        key_space_fingerprint="fp", key_dim=DIM, value_shape=[2], tau_levels=[0.9],
        capacity=100000, default_t_hit=0.9)))
    for e in range(EPISODES):
        ep = f"ep-{e}"
        stub.OpenEpisode(c.OpenEpisodeRequest(namespace_name="ns", key_space_fingerprint="fp",
                                              episode_id=ep, robot_id="arm"))
        stub.Stage(c.StageRequest(namespace_name="ns", key_space_fingerprint="fp",
                                  episode_id=ep, robot_id="arm", entries=[
            c.StagedEntry(step=s, key=tensor(t, key(e, s)),
                          value=tensor(t, np.full((1, 2), e + s / 10, np.float32)))
            for s in range(STEPS)]))
        stub.Commit(c.CommitRequest(namespace_name="ns", episode_id=ep, robot_id="arm",
                                    request_id=ep))
    proc.send_signal(stop_signal)
    proc.wait(timeout=20)
    return db


def check_served(stub):
    """Whole episodes only, each step's value exactly what was committed;
    returns the visible episodes' numbers."""
    c, _, t = stubs()
    visible = []
    for e in range(EPISODES):
        seen = 0
        for s in range(STEPS):
            r = stub.Lookup(c.LookupRequest(
                namespace_name="ns", key_space_fingerprint="fp", key=tensor(t, key(e, s)),
                options=c.LookupOptions(t_hit=0.9999, read_only=True)), timeout=5)
            if r.hit:
                seen += 1
                got = np.frombuffer(r.value.data, np.float32)
                assert np.array_equal(got, np.full(2, e + s / 10, np.float32)), (e, s, got)
        assert seen in (0, STEPS), f"episode {e}: {seen} of {STEPS} steps visible"
        if seen == STEPS:
            visible.append(e)
    return visible


def outcome(db, tmp_path):
    """('refused', log) or ('served', visible episodes)."""
    proc, port_file = serve(db, tmp_path / "restart.log")
    try:
        stub = connect(port_file, proc)
        return "served", check_served(stub)
    except (RuntimeError, grpc.RpcError):
        proc.wait(timeout=20)
        return "refused", open(tmp_path / "restart.log").read()
    finally:
        if proc.poll() is None:
            proc.terminate()
            proc.wait(timeout=20)


def test_an_intact_store_serves_every_episode(tmp_path):
    db = fill(tmp_path, signal.SIGTERM)
    assert outcome(db, tmp_path) == ("served", list(range(EPISODES)))


def test_a_truncated_store_refuses_to_start_and_says_why(tmp_path):
    db = fill(tmp_path, signal.SIGTERM)
    size = os.path.getsize(db)
    with open(db, "r+b") as f:
        f.truncate(size // 2)
    kind, detail = outcome(db, tmp_path)
    assert kind == "refused", detail
    assert "corrupted" in detail and db in detail, detail


def test_garbage_inside_the_store_is_refused_or_never_served(tmp_path):
    db = fill(tmp_path, signal.SIGTERM)
    size = os.path.getsize(db)
    with open(db, "r+b") as f:
        f.seek(size // 2 - 4096)
        f.write(np.random.default_rng(1).bytes(4096))
    kind, detail = outcome(db, tmp_path)
    print(f"store files: garbage block: {kind}")
    if kind == "refused":
        assert "corrupted" in detail, detail
    # "served" went through check_served: whole episodes, right values.


def test_a_flipped_bit_in_a_value_is_refused_not_served(tmp_path):
    """SQLite's page checks accept it; the entry's checksum does not."""
    db = fill(tmp_path, signal.SIGTERM)
    data = bytearray(open(db, "rb").read())
    value = np.full(2, 30 + 1 / 10, np.float32).tobytes()  # episode 30, step 1
    assert data.count(value) == 1
    data[data.find(value) + 2] ^= 0x10
    open(db, "wb").write(bytes(data))
    kind, detail = outcome(db, tmp_path)
    assert kind == "refused", detail
    print("store files: flipped bit:", detail.strip().splitlines()[-1])
    assert "corrupted" in detail and db in detail and "checksum" in detail, detail


def test_a_file_that_is_no_database_is_refused(tmp_path):
    db = str(tmp_path / "cache.db")
    with open(db, "wb") as f:
        f.write(np.random.default_rng(2).bytes(64 * 1024))
    kind, detail = outcome(db, tmp_path)
    assert kind == "refused" and "corrupted" in detail, detail


def test_a_cut_wal_recovers_to_the_last_good_commit(tmp_path):
    db = fill(tmp_path, signal.SIGKILL)  # the commits are in the WAL
    wal = db + "-wal"
    size = os.path.getsize(wal)
    assert size > 0
    with open(wal, "r+b") as f:
        f.truncate(size // 2)
    kind, visible = outcome(db, tmp_path)
    print(f"store files: WAL cut to half: {kind}, {len(visible)} of {EPISODES} episodes")
    assert kind == "served", visible
    # A prefix of the commits survives, each whole (check_served).
    assert visible == list(range(len(visible))) and len(visible) < EPISODES, visible
