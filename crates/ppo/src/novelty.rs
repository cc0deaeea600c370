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
//!
//! At free altitude the cells are columns over the plane unless `ppo.novelty_cell_height`
//! is set (issue 44): then each column is cut into altitude bands of that height (the
//! altitude, too, relative to the start), so a pilot that searches the target's altitude
//! earns the bonus that covering ground earns. Saved counts keep their two formats apart:
//! columns as `(x, y, n)` (the format of every checkpoint before the option), cells as
//! `(x, y, band, n)`.

use std::collections::BTreeMap;

/// One env's counts over columns, as saved: `(cell x, cell y, steps ended in it)` in cell
/// order.
pub type SavedCounts = Vec<(i32, i32, u32)>;

/// One env's counts over 3D cells (`ppo.novelty_cell_height`), as saved: `(cell x, cell y,
/// altitude band, steps ended in it)` in cell order.
pub type SavedCounts3 = Vec<(i32, i32, i32, u32)>;

/// A cell: `(x, y, altitude band)` in cell units (the band 0 over columns).
type Cell = (i32, i32, i32);

/// The visit counts of every env's current episode.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EpisodicNovelty {
    /// Whether the bonus is on (the configured first coefficient is positive): counts are
    /// kept, saved and loaded even while a schedule has brought `coef` to 0.
    on: bool,
    coef: f32,
    cell: f32,
    /// The altitude bands' height, metres; 0: columns (the band is always 0).
    cell_height: f32,
    counts: Vec<BTreeMap<Cell, u32>>,
}

impl EpisodicNovelty {
    /// Counts for `envs` envs, bonus `coef`, cells of `cell` metres, cut into altitude
    /// bands of `cell_height` metres (0: columns).
    pub fn new(envs: usize, coef: f64, cell: f64, cell_height: f64) -> Self {
        Self {
            on: coef > 0.0,
            coef: coef as f32,
            cell: cell as f32,
            cell_height: cell_height as f32,
            counts: vec![BTreeMap::new(); envs],
        }
    }

    /// Whether the bonus is on (the coefficient given to [`Self::new`] is positive).
    pub fn on(&self) -> bool {
        self.on
    }

    /// Whether the cells are cut into altitude bands.
    pub fn banded(&self) -> bool {
        self.cell_height > 0.0
    }

    /// Sets the coefficient of the steps that follow (a schedule's value for this
    /// update, `ppo.novelty_coef_final`); the counts are kept.
    pub fn set_coef(&mut self, coef: f64) {
        self.coef = coef as f32;
    }

    /// Counts a step of env `env` that ended at `rel` (metres from the episode's start:
    /// east, north, up; the last is ignored over columns) and returns its bonus.
    pub fn visit(&mut self, env: usize, rel: [f32; 3]) -> f32 {
        let band = if self.banded() {
            (rel[2] / self.cell_height).floor() as i32
        } else {
            0
        };
        let key = (
            (rel[0] / self.cell).floor() as i32,
            (rel[1] / self.cell).floor() as i32,
            band,
        );
        let n = self.counts[env].entry(key).or_insert(0);
        *n += 1;
        self.coef / (*n as f32).sqrt()
    }

    /// Forgets env `env`'s counts (its episode ended).
    pub fn end_episode(&mut self, env: usize) {
        self.counts[env].clear();
    }

    /// The counts over columns, for a checkpoint (empty when the bonus is off or banded,
    /// so that checkpoints without it are unchanged).
    pub fn save(&self) -> Vec<SavedCounts> {
        if !self.on() || self.banded() {
            return Vec::new();
        }
        self.counts
            .iter()
            .map(|m| m.iter().map(|(&(x, y, _), &n)| (x, y, n)).collect())
            .collect()
    }

    /// The counts over 3D cells, for a checkpoint (empty unless the bonus is on and
    /// banded).
    pub fn save3(&self) -> Vec<SavedCounts3> {
        if !self.on() || !self.banded() {
            return Vec::new();
        }
        self.counts
            .iter()
            .map(|m| m.iter().map(|(&(x, y, z), &n)| (x, y, z, n)).collect())
            .collect()
    }

