"""A Python client for policy_server, numpy in and out.

    from actioncache.client import PolicyClient

    client = PolicyClient("127.0.0.1:50051")          # tls_ca=, token=
    info = client.policy_info()
    with client.episode("arm-3", "press_button") as ep:
        for step in range(100):
            p = ep.predict({"state": state, "camera": image},
                           "press the red button")
            p.actions          # numpy float32 [H, A]
            p.hit, p.nfe, p.similarity, p.timing["total_us"]
        ep.end(success=True)   # commits the staged steps

An episode left by an exception is ended as aborted. Observations are a
dict of numpy arrays named as the model's observation spec; with
jpeg_quality set, uint8 [H, W, 3] images travel as JPEG (python3-pil).

Every call has a deadline (timeout_s). StartEpisode, EndEpisode (with one
request id across attempts) and GetPolicyInfo are retried on UNAVAILABLE
with backoff; Predict is not, since a late action is a wrong one. Errors
raise ActionCacheError, whose .code names the gRPC status
("INVALID_ARGUMENT", "PERMISSION_DENIED", ...).

Thread-safety: a PolicyClient may be shared by threads; an Episode
belongs to one robot loop.
"""
import io
import time
import uuid
from typing import Dict, List, Optional

import grpc
import numpy as np

from actioncache.v1 import policy_service_pb2 as pb
from actioncache.v1 import policy_service_pb2_grpc as pb_grpc
from actioncache.v1 import tensor_pb2

_DTYPES = {
    np.dtype(np.float32): tensor_pb2.DTYPE_FLOAT32,
    np.dtype(np.float16): tensor_pb2.DTYPE_FLOAT16,
    np.dtype(np.float64): tensor_pb2.DTYPE_FLOAT64,
    np.dtype(np.uint8): tensor_pb2.DTYPE_UINT8,
    np.dtype(np.int32): tensor_pb2.DTYPE_INT32,
    np.dtype(np.int64): tensor_pb2.DTYPE_INT64,
    np.dtype(np.bool_): tensor_pb2.DTYPE_BOOL,
}
_OUTCOMES = {True: pb.EPISODE_OUTCOME_SUCCESS, False: pb.EPISODE_OUTCOME_FAILURE}


class ActionCacheError(Exception):
    """A failed call: .code is the gRPC status name, .details its text."""

    def __init__(self, code: str, details: str):
        super().__init__(f"{code}: {details}")
        self.code = code
        self.details = details


def _error(e: grpc.RpcError) -> ActionCacheError:
    return ActionCacheError(e.code().name, e.details() or "")


def encode_tensor(array: np.ndarray) -> tensor_pb2.Tensor:
    """A numpy array as the wire's Tensor (row-major, little-endian)."""
    a = np.ascontiguousarray(array)
    if a.dtype not in _DTYPES:
        raise ValueError(f"dtype {a.dtype} is not one the server takes")
    return tensor_pb2.Tensor(shape=list(a.shape), dtype=_DTYPES[a.dtype],
                             data=a.astype(a.dtype.newbyteorder("<")).tobytes())


def decode_actions(t: tensor_pb2.Tensor) -> np.ndarray:
    return np.frombuffer(t.data, dtype="<f4").reshape(tuple(t.shape)).copy()


def _jpeg(image: np.ndarray, quality: int) -> bytes:
    from PIL import Image
    out = io.BytesIO()
    Image.fromarray(image).save(out, format="JPEG", quality=quality)
    return out.getvalue()


class Prediction:
    """One Predict's answer: actions and what the cache did."""

    def __init__(self, r: pb.PredictResponse):
        self.actions = decode_actions(r.actions)
        c = r.cache
        self.hit, self.similarity, self.nfe = c.hit, c.similarity, c.nfe
        self.staged, self.fallback, self.entry_id = c.staged, c.fallback, c.entry_id
        # With a near cache: how stale its answer may be (0: current).
        self.replica_staleness_ms = c.replica_staleness_ms
        t = r.timing
        self.timing = {f: getattr(t, f) for f in (
            "encode_us", "key_projection_us", "lookup_us", "action_head_us",
            "queue_us", "total_us", "batch_size")}


