"""LeRobot-shaped robot loops over PolicyClient.

LeRobotObservation maps a LeRobot observation dict to the server's
observation spec, by this rule:

  observation.state          -> the spec's float input named
                                "observation.state", else "state", else
                                its only non-image float input;
  observation.images.<cam>   -> the spec's image named
                                "observation.images.<cam>", else "<cam>";
                                LeRobot's float [3, H, W] images in [0, 1]
                                become uint8 [H, W, 3];
  task                       -> the instruction.

RobotLoop is an asynchronous control loop in the shape of LeRobot's
RobotClient: actions are executed from a queue at the control rate; when
the queue holds no more than `chunk_size_threshold` of a chunk, the
latest observation goes to the server on a worker thread, and the chunk
that comes back is merged by timestep: actions for steps already past are
dropped, overlapping ones combined by `aggregate` ("latest_only", or
"weighted_average": 0.3 old + 0.7 new, LeRobot's default weights), the
rest appended.

Thread-safety: a RobotLoop runs one episode at a time, from one thread
(its Predicts run on a helper thread it owns).
"""
import threading
import time
from typing import Callable, Dict, List, Optional, Tuple

import numpy as np

from actioncache.client import PolicyClient, Prediction

AGGREGATES = {
    "latest_only": lambda old, new: new,
    "weighted_average": lambda old, new: 0.3 * old + 0.7 * new,
}


def _to_hwc_uint8(image: np.ndarray) -> np.ndarray:
    a = np.asarray(image)
    if a.ndim == 3 and a.shape[0] == 3 and a.shape[2] != 3:
        a = np.transpose(a, (1, 2, 0))
    if a.dtype != np.uint8:
        a = np.clip(np.rint(a * 255.0), 0, 255).astype(np.uint8)
    return a


class LeRobotObservation:
    """Maps LeRobot observation dicts to the spec of `info` (PolicyInfo)."""

    def __init__(self, info):
        self.images = {s.name for s in info.observation_spec if s.is_image}
        floats = [s.name for s in info.observation_spec if not s.is_image]
        if "observation.state" in floats:
            self.state = "observation.state"
        elif "state" in floats:
            self.state = "state"
        else:
            self.state = floats[0] if len(floats) == 1 else None

    def __call__(self, observation: dict) -> Tuple[Dict[str, np.ndarray], str]:
        obs = {}
        for key, value in observation.items():
            if key == "observation.state":
                if self.state is None:
                    raise KeyError("the model has no single state input")
                obs[self.state] = np.asarray(value, dtype=np.float32)
            elif key.startswith("observation.images."):
                cam = key[len("observation.images."):]
                name = key if key in self.images else cam
                if name not in self.images:
                    raise KeyError(f"no model image for '{key}' "
                                   f"(the model's: {sorted(self.images)})")
                obs[name] = _to_hwc_uint8(value)
        return obs, str(observation.get("task", ""))


class RobotLoop:
    def __init__(self, client: PolicyClient, robot_id: str,
                 get_observation: Callable[[], dict],
                 send_action: Callable[[np.ndarray], None],
                 fps: float = 30.0, chunk_size_threshold: float = 0.5,
                 aggregate: str = "weighted_average"):
        self.client, self.robot_id = client, robot_id
        self.get_observation, self.send_action = get_observation, send_action
        self.period = 1.0 / fps
        self.threshold = chunk_size_threshold
        self.aggregate = AGGREGATES[aggregate]
        self.to_server = LeRobotObservation(client.policy_info())
        self.predictions: List[Prediction] = []

    def _merge(self, queue: List[Tuple[int, np.ndarray]], first: int,
               chunk: np.ndarray, now: int) -> List[Tuple[int, np.ndarray]]:
        held = dict(queue)
        for i, action in enumerate(chunk):
            t = first + i
            if t < now:
                continue
            held[t] = self.aggregate(held[t], action) if t in held else action
        return sorted(held.items(), key=lambda item: item[0])

    def run_episode(self, task: str, steps: int,
                    success: Optional[Callable[[], bool]] = None):
        """Runs `steps` control steps of one episode (bounded), then ends it
        with success() (failure if None). Returns EndEpisodeResponse."""
        queue: List[Tuple[int, np.ndarray]] = []
        lock = threading.Lock()
        pending: List[threading.Thread] = []
        with self.client.episode(self.robot_id, task) as ep:
            def ask(observation: dict, at: int) -> None:
                obs, instruction = self.to_server(observation)
                p = ep.predict(obs, instruction or task, step=at)
                with lock:
                    self.predictions.append(p)
                    queue[:] = self._merge(queue, at, p.actions, now[0])

            now = [0]
            chunk = None
            for t in range(steps):
                now[0] = t
                start = time.monotonic()
                with lock:
                    size = len(queue)
                busy = pending and pending[-1].is_alive()
                if not busy and (chunk is None or size <= self.threshold * chunk):
                    observation = dict(self.get_observation(), task=task)
                    worker = threading.Thread(target=ask, args=(observation, t))
                    worker.start()
                    pending.append(worker)
                    if chunk is None:  # the first chunk: wait for it
                        worker.join()
                        chunk = len(queue)
                with lock:
                    while queue and queue[0][0] < t:
                        queue.pop(0)
                    action = queue.pop(0)[1] if queue and queue[0][0] == t else None
                if action is not None:
                    self.send_action(action)
                time.sleep(max(0.0, self.period - (time.monotonic() - start)))
            for w in pending:
                w.join()
            return ep.end(success=bool(success and success()))
