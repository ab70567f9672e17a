"""actioncache.lerobot: the observation mapping rule, the chunk merge, and
a RobotLoop episode against the real binaries (fixture in test_client)."""
import types

import numpy as np
import pytest

from actioncache.client import PolicyClient
from actioncache.lerobot import AGGREGATES, LeRobotObservation, RobotLoop
from test_client import BUILD, scene, target  # noqa: F401 (fixture)


def _info(*specs):
    return types.SimpleNamespace(observation_spec=[
        types.SimpleNamespace(name=n, is_image=img) for n, img in specs])


def test_the_mapping_rule():
    m = LeRobotObservation(_info(("state", False), ("wrist", True),
                                 ("observation.images.top", True)))
    image = np.full((3, 8, 8), 0.5, dtype=np.float32)  # LeRobot's CHW in [0, 1]
    obs, instruction = m({"observation.state": [1, 2, 3, 4],
                          "observation.images.wrist": image,
                          "observation.images.top": np.zeros((8, 8, 3), np.uint8),
                          "task": "open the drawer"})
    assert instruction == "open the drawer"
    assert obs["state"].dtype == np.float32
    assert obs["wrist"].shape == (8, 8, 3) and obs["wrist"].dtype == np.uint8
    assert obs["wrist"][0, 0, 0] == 128
    assert "observation.images.top" in obs
    with pytest.raises(KeyError):
        m({"observation.images.side": image})


def _loop(aggregate):
    loop = RobotLoop.__new__(RobotLoop)  # the merge alone, no server
    loop.aggregate = AGGREGATES[aggregate]
    return loop


def test_chunks_merge_by_timestep():
    queue = [(2, np.array([1.0])), (3, np.array([1.0]))]
    chunk = np.array([[9.0], [2.0], [2.0], [2.0]])  # for steps 1..4
    merged = _loop("weighted_average")._merge(queue, 1, chunk, now=2)
    assert [t for t, _ in merged] == [2, 3, 4]        # step 1 is past
    assert merged[0][1][0] == pytest.approx(0.3 * 1 + 0.7 * 2)
    assert merged[2][1][0] == 2.0                      # new step, appended
    latest = _loop("latest_only")._merge(queue, 1, chunk, now=2)
    assert latest[0][1][0] == 2.0


@pytest.mark.skipif(not BUILD, reason="AC_BUILD_DIR not set")
def test_a_robot_loop_runs_an_episode(target):  # noqa: F811
    sent = []
    loop = RobotLoop(PolicyClient(target), "arm-loop",
                     get_observation=lambda: {
                         "observation.state": scene(len(sent))["state"],
                         "observation.images.camera": scene(0)["camera"]},
                     send_action=sent.append, fps=200.0,
                     aggregate="latest_only")
    end = loop.run_episode("press the red button", steps=12,
                           success=lambda: True)
    assert len(sent) >= 4                  # at least the first chunk
    assert all(a.shape == (2,) for a in sent)
    assert len(loop.predictions) >= 1
    assert end.cache_entries == sum(p.staged for p in loop.predictions)
