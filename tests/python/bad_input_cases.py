"""The bad-input table: every RPC of both services with malformed,
oversized, unknown or out-of-range input, and the status code each gets.

test_bad_input.py sends every case to the real binaries and checks the
code, and that nothing reached the model or the store. The table is also
the status-code section of docs/RELIABILITY.md:

  python3 tests/python/bad_input_cases.py --write   # regenerate the docs
  python3 tests/python/bad_input_cases.py --check   # fail if they differ

A case's request is built from a Ctx, the state the test set up: a
namespace `ns` bound to fingerprint `fp` (key_dim 4, value [1, 2, 3]),
an episode `ep-open` of robot `arm-1` with step 0 staged, an episode
`ep-done` committed, and on the policy server an episode `pe-open` of
`arm-1`."""
import argparse
import io
import os
import sys
from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DOC = os.path.join(ROOT, "docs", "RELIABILITY.md")
BEGIN, END = "<!-- bad-input-table begin -->", "<!-- bad-input-table end -->"

F32, U8, UNSPEC, I64 = 1, 5, 0, 7


@dataclass
class Ctx:
    c: object          # cache_service_pb2
    p: object          # policy_service_pb2
    t: object          # tensor_pb2
    ns: str = "ns"
    fp: str = "fp"
    key_dim: int = 4
    value_shape: tuple = (1, 2, 3)  # [len(tau_levels)] + [H, A]

    def tensor(self, array=None, shape=None, dtype=F32, data=None):
        a = None if array is None else np.asarray(array)
        return self.t.Tensor(
            shape=list(a.shape if shape is None else shape), dtype=dtype,
            data=a.tobytes() if data is None else data)

    def key(self, values=(1, 0, 0, 0), **kw):
        return self.tensor(np.asarray(values, np.float32), **kw)

    def value(self, fill=0.5, shape=None):
        return self.tensor(np.full(shape or self.value_shape, fill, np.float32))

    def entry(self, step=1, key=None, value=None):
        return self.c.StagedEntry(step=step, key=key or self.key(),
                                  value=value or self.value())

    def config(self, **kw):
        base = dict(key_space_fingerprint=self.fp, key_dim=self.key_dim,
                    value_shape=[2, 3], tau_levels=[0.9], capacity=10,
                    default_t_hit=0.9)
        base.update(kw)
        return self.c.NamespaceConfig(**base)

    def lookup(self, key=None, ns=None, fp=None, **options):
        return self.c.LookupRequest(
            namespace_name=self.ns if ns is None else ns,
            key_space_fingerprint=self.fp if fp is None else fp,
            key=key or self.key(), options=self.c.LookupOptions(**options))

    def stage(self, entries=None, episode="ep-open", robot="arm-1", fp=None):
        return self.c.StageRequest(
            namespace_name=self.ns, key_space_fingerprint=self.fp if fp is None else fp,
            episode_id=episode, robot_id=robot,
            entries=[self.entry()] if entries is None else entries)

    def open(self, episode="ep-new", robot="arm-1", fp=None, ns=None, task=""):
        return self.c.OpenEpisodeRequest(
            namespace_name=self.ns if ns is None else ns,
            key_space_fingerprint=self.fp if fp is None else fp,
            episode_id=episode, robot_id=robot, task=task)

    # The policy server's test model: state float32 [4], camera uint8 [8, 8, 3].
    def obs(self, state=None, camera=None, jpeg=None):
        o = self.p.Observation(instruction="press the red button")
        o.tensors["state"].CopyFrom(
            state or self.tensor(np.zeros(4, np.float32)))
        if jpeg is None:
            o.tensors["camera"].CopyFrom(
                camera or self.tensor(np.zeros((8, 8, 3), np.uint8), dtype=U8))
        else:
            o.jpeg_images["camera"] = jpeg
        return o

    def predict(self, obs=None, episode="pe-open", robot="arm-1", **options):
        return self.p.PredictRequest(
            episode_id=episode, robot_id=robot, step=1, observation=obs or self.obs(),
            options=self.p.PredictOptions(**options))


def jpeg(size=(8, 8)):
    from PIL import Image
    out = io.BytesIO()
    Image.new("RGB", size, (200, 10, 10)).save(out, format="JPEG")
    return out.getvalue()