    /// Puts back counts [`Self::save`] and [`Self::save3`] returned; an error names what
    /// does not fit.
    pub fn load(&mut self, saved: &[SavedCounts], saved3: &[SavedCounts3]) -> Result<(), String> {
        if !self.on() {
            return if saved.is_empty() && saved3.is_empty() {
                Ok(())
            } else {
                Err("it holds novelty counts, but the config has no novelty bonus".into())
            };
        }
        let cells: Vec<Vec<(Cell, u32)>> = match (self.banded(), saved.is_empty(), saved3.is_empty()) {
            (false, _, false) => {
                return Err("it holds novelty counts over altitude bands, but the config counts columns (no ppo.novelty_cell_height)".into())
            }
            (true, false, _) => {
                return Err("it holds novelty counts over columns, but the config counts altitude bands (ppo.novelty_cell_height)".into())
            }
            (false, _, true) => saved
                .iter()
                .map(|s| s.iter().map(|&(x, y, n)| ((x, y, 0), n)).collect())
                .collect(),
            (true, true, _) => saved3
                .iter()
                .map(|s| s.iter().map(|&(x, y, z, n)| ((x, y, z), n)).collect())
                .collect(),
        };
        if cells.len() != self.counts.len() {
            return Err(format!(
                "it holds novelty counts of {} envs, the config {} envs",
                cells.len(),
                self.counts.len()
            ));
        }
        for (m, s) in self.counts.iter_mut().zip(cells) {
            m.clear();
            for (key, n) in s {
                if n == 0 {
                    return Err("a novelty count is 0".into());
                }
                m.insert(key, n);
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
        let mut n = EpisodicNovelty::new(2, 0.04, 2.0, 0.0);
        assert_eq!(n.visit(0, [0.5, 0.5, 0.0]), 0.04);
        assert_eq!(n.visit(0, [1.9, 0.1, 0.0]), 0.04 / 2f32.sqrt());
        assert_eq!(n.visit(0, [1.9, 1.9, 0.0]), 0.04 / 3f32.sqrt());
        // Another cell (negative coordinates floor away from zero), another env.
        assert_eq!(n.visit(0, [-0.1, 0.5, 0.0]), 0.04);
        assert_eq!(n.visit(1, [0.5, 0.5, 0.0]), 0.04);
        n.end_episode(0);
        assert_eq!(n.visit(0, [0.5, 0.5, 0.0]), 0.04);
    }

    #[test]
    fn saved_counts_come_back_and_mismatches_are_refused() {
        let mut a = EpisodicNovelty::new(2, 0.01, 2.0, 0.0);
        a.visit(0, [3.0, -5.0, 0.0]);
        a.visit(0, [3.0, -5.0, 0.0]);
        a.visit(1, [0.0, 0.0, 0.0]);
        let saved = a.save();
        assert_eq!(saved, vec![vec![(1, -3, 2)], vec![(0, 0, 1)]]);
        let mut b = EpisodicNovelty::new(2, 0.01, 2.0, 0.0);
        b.load(&saved, &[]).unwrap();
        assert_eq!(a, b);
        assert!(EpisodicNovelty::new(3, 0.01, 2.0, 0.0)
            .load(&saved, &[])
            .is_err());
        let mut off = EpisodicNovelty::new(2, 0.0, 2.0, 0.0);
        assert!(off.save().is_empty());
        assert!(off.load(&saved, &[]).is_err());
        off.load(&[], &[]).unwrap();
    }

    #[test]
    fn altitude_bands_count_apart_and_columns_ignore_the_altitude() {
        let mut cols = EpisodicNovelty::new(1, 0.04, 2.0, 0.0);
        assert_eq!(cols.visit(0, [0.5, 0.5, 0.2]), 0.04);
        assert_eq!(cols.visit(0, [0.5, 0.5, 9.0]), 0.04 / 2f32.sqrt());
        let mut bands = EpisodicNovelty::new(1, 0.04, 2.0, 3.0);
        assert_eq!(bands.visit(0, [0.5, 0.5, 0.2]), 0.04);
        assert_eq!(bands.visit(0, [0.5, 0.5, 2.9]), 0.04 / 2f32.sqrt());
        // Above the band, and below the start (negative altitudes floor down).
        assert_eq!(bands.visit(0, [0.5, 0.5, 3.0]), 0.04);
        assert_eq!(bands.visit(0, [0.5, 0.5, -0.1]), 0.04);
        assert_eq!(
            bands.save3(),
            vec![vec![(0, 0, -1, 1), (0, 0, 0, 2), (0, 0, 1, 1)]]
        );
    }

    #[test]
    fn banded_counts_come_back_in_their_own_format_and_the_two_formats_do_not_mix() {
        let mut a = EpisodicNovelty::new(2, 0.01, 2.0, 2.5);
        a.visit(0, [3.0, -5.0, 6.0]);
        a.visit(1, [0.0, 0.0, -1.0]);
        assert!(
            a.save().is_empty(),
            "banded counts never use the columns' format"
        );
        let saved3 = a.save3();
        assert_eq!(saved3, vec![vec![(1, -3, 2, 1)], vec![(0, 0, -1, 1)]]);
        let mut b = EpisodicNovelty::new(2, 0.01, 2.0, 2.5);
        b.load(&[], &saved3).unwrap();
        assert_eq!(a, b);
        // A banded checkpoint into a columns config, and the other way round.
        let err = EpisodicNovelty::new(2, 0.01, 2.0, 0.0)
            .load(&[], &saved3)
            .unwrap_err();
        assert!(err.contains("altitude bands"), "{err}");
        let mut cols = EpisodicNovelty::new(2, 0.01, 2.0, 0.0);
        cols.visit(0, [1.0, 1.0, 0.0]);
        assert!(cols.save3().is_empty());
        let err = b.load(&cols.save(), &[]).unwrap_err();
        assert!(err.contains("columns"), "{err}");
        assert!(EpisodicNovelty::new(2, 0.0, 2.0, 2.5)
            .load(&[], &saved3)
            .is_err());
    }
}
