//! Checkpoints of finished points and chains, so that an interrupted sweep resumes.

use super::spec::{Guard, SweepParam};
use crate::error::AdsmError;
use crate::io::write_atomic;
use crate::sqp::Settings;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Where a sweep keeps finished points so that an interrupted run can resume:
/// `DIR/checkpoint/<param>-<index>.json` per point of the forward pass and
/// `DIR/checkpoint/<param>-<first>-<last>.chain.json` once a chain (backward pass
/// included) is final; a multi-start sweep keeps its single-start chain's files in
/// `DIR/checkpoint/starts-1/`. Each file is written atomically and holds the row together with
/// its exact parameters and settings; a file that does not match the run is ignored.
#[derive(Clone, Debug)]
pub struct Checkpoint {
    dir: PathBuf,
}

#[derive(Serialize, Deserialize)]
pub(super) struct Saved<T> {
    settings: Settings,
    warm: bool,
    #[serde(default)]
    guard: Guard,
    #[serde(default = "one")]
    starts: usize,
    item: T,
}

fn one() -> usize {
    1
}

impl Checkpoint {
    /// Checkpoints under `out_dir/checkpoint`.
    pub fn new(out_dir: &Path) -> Checkpoint {
        Checkpoint {
            dir: out_dir.join("checkpoint"),
        }
    }

    pub(super) fn point_path(&self, param: SweepParam, i: usize) -> PathBuf {
        self.dir.join(format!("{}-{i}.json", param.name()))
    }

    pub(super) fn chain_path(&self, param: SweepParam, r: &std::ops::Range<usize>) -> PathBuf {
        self.dir
            .join(format!("{}-{}-{}.chain.json", param.name(), r.start, r.end))
    }

    pub(super) fn save<T: Serialize>(
        &self,
        path: &Path,
        settings: &Settings,
        (warm, guard, starts): (bool, Guard, usize),
        item: T,
    ) -> Result<(), AdsmError> {
        std::fs::create_dir_all(&self.dir).map_err(|e| AdsmError::Io {
            path: self.dir.display().to_string(),
            source: e,
        })?;
        let text = serde_json::to_string(&Saved {
            settings: settings.clone(),
            warm,
            guard,
            starts,
            item,
        })
        .expect("rows serialize");
        write_atomic(path, text.as_bytes())
    }

    pub(super) fn load<T: for<'de> Deserialize<'de>>(
        &self,
        path: &Path,
        settings: &Settings,
        (warm, guard, starts): (bool, Guard, usize),
    ) -> Option<T> {
        let text = std::fs::read_to_string(path).ok()?;
        let saved: Saved<T> = serde_json::from_str(&text).ok()?;
        (saved.settings == *settings
            && saved.warm == warm
            && saved.guard == guard
            && saved.starts == starts)
            .then_some(saved.item)
    }

    /// The checkpoints of the single-start chain that a multi-start sweep runs beside
    /// its own (`checkpoint/starts-1/`).
    pub(super) fn single_start(&self) -> Checkpoint {
        Checkpoint {
            dir: self.dir.join("starts-1"),
        }
    }

    /// The checkpoints of the single-start chain by the other method that a
    /// multi-start sweep runs beside its own (`checkpoint/starts-1-other-method/`).
    pub(super) fn other_method(&self) -> Checkpoint {
        Checkpoint {
            dir: self.dir.join("starts-1-other-method"),
        }
    }

    /// The checkpoint directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }
}
