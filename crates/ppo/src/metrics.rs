//! What one update measured, as one named struct that writes both the `metrics.csv`
//! header and its rows (CleanRL's metric names), and what one finished training episode
//! was (an `episodes.csv` row).

use reppo_sim::Outcome;

/// A metric value as it is written: counts as integers, `charts/SPS` with one decimal,
/// everything else in full (`NaN` where undefined, e.g. no episode finished).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MetricValue {
    /// A count.
    Count(u64),
    /// A rate, rounded to one decimal when written.
    Rate(f64),
    /// A real number, written in full.
    Real(f64),
}

impl MetricValue {
    /// The value as a float.
    pub fn as_f64(self) -> f64 {
        match self {
            MetricValue::Count(c) => c as f64,
            MetricValue::Rate(x) | MetricValue::Real(x) => x,
        }
    }
}

impl std::fmt::Display for MetricValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MetricValue::Count(c) => write!(f, "{c}"),
            MetricValue::Rate(x) => write!(f, "{x:.1}"),
            MetricValue::Real(x) => write!(f, "{x}"),
        }
    }
}

/// What one update (rollout + learning) measured: a `metrics.csv` row.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct UpdateMetrics {
    /// Env steps so far.
    pub global_step: u64,
    /// Updates so far.
    pub update: u64,
    /// Env steps per second over this update (rollout + learning). The one column that
    /// depends on the machine: two runs of one config differ only here.
    pub sps: f64,
    /// Learning rate used.
    pub learning_rate: f64,
    /// Mean clipped policy loss.
    pub policy_loss: f64,
    /// Mean value loss `0.5 (V - R)^2`.
    pub value_loss: f64,
    /// Entropy of the Gaussian policy.
    pub entropy: f64,
    /// Mean approximate KL (the "k3" estimator).
    pub approx_kl: f64,
    /// Fraction of clipped ratios.
    pub clipfrac: f64,
    /// `1 - Var(R - V) / Var(R)` over the rollout.
    pub explained_variance: f64,
    /// Mean gradient norm before clipping.
    pub grad_norm: f64,
    /// Episodes finished in this update.
    pub episodes: u64,
    /// Their mean return (NaN if none).
    pub episodic_return: f64,
    /// Their mean length.
    pub episodic_length: f64,
    /// Their success fraction.
    pub success_rate: f64,
    /// Their timeout fraction.
    pub timeout_rate: f64,
    /// Their collision fraction.
    pub collision_rate: f64,
    /// In a run on a mixture of worlds, per world (in the mixture's order): episodes
    /// finished in this update and their success fraction (NaN if none); empty for one
    /// world. Written after the fixed columns as [`UpdateMetrics::world_columns`].
    pub worlds: Vec<(u64, f64)>,
    /// With a curriculum, each world's share of new episodes after this update (empty
    /// otherwise).
    pub world_weights: Vec<f64>,
}