class Episode:
    """One robot's episode; use through PolicyClient.episode."""

    def __init__(self, client: "PolicyClient", episode_id: str, robot_id: str):
        self.client, self.episode_id, self.robot_id = client, episode_id, robot_id
        self.step = 0
        self.staged_steps: List[int] = []
        self.ended: Optional[pb.EndEpisodeResponse] = None

    def predict(self, obs: Dict[str, np.ndarray], instruction: str = "",
                step: Optional[int] = None, **options) -> Prediction:
        """options: bypass_cache, read_only_cache, t_hit, n_hit, noise_seed."""
        step = self.step if step is None else step
        self.step = step + 1
        p = self.client.predict(self.episode_id, self.robot_id, step, obs,
                                instruction, **options)
        if p.staged:
            self.staged_steps.append(step)
        return p

    def end(self, success: bool, aborted: bool = False) -> pb.EndEpisodeResponse:
        outcome = pb.EPISODE_OUTCOME_ABORTED if aborted else _OUTCOMES[success]
        self.ended = self.client.end_episode(
            self.episode_id, self.robot_id, outcome,
            self.staged_steps if outcome == pb.EPISODE_OUTCOME_SUCCESS else [])
        return self.ended

    def __enter__(self) -> "Episode":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if self.ended is None:
            self.end(False, aborted=True)


class PolicyClient:
    def __init__(self, target: str, tls_ca: Optional[bytes] = None,
                 tls_cert: Optional[bytes] = None,
                 tls_key: Optional[bytes] = None, token: Optional[str] = None,
                 timeout_s: float = 5.0, retries: int = 4,
                 jpeg_quality: Optional[int] = None):
        """tls_*: PEM bytes (CA; client certificate and key for mTLS);
        token: a bearer token; jpeg_quality: send images as JPEG."""
        if tls_ca is not None:
            creds = grpc.ssl_channel_credentials(tls_ca, tls_key, tls_cert)
            self._channel = grpc.secure_channel(target, creds)
        else:
            self._channel = grpc.insecure_channel(target)
        self._stub = pb_grpc.PolicyServiceStub(self._channel)
        self._metadata = (("authorization", f"Bearer {token}"),) if token else ()
        self.timeout_s, self.retries = timeout_s, retries
        self.jpeg_quality = jpeg_quality
        self._info: Optional[pb.PolicyInfo] = None

    def close(self) -> None:
        self._channel.close()

    def _call(self, method, request, retry: bool):
        for attempt in range(self.retries + 1 if retry else 1):
            try:
                return method(request, timeout=self.timeout_s,
                              metadata=self._metadata)
            except grpc.RpcError as e:
                last = attempt == self.retries or not retry
                if e.code() != grpc.StatusCode.UNAVAILABLE or last:
                    raise _error(e) from None
                time.sleep(min(1.0, 0.05 * 2 ** attempt))
        raise AssertionError("unreachable")

    def policy_info(self) -> pb.PolicyInfo:
        info = self._call(self._stub.GetPolicyInfo, pb.GetPolicyInfoRequest(),
                          retry=True)
        self._info = info
        return info

    def episode(self, robot_id: str, task: str = "",
                episode_id: Optional[str] = None) -> Episode:
        episode_id = episode_id or f"{robot_id}-{uuid.uuid4().hex[:12]}"
        self._call(self._stub.StartEpisode, pb.StartEpisodeRequest(
            episode_id=episode_id, robot_id=robot_id, task=task), retry=True)
        return Episode(self, episode_id, robot_id)

    def observation(self, obs: Dict[str, np.ndarray],
                    instruction: str) -> pb.Observation:
        o = pb.Observation(instruction=instruction)
        for name, array in obs.items():
            a = np.asarray(array)
            if (self.jpeg_quality and a.dtype == np.uint8 and a.ndim == 3
                    and a.shape[2] == 3):
                o.jpeg_images[name] = _jpeg(a, self.jpeg_quality)
            else:
                o.tensors[name].CopyFrom(encode_tensor(a))
        return o

    def predict(self, episode_id: str, robot_id: str, step: int,
                obs: Dict[str, np.ndarray], instruction: str = "",
                **options) -> Prediction:
        req = pb.PredictRequest(episode_id=episode_id, robot_id=robot_id,
                                step=step,
                                observation=self.observation(obs, instruction),
                                options=pb.PredictOptions(**options))
        return Prediction(self._call(self._stub.Predict, req, retry=False))

    def end_episode(self, episode_id: str, robot_id: str, outcome: int,
                    staged_steps=()) -> pb.EndEpisodeResponse:
        req = pb.EndEpisodeRequest(
            episode_id=episode_id, robot_id=robot_id, outcome=outcome,
            request_id=f"{episode_id}-{uuid.uuid4().hex[:8]}",
            staged_steps=list(staged_steps))
        return self._call(self._stub.EndEpisode, req, retry=True)
