"""The single env: Gymnasium's checker, spaces, seeding, info, rendering, NaN actions."""

from pathlib import Path
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import reppo
from conftest import IDS, SCENARIOS


@pytest.mark.parametrize("env_id", IDS)
def test_check_env_passes(env_id):
    env = gym.make(env_id, render_mode="rgb_array", render_width=200, render_height=210)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert not [str(x.message) for x in w], [str(x.message) for x in w]


EXAMPLES = Path(__file__).resolve().parents[3] / "examples" / "scenes"


def test_make_ids_and_spaces():
    for env_id, scenario in reppo.ENV_IDS.items():
        kw = {"scene": EXAMPLES / "maze.toml"} if scenario == "scene" else {}
        env = gym.make(env_id, **kw)
        assert env.unwrapped.scenario == scenario
        space = scenario.endswith("3d")
        # 15 rays x 4 + (x, y, v, theta); at free altitude 45 rays x 4 + 6 and a climb.
        assert env.observation_space.shape == ((186,) if space else (64,))
        assert env.observation_space.dtype == np.float32
        a = 3 if space else 2
        assert env.action_space.shape == (a,)
        np.testing.assert_array_equal(env.action_space.low, [-1] * a)
        np.testing.assert_array_equal(env.action_space.high, [1] * a)
    rel = reppo.UavEnv("b").observation_space
    ab = reppo.UavEnv("b", obs_mode="absolute").observation_space
    assert rel.high[60] == 2.0 and ab.high[60] == 1.0
    assert (rel.low[:60] == 0).all() and (rel.high[:60] == 1).all()


def test_the_spaces_and_names_come_from_the_native_contract():
    """EnvSpec carries what a front end needs: Python hard-codes no bound or name."""
    for scenario, state, actions in [
        ("b", ["x", "y", "v", "theta"], ["speed", "turn"]),
        ("b3d", ["x", "y", "z", "v", "theta", "v_z"], ["speed", "turn", "climb"]),
    ]:
        for mode in ["relative", "absolute"]:
            env = reppo.UavEnv(scenario, obs_mode=mode)
            spec = env.contract
            assert (spec["state"], spec["actions"]) == (state, actions)
            assert spec["ray_features"] == ["void", "obstacle", "target", "distance"]
            assert spec["reward_terms"] == ["avoidance", "step", "navigation", "progress"]
            assert spec["obs_mode"] == mode
            np.testing.assert_array_equal(env.observation_space.low, spec["obs_low"])
            np.testing.assert_array_equal(env.observation_space.high, spec["obs_high"])
            assert env.action_space.shape == (len(actions),)
            vec = reppo.UavVectorEnv(2, scenario, obs_mode=mode)
            assert vec.contract == spec and vec.single_observation_space == env.observation_space
    # The state of a free-altitude world relative to its start: z in [-1, 1].
    spec = reppo.UavEnv("b3d").contract
    z = spec["obs_dim"] - 6 + 2
    assert (spec["obs_low"][z], spec["obs_high"][z]) == (-1.0, 1.0)


def test_spec_is_gymnasiums_and_the_contract_has_its_own_attribute():
    """Issue 41 item 2: ``spec`` is Gymnasium's ``EnvSpec`` (``None`` on an env built
    directly, the registration's after ``gym.make``), never the env contract, which is
    ``contract`` on both paths."""
    direct = reppo.UavEnv("b", obs_mode="absolute")
    assert direct.spec is None
    made = gym.make("reppo/UAV-B-v0", obs_mode="absolute")
    assert isinstance(made.spec, gym.envs.registration.EnvSpec)
    assert made.spec.id == "reppo/UAV-B-v0" and made.spec.max_episode_steps is None
    assert made.unwrapped.spec.kwargs["obs_mode"] == "absolute"
    assert made.unwrapped.contract == direct.contract
    assert direct.contract["state"] == ["x", "y", "v", "theta"] and direct.contract["obs_mode"] == "absolute"
    # gym.make over a directly built env's spec round-trips (what tools that rebuild do).
    again = gym.make(made.spec)
    assert again.unwrapped.contract == direct.contract
    vec = reppo.UavVectorEnv(2, "b", obs_mode="absolute")
    assert vec.spec is None and vec.contract == direct.contract
    made_vec = gym.make_vec("reppo/UAV-B-v0", num_envs=2, obs_mode="absolute")
    assert made_vec.spec.id == "reppo/UAV-B-v0" and made_vec.contract == direct.contract


def test_the_progressive_term_reaches_info_and_sums_to_the_reward(rng):
    env = reppo.UavEnv("b", reward_set="ASNP")
    env.reset(seed=3)
    seen = 0.0
    for _ in range(200):
        obs, r, term, trunc, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        seen += abs(info["reward_progress"])
        assert abs(sum(info[f"reward_{t}"] for t in reppo.env.REWARD_TERMS) - r) < 1e-6
        if term or trunc:
            env.reset()
    assert seen > 0, "the ASNP reward pays a progressive term"
    vec = reppo.UavVectorEnv(2, "b", reward_set="ASNP")
    vec.reset(seed=1)
    _, r, _, _, info = vec.step(np.ones((2, 2), dtype=np.float32))
    assert "reward_progress" in info and info["reward_progress"].shape == (2,)


