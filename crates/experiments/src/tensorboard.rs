//! TensorBoard event files: every round's metrics and timing as scalars, so that
//! `tensorboard --logdir runs` shows every seed of every experiment and matrix cell.
//!
//! The format is TensorFlow's record file of `Event` protocol buffers: each record is its
//! length (u64, little-endian), the masked CRC-32C of those 8 bytes, the bytes, and their
//! masked CRC-32C. The first event names the file version; each round is then one event at
//! step = the round's exploration frames (the x axis of `learning_curve.svg`), with one scalar
//! per number of its `metrics.jsonl` line (`metrics/<field>`, e.g. `metrics/eval_success`) and
//! of its `timing.jsonl` line (`timing/<field>`). The file is rebuilt from those two files
//! whenever a run folder is opened, so a resumed run has each round once. Behaviour learning
//! writes its curve to a file of its own beside it ([`write_event_file`]).

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use serde_json::Value;

use crate::ExperimentError;

/// The event file of a run folder (TensorBoard reads any file whose name has `tfevents`).
pub const TENSORBOARD_FILE: &str = "events.out.tfevents.mead";

/// The CRC-32C (Castagnoli) table, reflected polynomial 0x82F63B78.
const CRC_TABLE: [u32; 256] = {
    let mut table = [0u32; 256];
    let mut i = 0;
    while i < 256 {
        let mut crc = i as u32;
        let mut bit = 0;
        while bit < 8 {
            crc = if crc & 1 == 1 {
                (crc >> 1) ^ 0x82F6_3B78
            } else {
                crc >> 1
            };
            bit += 1;
        }
        table[i] = crc;
        i += 1;
    }
    table
};

fn crc32c(bytes: &[u8]) -> u32 {
    !bytes.iter().fold(!0u32, |crc, &b| {
        CRC_TABLE[((crc ^ u32::from(b)) & 0xff) as usize] ^ (crc >> 8)
    })
}

/// The record format's masked CRC.
fn masked_crc(bytes: &[u8]) -> u32 {
    let crc = crc32c(bytes);
    (crc.rotate_right(15)).wrapping_add(0xa282_ead8)
}

