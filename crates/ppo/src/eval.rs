//! Evaluation: a pilot (a trained network, or any other [`Pilot`]) flown for a number of
//! episodes on seeds never used in training, all at once, stepped through the same
//! episode core ([`reppo_sim::Slot`]) as training.

use rand::SeedableRng;
use reppo_nn::{ActorCritic, DiagGaussian, StepWorkspace};
use reppo_sim::{
    derive_seed, AutoReset, EnvSpec, ObsMode, Outcome, SimConfig, SimRng, Slot, Trace, UavEnv,
    WorldMix, TRAIN_SEED_LIMIT,
};
use serde::{Deserialize, Serialize};

/// The seed of evaluation episode `k` under `eval_seed`: always >= 2^63, where training
/// seeds never are.
pub fn eval_episode_seed(eval_seed: u64, k: u64) -> u64 {
    derive_seed(eval_seed ^ 0xe7a1_5eed, k) | TRAIN_SEED_LIMIT
}

/// The evaluation seed of the grids' held-out episodes for a run trained with
/// `train_seed` (`reppo reproduce`, `reppo study`, their baselines and the zero-shot
/// flights): `1000 + train_seed`, so each seed's run and the baselines beside it fly the
/// same episodes, and no two seeds of a grid share theirs.
pub fn held_out_eval_seed(train_seed: u64) -> u64 {
    train_seed.wrapping_add(1000)
}

/// What flies the UAV: the learned policy or a hand-written one.
///
/// An evaluation runs `n` episodes in slots `0..n`; each step it asks for the actions of
/// the slots still flying (`active`, in increasing order) given their observations in
/// [`Pilot::obs_mode`], packed in the same order.
pub trait Pilot {
    /// Name written into reports (`re-ppo`, `astar-oracle`, ...).
    fn name(&self) -> String;
    /// The observation the pilot reads.
    fn obs_mode(&self) -> ObsMode;
    /// Prepares for `n` episodes (slot `k` flies `envs[k]`), e.g. zeroes memory.
    fn begin(&mut self, envs: &[&UavEnv]);
    /// Writes the actions of the `active` slots (`[active.len(), action_dim]`), given
    /// their observations (`[active.len(), obs_dim]`) and worlds.
    fn act(&mut self, active: &[usize], envs: &[&UavEnv], obs: &[f32], actions: &mut [f32]);
    /// Whether this pilot can fly the world of `sim`: `Err` says why not, in a sentence
    /// every front end shows as it is (a trained network flies the world it fits; the
    /// reactive rule is planar, and the oracle refuses a held climb).
    fn check_world(&self, sim: &reppo_sim::SimConfig) -> Result<(), String> {
        let _ = sim;
        Ok(())
    }
}

/// A trained network as a [`Pilot`]: the mean action, or a sample of the Gaussian
/// policy when built with [`NetPilot::sampled`]; one GRU state per slot.
pub struct NetPilot<'m> {
    model: &'m ActorCritic<f32>,
    name: String,
    mode: ObsMode,
    rng: Option<SimRng>,
    hidden: Vec<f32>,
    h: Vec<f32>,
    mean: Vec<f32>,
    value: Vec<f32>,
    ws: StepWorkspace<f32>,
}

impl<'m> NetPilot<'m> {
    /// The network flying its mean action.
    pub fn mean(model: &'m ActorCritic<f32>, name: &str, mode: ObsMode) -> Self {
        Self {
            model,
            name: name.into(),
            mode,
            rng: None,
            hidden: Vec::new(),
            h: Vec::new(),
            mean: Vec::new(),
            value: Vec::new(),
            ws: StepWorkspace::default(),
        }
    }
    /// The pilot of an evaluation of `eval_seed`: the mean action, or (`stochastic`)
    /// actions sampled from the one generator every evaluation of that seed uses, so
    /// `reppo eval --stochastic` and the runs' `eval_sampled.json` fly the same actions.
    pub fn for_eval(
        model: &'m ActorCritic<f32>,
        name: &str,
        mode: ObsMode,
        eval_seed: u64,
        stochastic: bool,
    ) -> Self {
        if stochastic {
            Self::sampled(model, name, mode, derive_seed(eval_seed, 0xac7))
        } else {
            Self::mean(model, name, mode)
        }
    }
    /// The network sampling its actions from a generator seeded by `seed`.
    pub fn sampled(model: &'m ActorCritic<f32>, name: &str, mode: ObsMode, seed: u64) -> Self {
        let mut p = Self::mean(model, name, mode);
        p.rng = Some(SimRng::seed_from_u64(seed));
        p
    }
}

