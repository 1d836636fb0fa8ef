//! Checkpoints: everything the next step reads, written atomically so that a run killed at any
//! moment resumes from its newest *complete* checkpoint, bitwise as if never stopped.
//!
//! File `checkpoints/ckpt-<step>.bin`: the magic `DLMCKPT1`, a little-endian u64 header length,
//! a JSON header ([`CheckpointHeader`]), the arrays as little-endian f64 in header order, and a
//! trailing FNV-1a 64 checksum of everything before it. The fluid's seven arrays come first; runs
//! with particles add theirs (state, lagged multiplier, contact history) after them. Written to a temporary file, fsynced,
//! renamed, the folder fsynced; the two newest are kept.

use crate::fluid::FluidState;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

const MAGIC: &[u8; 8] = b"DLMCKPT1";

/// What a checkpoint says about itself.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct CheckpointHeader {
    /// "2d" or "3d".
    pub dimension: String,
    /// Cells per axis.
    pub cells: Vec<usize>,
    /// Simulated time.
    pub time: f64,
    /// Steps taken.
    pub step: u64,
    /// Previous step size.
    pub dt_prev: Option<f64>,
    /// Next history output time.
    pub next_history: f64,
    /// Step of the last history row written before this checkpoint.
    #[serde(default)]
    pub last_history_step: Option<u64>,
    /// Running diagnostics.
    pub diagnostics: super::Diagnostics,
    /// Scale of the step after guard retries (1: none in effect).
    #[serde(default = "one")]
    pub dt_scale: f64,
    /// Names and lengths of the arrays that follow.
    pub arrays: Vec<(String, usize)>,
}

fn one() -> f64 {
    1.0
}

/// A checkpoint that could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// File system error.
    #[error("{path}: {source}")]
    Io {
        /// File.
        path: PathBuf,
        /// Cause.
        #[source]
        source: std::io::Error,
    },
    /// The file is not a complete, valid checkpoint.
    #[error("{path}: not a complete checkpoint: {reason}")]
    Invalid {
        /// File.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// No complete checkpoint in the folder.
    #[error("{dir}: no complete checkpoint to resume from")]
    None {
        /// Folder searched.
        dir: PathBuf,
    },
}

fn fnv1a(bytes: &[u8], mut h: u64) -> u64 {
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
}
const FNV_OFFSET: u64 = 0xcbf29ce484222325;

/// Named arrays beyond the fluid's, in file order.
pub type ExtraArrays = Vec<(String, Vec<f64>)>;

/// Write a checkpoint of `state` (and the `extra` arrays) into `dir` and keep the newest two,
/// and also those whose step is a multiple of `keep_every` (scene `checkpoint.keep_every_steps`,
/// so that a long run can be restarted from well before a late problem); returns its path.
pub fn write(dir: &Path, header: &CheckpointHeader, state: &FluidState, extra: &ExtraArrays, keep_every: Option<u64>) -> Result<PathBuf, CheckpointError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |e| CheckpointError::Io { path: path.clone(), source: e }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let mut h = header.clone();
    h.arrays = arrays(state).iter().map(|(n, a)| (n.to_string(), a.len())).collect();
    h.arrays.extend(extra.iter().map(|(n, a)| (n.clone(), a.len())));
    let json = serde_json::to_vec(&h).map_err(|e| CheckpointError::Invalid { path: dir.into(), reason: e.to_string() })?;
    let mut buf = Vec::with_capacity(16 + json.len() + 8 * h.arrays.iter().map(|a| a.1).sum::<usize>() + 8);
    buf.extend_from_slice(MAGIC);
    buf.extend_from_slice(&(json.len() as u64).to_le_bytes());
    buf.extend_from_slice(&json);
    for a in arrays(state).into_iter().map(|(_, a)| a).chain(extra.iter().map(|(_, a)| a)) {
        for v in a {
            buf.extend_from_slice(&v.to_le_bytes());
        }
    }
    let sum = fnv1a(&buf, FNV_OFFSET);
    buf.extend_from_slice(&sum.to_le_bytes());
    let path = dir.join(format!("ckpt-{:012}.bin", header.step));
    let tmp = dir.join(format!(".ckpt-{:012}.bin.tmp", header.step));
    {
        let mut f = std::fs::File::create(&tmp).map_err(io(&tmp))?;
        f.write_all(&buf).map_err(io(&tmp))?;
        f.sync_all().map_err(io(&tmp))?;
    }
    std::fs::rename(&tmp, &path).map_err(io(&path))?;
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
    let list = list(dir);
    let archived = |p: &Path| {
        let step = p.file_name().and_then(|n| n.to_str()).and_then(|n| n.strip_prefix("ckpt-")?.strip_suffix(".bin")?.parse::<u64>().ok());
        matches!((keep_every, step), (Some(k), Some(s)) if k > 0 && s % k == 0)
    };
    for old in list.iter().skip(2).filter(|p| !archived(p)) {
        let _ = std::fs::remove_file(old);
    }
    Ok(path)
}