impl UpdateMetrics {
    /// Every column as `(name, value)`, in `metrics.csv` order: the one list the header,
    /// the rows, TensorBoard and Python read.
    pub fn columns(&self) -> [(&'static str, MetricValue); 17] {
        use MetricValue::{Count, Rate, Real};
        [
            ("global_step", Count(self.global_step)),
            ("update", Count(self.update)),
            ("charts/SPS", Rate(self.sps)),
            ("charts/learning_rate", Real(self.learning_rate)),
            ("losses/policy_loss", Real(self.policy_loss)),
            ("losses/value_loss", Real(self.value_loss)),
            ("losses/entropy", Real(self.entropy)),
            ("losses/approx_kl", Real(self.approx_kl)),
            ("losses/clipfrac", Real(self.clipfrac)),
            ("losses/explained_variance", Real(self.explained_variance)),
            ("losses/grad_norm", Real(self.grad_norm)),
            ("charts/episodes", Count(self.episodes)),
            ("charts/episodic_return", Real(self.episodic_return)),
            ("charts/episodic_length", Real(self.episodic_length)),
            ("charts/success_rate", Real(self.success_rate)),
            ("charts/timeout_rate", Real(self.timeout_rate)),
            ("charts/collision_rate", Real(self.collision_rate)),
        ]
    }

    /// The `metrics.csv` header line.
    pub fn csv_header() -> String {
        UpdateMetrics::default()
            .columns()
            .iter()
            .map(|(n, _)| *n)
            .collect::<Vec<_>>()
            .join(",")
    }

    /// The names of the per-world columns of a run on the mixture whose worlds are
    /// `worlds`: `worlds/<name>/episodes` and `worlds/<name>/success_rate` for each, and
    /// with a curriculum (`weights`) `worlds/<name>/weight`, the world's share of new
    /// episodes after the update.
    pub fn world_column_names(worlds: &[String], weights: bool) -> Vec<String> {
        worlds
            .iter()
            .flat_map(|w| {
                [
                    Some(format!("worlds/{w}/episodes")),
                    Some(format!("worlds/{w}/success_rate")),
                    weights.then(|| format!("worlds/{w}/weight")),
                ]
            })
            .flatten()
            .collect()
    }

    /// The `metrics.csv` header of a run on a mixture of `worlds` (the fixed columns
    /// alone, [`UpdateMetrics::csv_header`], when there is one world), with a curriculum's
    /// weight columns when `weights`.
    pub fn csv_header_for(worlds: &[String], weights: bool) -> String {
        let mut h = Self::csv_header();
        if worlds.len() > 1 {
            for n in Self::world_column_names(worlds, weights) {
                h.push(',');
                h.push_str(&n);
            }
        }
        h
    }

    /// The per-world values, in the order of [`UpdateMetrics::world_column_names`].
    pub fn world_columns(&self) -> Vec<MetricValue> {
        self.worlds
            .iter()
            .enumerate()
            .flat_map(|(i, &(n, s))| {
                [
                    Some(MetricValue::Count(n)),
                    Some(MetricValue::Real(s)),
                    self.world_weights.get(i).map(|&w| MetricValue::Real(w)),
                ]
            })
            .flatten()
            .collect()
    }

    /// This update as a `metrics.csv` line (with the per-world columns of a mixture).
    pub fn csv_row(&self) -> String {
        self.columns()
            .iter()
            .map(|(_, v)| *v)
            .chain(self.world_columns())
            .map(|v| v.to_string())
            .collect::<Vec<_>>()
            .join(",")
    }

    /// Fills the per-world columns of a run on `worlds` worlds (nothing for one).
    pub fn summarise_worlds(&mut self, eps: &[EpisodeRecord], worlds: usize) {
        if worlds <= 1 {
            self.worlds.clear();
            return;
        }
        self.worlds = (0..worlds)
            .map(|w| {
                let mine: Vec<_> = eps.iter().filter(|e| e.world as usize == w).collect();
                let k = mine.len();
                let wins = mine
                    .iter()
                    .filter(|e| e.outcome == Outcome::Success)
                    .count();
                (
                    k as u64,
                    if k == 0 {
                        f64::NAN
                    } else {
                        wins as f64 / k as f64
                    },
                )
            })
            .collect();
    }

    /// Fills the episode columns from the episodes that finished in this update.
    pub fn summarise_episodes(&mut self, eps: &[EpisodeRecord]) {
        let k = eps.len() as f64;
        self.episodes = eps.len() as u64;
        if eps.is_empty() {
            self.episodic_return = f64::NAN;
            self.episodic_length = f64::NAN;
            self.success_rate = f64::NAN;
            self.timeout_rate = f64::NAN;
            self.collision_rate = f64::NAN;
            return;
        }
        self.episodic_return = eps.iter().map(|e| e.ret).sum::<f64>() / k;
        self.episodic_length = eps.iter().map(|e| e.length as f64).sum::<f64>() / k;
        let frac = |o: Outcome| eps.iter().filter(|e| e.outcome == o).count() as f64 / k;
        self.success_rate = frac(Outcome::Success);
        self.timeout_rate = frac(Outcome::Timeout);
        self.collision_rate = frac(Outcome::Collision);
    }
}

/// A finished training episode: an `episodes.csv` row.
#[derive(Clone, Debug, PartialEq)]
pub struct EpisodeRecord {
    /// Global step at the episode's end.
    pub global_step: u64,
    /// Env index.
    pub env: usize,
    /// Return.
    pub ret: f64,
    /// Steps.
    pub length: u32,
    /// How it ended.
    pub outcome: Outcome,
    /// Sums of each reward term over the episode, in the order of
    /// [`reppo_sim::REWARD_TERMS`] (avoidance, step, navigation, progress).
    pub components: [f64; 4],
    /// The index of its world in the run's mixture (0 for one world; not in
    /// `episodes.csv`, whose rows read back with 0).
    pub world: u16,
}

impl EpisodeRecord {
    /// The `episodes.csv` header line.
    pub const CSV_HEADER: &'static str =
        "global_step,env,return,length,outcome,avoidance,step,navigation,progress";

    /// The header of files written before the progressive term was logged (0.6 and
    /// earlier): they are read with a progress sum of 0, which is exact for every run
    /// whose reward set has no `P`.
    pub const CSV_HEADER_WITHOUT_PROGRESS: &'static str =
        "global_step,env,return,length,outcome,avoidance,step,navigation";