impl Pilot for NetPilot<'_> {
    fn name(&self) -> String {
        self.name.clone()
    }
    fn obs_mode(&self) -> ObsMode {
        self.mode
    }
    fn begin(&mut self, envs: &[&UavEnv]) {
        self.hidden = vec![0.0; envs.len() * self.model.hidden_size()];
    }
    fn act(&mut self, active: &[usize], _envs: &[&UavEnv], obs: &[f32], actions: &mut [f32]) {
        let (n, hs, a) = (
            active.len(),
            self.model.hidden_size(),
            self.model.action_dim(),
        );
        // Active slots are packed into the first rows; hidden states move with them.
        self.h.resize(n * hs, 0.0);
        for (row, &k) in active.iter().enumerate() {
            self.h[row * hs..(row + 1) * hs].copy_from_slice(&self.hidden[k * hs..(k + 1) * hs]);
        }
        self.mean.resize(n * a, 0.0);
        self.value.resize(n, 0.0);
        self.model.step(
            obs,
            &mut self.h,
            n,
            &mut self.mean,
            &mut self.value,
            &mut self.ws,
        );
        for (row, &k) in active.iter().enumerate() {
            self.hidden[k * hs..(k + 1) * hs].copy_from_slice(&self.h[row * hs..(row + 1) * hs]);
        }
        match &mut self.rng {
            None => actions.copy_from_slice(&self.mean),
            Some(rng) => {
                let log_std = self.model.log_std();
                for i in 0..n {
                    DiagGaussian::sample(
                        &self.mean[i * a..(i + 1) * a],
                        log_std,
                        rng,
                        &mut actions[i * a..(i + 1) * a],
                    );
                }
            }
        }
    }
}

/// One evaluation episode.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeResult {
    /// Its seed.
    pub seed: u64,
    /// How it ended.
    pub outcome: Outcome,
    /// Steps.
    pub length: u32,
    /// Sum of rewards.
    #[serde(rename = "return")]
    pub ret: f32,
    /// Distance flown, metres.
    #[serde(default)]
    pub path_length: f32,
    /// Length of the shortest collision-free path from the start to the arrival disc
    /// (`L*`, [`reppo_sim::planner`]); `None` when the target cannot be reached.
    #[serde(default)]
    pub shortest: Option<f32>,
    /// The world it flew, in an evaluation over a mixture of worlds (absent otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub world: Option<String>,
}

impl EpisodeResult {
    /// Success weighted by path length (Anderson et al. 2018): `L* / max(path, L*)` for
    /// a success, 0 otherwise; `None` for an unreachable target.
    pub fn spl(&self) -> Option<f64> {
        let best = self.shortest? as f64;
        Some(if self.outcome == Outcome::Success {
            best / (self.path_length as f64).max(best).max(1e-9)
        } else {
            0.0
        })
    }
}

/// What `eval.json` holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalReport {
    /// Episodes run.
    pub episodes: usize,
    /// Fraction that reached the target.
    pub success_rate: f64,
    /// Fraction that hit the step limit.
    pub timeout_rate: f64,
    /// Fraction that collided.
    pub collision_rate: f64,
    /// Mean episode return.
    pub mean_return: f64,
    /// Mean episode length.
    pub mean_length: f64,
    /// Success weighted by path length: the mean of [`EpisodeResult::spl`] over the
    /// episodes whose target can be reached.
    #[serde(default)]
    pub spl: f64,
    /// Mean distance flown in the successful episodes, metres (none without one).
    #[serde(default)]
    pub mean_success_path_length: Option<f64>,
    /// Episodes whose target cannot be reached at all (left out of `spl`).
    #[serde(default)]
    pub unreachable: usize,
    /// Scenario evaluated in.
    pub scenario: String,
    /// The pilot (method name of a trained policy).
    pub method: String,
    /// Evaluation seed.
    pub seed: u64,
    /// Whether actions were sampled (else the mean action).
    pub stochastic: bool,
    /// The noise and wind the episodes were flown under (`[noise]`, `reppo eval
    /// --noise`); absent when off.
    #[serde(default, skip_serializing_if = "reppo_sim::noise::NoiseConfig::is_off")]
    pub noise: reppo_sim::noise::NoiseConfig,
    /// In an evaluation over a mixture of worlds, each world's share of the episodes
    /// (in the mixture's order); absent otherwise.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub worlds: Vec<WorldSummary>,
    /// Every episode.
    pub results: Vec<EpisodeResult>,
}