fn varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push((v as u8) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

/// A length-delimited protobuf field.
fn bytes_field(out: &mut Vec<u8>, field: u64, bytes: &[u8]) {
    varint(out, (field << 3) | 2);
    varint(out, bytes.len() as u64);
    out.extend_from_slice(bytes);
}

/// An `Event` with its wall time, step, and either a file version or a summary.
fn event(
    wall_time: f64,
    step: i64,
    file_version: Option<&str>,
    scalars: &[(String, f32)],
) -> Vec<u8> {
    let mut out = vec![0x09];
    out.extend_from_slice(&wall_time.to_le_bytes());
    out.push(0x10);
    varint(&mut out, step as u64);
    if let Some(version) = file_version {
        bytes_field(&mut out, 3, version.as_bytes());
    }
    if !scalars.is_empty() {
        let mut summary = Vec::new();
        for (tag, value) in scalars {
            let mut v = Vec::new();
            bytes_field(&mut v, 1, tag.as_bytes());
            v.push(0x15);
            v.extend_from_slice(&value.to_le_bytes());
            bytes_field(&mut summary, 1, &v);
        }
        bytes_field(&mut out, 5, &summary);
    }
    out
}

/// One record of the file.
fn record(data: &[u8]) -> Vec<u8> {
    let len = (data.len() as u64).to_le_bytes();
    let mut out = Vec::with_capacity(data.len() + 16);
    out.extend_from_slice(&len);
    out.extend_from_slice(&masked_crc(&len).to_le_bytes());
    out.extend_from_slice(data);
    out.extend_from_slice(&masked_crc(data).to_le_bytes());
    out
}

fn now() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// The numbers of a JSON object as `<prefix>/<key>` scalars (other values skipped).
fn scalars_of(object: &Value, prefix: &str, out: &mut Vec<(String, f32)>) {
    if let Value::Object(map) = object {
        for (key, value) in map {
            if let Some(x) = value.as_f64() {
                out.push((format!("{prefix}/{key}"), x as f32));
            }
        }
    }
}

/// The whole file: the version record, then one record per `(step, scalars)` of `events`.
fn file_bytes(events: impl IntoIterator<Item = (i64, Vec<(String, f32)>)>) -> Vec<u8> {
    let mut bytes = record(&event(now(), 0, Some("brain.Event:2"), &[]));
    for (step, scalars) in events {
        bytes.extend(record(&event(now(), step, None, &scalars)));
    }
    bytes
}

/// A run folder's event file, open for appending rounds.
#[derive(Debug)]
pub struct EventFile {
    path: PathBuf,
    file: File,
}

impl EventFile {
    /// Creates (or replaces) `dir`'s event file with the rounds already written: their
    /// `metrics.jsonl` and `timing.jsonl` lines.
    pub fn rebuild(
        dir: &Path,
        metrics: &[String],
        timing: &[String],
    ) -> Result<Self, ExperimentError> {
        let path = dir.join(TENSORBOARD_FILE);
        let rounds = metrics
            .iter()
            .enumerate()
            .map(|(i, line)| round_event(line, timing.get(i).map(String::as_str)));
        write_event_file(&path, rounds)?;
        let file = OpenOptions::new()
            .append(true)
            .open(&path)
            .map_err(|e| ExperimentError::io(&path, e))?;
        Ok(Self { path, file })
    }

    /// Appends one round from its `metrics.jsonl` and `timing.jsonl` lines.
    pub fn append_round(&mut self, metrics: &str, timing: &str) -> Result<(), ExperimentError> {
        let (step, scalars) = round_event(metrics, Some(timing));
        self.write(&record(&event(now(), step, None, &scalars)))
    }

    fn write(&mut self, bytes: &[u8]) -> Result<(), ExperimentError> {
        self.file
            .write_all(bytes)
            .and_then(|()| self.file.flush())
            .map_err(|e| ExperimentError::io(&self.path, e))
    }
}

/// Writes an event file at `path` (replacing one there) with one event per `(step, scalars)`
/// of `events`: for curves a run writes whole, such as behaviour learning's.
pub fn write_event_file(
    path: &Path,
    events: impl IntoIterator<Item = (i64, Vec<(String, f32)>)>,
) -> Result<(), ExperimentError> {
    std::fs::write(path, file_bytes(events)).map_err(|e| ExperimentError::io(path, e))
}

/// One round's event: step = its frames, a scalar per number of its two lines (each parsed
/// once).
fn round_event(metrics: &str, timing: Option<&str>) -> (i64, Vec<(String, f32)>) {
    let metrics: Value = serde_json::from_str(metrics).unwrap_or_default();
    let step = metrics.get("frames").and_then(Value::as_i64).unwrap_or(0);
    let mut scalars = Vec::new();
    scalars_of(&metrics, "metrics", &mut scalars);
    if let Some(timing) = timing {
        let timing: Value = serde_json::from_str(timing).unwrap_or_default();
        scalars_of(&timing, "timing", &mut scalars);
    }
    (step, scalars)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32c_and_the_record_framing_match_the_format() {
        // The CRC-32C check value of "123456789".
        assert_eq!(crc32c(b"123456789"), 0xE306_9283);
        let r = record(b"abc");
        assert_eq!(r.len(), 8 + 4 + 3 + 4);
        assert_eq!(&r[..8], &3u64.to_le_bytes());
        assert_eq!(&r[12..15], b"abc");
        assert_eq!(&r[15..], &masked_crc(b"abc").to_le_bytes());
    }

    #[test]
    fn a_round_is_one_event_at_its_frames_with_a_scalar_per_number() {
        let e = event(1.5, 300, None, &[("metrics/eval_success".into(), 0.5)]);
        assert_eq!(e[0], 0x09);
        assert_eq!(&e[1..9], &1.5f64.to_le_bytes());
        assert_eq!(&e[9..12], &[0x10, 0xac, 0x02]);
        let tag = b"metrics/eval_success";
        let at = e.windows(tag.len()).position(|w| w == tag).unwrap();
        assert_eq!(e[at + tag.len()], 0x15);
        assert_eq!(
            &e[at + tag.len() + 1..at + tag.len() + 5],
            &0.5f32.to_le_bytes()
        );
        let mut scalars = Vec::new();
        scalars_of(
            &serde_json::from_str(r#"{"round":2,"frames":300,"eval_success":0.5,"name":"x"}"#)
                .unwrap(),
            "metrics",
            &mut scalars,
        );
        assert_eq!(scalars.len(), 3, "{scalars:?}");
    }
}