def jpeg_bomb():
    """An 8x8 JPEG whose frame header claims 65,000 x 65,000 pixels."""
    data = bytearray(jpeg())
    sof = data.find(b"\xff\xc0")
    data[sof + 5:sof + 9] = (65000).to_bytes(2, "big") * 2
    return bytes(data)


@dataclass
class Case:
    service: str   # "cache" or "policy"
    rpc: str
    what: str      # the input, as the docs list it
    code: str      # grpc.StatusCode name
    request: Callable[[Ctx], object]
    # Reaches the model although it fails (the key is computed from the
    # model's embedding); documented in the table.
    reaches_model: bool = False
    check: Optional[Callable[[object], bool]] = None  # for OK answers
    # A server-streaming RPC: the code is the first message's or the error.
    streaming: bool = False


def _cache_cases():
    S = "cache"
    big = 17 << 20  # over the default --max_message_bytes (16 MiB)
    return [
        Case(S, "CreateNamespace", "empty name", "INVALID_ARGUMENT",
             lambda x: x.c.CreateNamespaceRequest(name="", config=x.config())),
        Case(S, "CreateNamespace", "non-ASCII name", "INVALID_ARGUMENT",
             lambda x: x.c.CreateNamespaceRequest(name="n\u00e9", config=x.config())),
        Case(S, "CreateNamespace", "65-character name", "INVALID_ARGUMENT",
             lambda x: x.c.CreateNamespaceRequest(name="a" * 65, config=x.config())),
        Case(S, "CreateNamespace", "key_dim 0", "INVALID_ARGUMENT",
             lambda x: x.c.CreateNamespaceRequest(name="n2", config=x.config(key_dim=0))),
        Case(S, "CreateNamespace", "key_dim 65,537", "INVALID_ARGUMENT",
             lambda x: x.c.CreateNamespaceRequest(name="n2", config=x.config(key_dim=65537))),
        Case(S, "CreateNamespace", "negative value dim", "INVALID_ARGUMENT",
             lambda x: x.c.CreateNamespaceRequest(name="n2", config=x.config(value_shape=[2, -3]))),
        Case(S, "CreateNamespace", "zero value dim", "INVALID_ARGUMENT",
             lambda x: x.c.CreateNamespaceRequest(name="n2", config=x.config(value_shape=[0, 3]))),
        Case(S, "CreateNamespace", "value shape whose product overflows", "INVALID_ARGUMENT",
             lambda x: x.c.CreateNamespaceRequest(name="n2", config=x.config(value_shape=[1 << 40, 1 << 40]))),
        Case(S, "CreateNamespace", "no tau level", "INVALID_ARGUMENT",
             lambda x: x.c.CreateNamespaceRequest(name="n2", config=x.config(tau_levels=[]))),
        Case(S, "CreateNamespace", "tau level NaN", "INVALID_ARGUMENT",
             lambda x: x.c.CreateNamespaceRequest(name="n2", config=x.config(tau_levels=[float("nan")]))),
        Case(S, "CreateNamespace", "capacity 0", "INVALID_ARGUMENT",
             lambda x: x.c.CreateNamespaceRequest(name="n2", config=x.config(capacity=0))),
        Case(S, "CreateNamespace", "default T_hit 1.5", "INVALID_ARGUMENT",
             lambda x: x.c.CreateNamespaceRequest(name="n2", config=x.config(default_t_hit=1.5))),
        Case(S, "CreateNamespace", "empty fingerprint", "INVALID_ARGUMENT",
             lambda x: x.c.CreateNamespaceRequest(name="n2", config=x.config(key_space_fingerprint=""))),
        Case(S, "CreateNamespace", "existing name, other config", "ALREADY_EXISTS",
             lambda x: x.c.CreateNamespaceRequest(name=x.ns, config=x.config(capacity=11))),
        Case(S, "GetNamespace", "empty name", "INVALID_ARGUMENT",
             lambda x: x.c.GetNamespaceRequest(name="")),
        Case(S, "GetNamespace", "unknown namespace", "NOT_FOUND",
             lambda x: x.c.GetNamespaceRequest(name="nope")),
        Case(S, "UpdateNamespace", "default T_hit 0", "INVALID_ARGUMENT",
             lambda x: x.c.UpdateNamespaceRequest(name=x.ns, default_t_hit=0.0)),
        Case(S, "UpdateNamespace", "capacity 0", "INVALID_ARGUMENT",
             lambda x: x.c.UpdateNamespaceRequest(name=x.ns, capacity=0)),
        Case(S, "UpdateNamespace", "unknown namespace", "NOT_FOUND",
             lambda x: x.c.UpdateNamespaceRequest(name="nope", capacity=5)),
        Case(S, "DropNamespace", "non-ASCII name", "INVALID_ARGUMENT",
             lambda x: x.c.DropNamespaceRequest(name="n\u00e9")),
        Case(S, "DropNamespace", "unknown namespace", "NOT_FOUND",
             lambda x: x.c.DropNamespaceRequest(name="nope")),
        Case(S, "Lookup", "shape that does not match the byte length", "INVALID_ARGUMENT",
             lambda x: x.lookup(key=x.key(shape=[5]))),
        Case(S, "Lookup", "dims whose product overflows", "INVALID_ARGUMENT",
             lambda x: x.lookup(key=x.key(shape=[1 << 62, 4]))),
        Case(S, "Lookup", "key [2^62] with no data (the byte count wraps to 0)",
             "INVALID_ARGUMENT", lambda x: x.lookup(key=x.tensor(shape=[1 << 62], data=b""))),
        Case(S, "Lookup", "negative dim", "INVALID_ARGUMENT",
             lambda x: x.lookup(key=x.key(shape=[-4]))),
        Case(S, "Lookup", "zero dim", "INVALID_ARGUMENT",
             lambda x: x.lookup(key=x.tensor(np.zeros(0, np.float32)))),
        Case(S, "Lookup", "wrong dtype (uint8)", "INVALID_ARGUMENT",
             lambda x: x.lookup(key=x.tensor(np.ones(4, np.uint8), dtype=U8))),
        Case(S, "Lookup", "dtype unspecified", "INVALID_ARGUMENT",
             lambda x: x.lookup(key=x.key(dtype=UNSPEC))),
        Case(S, "Lookup", "key of another length", "INVALID_ARGUMENT",
             lambda x: x.lookup(key=x.key((1, 0, 0)))),
        Case(S, "Lookup", "NaN in the key", "INVALID_ARGUMENT",
             lambda x: x.lookup(key=x.key((1, float("nan"), 0, 0)))),
        Case(S, "Lookup", "Inf in the key", "INVALID_ARGUMENT",
             lambda x: x.lookup(key=x.key((1, float("inf"), 0, 0)))),
        Case(S, "Lookup", "zero-norm key", "INVALID_ARGUMENT",
             lambda x: x.lookup(key=x.key((0, 0, 0, 0)))),
        Case(S, "Lookup", "T_hit override 0", "INVALID_ARGUMENT",
             lambda x: x.lookup(t_hit=0.0)),
        Case(S, "Lookup", "T_hit override 1.5", "INVALID_ARGUMENT",
             lambda x: x.lookup(t_hit=1.5)),
        Case(S, "Lookup", "T_hit override NaN", "INVALID_ARGUMENT",
             lambda x: x.lookup(t_hit=float("nan"))),
        Case(S, "Lookup", "wrong fingerprint", "FAILED_PRECONDITION",
             lambda x: x.lookup(fp="other")),
        Case(S, "Lookup", "empty namespace name", "INVALID_ARGUMENT",
             lambda x: x.lookup(ns="")),
        Case(S, "Lookup", "unknown namespace", "NOT_FOUND",
             lambda x: x.lookup(ns="nope")),
        Case(S, "Lookup", "message over --max_message_bytes", "RESOURCE_EXHAUSTED",
             lambda x: x.lookup(key=x.key(np.ones(big // 4, np.float32)))),
        Case(S, "LookupBatch", "no key", "INVALID_ARGUMENT",
             lambda x: x.c.LookupBatchRequest(namespace_name=x.ns, key_space_fingerprint=x.fp)),
        Case(S, "LookupBatch", "4,097 keys (over --max_batch_keys)", "RESOURCE_EXHAUSTED",
             lambda x: x.c.LookupBatchRequest(namespace_name=x.ns, key_space_fingerprint=x.fp,
                                              keys=[x.key()] * 4097)),
        Case(S, "LookupBatch", "steps not one per key", "INVALID_ARGUMENT",
             lambda x: x.c.LookupBatchRequest(
                 namespace_name=x.ns, key_space_fingerprint=x.fp, keys=[x.key()] * 2,
                 steps=[x.c.EpisodeStep(episode_id="ep-open", robot_id="arm-1")])),
        Case(S, "LookupBatch", "one NaN key among good ones", "INVALID_ARGUMENT",
             lambda x: x.c.LookupBatchRequest(
                 namespace_name=x.ns, key_space_fingerprint=x.fp,
                 keys=[x.key(), x.key((float("nan"), 0, 0, 0))])),
        Case(S, "OpenEpisode", "empty episode id", "INVALID_ARGUMENT",
             lambda x: x.open(episode="")),
        Case(S, "OpenEpisode", "129-character episode id", "INVALID_ARGUMENT",
             lambda x: x.open(episode="e" * 129)),
        Case(S, "OpenEpisode", "episode id with a control character", "INVALID_ARGUMENT",
             lambda x: x.open(episode="ep\n1")),
        Case(S, "OpenEpisode", "non-ASCII robot id", "INVALID_ARGUMENT",
             lambda x: x.open(robot="arm-\u00e9")),
        Case(S, "OpenEpisode", "129-character robot id", "INVALID_ARGUMENT",
             lambda x: x.open(robot="r" * 129)),
        Case(S, "OpenEpisode", "wrong fingerprint", "FAILED_PRECONDITION",
             lambda x: x.open(fp="other")),
        Case(S, "OpenEpisode", "unknown namespace", "NOT_FOUND",
             lambda x: x.open(ns="nope")),
        Case(S, "OpenEpisode", "an id another robot opened", "ALREADY_EXISTS",
             lambda x: x.open(episode="ep-open", robot="arm-2")),
        Case(S, "Stage", "no entry", "INVALID_ARGUMENT",
             lambda x: x.stage(entries=[])),
        Case(S, "Stage", "value of the wrong shape", "INVALID_ARGUMENT",
             lambda x: x.stage(entries=[x.entry(value=x.value(shape=(1, 3, 2)))])),
        Case(S, "Stage", "NaN in the value", "INVALID_ARGUMENT",
             lambda x: x.stage(entries=[x.entry(value=x.value(fill=float("nan")))])),
        Case(S, "Stage", "Inf in the key", "INVALID_ARGUMENT",
             lambda x: x.stage(entries=[x.entry(key=x.key((float("inf"), 0, 0, 0)))])),
        Case(S, "Stage", "value bytes short of its shape", "INVALID_ARGUMENT",
             lambda x: x.stage(entries=[x.entry(value=x.tensor(
                 np.zeros(5, np.float32), shape=[1, 2, 3]))])),
        Case(S, "Stage", "wrong fingerprint", "FAILED_PRECONDITION",
             lambda x: x.stage(fp="other")),
        Case(S, "Stage", "episode never opened", "NOT_FOUND",
             lambda x: x.stage(episode="never")),
        Case(S, "Stage", "another robot's episode", "PERMISSION_DENIED",
             lambda x: x.stage(robot="arm-2")),
        Case(S, "Stage", "an episode already committed", "FAILED_PRECONDITION",
             lambda x: x.stage(episode="ep-done")),
        Case(S, "Stage", "4,097 entries (over --max_episode_entries)", "RESOURCE_EXHAUSTED",
             lambda x: x.stage(entries=[x.entry(step=s) for s in range(1, 4098)])),
        Case(S, "Commit", "episode never opened", "NOT_FOUND",
             lambda x: x.c.CommitRequest(namespace_name=x.ns, episode_id="never", robot_id="arm-1")),
        Case(S, "Commit", "another robot's episode", "PERMISSION_DENIED",
             lambda x: x.c.CommitRequest(namespace_name=x.ns, episode_id="ep-open", robot_id="arm-2")),
        Case(S, "Commit", "empty episode id", "INVALID_ARGUMENT",
             lambda x: x.c.CommitRequest(namespace_name=x.ns, episode_id="", robot_id="arm-1")),
        Case(S, "Commit", "replay: the same request_id with another body", "OK",
             lambda x: x.c.CommitRequest(
                 namespace_name=x.ns, episode_id="ep-done", robot_id="arm-1",
                 request_id="r-done", expected_steps=x.c.StepSet(steps=[7, 8])),
             check=lambda r: r.replayed and r.committed_entries == 1),
        Case(S, "Abort", "a committed episode", "FAILED_PRECONDITION",
             lambda x: x.c.AbortRequest(namespace_name=x.ns, episode_id="ep-done", robot_id="arm-1",
                                        request_id="r-done")),
        Case(S, "Abort", "another robot's episode", "PERMISSION_DENIED",
             lambda x: x.c.AbortRequest(namespace_name=x.ns, episode_id="ep-open", robot_id="arm-2")),
        Case(S, "Abort", "episode never opened", "NOT_FOUND",
             lambda x: x.c.AbortRequest(namespace_name=x.ns, episode_id="never", robot_id="arm-1")),
        Case(S, "GetEpisode", "episode never opened", "NOT_FOUND",
             lambda x: x.c.GetEpisodeRequest(namespace_name=x.ns, episode_id="never")),
        Case(S, "GetEpisode", "non-ASCII episode id", "INVALID_ARGUMENT",
             lambda x: x.c.GetEpisodeRequest(namespace_name=x.ns, episode_id="\u00e9")),
        Case(S, "GetStats", "unknown namespace", "NOT_FOUND",
             lambda x: x.c.GetStatsRequest(namespace_name="nope")),
        Case(S, "GetStats", "empty namespace name", "INVALID_ARGUMENT",
             lambda x: x.c.GetStatsRequest(namespace_name="")),
        Case(S, "GetEntry", "unknown entry id", "NOT_FOUND",
             lambda x: x.c.GetEntryRequest(namespace_name=x.ns, entry_id=987654)),
        Case(S, "ListRobotStats", "unknown namespace", "NOT_FOUND",
             lambda x: x.c.ListRobotStatsRequest(namespace_name="nope")),
        Case(S, "Purge", "no filter", "INVALID_ARGUMENT",
             lambda x: x.c.PurgeRequest(namespace_name=x.ns)),
        Case(S, "Purge", "empty time range", "INVALID_ARGUMENT",
             lambda x: x.c.PurgeRequest(namespace_name=x.ns, committed_after_unix_ms=10,
                                        committed_before_unix_ms=5)),
        Case(S, "Purge", "unknown namespace", "NOT_FOUND",
             lambda x: x.c.PurgeRequest(namespace_name="nope", robot_id="arm-1")),
        Case(S, "WatchNamespace", "unknown namespace", "NOT_FOUND",
             lambda x: x.c.WatchNamespaceRequest(namespace_name="nope",
                                                 key_space_fingerprint=x.fp),
             streaming=True),
        Case(S, "WatchNamespace", "wrong fingerprint", "FAILED_PRECONDITION",
             lambda x: x.c.WatchNamespaceRequest(namespace_name=x.ns,
                                                 key_space_fingerprint="other"),
             streaming=True),
        Case(S, "WatchNamespace", "an epoch the service never had (a new snapshot)", "OK",
             lambda x: x.c.WatchNamespaceRequest(namespace_name=x.ns,
                                                 key_space_fingerprint=x.fp,
                                                 epoch=12345, sequence=99),
             check=lambda a: a.snapshot_begin and a.epoch != 12345, streaming=True),
        Case(S, "ReportLookups", "unknown namespace", "NOT_FOUND",
             lambda x: x.c.ReportLookupsRequest(namespace_name="nope",
                                                key_space_fingerprint=x.fp)),
        Case(S, "ReportLookups", "wrong fingerprint", "FAILED_PRECONDITION",
             lambda x: x.c.ReportLookupsRequest(namespace_name=x.ns,
                                                key_space_fingerprint="other")),
        Case(S, "ReportLookups", "episode id with a control character", "INVALID_ARGUMENT",
             lambda x: x.c.ReportLookupsRequest(
                 namespace_name=x.ns, key_space_fingerprint=x.fp,
                 lookups=[x.c.ReportedLookup(step=x.c.EpisodeStep(
                     episode_id="ep\x01", robot_id="arm-1"))])),
        Case(S, "ReportLookups", "65,537 lookups", "RESOURCE_EXHAUSTED",
             lambda x: x.c.ReportLookupsRequest(
                 namespace_name=x.ns, key_space_fingerprint=x.fp,
                 lookups=[x.c.ReportedLookup()] * 65537)),
    ]


def _policy_cases():
    S = "policy"
    big = 17 << 20
    return [
        Case(S, "StartEpisode", "empty episode id", "INVALID_ARGUMENT",
             lambda x: x.p.StartEpisodeRequest(episode_id="", robot_id="arm-1")),
        Case(S, "StartEpisode", "non-ASCII episode id", "INVALID_ARGUMENT",
             lambda x: x.p.StartEpisodeRequest(episode_id="\u00e9p", robot_id="arm-1")),
        Case(S, "StartEpisode", "129-character robot id", "INVALID_ARGUMENT",
             lambda x: x.p.StartEpisodeRequest(episode_id="pe-2", robot_id="r" * 129)),
        Case(S, "StartEpisode", "an id another robot started", "ALREADY_EXISTS",
             lambda x: x.p.StartEpisodeRequest(episode_id="pe-open", robot_id="arm-2")),
        Case(S, "Predict", "no state", "INVALID_ARGUMENT",
             lambda x: x.predict(obs=x.p.Observation(
                 tensors={"camera": x.tensor(np.zeros((8, 8, 3), np.uint8), dtype=U8)}))),
        Case(S, "Predict", "state of the wrong shape", "INVALID_ARGUMENT",
             lambda x: x.predict(obs=x.obs(state=x.tensor(np.zeros(5, np.float32))))),
        Case(S, "Predict", "state shape that does not match the byte length", "INVALID_ARGUMENT",
             lambda x: x.predict(obs=x.obs(state=x.tensor(np.zeros(4, np.float32), shape=[8])))),
        Case(S, "Predict", "state dims whose product overflows", "INVALID_ARGUMENT",
             lambda x: x.predict(obs=x.obs(state=x.tensor(np.zeros(4, np.float32),
                                                          shape=[1 << 62, 1 << 3])))),
        Case(S, "Predict", "state [2^62] with no data (the byte count wraps to 0)",
             "INVALID_ARGUMENT",
             lambda x: x.predict(obs=x.obs(state=x.tensor(shape=[1 << 62], data=b"")))),
        Case(S, "Predict", "negative state dim", "INVALID_ARGUMENT",
             lambda x: x.predict(obs=x.obs(state=x.tensor(np.zeros(4, np.float32), shape=[-4])))),
        Case(S, "Predict", "state as float64", "INVALID_ARGUMENT",
             lambda x: x.predict(obs=x.obs(state=x.tensor(np.zeros(4, np.float64), dtype=4)))),
        Case(S, "Predict", "NaN in the state", "INVALID_ARGUMENT",
             lambda x: x.predict(obs=x.obs(state=x.tensor(np.array([0, np.nan, 0, 0], np.float32))))),
        Case(S, "Predict", "Inf in the state", "INVALID_ARGUMENT",
             lambda x: x.predict(obs=x.obs(state=x.tensor(np.array([0, np.inf, 0, 0], np.float32))))),
        Case(S, "Predict", "finite state so large its cache key overflows (3e38)", "INVALID_ARGUMENT",
             lambda x: x.predict(obs=x.obs(state=x.tensor(np.full(4, 3e38, np.float32)))),
             reaches_model=True),
        Case(S, "Predict", "image of the wrong shape", "INVALID_ARGUMENT",
             lambda x: x.predict(obs=x.obs(camera=x.tensor(np.zeros((8, 9, 3), np.uint8), dtype=U8)))),
        Case(S, "Predict", "image as float32", "INVALID_ARGUMENT",
             lambda x: x.predict(obs=x.obs(camera=x.tensor(np.zeros((8, 8, 3), np.float32))))),
        Case(S, "Predict", "corrupt JPEG", "INVALID_ARGUMENT",
             lambda x: x.predict(obs=x.obs(jpeg=b"\xff\xd8\xff\xe0 not a jpeg"))),
        Case(S, "Predict", "JPEG bomb (header claims 65,000 x 65,000)", "INVALID_ARGUMENT",
             lambda x: x.predict(obs=x.obs(jpeg=jpeg_bomb()))),
        Case(S, "Predict", "JPEG of the wrong size", "INVALID_ARGUMENT",
             lambda x: x.predict(obs=x.obs(jpeg=jpeg((16, 16))))),
        Case(S, "Predict", "an image both raw and as JPEG", "INVALID_ARGUMENT",
             lambda x: x.predict(obs=_both(x))),
        Case(S, "Predict", "T_hit override 0", "INVALID_ARGUMENT",
             lambda x: x.predict(t_hit=0.0)),
        Case(S, "Predict", "T_hit override NaN", "INVALID_ARGUMENT",
             lambda x: x.predict(t_hit=float("nan"))),
        Case(S, "Predict", "N_hit -1", "INVALID_ARGUMENT",
             lambda x: x.predict(n_hit=-1)),
        Case(S, "Predict", "N_hit not a cached level (0 with --n_hit_levels=1)", "INVALID_ARGUMENT",
             lambda x: x.predict(n_hit=0)),
        Case(S, "Predict", "N_hit 99", "INVALID_ARGUMENT",
             lambda x: x.predict(n_hit=99)),
        Case(S, "Predict", "empty episode id", "INVALID_ARGUMENT",
             lambda x: x.predict(episode="")),
        Case(S, "Predict", "episode id with a control character", "INVALID_ARGUMENT",
             lambda x: x.predict(episode="pe\x01")),
        Case(S, "Predict", "non-ASCII robot id", "INVALID_ARGUMENT",
             lambda x: x.predict(robot="arm-\u00e9")),
        Case(S, "Predict", "message over --max_message_bytes", "RESOURCE_EXHAUSTED",
             lambda x: x.predict(obs=x.obs(state=x.tensor(np.zeros(big // 4, np.float32))))),
        Case(S, "EndEpisode", "outcome unspecified", "INVALID_ARGUMENT",
             lambda x: x.p.EndEpisodeRequest(episode_id="pe-open", robot_id="arm-1")),
        Case(S, "EndEpisode", "another robot's episode", "PERMISSION_DENIED",
             lambda x: x.p.EndEpisodeRequest(episode_id="pe-open", robot_id="arm-2",
                                             outcome=x.p.EPISODE_OUTCOME_FAILURE)),
        Case(S, "EndEpisode", "success naming steps of an unknown episode", "NOT_FOUND",
             lambda x: x.p.EndEpisodeRequest(episode_id="never", robot_id="arm-1",
                                             outcome=x.p.EPISODE_OUTCOME_SUCCESS,
                                             staged_steps=[1])),
        Case(S, "EndEpisode", "empty episode id", "INVALID_ARGUMENT",
             lambda x: x.p.EndEpisodeRequest(episode_id="", robot_id="arm-1",
                                             outcome=x.p.EPISODE_OUTCOME_FAILURE)),
    ]


def _both(x):
    o = x.obs(jpeg=jpeg())
    o.tensors["camera"].CopyFrom(x.tensor(np.zeros((8, 8, 3), np.uint8), dtype=U8))
    return o


def cases():
    return _cache_cases() + _policy_cases()


def render():
    rows = ["| service | RPC | input | status |", "|---|---|---|---|"]
    for k in cases():
        service = "cache_service" if k.service == "cache" else "policy_server"
        note = " (reaches the model: the key is computed from its embedding)" if k.reaches_model else ""
        rows.append(f"| {service} | {k.rpc} | {k.what}{note} | `{k.code}` |")
    return "\n".join(rows)


def doc_table():
    text = open(DOC).read()
    start, end = text.find(BEGIN), text.find(END)
    if start < 0 or end < 0:
        return None, text
    return text[start + len(BEGIN):end].strip(), text


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--write", action="store_true")
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args()
    current, text = doc_table()
    if args.write:
        start, end = text.find(BEGIN), text.find(END)
        open(DOC, "w").write(text[:start + len(BEGIN)] + "\n" + render() + "\n" + text[end:])
        return 0
    if current != render():
        print(f"{DOC}: the bad-input table is not current; run "
              "tests/python/bad_input_cases.py --write", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