/// One world's part of an evaluation over a mixture.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WorldSummary {
    /// The world's name in the mixture.
    pub name: String,
    /// Its scenario (as in file names).
    pub scenario: String,
    /// Episodes it flew.
    pub episodes: usize,
    /// Their success fraction (0 without episodes).
    pub success_rate: f64,
    /// Their collision fraction.
    pub collision_rate: f64,
    /// Their timeout fraction.
    pub timeout_rate: f64,
    /// Their SPL.
    pub spl: f64,
}

/// Flies episodes `0..episodes` of `seed` in `sim` with `pilot`, all at once, and
/// summarises them (`stochastic` is recorded as given).
pub fn evaluate_pilot(
    pilot: &mut dyn Pilot,
    sim: &SimConfig,
    episodes: usize,
    seed: u64,
    stochastic: bool,
) -> EvalReport {
    let spec = sim.spec(pilot.obs_mode());
    let slots: Vec<Slot> = (0..episodes)
        .map(|k| Slot::with_episode(sim, eval_episode_seed(seed, k as u64)))
        .collect();
    let results = fly_slots(pilot, slots, spec);
    summarise(results, sim, &pilot.name(), seed, stochastic)
}

/// [`evaluate_pilot`] over a mixture of worlds: episode `k` flies the world its seed
/// picks ([`reppo_sim::mixture`]). The report's `scenario` is the mixture's name, each
/// episode names its world, and `worlds` summarises each world's share.
pub fn evaluate_pilot_mixed(
    pilot: &mut dyn Pilot,
    mix: &WorldMix,
    episodes: usize,
    seed: u64,
    stochastic: bool,
) -> EvalReport {
    let spec = mix.spec(pilot.obs_mode());
    let slots: Vec<Slot> = (0..episodes)
        .map(|k| Slot::with_mixed_episode(mix, eval_episode_seed(seed, k as u64)))
        .collect();
    let mut results = fly_slots(pilot, slots, spec);
    for r in &mut results {
        r.world = Some(mix.entries[mix.pick(r.seed)].name.clone());
    }
    let worlds = mix
        .entries
        .iter()
        .map(|e| {
            let mine: Vec<EpisodeResult> = results
                .iter()
                .filter(|r| r.world.as_deref() == Some(&e.name))
                .cloned()
                .collect();
            let part = summarise(mine, &e.sim, &pilot.name(), seed, stochastic);
            WorldSummary {
                name: e.name.clone(),
                scenario: e.sim.world_label(),
                episodes: part.episodes,
                success_rate: part.success_rate,
                collision_rate: part.collision_rate,
                timeout_rate: part.timeout_rate,
                spl: part.spl,
            }
        })
        .collect();
    let mut report = summarise(results, mix.first(), &pilot.name(), seed, stochastic);
    report.scenario = mix.name.clone();
    report.worlds = worlds;
    report
}