@pytest.mark.parametrize("scenario", SCENARIOS)
@pytest.mark.parametrize("obs_mode", ["relative", "absolute"])
def test_rollouts_stay_in_space_and_info_adds_up(scenario, obs_mode, rng):
    env = reppo.UavEnv(scenario, obs_mode=obs_mode, episode_max_steps=80)
    obs, info = env.reset(seed=7)
    assert obs in env.observation_space
    outcomes = set()
    for _ in range(600):
        obs, r, term, trunc, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        assert obs in env.observation_space, obs
        parts = sum(info[f"reward_{t}"] for t in reppo.env.REWARD_TERMS)
        assert abs(parts - r) < 1e-6
        assert info["is_success"] == (info["outcome"] == "success")
        assert term == (info["outcome"] in ("success", "collision"))
        assert trunc == (info["outcome"] == "timeout")
        if term or trunc:
            outcomes.add(info["outcome"])
            assert info["steps"] <= 80
            obs, info = env.reset()
            assert info["steps"] == 0 and info["outcome"] == "running"
    assert outcomes, "some episodes must end"


def _trajectory(env, seed, n=300, actions_seed=3, reseed_each=False):
    rng = np.random.default_rng(actions_seed)
    obs, info = env.reset(seed=seed)
    out = [obs]
    seeds = [info["episode_seed"]]
    for _ in range(n):
        obs, r, term, trunc, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        out.append(obs)
        out.append(np.array([r]))
        if term or trunc:
            obs, info = env.reset()
            out.append(obs)
            seeds.append(info["episode_seed"])
    return np.concatenate(out), seeds


def test_seeding_reproduces_episodes_and_streams():
    a, sa = _trajectory(reppo.UavEnv("b", episode_max_steps=40), 11)
    b, sb = _trajectory(reppo.UavEnv("b", episode_max_steps=40), 11)
    c, sc = _trajectory(reppo.UavEnv("b", episode_max_steps=40), 12)
    np.testing.assert_array_equal(a, b)
    assert sa == sb and len(sa) > 3, "reset(seed) fixes the whole episode-seed stream"
    assert sa != sc
    # Reseeding the same env restarts the stream.
    env = reppo.UavEnv("b", episode_max_steps=40)
    _trajectory(env, 99)
    d, sd = _trajectory(env, 11)
    np.testing.assert_array_equal(a, d)
    assert sd == sa


def test_unseeded_resets_differ_and_np_random_is_untouched_by_reset():
    o1, _ = reppo.UavEnv("b").reset()
    o2, _ = reppo.UavEnv("b").reset()
    assert not np.array_equal(o1, o2)  # entropy-seeded
    env = reppo.UavEnv("b")
    env.reset(seed=5)
    state = env.np_random.bit_generator.state
    env.reset()
    assert env.np_random.bit_generator.state == state


def test_episode_seed_option_replays_an_episode():
    env = reppo.UavEnv("city")
    env.reset(seed=1)
    obs1, info1 = env.reset()
    ep = info1["episode_seed"]
    env.reset(seed=1234)
    obs2, info2 = env.reset(options={"episode_seed": ep})
    np.testing.assert_array_equal(obs1, obs2)
    assert info2["episode_seed"] == ep
    with pytest.raises(ValueError, match="unknown reset options"):
        env.reset(options={"epsiode_seed": 3})
    with pytest.raises(ValueError, match="seed"):
        env.reset(seed=-1)


def test_render_rgb_array():
    env = reppo.UavEnv("b", render_mode="rgb_array", render_width=160, render_height=170)
    env.reset(seed=0)
    env.step(np.array([1.0, 0.0], np.float32))
    img = env.render()
    assert img.shape == (170, 160, 3) and img.dtype == np.uint8
    assert img.std() > 0
    with pytest.warns(UserWarning, match="render_mode"):
        assert reppo.UavEnv("b").render() is None
    with pytest.raises(ValueError, match="render_mode"):
        reppo.UavEnv("b", render_mode="human")


def _pair(**kw):
    a, b = reppo.UavEnv("b", **kw), reppo.UavEnv("b", **kw)
    a.reset(seed=4)
    b.reset(seed=4)
    return a, b


def test_nan_action_counts_as_zero_by_default():
    a, b = _pair()
    oa = a.step(np.array([np.nan, np.nan], np.float32))
    ob = b.step(np.array([0.0, 0.0], np.float32))
    np.testing.assert_array_equal(oa[0], ob[0])
    assert oa[1] == ob[1]
    # Out-of-range components are clipped to [-1, 1].
    oa = a.step(np.array([7.0, -np.inf], np.float32))
    ob = b.step(np.array([1.0, -1.0], np.float32))
    np.testing.assert_array_equal(oa[0], ob[0])


