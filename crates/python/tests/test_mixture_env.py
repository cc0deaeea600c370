"""A Gymnasium env over a mixture of worlds (issue 41 item 2; docs/WORLDS.md): the
mixture file of ``reppo train --worlds``, single and vectorised, each episode in the
world its seed picks, exactly as the learner's rollouts fly it."""

import copy
import pickle
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env, data_equivalence
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import reppo
from reppo.env import DEFAULT_WORLDS

ROOT = Path(__file__).resolve().parents[3]
MIX = ROOT / "examples" / "worlds" / "mix.toml"
NAMES = ["b", "b-far", "maze", "forest", "city"]


def test_a_gymnasium_env_flies_a_mixture_of_worlds():
    env = reppo.UavEnv(worlds=MIX)
    assert env.scenario is None
    assert env.mixture["name"] == "mix" and [e["name"] for e in env.mixture["entries"]] == NAMES
    assert env.config == env.mixture["entries"][0]["sim"]
    # One contract for every world: the widest position bound (the City's, under the
    # mixture's state scale).
    city = reppo.UavEnv("city", state_position_scale=30.0)
    assert env.observation_space == city.observation_space
    seen = {}
    obs, info = env.reset(seed=0)
    for _ in range(40):
        assert info["world"] == env.world and info["world"] in NAMES
        seen[info["world"]] = seen.get(info["world"], 0) + 1
        assert env.observation_space.contains(obs)
        obs, info = env.reset()
    assert len(seen) >= 4, seen  # the city has weight 2, the others 1
    # Steps keep the episode's world and every info key.
    obs, info = env.reset(seed=3)
    world = info["world"]
    for _ in range(30):
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        assert info["world"] == world and set(info) >= {"outcome", "episode_seed", "steps"}
        if term or trunc:
            break
    check_env(gym.make(reppo.MIX_ID, worlds=MIX).unwrapped)


def test_an_episode_of_a_mixture_is_the_world_alone_of_its_seed():
    """Episode seed k flies exactly the episode k of the world it picks."""
    env = reppo.UavEnv(worlds=MIX)
    for k in range(12):
        obs, info = env.reset(options={"episode_seed": k})
        entry = env.mixture["entries"][NAMES.index(info["world"])]
        sim = entry["sim"]
        alone = reppo.UavEnv(sim["scenario"], **{s: v for s, v in sim.items() if s != "scenario"})
        o2, i2 = alone.reset(options={"episode_seed": k})
        # The mixture observes under its widest bound's scale only where the bounds differ;
        # the state scale is the mixture's, so the observations are the same numbers.
        np.testing.assert_array_equal(obs, o2)
        a = np.array([0.4, -0.2], np.float32)
        for _ in range(5):
            s1, s2 = env.step(a), alone.step(a)
            np.testing.assert_array_equal(s1[0], s2[0])
            assert s1[1:4] == s2[1:4]
            if s1[2] or s1[3]:
                break


def test_the_native_vector_env_over_a_mixture_is_sync_vector_env_over_it():
    for mode in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP):
        kw = {"worlds": MIX}
        native = reppo.UavVectorEnv(4, threads=2, autoreset_mode=mode, **kw)
        sync = SyncVectorEnv([lambda: reppo.UavEnv(**kw) for _ in range(4)], autoreset_mode=mode)
        assert native.mixture == sync.envs[0].mixture and native.contract == sync.envs[0].contract
        assert data_equivalence(native.reset(seed=5), sync.reset(seed=5), exact=True)
        rng = np.random.default_rng(0)
        ended = 0
        for t in range(250):
            a = rng.uniform(-1, 1, (4, 2)).astype(np.float32)
            out_n, out_s = native.step(a), sync.step(a)
            assert data_equivalence(out_n, out_s, exact=True), (mode, t)
            ended += int(np.sum(out_n[2] | out_n[3]))
        assert ended > 3


def test_a_mixture_env_copies_and_pickles_mid_episode():
    env = reppo.UavEnv(worlds=MIX)
    env.reset(seed=11)
    for _ in range(3):
        env.step(np.array([0.5, 0.1], np.float32))
    copies = [copy.deepcopy(env), pickle.loads(pickle.dumps(env))]
    rng = np.random.default_rng(2)
    for _ in range(60):
        a = rng.uniform(-1, 1, 2).astype(np.float32)
        ref = env.step(a)
        for other in copies:
            got = other.step(a)
            np.testing.assert_array_equal(ref[0], got[0])
            assert ref[1:] == got[1:] and other.world == env.world
        if ref[2] or ref[3]:
            for e in [env] + copies:
                e.reset()


def test_make_mix_plays_the_embedded_example_or_worlds():
    env = gym.make(reppo.MIX_ID)
    assert env.unwrapped.mixture["name"] == "mix"
    assert Path(DEFAULT_WORLDS).read_bytes() == MIX.read_bytes()
    assert Path(DEFAULT_WORLDS).parent.parent == Path(reppo.__file__).resolve().parent
    one = ROOT / "bench" / "models" / "b-far.toml"
    env = gym.make(reppo.MIX_ID, worlds=one)
    assert [e["name"] for e in env.unwrapped.mixture["entries"]] == ["b-far"]
    obs, info = env.reset(seed=0)
    assert info["world"] == "b-far"
    vec = gym.make_vec(reppo.MIX_ID, num_envs=2)
    assert isinstance(vec, reppo.UavVectorEnv) and vec.mixture["name"] == "mix"
    img = reppo.UavEnv(worlds=MIX, render_mode="rgb_array", render_width=80, render_height=84)
    img.reset(seed=0)
    assert img.render().shape == (84, 80, 3)


def test_a_mixture_names_its_own_worlds(tmp_path):
    with pytest.raises(ValueError, match="a mixture names its own worlds") as e:
        reppo.UavEnv("b", worlds=MIX)
    assert "`worlds`" in str(e.value)
    with pytest.raises(ValueError, match="a mixture names its own worlds"):
        reppo.UavEnv(worlds=MIX, scene=ROOT / "examples" / "scenes" / "maze.toml")
    with pytest.raises(ValueError, match="a mixture names its own worlds"):
        gym.make("reppo/UAV-B-v0", worlds=MIX)
    with pytest.raises(TypeError, match="`sensor_rays` does not apply to a mixture"):
        reppo.UavVectorEnv(2, worlds=MIX, sensor_rays=9)
    with pytest.raises(TypeError, match="mixture file path"):
        reppo.UavEnv(worlds=3)
    bad = tmp_path / "bad.toml"
    bad.write_text('[[worlds]]\nscenario = "b"\n[[worlds]]\nscenario = "city"\n')
    with pytest.raises(ValueError, match="position_scale") as e:
        reppo.UavEnv(worlds=bad)
    assert "keyword `worlds`" in str(e.value) and "bad.toml" in str(e.value)
    with pytest.raises(ValueError, match="cannot read it"):
        reppo.UavEnv(worlds=tmp_path / "missing.toml")