/// Flies every slot's episode to its end with `pilot` (all at once, the ones still
/// flying packed together) and returns the episodes in slot order.
fn fly_slots(pilot: &mut dyn Pilot, mut slots: Vec<Slot>, spec: EnvSpec) -> Vec<EpisodeResult> {
    let (d, a, mode) = (spec.obs_dim(), spec.action_dim, spec.obs_mode);
    let episodes = slots.len();
    let mut results: Vec<Option<EpisodeResult>> = vec![None; episodes];
    let shortest: Vec<Option<f32>> = slots.iter().map(|s| shortest_of(s.env())).collect();
    {
        let envs: Vec<&UavEnv> = slots.iter().map(Slot::env).collect();
        pilot.begin(&envs);
    }
    let mut active: Vec<usize> = (0..episodes).collect();
    let (mut obs, mut actions, mut unused) = (Vec::new(), Vec::new(), vec![0.0f32; d]);
    while !active.is_empty() {
        let n = active.len();
        obs.resize(n * d, 0.0);
        actions.resize(n * a, 0.0);
        for (row, &k) in active.iter().enumerate() {
            slots[k]
                .env()
                .observe(mode, &mut obs[row * d..(row + 1) * d]);
        }
        {
            let envs: Vec<&UavEnv> = active.iter().map(|&k| slots[k].env()).collect();
            pilot.act(&active, &envs, &obs, &mut actions);
        }
        let mut still = Vec::with_capacity(n);
        for (row, &k) in active.iter().enumerate() {
            let o = &mut obs[row * d..(row + 1) * d];
            let st = slots[k].step(
                &actions[row * a..(row + 1) * a],
                AutoReset::Never,
                mode,
                o,
                &mut unused,
            );
            if st.ended() {
                results[k] = Some(EpisodeResult {
                    seed: st.episode_seed,
                    outcome: st.outcome,
                    length: st.episode_steps,
                    ret: st.episode_return,
                    path_length: st.episode_path,
                    shortest: shortest[k],
                    world: None,
                });
            } else {
                still.push(k);
            }
        }
        active = still;
    }
    results
        .into_iter()
        .map(|r| r.expect("every episode ends"))
        .collect()
}

/// Whether `sim` is a space world with `space.climb_held` (no `L*`: the UAV keeps its
/// altitude, which the 3D planner does not).
fn held_climb(sim: &SimConfig) -> bool {
    sim.scenario.is_space() && sim.space().climb_held
}

/// `L*` of the episode `env` is at the start of: the shortest path of the UAV's disc from
/// its start to the arrival disc (exact, `reppo_sim::planner`); at free altitude its
/// ball's to the arrival ball (resolution complete on 0.5 m voxels, an upper bound within
/// about 2% of the optimum: `reppo_sim::planner3`). `None` when the target cannot be
/// reached, and with a held climb (`space.climb_held`: not computed).
pub fn shortest_of(env: &UavEnv) -> Option<f32> {
    let cfg = env.config();
    let reach = cfg.uav.radius + cfg.target.radius + cfg.reward.d_min;
    if held_climb(cfg) {
        return None;
    }
    if let Some((scene, start, goal)) = reppo_sim::planner3::SpaceScene::of_episode(env) {
        return reppo_sim::planner3::shortest_path_3d(
            &scene,
            start,
            goal,
            reach,
            cfg.uav.radius,
            reppo_sim::planner3::DEFAULT_CELL,
        )
        .map(|p| p.length as f32);
    }
    reppo_sim::planner::shortest_path(
        env.layout(),
        env.start().pos,
        env.target(),
        reach,
        cfg.uav.radius,
    )
    .map(|p| p.length as f32)
}

/// Flies `episodes` held-out episodes of `sim` with a trained network (its mean action,
/// or sampled actions when `stochastic`) and summarises them.
pub fn evaluate(
    model: &ActorCritic<f32>,
    name: &str,
    mode: ObsMode,
    sim: &SimConfig,
    episodes: usize,
    seed: u64,
    stochastic: bool,
) -> EvalReport {
    let mut pilot = NetPilot::for_eval(model, name, mode, seed, stochastic);
    evaluate_pilot(&mut pilot, sim, episodes, seed, stochastic)
}

/// Flies held-out episodes `0..episodes` of `seed` with `pilot` (one at a time) and
/// records each as a [`Trace`] (for pictures).
pub fn fly(pilot: &mut dyn Pilot, sim: &SimConfig, seed: u64, episodes: usize) -> Vec<Trace> {
    (0..episodes)
        .map(|k| {
            let name = pilot.name();
            let mode = pilot.obs_mode();
            let mut started = false;
            Trace::record(
                sim,
                eval_episode_seed(seed, k as u64),
                &name,
                mode,
                |env, obs| {
                    if !started {
                        pilot.begin(&[env]);
                        started = true;
                    }
                    let mut act = vec![0.0f32; sim.spec(mode).action_dim];
                    pilot.act(&[0], &[env], obs, &mut act);
                    act
                },
            )
        })
        .collect()
}

