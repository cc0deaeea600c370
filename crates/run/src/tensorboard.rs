//! TensorBoard event files, written as training goes (`<run>/tb/`): the same scalars as
//! `metrics.csv`, under the same names, at step = env steps, and the final evaluation.
//!
//! The format is TensorFlow's: a TFRecord file (each record `u64` length, masked CRC32C
//! of the length, the bytes, masked CRC32C of the bytes; little-endian) of `Event`
//! protobufs (`tensorflow/core/util/event.proto`, `summary.proto`); the first event
//! carries `file_version = "brain.Event:2"`. The messages are declared here with `prost`
//! (only the fields written); the checksums come from the `crc32c` crate. TensorBoard's
//! own reader (`EventAccumulator`) reads the files back in the Python tests.
//!
//! The file is named `events.out.tfevents.0.reppo` (TensorBoard needs `tfevents` in the
//! name; a fixed name keeps one file per run). On resume, records after the checkpoint's
//! step are dropped, as the CSV rows are. Event times are wall-clock times, so this file,
//! like `metrics.csv`'s `charts/SPS`, differs between two runs of one config.

use crate::error::RunError;
use prost::Message;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The folder of a run's event file.
pub const TB_DIR: &str = "tb";
/// The event file's name.
pub const EVENT_FILE: &str = "events.out.tfevents.0.reppo";

/// `tensorflow.Event` (the fields reppo writes).
#[derive(Clone, PartialEq, Message)]
pub struct Event {
    /// Seconds since the epoch.
    #[prost(double, tag = "1")]
    pub wall_time: f64,
    /// The global step.
    #[prost(int64, tag = "2")]
    pub step: i64,
    /// `brain.Event:2` in the first event of a file.
    #[prost(string, optional, tag = "3")]
    pub file_version: Option<String>,
    /// Scalars.
    #[prost(message, optional, tag = "5")]
    pub summary: Option<Summary>,
}

/// `tensorflow.Summary`.
#[derive(Clone, PartialEq, Message)]
pub struct Summary {
    /// The values.
    #[prost(message, repeated, tag = "1")]
    pub value: Vec<SummaryValue>,
}

/// `tensorflow.Summary.Value` with a `simple_value`.
#[derive(Clone, PartialEq, Message)]
pub struct SummaryValue {
    /// The scalar's name.
    #[prost(string, tag = "1")]
    pub tag: String,
    /// Its value.
    #[prost(float, optional, tag = "2")]
    pub simple_value: Option<f32>,
}

fn masked_crc(bytes: &[u8]) -> u32 {
    let c = crc32c::crc32c(bytes);
    c.rotate_right(15).wrapping_add(0xa282_ead8)
}

/// One TFRecord of `data`.
pub fn record(data: &[u8]) -> Vec<u8> {
    let len = (data.len() as u64).to_le_bytes();
    let mut out = Vec::with_capacity(data.len() + 16);
    out.extend_from_slice(&len);
    out.extend_from_slice(&masked_crc(&len).to_le_bytes());
    out.extend_from_slice(data);
    out.extend_from_slice(&masked_crc(data).to_le_bytes());
    out
}

/// The records of a TFRecord file, checking both checksums (a record cut short by a kill
/// ends the list).
pub fn records(bytes: &[u8]) -> Vec<&[u8]> {
    let mut out = Vec::new();
    let mut at = 0;
    while at + 12 <= bytes.len() {
        let len_bytes = &bytes[at..at + 8];
        let len = u64::from_le_bytes(len_bytes.try_into().expect("8 bytes")) as usize;
        let crc = u32::from_le_bytes(bytes[at + 8..at + 12].try_into().expect("4 bytes"));
        if crc != masked_crc(len_bytes) || at + 12 + len + 4 > bytes.len() {
            break;
        }
        let data = &bytes[at + 12..at + 12 + len];
        let dcrc = u32::from_le_bytes(bytes[at + 12 + len..at + 16 + len].try_into().expect("4"));
        if dcrc != masked_crc(data) {
            break;
        }
        out.push(data);
        at += 16 + len;
    }
    out
}

fn now() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// An event file being appended to.
pub struct EventWriter {
    path: PathBuf,
    file: std::fs::File,
}

