//! The episodic novelty bonus, a learning aid for exploration under partial observation
//! (off in the paper's settings; `ppo.novelty_coef`).
//!
//! Each step that leaves its episode running earns `coef / sqrt(n)` on top of the env's
//! reward, `n` the number of steps of this episode that ended in the square cell (side
//! `ppo.novelty_cell` metres, in the episode's own start-relative frame) the UAV is now
//! in. This is count-based exploration (the `1 / sqrt(n)` bonus of MBIE-EB, Strehl and
//! Littman 2008; pseudo-counts, Bellemare et al. 2016) kept per episode, as the episodic
//! bonus of Never Give Up (Badia et al. 2020) and E3B (Henaff et al. 2022) is, which is
//! what a world that changes every episode calls for: a count that outlived its episode
//! would reward cells of a layout that no longer exists. The counts use the UAV's
//! position relative to its start, which the policy's own odometry (DRPAR's state) also
//! knows; they are the learner's, so the env's rewards, the episode returns and every
//! evaluation are unchanged by it.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// One env's counts, as saved: `(cell x, cell y, steps ended in it)` in cell order.
pub type SavedCounts = Vec<(i32, i32, u32)>;

/// The visit counts of every env's current episode.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EpisodicNovelty {
    /// Whether the bonus is on (the configured first coefficient is positive): counts are
    /// kept, saved and loaded even while a schedule has brought `coef` to 0.
    on: bool,
    coef: f32,
    cell: f32,
    counts: Vec<BTreeMap<(i32, i32), u32>>,
}

impl EpisodicNovelty {
    /// Counts for `envs` envs, bonus `coef`, cells of `cell` metres.
    pub fn new(envs: usize, coef: f64, cell: f64) -> Self {
        Self {
            on: coef > 0.0,
            coef: coef as f32,
            cell: cell as f32,
            counts: vec![BTreeMap::new(); envs],
        }
    }

    /// Whether the bonus is on (the coefficient given to [`Self::new`] is positive).
    pub fn on(&self) -> bool {
        self.on
    }

    /// Sets the coefficient of the steps that follow (a schedule's value for this
    /// update, `ppo.novelty_coef_final`); the counts are kept.
    pub fn set_coef(&mut self, coef: f64) {
        self.coef = coef as f32;
    }

    /// Counts a step of env `env` that ended at `rel` (metres from the episode's start)
    /// and returns its bonus.
    pub fn visit(&mut self, env: usize, rel: [f32; 2]) -> f32 {
        let key = (
            (rel[0] / self.cell).floor() as i32,
            (rel[1] / self.cell).floor() as i32,
        );
        let n = self.counts[env].entry(key).or_insert(0);
        *n += 1;
        self.coef / (*n as f32).sqrt()
    }

    /// Forgets env `env`'s counts (its episode ended).
    pub fn end_episode(&mut self, env: usize) {
        self.counts[env].clear();
    }

    /// The counts, for a checkpoint (empty when the bonus is off, so that checkpoints
    /// without it are unchanged).
    pub fn save(&self) -> Vec<SavedCounts> {
        if !self.on() {
            return Vec::new();
        }
        self.counts
            .iter()
            .map(|m| m.iter().map(|(&(x, y), &n)| (x, y, n)).collect())
            .collect()
    }

    /// Puts back counts [`Self::save`] returned; an error names what does not fit.
    pub fn load(&mut self, saved: &[SavedCounts]) -> Result<(), String> {
        if !self.on() {
            return if saved.is_empty() {
                Ok(())
            } else {
                Err("it holds novelty counts, but the config has no novelty bonus".into())
            };
        }
        if saved.len() != self.counts.len() {
            return Err(format!(
                "it holds novelty counts of {} envs, the config {} envs",
                saved.len(),
                self.counts.len()
            ));
        }
        for (m, s) in self.counts.iter_mut().zip(saved) {
            m.clear();
            for &(x, y, n) in s {
                if n == 0 {
                    return Err("a novelty count is 0".into());
                }
                m.insert((x, y), n);
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bonus_falls_as_one_over_the_root_of_the_count_per_cell_and_episode() {
        let mut n = EpisodicNovelty::new(2, 0.04, 2.0);
        assert_eq!(n.visit(0, [0.5, 0.5]), 0.04);
        assert_eq!(n.visit(0, [1.9, 0.1]), 0.04 / 2f32.sqrt());
        assert_eq!(n.visit(0, [1.9, 1.9]), 0.04 / 3f32.sqrt());
        // Another cell (negative coordinates floor away from zero), another env.
        assert_eq!(n.visit(0, [-0.1, 0.5]), 0.04);
        assert_eq!(n.visit(1, [0.5, 0.5]), 0.04);
        n.end_episode(0);
        assert_eq!(n.visit(0, [0.5, 0.5]), 0.04);
    }

    #[test]
    fn saved_counts_come_back_and_mismatches_are_refused() {
        let mut a = EpisodicNovelty::new(2, 0.01, 2.0);
        a.visit(0, [3.0, -5.0]);
        a.visit(0, [3.0, -5.0]);
        a.visit(1, [0.0, 0.0]);
        let saved = a.save();
        assert_eq!(saved, vec![vec![(1, -3, 2)], vec![(0, 0, 1)]]);
        let mut b = EpisodicNovelty::new(2, 0.01, 2.0);
        b.load(&saved).unwrap();
        assert_eq!(a, b);
        assert!(EpisodicNovelty::new(3, 0.01, 2.0).load(&saved).is_err());
        let mut off = EpisodicNovelty::new(2, 0.0, 2.0);
        assert!(off.save().is_empty());
        assert!(off.load(&saved).is_err());
        off.load(&[]).unwrap();
    }
}
