"""actioncache.export: the stage tracing, the KV convention, the server's
noise and Euler loop in Python, and the reference VLA's export against its
eager sampler."""
import pytest
import torch

from actioncache import export
from pi0_reference import Config, ReferenceVLA
from stages import PrefixStage, StepStage


def test_noise_is_the_servers():
    # The same golden values as flow_sampler_test's GaussianNoiseTest.
    golden = [1.3649922609329224, 0.14452122151851654, -0.39652398228645325,
              -0.22759631276130676, 0.0044985259883105755]
    assert export.gaussian_noise(7, 5).tolist() == golden


def test_grid_runs_both_ways():
    assert [export.grid_time("noise_at_0", 4, k) for k in range(5)] == \
        [0.0, 0.25, 0.5, 0.75, 1.0]
    assert [export.grid_time("noise_at_1", 4, k) for k in range(5)] == \
        [1.0, 0.75, 0.5, 0.25, 0.0]


def test_euler_of_a_constant_field_moves_by_its_sign():
    x = torch.zeros(2, 3, 4)
    one = lambda x, t: torch.ones_like(x)  # noqa: E731
    assert torch.allclose(export.euler_sample(one, x, "noise_at_0", 5),
                          torch.ones_like(x))
    assert torch.allclose(export.euler_sample(one, x, "noise_at_1", 5),
                          -torch.ones_like(x))


def _cond(**overrides):
    cond = {"key_source": torch.zeros(2, 8),
            "prefix_pad_mask": torch.ones(2, 5, dtype=torch.bool),
            "kv.0.k": torch.zeros(2, 1, 5, 4), "kv.0.v": torch.zeros(2, 1, 5, 4)}
    cond.update(overrides)
    return {k: v for k, v in cond.items() if v is not None}


def test_kv_convention_is_checked():
    export.check_condition_names(_cond())
    with pytest.raises(ValueError, match="prefix_pad_mask"):
        export.check_condition_names(_cond(prefix_pad_mask=None))
    with pytest.raises(ValueError, match="kv.<i>|must be"):
        export.check_condition_names(_cond(**{"kv.0.v": None,
                                              "kv.1.v": torch.zeros(2, 1, 5, 4)}))
    with pytest.raises(ValueError, match="L = 5"):
        export.check_condition_names(_cond(**{"kv.0.k": torch.zeros(2, 1, 6, 4)}))


def test_flatten_and_unflatten_are_inverse():
    pairs = [(torch.randn(1, 2, 3, 4), torch.randn(1, 2, 3, 4)) for _ in range(3)]
    flat = export.flatten_kv(pairs)
    assert sorted(flat) == ["kv.0.k", "kv.0.v", "kv.1.k", "kv.1.v",
                            "kv.2.k", "kv.2.v"]
    back = export.unflatten_kv(flat, 3)
    assert all(a is c and b is d for (a, b), (c, d) in zip(pairs, back))


def _reference(variant, convention, state_in_key=True):
    torch.manual_seed(0)
    cfg = Config(variant=variant, time_convention=convention, depth=2,
                 width=64, mlp=128, head_dim=16, vit_depth=1)
    model = ReferenceVLA(cfg).eval()
    gen = torch.Generator().manual_seed(1)

    def obs(batch):
        return {
            "observation.images.base": torch.randint(
                0, 256, (batch, 32, 32, 3), dtype=torch.uint8, generator=gen),
            "observation.state": torch.rand(batch, 6, generator=gen) - 0.5,
            "instruction_tokens": torch.randint(1, cfg.vocab_size,
                                                (batch, cfg.prompt_length),
                                                generator=gen),
            "instruction_mask": torch.arange(cfg.prompt_length)[None]
            < torch.tensor([[3], [9], [16], [1], [5]])[:batch]}

    meta = export.ContractMetadata(
        model_name="ref", action_horizon=cfg.horizon,
        action_dim=cfg.max_action_dim, output_action_dim=cfg.action_dim,
        num_steps=cfg.num_steps, time_convention=convention,
        observation_spec=[], state_in_key=state_in_key)
    prefix = PrefixStage(model, state_in_key and variant == "pi0")
    module = export.export_policy(prefix, StepStage(model), obs(2), meta)
    return model, module, obs

@pytest.mark.parametrize("variant,convention", [
    ("pi0", "noise_at_1"), ("pi0", "noise_at_0"),
    ("pi05", "noise_at_1"), ("pi05", "noise_at_0")])