impl EventWriter {
    /// Creates `<dir>/tb/events...` with its version event, or, when it exists, keeps the
    /// events up to `keep_until_step` (a resume) and appends after them.
    pub fn open(dir: &Path, keep_until_step: Option<u64>) -> Result<Self, RunError> {
        let tb = dir.join(TB_DIR);
        std::fs::create_dir_all(&tb).map_err(RunError::io("cannot create", &tb))?;
        let path = tb.join(EVENT_FILE);
        let existing = std::fs::read(&path).ok();
        let kept: Vec<u8> = match (keep_until_step, existing.as_deref()) {
            (Some(step), Some(bytes)) => records(bytes)
                .into_iter()
                .filter(|r| {
                    Event::decode(*r)
                        .is_ok_and(|e| e.file_version.is_some() || e.step as u64 <= step)
                })
                .flat_map(record)
                .collect(),
            _ => {
                let first = Event {
                    wall_time: now(),
                    step: 0,
                    file_version: Some("brain.Event:2".into()),
                    summary: None,
                };
                record(&first.encode_to_vec())
            }
        };
        // A resume with nothing to drop leaves the file as it is (regression: resuming a
        // finished run rewrote its events file).
        if existing.as_deref() != Some(kept.as_slice()) {
            reppo_ppo::io::write_atomic(&path, &kept)?;
        }
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(&path)
            .map_err(RunError::io("cannot open", &path))?;
        Ok(Self { path, file })
    }

    /// Appends one event with `scalars` at `step` (non-finite values are left out, as
    /// TensorBoard cannot plot them).
    pub fn scalars(&mut self, step: u64, scalars: &[(&str, f64)]) -> Result<(), RunError> {
        let value = scalars
            .iter()
            .filter(|(_, v)| v.is_finite())
            .map(|(tag, v)| SummaryValue {
                tag: (*tag).to_string(),
                simple_value: Some(*v as f32),
            })
            .collect();
        let e = Event {
            wall_time: now(),
            step: step as i64,
            file_version: None,
            summary: Some(Summary { value }),
        };
        self.file
            .write_all(&record(&e.encode_to_vec()))
            .and_then(|()| self.file.flush())
            .map_err(RunError::io("cannot write", &self.path))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_round_trip_and_a_cut_record_ends_the_file() {
        let a = record(b"hello");
        let b = record(&[7u8; 300]);
        let mut f = [a.clone(), b.clone()].concat();
        assert_eq!(records(&f), vec![&b"hello"[..], &[7u8; 300][..]]);
        f.truncate(f.len() - 3);
        assert_eq!(records(&f).len(), 1);
        // The masked CRC32C of TensorFlow's reference: crc32c("") = 0.
        assert_eq!(masked_crc(b""), 0xa282_ead8);
    }

    #[test]
    fn resume_keeps_events_up_to_the_checkpoint() {
        let d = tempfile::tempdir().unwrap();
        let mut w = EventWriter::open(d.path(), None).unwrap();
        for step in [100, 200, 300] {
            w.scalars(step, &[("losses/value_loss", step as f64), ("x", f64::NAN)])
                .unwrap();
        }
        drop(w);
        let mut w = EventWriter::open(d.path(), Some(200)).unwrap();
        w.scalars(300, &[("losses/value_loss", 3.0)]).unwrap();
        let bytes = std::fs::read(d.path().join(TB_DIR).join(EVENT_FILE)).unwrap();
        let events: Vec<Event> = records(&bytes)
            .into_iter()
            .map(|r| Event::decode(r).unwrap())
            .collect();
        let steps: Vec<i64> = events.iter().map(|e| e.step).collect();
        assert_eq!(steps, vec![0, 100, 200, 300]);
        assert_eq!(events[0].file_version.as_deref(), Some("brain.Event:2"));
        let last = events[3].summary.as_ref().unwrap();
        assert_eq!(last.value.len(), 1);
        assert_eq!(last.value[0].simple_value, Some(3.0));
        assert_eq!(
            events[1].summary.as_ref().unwrap().value.len(),
            1,
            "NaN left out"
        );
    }
}