fn arrays(s: &FluidState) -> Vec<(&'static str, &Vec<f64>)> {
    let n = arrays_names();
    vec![(n[0], &s.u[0]), (n[1], &s.u[1]), (n[2], &s.u[2]), (n[3], &s.n_old[0]), (n[4], &s.n_old[1]), (n[5], &s.n_old[2]), (n[6], &s.p)]
}

/// Checkpoint files in `dir`, newest (highest step) first.
pub fn list(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|r| {
            r.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.starts_with("ckpt-") && n.ends_with(".bin")))
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v.reverse();
    v
}

/// Read one checkpoint, verifying its structure and checksum.
pub fn read(path: &Path) -> Result<(CheckpointHeader, FluidState, ExtraArrays), CheckpointError> {
    let bad = |reason: String| CheckpointError::Invalid { path: path.into(), reason };
    let buf = std::fs::read(path).map_err(|e| CheckpointError::Io { path: path.into(), source: e })?;
    if buf.len() < 24 || &buf[..8] != MAGIC {
        return Err(bad("bad magic or too short".into()));
    }
    let (body, tail) = buf.split_at(buf.len() - 8);
    if fnv1a(body, FNV_OFFSET).to_le_bytes() != tail {
        return Err(bad("checksum mismatch (truncated or damaged)".into()));
    }
    let hl = u64::from_le_bytes(body[8..16].try_into().expect("8 bytes")) as usize;
    if 16 + hl > body.len() {
        return Err(bad("header length beyond the file".into()));
    }
    let header: CheckpointHeader = serde_json::from_slice(&body[16..16 + hl]).map_err(|e| bad(format!("header: {e}")))?;
    let mut off = 16 + hl;
    let mut out: Vec<Vec<f64>> = Vec::new();
    for (name, len) in &header.arrays {
        let end = off + 8 * len;
        if end > body.len() {
            return Err(bad(format!("array {name} beyond the file")));
        }
        out.push(body[off..end].chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes"))).collect());
        off = end;
    }
    let fluid_names = arrays_names();
    if off != body.len() || out.len() < 7 || header.arrays.iter().zip(fluid_names).any(|((n, _), f)| n != f) {
        return Err(bad("unexpected array layout".into()));
    }
    let extra: ExtraArrays = header.arrays[7..].iter().map(|(n, _)| n.clone()).zip(out.drain(7..)).collect();
    let mut it = out.into_iter();
    let mut next = || it.next().expect("7 arrays");
    let state = FluidState {
        time: header.time,
        step_count: header.step,
        dt_prev: header.dt_prev,
        u: [next(), next(), next()],
        n_old: [next(), next(), next()],
        p: next(),
    };
    Ok((header, state, extra))
}

fn arrays_names() -> [&'static str; 7] {
    ["u0", "u1", "u2", "n0", "n1", "n2", "p"]
}

/// The newest complete checkpoint in `dir` (incomplete or damaged ones are skipped).
pub fn newest(dir: &Path) -> Result<(PathBuf, CheckpointHeader, FluidState, ExtraArrays), CheckpointError> {
    for p in list(dir) {
        if let Ok((h, s, e)) = read(&p) {
            return Ok((p, h, s, e));
        }
    }
    Err(CheckpointError::None { dir: dir.into() })
}
