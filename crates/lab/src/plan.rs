//! A grid as steps that any driver can execute, for drivers other than the CLI's own
//! worker threads (the Ray sweep of the Python package runs each step as a Ray task).
//!
//! The steps, in order: [`Grid::pin`]; [`Grid::run`] for every name of
//! [`Grid::main_runs`] (in any order, anywhere: each writes only its own folder);
//! [`Grid::baselines`]; for the study, [`Grid::long_runs`] (picked from the main
//! column's results) and [`Grid::run`] for each; then [`Grid::report`]. The runs,
//! folders, markers and report are those of `reppo reproduce` / `reppo study`, so a
//! grid run either way gives the same `results.json` / `study.json`.

use crate::grid::{self, run_dir, ReproduceConfig, RunSpec, DONE_FILE};
use crate::options::{find_run, pin_reproduce, pin_study, GridOptions};
use crate::study::{self, StudyConfig};
use crate::{LabError, RunInfo};
use reppo_sim::ConfigError;
use std::path::Path;

/// Which grid.
#[derive(Clone, Debug)]
pub enum Grid {
    /// `reppo reproduce`: the paper's section 4.
    Reproduce(ReproduceConfig),
    /// `reppo study`: the difficulty ladder.
    Study(StudyConfig),
}

impl Grid {
    /// The grid `kind` (`reproduce` or `study`) with `options`; the error names the
    /// setting (or `kind`).
    pub fn new(kind: &str, options: &GridOptions) -> Result<Grid, ConfigError> {
        match kind {
            "reproduce" => Ok(Grid::Reproduce(options.reproduce()?)),
            "study" => Ok(Grid::Study(options.study()?)),
            other => Err(ConfigError::new(
                "kind",
                other,
                "must be `reproduce` or `study`",
            )),
        }
    }

    /// The runner settings shared by every run.
    fn runner(&self) -> ReproduceConfig {
        match self {
            Grid::Reproduce(c) => c.clone(),
            Grid::Study(c) => c.runner(),
        }
    }

    /// Records the settings in `out` or checks them against the ones there.
    pub fn pin(&self, out: &Path) -> Result<(), LabError> {
        match self {
            Grid::Reproduce(c) => pin_reproduce(out, c),
            Grid::Study(c) => pin_study(out, c),
        }
    }

    /// The runs known before any result: the whole reproduction, or the study's main
    /// column and reward study.
    pub fn main_runs(&self) -> Vec<RunSpec> {
        match self {
            Grid::Reproduce(c) => grid::grid(c),
            Grid::Study(c) => study::main_grid(c),
        }
    }

    /// The study's long-budget column, chosen by its fixed rule from the main column's
    /// results in `out` (which must be done); empty for the reproduction.
    pub fn long_runs(&self, out: &Path) -> Result<(Vec<&'static str>, Vec<RunSpec>), LabError> {
        match self {
            Grid::Reproduce(_) => Ok((Vec::new(), Vec::new())),
            Grid::Study(c) => {
                let rungs = study::long_rungs(c, out)?;
                let runs = study::long_grid(c, &rungs);
                Ok((rungs, runs))
            }
        }
    }

    /// Whether run `name` is done (its `DONE` marker).
    pub fn done(out: &Path, name: &str) -> bool {
        out.join("runs").join(name).join(DONE_FILE).exists()
    }

    /// Trains and evaluates run `name` on `threads` threads, resuming it if it was
    /// interrupted; nothing to do if it is done. Names come from [`Grid::main_runs`] or
    /// [`Grid::long_runs`] (every rung's long column is accepted).
    pub fn run(&self, out: &Path, name: &str, threads: usize) -> Result<(), LabError> {
        if Self::done(out, name) {
            return Ok(());
        }
        let mut runs = self.main_runs();
        if let Grid::Study(c) = self {
            let all: Vec<&str> = c.rungs().iter().map(|r| r.name).collect();
            runs.extend(study::long_grid(c, &all));
        }
        let spec = find_run(&runs, name)?;
        let dir = run_dir(out, spec);
        if let Some(parent) = dir.parent() {
            std::fs::create_dir_all(parent).map_err(LabError::io("cannot create", parent))?;
        }
        grid::run_one(&self.runner(), spec, &dir, threads).map_err(|e| LabError::RunFailed {
            name: name.into(),
            source: Box::new(e),
        })
    }

    /// The evaluations that are not training runs (skipping those already written): the
    /// oracle's and the reactive rule's, and for the reproduction the Scenario-B models
    /// flown zero-shot in the example scenes. The report only reads them.
    pub fn baselines(&self, out: &Path) -> Result<(), LabError> {
        match self {
            Grid::Reproduce(c) => {
                grid::run_baselines(c, out)?;
                crate::zero_shot::run_evals(c, out, &grid::grid(c))?;
                Ok(())
            }
            Grid::Study(c) => study::run_study_baselines(c, out),
        }
    }

    /// The whole grid on this machine with the runner's worker threads (`jobs`): the
    /// pinned settings, the main runs, the evaluations and, for the study, the
    /// long-budget column; `progress` gets a line per step and finished run. Rerunning
    /// skips what is done. [`Grid::report`] then writes the report. (`reppo reproduce`
    /// and `reppo study`; the Ray sweep runs the same steps as tasks.)
    pub fn run_local(
        &self,
        out: &Path,
        mut progress: impl FnMut(&str) + Send,
    ) -> Result<(), LabError> {
        self.pin(out)?;
        match self {
            Grid::Reproduce(c) => {
                grid::run_all(c, &grid::grid(c), out, &mut progress)?;
                progress("evaluating the oracle and reactive baselines, and the Scenario-B models zero-shot in the example scenes");
                self.baselines(out)
            }
            Grid::Study(c) => study::run_study(c, out, progress).map(|_| ()),
        }
    }

    /// Writes the report (`REPORT.md` + `results.json`, or `STUDY.md` + `study.json`)
    /// and its figures; every run must be done.
    pub fn report(&self, out: &Path, info: &RunInfo) -> Result<(), LabError> {
        match self {
            Grid::Reproduce(c) => crate::write_report(out, c, &grid::grid(c), info),
            Grid::Study(c) => {
                let (rungs, _) = self.long_runs(out)?;
                crate::write_study_report(out, c, &rungs, info)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_unknown_kind_or_run_is_refused() {
        let e = Grid::new("sweep", &GridOptions::default()).unwrap_err();
        assert_eq!(e.field, "kind");
        let g = Grid::new(
            "reproduce",
            &GridOptions {
                quick: true,
                ..Default::default()
            },
        )
        .unwrap();
        let dir = tempfile::tempdir().unwrap();
        let e = g.run(dir.path(), "no-such-run", 1).unwrap_err();
        assert!(e.to_string().contains("no run named no-such-run"), "{e}");
    }

    #[test]
    fn study_runs_include_every_long_column() {
        let g = Grid::new(
            "study",
            &GridOptions {
                quick: true,
                ..Default::default()
            },
        )
        .unwrap();
        assert!(g.main_runs().iter().any(|r| r.name.starts_with("b/")));
        let Grid::Study(c) = &g else { unreachable!() };
        let long = study::long_grid(c, &["city"]);
        assert!(long.iter().all(|r| r.name.starts_with("city-long/")));
    }
}