    /// This episode as an `episodes.csv` line.
    pub fn csv_row(&self) -> String {
        format!(
            "{},{},{},{},{},{},{},{},{}",
            self.global_step,
            self.env,
            self.ret,
            self.length,
            self.outcome.name(),
            self.components[0],
            self.components[1],
            self.components[2],
            self.components[3]
        )
    }

    /// Parses an `episodes.csv` line (`None` for a line cut short or malformed); a line
    /// of a file without the progress column ([`Self::CSV_HEADER_WITHOUT_PROGRESS`]) has
    /// a progress sum of 0.
    pub fn parse_csv(line: &str) -> Option<Self> {
        let c: Vec<&str> = line.split(',').collect();
        if c.len() != 8 && c.len() != 9 {
            return None;
        }
        let progress = match c.get(8) {
            Some(p) => p.parse().ok()?,
            None => 0.0,
        };
        Some(Self {
            global_step: c[0].parse().ok()?,
            env: c[1].parse().ok()?,
            ret: c[2].parse().ok()?,
            length: c[3].parse().ok()?,
            outcome: Outcome::parse(c[4])?,
            components: [
                c[5].parse().ok()?,
                c[6].parse().ok()?,
                c[7].parse().ok()?,
                progress,
            ],
            world: 0,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_and_row_come_from_one_list() {
        assert_eq!(
            UpdateMetrics::csv_header(),
            "global_step,update,charts/SPS,charts/learning_rate,losses/policy_loss,losses/value_loss,losses/entropy,losses/approx_kl,losses/clipfrac,losses/explained_variance,losses/grad_norm,charts/episodes,charts/episodic_return,charts/episodic_length,charts/success_rate,charts/timeout_rate,charts/collision_rate"
        );
        let m = UpdateMetrics {
            global_step: 2048,
            update: 1,
            sps: 12345.678,
            ..Default::default()
        };
        let row = m.csv_row();
        assert!(row.starts_with("2048,1,12345.7,0,"), "{row}");
        assert_eq!(
            row.split(',').count(),
            UpdateMetrics::csv_header().split(',').count()
        );
    }

    #[test]
    fn a_mixture_adds_one_pair_of_columns_per_world() {
        let names = vec!["b".to_string(), "city".to_string()];
        assert_eq!(
            UpdateMetrics::csv_header_for(&names[..1], true),
            UpdateMetrics::csv_header()
        );
        let header = UpdateMetrics::csv_header_for(&names, false);
        assert!(
            header.ends_with(",worlds/b/episodes,worlds/b/success_rate,worlds/city/episodes,worlds/city/success_rate"),
            "{header}"
        );
        let ep = |world, outcome| EpisodeRecord {
            global_step: 1,
            env: 0,
            ret: 0.0,
            length: 1,
            outcome,
            components: [0.0; 4],
            world,
        };
        let eps = [
            ep(0, Outcome::Success),
            ep(0, Outcome::Timeout),
            ep(0, Outcome::Success),
            ep(0, Outcome::Collision),
        ];
        let mut m = UpdateMetrics::default();
        m.summarise_worlds(&eps, 2);
        assert_eq!(m.worlds[0], (4, 0.5));
        assert_eq!(m.worlds[1].0, 0);
        assert!(m.worlds[1].1.is_nan());
        let row = m.csv_row();
        assert_eq!(row.split(',').count(), header.split(',').count());
        assert!(row.ends_with(",4,0.5,0,NaN"), "{row}");
        // With a curriculum, a third column per world: its share of new episodes.
        let header = UpdateMetrics::csv_header_for(&names, true);
        assert!(
            header.ends_with(",worlds/b/success_rate,worlds/b/weight,worlds/city/episodes,worlds/city/success_rate,worlds/city/weight"),
            "{header}"
        );
        m.world_weights = vec![0.25, 0.75];
        let row = m.csv_row();
        assert_eq!(row.split(',').count(), header.split(',').count());
        assert!(row.ends_with(",0.75"), "{row}");
        m.summarise_worlds(&eps, 1);
        assert!(m.worlds.is_empty());
    }

    #[test]
    fn episode_rows_round_trip() {
        let e = EpisodeRecord {
            global_step: 96,
            env: 3,
            ret: -0.123,
            length: 17,
            outcome: Outcome::Collision,
            components: [-1.0, -0.017, 0.0, 0.25],
            world: 0,
        };
        assert_eq!(EpisodeRecord::parse_csv(&e.csv_row()), Some(e.clone()));
        assert_eq!(EpisodeRecord::parse_csv("96,3,-0.1"), None);
        // A row of a file written before the progress column: progress 0.
        let old = "96,3,-0.123,17,collision,-1,-0.017,0";
        let want = EpisodeRecord {
            components: [-1.0, -0.017, 0.0, 0.0],
            ..e
        };
        assert_eq!(EpisodeRecord::parse_csv(old), Some(want));
    }
}