/// Rates and means of a list of episodes.
pub fn summarise(
    results: Vec<EpisodeResult>,
    sim: &SimConfig,
    pilot: &str,
    seed: u64,
    stochastic: bool,
) -> EvalReport {
    let n = results.len().max(1) as f64;
    let rate = |o: Outcome| results.iter().filter(|r| r.outcome == o).count() as f64 / n;
    let spls: Vec<f64> = results.iter().filter_map(EpisodeResult::spl).collect();
    let success_paths: Vec<f64> = results
        .iter()
        .filter(|r| r.outcome == Outcome::Success)
        .map(|r| r.path_length as f64)
        .collect();
    let mean = |v: &[f64]| {
        if v.is_empty() {
            f64::NAN
        } else {
            v.iter().sum::<f64>() / v.len() as f64
        }
    };
    EvalReport {
        episodes: results.len(),
        success_rate: rate(Outcome::Success),
        timeout_rate: rate(Outcome::Timeout),
        collision_rate: rate(Outcome::Collision),
        mean_return: results.iter().map(|r| r.ret as f64).sum::<f64>() / n,
        mean_length: results.iter().map(|r| r.length as f64).sum::<f64>() / n,
        // No reachable target at all: 0 (and `unreachable` says why).
        spl: if spls.is_empty() { 0.0 } else { mean(&spls) },
        mean_success_path_length: (!success_paths.is_empty()).then(|| mean(&success_paths)),
        // A held climb's world has no L* (the 3D planner would climb): its episodes are
        // not "unreachable", just unscored.
        unreachable: if held_climb(sim) {
            0
        } else {
            results.len() - spls.len()
        },
        scenario: sim.scenario.name().into(),
        method: pilot.into(),
        seed,
        stochastic,
        noise: sim.noise.clone(),
        worlds: Vec::new(),
        results,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Method;

    #[test]
    fn eval_seeds_are_disjoint_from_training_seeds() {
        for k in 0..1000 {
            assert!(eval_episode_seed(3, k) >= TRAIN_SEED_LIMIT);
        }
        assert_ne!(eval_episode_seed(3, 0), eval_episode_seed(4, 0));
    }

    #[test]
    fn rates_sum_to_one_and_runs_are_reproducible() {
        let cfg = crate::TrainConfig::default();
        let model = ActorCritic::<f32>::new(&cfg.net_config(), 1).unwrap();
        let m = Method::RE_PPO;
        let a = evaluate(&model, m.name(), m.obs_mode(), &cfg.sim, 12, 5, false);
        let b = evaluate(&model, m.name(), m.obs_mode(), &cfg.sim, 12, 5, false);
        assert_eq!(a, b);
        assert_eq!(a.episodes, 12);
        assert!((a.success_rate + a.timeout_rate + a.collision_rate - 1.0).abs() < 1e-12);
        let s = evaluate(&model, m.name(), m.obs_mode(), &cfg.sim, 12, 5, true);
        assert_eq!(s.episodes, 12);
    }

    #[test]
    fn a_flown_trace_is_the_evaluated_episode() {
        let cfg = crate::TrainConfig::default();
        let model = ActorCritic::<f32>::new(&cfg.net_config(), 2).unwrap();
        let m = Method::RE_PPO;
        let r = evaluate(&model, m.name(), m.obs_mode(), &cfg.sim, 2, 9, false);
        let traces = fly(
            &mut NetPilot::mean(&model, m.name(), m.obs_mode()),
            &cfg.sim,
            9,
            2,
        );
        for (t, e) in traces.iter().zip(&r.results) {
            assert_eq!(t.episode_seed, e.seed);
            assert_eq!(t.summary.length, e.length);
            assert_eq!(t.summary.outcome, e.outcome);
        }
    }
}