def test_the_export_serves_what_the_eager_model_samples(variant, convention):
    model, module, obs = _reference(variant, convention)
    o = obs(5)  # traced at batch 2, run at 5: no size was frozen
    noise = torch.stack([export.gaussian_noise(s, 10 * 32) for s in range(5)]
                        ).view(5, 10, 32)

    def eager(o, z):
        return model.sample_actions([o["observation.images.base"]],
                                    o["instruction_tokens"],
                                    o["instruction_mask"],
                                    o["observation.state"], z)

    assert export.max_export_error(eager, module, o, noise) < 1e-4
    assert export.served_actions(module, o, noise).shape == (5, 10, 6)


def test_pi0_keys_see_the_state_only_when_asked():
    for state_in_key in (True, False):
        _, module, obs = _reference("pi0", "noise_at_1", state_in_key)
        o = obs(2)
        moved = dict(o, **{"observation.state": o["observation.state"] + 0.3})
        same = torch.equal(module.encode(o, "")["key_source"],
                           module.encode(moved, "")["key_source"])
        assert same != state_in_key


def test_pi05_keys_see_the_state_through_the_prefix():
    _, module, obs = _reference("pi05", "noise_at_1")
    o = obs(2)
    moved = dict(o, **{"observation.state": o["observation.state"] + 0.3})
    assert not torch.equal(module.encode(o, "")["key_source"],
                           module.encode(moved, "")["key_source"])


def test_the_padded_tail_of_the_prompt_does_not_reach_the_key():
    _, module, obs = _reference("pi0", "noise_at_1")
    o = obs(2)
    junk = o["instruction_tokens"].clone()
    junk[~o["instruction_mask"]] = 7
    other = dict(o, instruction_tokens=junk)
    assert torch.allclose(module.encode(o, "")["key_source"],
                          module.encode(other, "")["key_source"], atol=1e-5)


def test_package_metadata_states_the_contract():
    meta = export.ContractMetadata(
        model_name="m", action_horizon=4, action_dim=32, output_action_dim=6,
        num_steps=10, time_convention="noise_at_1",
        observation_spec=[("cam", "uint8", [8, 8, 3]), ("state", "float32", [6])],
        tokenizer="t.model", prompt_length=12)
    md = export.package_metadata(meta, ["key_source", "kv.0.k"])
    assert md["observation_spec"] == "cam:uint8:8x8x3;state:float32:6"
    assert md["encode_inputs"] == \
        "cam,state,instruction_tokens,instruction_mask"
    assert md["encode_outputs"] == "key_source,kv.0.k"
    assert md["output_action_dim"] == "6" and md["prompt_length"] == "12"
    assert all(isinstance(v, str) for v in md.values())


@pytest.mark.skipif(tuple(int(p) for p in torch.__version__.split(".")[:2])
                    >= (2, 6), reason="this torch can build packages")
def test_packages_need_torch_2_6():
    _, _, obs = _reference("pi0", "noise_at_1")
    with pytest.raises(RuntimeError, match="2.6"):
        export.export_aoti_package(None, None, obs(2), None, "/tmp/x.pt2")


def test_robot_actions_cut_the_padding_and_unnormalize():
    x = torch.arange(2 * 3 * 4, dtype=torch.float32).view(2, 3, 4)
    out = export.robot_actions(x, 2, [2.0, -1.0], [0.5, 10.0])
    assert out.shape == (2, 3, 2)
    assert torch.equal(out[..., 0], 0.5 + 2 * x[..., 0])
    assert torch.equal(out[..., 1], 10 - x[..., 1])
    assert torch.equal(export.robot_actions(x, 4, [], []), x)


def test_format_prompt_bins_the_state_as_numpy_digitizes():
    import numpy as np
    meta = export.ContractMetadata(
        model_name="m", action_horizon=1, action_dim=1, num_steps=1,
        time_convention="noise_at_1", observation_spec=[],
        prompt_template="Task: {instruction}, State: {state};\nAction: ",
        prompt_state_input="s")
    state = [-1.0, -0.5, 0.0, 0.999, 1.0, 0.3, 2.0]
    want = np.digitize(np.clip(np.array(state, dtype=np.float32), -1, 1),
                       np.linspace(-1, 1, 257)[:-1]) - 1
    assert export.format_prompt(meta, "go {state}", state) == (
        "Task: go {state}, State: " + " ".join(map(str, want))
        + ";\nAction: ")
