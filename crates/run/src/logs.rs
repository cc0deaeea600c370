//! The run's CSV logs: `metrics.csv` (one row per update) and `episodes.csv` (one row per
//! finished training episode), appended as training goes and cut back to a checkpoint's
//! step when an interrupted run resumes.

use crate::error::RunError;
use reppo_ppo::io::write_atomic;
use reppo_ppo::{EpisodeRecord, UpdateMetrics};
use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Write};
use std::path::Path;

/// Creates `path` holding just `header` (refusing to replace an existing file).
pub fn create_csv(path: &Path, header: &str) -> Result<File, RunError> {
    let mut f = OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(path)
        .map_err(RunError::io("cannot create", path))?;
    writeln!(f, "{header}").map_err(RunError::io("cannot write", path))?;
    Ok(f)
}

/// Opens `path` for appending.
pub fn append_csv(path: &Path) -> Result<File, RunError> {
    OpenOptions::new()
        .append(true)
        .open(path)
        .map_err(RunError::io("cannot open", path))
}

/// Keeps the header and the rows whose first column (global step) is at most `step`,
/// rewriting the file atomically; returns the kept rows. A line cut short by a kill is
/// dropped; a wrong header is an error (not a file this program wrote).
pub fn truncate_csv(path: &Path, header: &str, step: u64) -> Result<Vec<String>, RunError> {
    let original = std::fs::read(path).map_err(RunError::io("cannot read", path))?;
    let mut out = String::new();
    let mut kept = Vec::new();
    let columns = header.split(',').count();
    for (k, line) in BufReader::new(original.as_slice()).lines().enumerate() {
        let line = line.map_err(RunError::io("cannot read", path))?;
        if k == 0 {
            if line != header {
                return Err(RunError::BadLog {
                    path: path.to_path_buf(),
                    reason: "unexpected header (not a file reppo wrote?)".into(),
                });
            }
            out.push_str(&line);
            out.push('\n');
            continue;
        }
        if line.split(',').count() != columns {
            continue;
        }
        match line.split(',').next().and_then(|c| c.parse::<u64>().ok()) {
            Some(s) if s <= step => {
                out.push_str(&line);
                out.push('\n');
                kept.push(line);
            }
            _ => {}
        }
    }
    // Nothing to drop (a run resumed right at its checkpoint, or a finished one): the
    // file is left untouched, byte for byte and inode.
    if out.as_bytes() != original.as_slice() {
        write_atomic(path, out.as_bytes())?;
    }
    Ok(kept)
}

/// [`truncate_csv`] for `episodes.csv`: a file written before the progress column
/// ([`EpisodeRecord::CSV_HEADER_WITHOUT_PROGRESS`]) is first rewritten with it, each
/// complete row's progress sum 0 (exact for runs without the `P` reward), so the rows a
/// resumed run appends match the header.
pub fn truncate_episodes(path: &Path, step: u64) -> Result<Vec<String>, RunError> {
    let text = std::fs::read_to_string(path).map_err(RunError::io("cannot read", path))?;
    let mut lines = text.lines();
    if lines.next() == Some(EpisodeRecord::CSV_HEADER_WITHOUT_PROGRESS) {
        let old_columns = EpisodeRecord::CSV_HEADER_WITHOUT_PROGRESS
            .split(',')
            .count();
        let mut out = format!("{}\n", EpisodeRecord::CSV_HEADER);
        for line in lines.filter(|l| l.split(',').count() == old_columns) {
            out.push_str(line);
            out.push_str(",0\n");
        }
        write_atomic(path, out.as_bytes())?;
    }
    truncate_csv(path, EpisodeRecord::CSV_HEADER, step)
}

/// Reads a run's `episodes.csv` (files without the progress column too, with progress
/// sums of 0).
pub fn read_episodes(dir: &Path) -> Result<Vec<EpisodeRecord>, RunError> {
    let path = dir.join(crate::EPISODES_FILE);
    let text = std::fs::read_to_string(&path).map_err(RunError::io("cannot read", &path))?;
    let mut lines = text.lines();
    let header = lines.next();
    if header != Some(EpisodeRecord::CSV_HEADER)
        && header != Some(EpisodeRecord::CSV_HEADER_WITHOUT_PROGRESS)
    {
        return Err(RunError::BadLog {
            path,
            reason: "unexpected header (not a file reppo wrote?)".into(),
        });
    }
    lines
        .map(|l| {
            EpisodeRecord::parse_csv(l).ok_or_else(|| RunError::BadLog {
                path: path.clone(),
                reason: format!("bad row `{l}`"),
            })
        })
        .collect()
}

/// Reads a run's `metrics.csv` as `(column names, rows of numbers)` (`NaN` kept).
pub fn read_metrics(dir: &Path) -> Result<(Vec<String>, Vec<Vec<f64>>), RunError> {
    let path = dir.join(crate::METRICS_FILE);
    let text = std::fs::read_to_string(&path).map_err(RunError::io("cannot read", &path))?;
    let mut lines = text.lines();
    let fixed = UpdateMetrics::csv_header();
    // The fixed columns, then (a run on a mixture of worlds) `worlds/<name>/...` pairs.
    let header = lines.next().unwrap_or_default();
    let names: Vec<String> = header.split(',').map(String::from).collect();
    let fixed_len = fixed.split(',').count();
    if !header.starts_with(fixed.as_str())
        || names.len() < fixed_len
        || !names[fixed_len..].iter().all(|n| n.starts_with("worlds/"))
    {
        return Err(RunError::BadLog {
            path,
            reason: "unexpected header (not a file reppo wrote?)".into(),
        });
    }
    let rows = lines
        .map(|l| {
            let v: Result<Vec<f64>, _> = l.split(',').map(str::parse::<f64>).collect();
            match v {
                Ok(v) if v.len() == names.len() => Ok(v),
                _ => Err(RunError::BadLog {
                    path: path.clone(),
                    reason: format!("bad row `{l}`"),
                }),
            }
        })
        .collect::<Result<_, _>>()?;
    Ok((names, rows))
}