def test_nan_action_raises_when_asked():
    env = reppo.UavEnv("b", nan_action="raise")
    env.reset(seed=0)
    pose = env.pose
    with pytest.raises(ValueError, match="NaN"):
        env.step(np.array([0.3, np.nan], np.float32))
    assert env.pose == pose and env._core.steps == 0
    with pytest.raises(ValueError, match="nan_action"):
        reppo.UavEnv("b", nan_action="ignore")


def test_bad_action_shape():
    env = reppo.UavEnv("a")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="2 components"):
        env.step(np.zeros(3, np.float32))


def test_the_map_observation_reaches_the_spaces_and_survives_a_pickle():
    """``map={...}`` (the config's ``[map]``, issue 42): the window follows the state in
    the observation, its flags inside the space's bounds, and a pickled env resumes with
    its map."""
    import pickle

    env = reppo.UavEnv("b", map={"window": 7, "cell": 2.0})
    spec = env.contract
    assert spec["map_window"] == 7 and spec["map_channels"] == ["occupied", "free", "visited", "target"]
    assert env.observation_space.shape == (60 + 4 + 4 * 49,)
    assert "map_window" not in reppo.UavEnv("b").contract
    obs, _ = env.reset(seed=3)
    for k in range(60):
        obs, _, term, trunc, _ = env.step(np.array([0.4, ((k % 9) - 4) / 4], dtype=np.float32))
        assert env.observation_space.contains(obs)
        if term or trunc:
            obs, _ = env.reset()
    window = obs[64:]
    assert set(np.unique(window)) <= {0.0, 1.0} and window.sum() > 0
    other = pickle.loads(pickle.dumps(env))
    for _ in range(30):
        a = np.array([0.3, 0.2], dtype=np.float32)
        o1, r1, *_ = env.step(a)
        o2, r2, *_ = other.step(a)
        np.testing.assert_array_equal(o1, o2)
        assert r1 == r2
    with pytest.raises(ValueError, match="map.window"):
        reppo.UavEnv("b", map={"window": 4})


def test_the_guide_reaches_the_spaces_and_survives_a_pickle():
    """``guide=True`` (the config's ``[guide]``, issue 42): the frontier explorer's
    waypoint follows the state, inside the space's bounds, and a pickled env resumes with
    the guide's map."""
    import pickle

    env = reppo.UavEnv("maze", guide=True)
    assert env.contract["guide"] == [
        "has waypoint", "cos bearing", "sin bearing", "distance / ray length",
        "waypoint is the target"]
    assert env.observation_space.shape == (60 + 4 + 5,)
    assert "guide" not in reppo.UavEnv("maze").contract
    assert reppo.UavEnv("maze", guide=False).observation_space.shape == (64,)
    assert reppo.UavEnv("maze", guide_margin=0.5).observation_space.shape == (69,)
    obs, _ = env.reset(seed=3)
    for k in range(60):
        obs, _, term, trunc, _ = env.step(np.array([0.4, ((k % 9) - 4) / 4], dtype=np.float32))
        assert env.observation_space.contains(obs)
        assert obs[64] in (0.0, 1.0)
        if term or trunc:
            obs, _ = env.reset()
    other = pickle.loads(pickle.dumps(env))
    for _ in range(30):
        a = np.array([0.3, 0.2], dtype=np.float32)
        o1, r1, *_ = env.step(a)
        o2, r2, *_ = other.step(a)
        np.testing.assert_array_equal(o1, o2)
        assert r1 == r2
    # guide.follow: a zero action flies the guide's follower, which finds the target.
    follow = reppo.UavEnv("maze", guide={"follow": True})
    found = 0
    for k in range(5):
        follow.reset(seed=40 + k)
        while True:
            _, _, term, trunc, info = follow.step(np.zeros(2, np.float32))
            if term or trunc:
                found += info["outcome"] == "success"
                break
    assert found >= 4, found
    # guide.residual_scale: the residual clipped and halved; a residual of 7 then flies
    # as one of 0.5 does without the scale.
    scaled = reppo.UavEnv("maze", guide={"follow": True, "residual_scale": 0.5})
    plain = reppo.UavEnv("maze", guide_follow=True)
    scaled.reset(seed=50)
    plain.reset(seed=50)
    for _ in range(20):
        o1, r1, t1, u1, _ = scaled.step(np.array([7.0, -3.0], np.float32))
        o2, r2, t2, u2, _ = plain.step(np.array([0.5, -0.5], np.float32))
        np.testing.assert_array_equal(o1, o2)
        assert (r1, t1, u1) == (r2, t2, u2)
        if t1 or u1:
            break
    with pytest.raises(ValueError, match="guide.residual_scale"):
        reppo.UavEnv("b", guide={"residual_scale": 0.5})
    with pytest.raises(ValueError, match="guide.cell"):
        reppo.UavEnv("b", guide={"cell": 0.1})
    with pytest.raises(TypeError, match="guide=False"):
        reppo.UavEnv("b", guide=False, guide_cell=0.5)
