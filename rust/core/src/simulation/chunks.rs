//! The reference chunks a caller hands to runs in progress, checked here: arrays of samples (read
//! in place), or one of the paper's paths evaluated by the core on the runs' grid. A batch call
//! (one chunk for each of many runs, several runs sharing a chunk) is checked as a whole before
//! any run steps ([`prepare_batch`]).

use crate::error::{slice_is_finite, CoreError, CoreResult};
use crate::reference::{RefColumns, RefSample, StageSamples, TimeGrid};
use crate::simulation::run::Run;
use crate::trajectory::{PaperPath, PathSamples};

/// One chunk of reference as the caller gives it.
#[derive(Debug, Clone, Copy)]
pub enum ChunkSource<'a> {
    /// Stage samples from `first` on: three flattened `(m, 3)` arrays.
    Columns {
        first: u64,
        eta: &'a [f64],
        eta_dot: &'a [f64],
        eta_ddot: &'a [f64],
    },
    /// Stages `first..stop` of one of the paper's paths.
    Path {
        first: u64,
        stop: u64,
        path: PaperPath,
    },
}

impl ChunkSource<'_> {
    /// The index of the chunk's first stage sample.
    pub fn first(&self) -> u64 {
        match self {
            Self::Columns { first, .. } | Self::Path { first, .. } => *first,
        }
    }
}

/// A checked chunk, ready to step through.
#[derive(Debug, Clone, Copy)]
pub enum Chunk<'a> {
    Columns(RefColumns<'a>),
    Path(PathSamples),
}

impl StageSamples for Chunk<'_> {
    #[inline]
    fn len(&self) -> usize {
        match self {
            Self::Columns(c) => c.len(),
            Self::Path(p) => p.len(),
        }
    }

    #[inline]
    fn get(&self, k: usize) -> RefSample {
        match self {
            Self::Columns(c) => c.get(k),
            Self::Path(p) => p.get(k),
        }
    }
}

/// Refuse reference columns with a non-finite value, naming its stage (`first` numbers the
/// rows) and column (0-2 `eta_d`, 3-5 `eta_d-dot`, 6-8 `eta_d-ddot`).
pub fn check_columns_finite(columns: [&[f64]; 3], first: u64) -> CoreResult<()> {
    if columns.iter().all(|c| slice_is_finite(c)) {
        return Ok(());
    }
    let rows = columns[0].len() / 3;
    for i in 0..rows {
        for (block, c) in columns.iter().enumerate() {
            for j in 0..3 {
                let value = c[3 * i + j];
                if !value.is_finite() {
                    return Err(CoreError::NonFiniteReference {
                        stage: first + i as u64,
                        column: 3 * block + j,
                        value,
                    });
                }
            }
        }
    }
    Ok(())
}

impl<'a> ChunkSource<'a> {
    /// Check what can be checked without the runs (a path chunk's range, finite columns).
    pub fn check(&self) -> CoreResult<()> {
        match *self {
            Self::Columns {
                first,
                eta,
                eta_dot,
                eta_ddot,
            } => {
                RefColumns::new(eta, eta_dot, eta_ddot)?;
                check_columns_finite([eta, eta_dot, eta_ddot], first)
            }
            Self::Path { first, stop, .. } if stop <= first => {
                Err(CoreError::PathChunk { first, stop })
            }
            Self::Path { .. } => Ok(()),
        }
    }

    /// The chunk, checked, on `grid` (that of the runs it feeds; `None`: no run uses it).
    pub fn prepare(&self, grid: Option<TimeGrid>, reference: usize) -> CoreResult<Chunk<'a>> {
        self.check()?;
        match *self {
            Self::Columns {
                eta,
                eta_dot,
                eta_ddot,
                ..
            } => Ok(Chunk::Columns(RefColumns::new(eta, eta_dot, eta_ddot)?)),
            Self::Path { first, stop, path } => Ok(Chunk::Path(PathSamples {
                path,
                grid: grid.ok_or(CoreError::UnusedChunk { reference })?,
                first,
                len: (stop - first) as usize,
            })),
        }
    }
}

/// Check a batch call: `which[i]` names the chunk of `runs[i]` among `sources`; runs sharing a
/// path chunk share its grid, every path chunk has a run, every run is at its chunk's first
/// stage. Returns the chunks, in the order of `sources`.
pub fn prepare_batch<'a>(
    sources: &[ChunkSource<'a>],
    runs: &[&Run],
    which: &[usize],
    threads: usize,
) -> CoreResult<Vec<Chunk<'a>>> {
    if threads == 0 {
        return Err(CoreError::ZeroThreads);
    }
    if which.len() != runs.len() {
        return Err(CoreError::WhichLength {
            runs: runs.len(),
            got: which.len(),
        });
    }
    for source in sources {
        source.check()?;
    }
    let mut grids: Vec<Option<TimeGrid>> = vec![None; sources.len()];
    for (run, (&w, r)) in which.iter().zip(runs).enumerate() {
        let Some(slot) = grids.get_mut(w) else {
            return Err(CoreError::NoReference { run, reference: w });
        };
        let grid = r.config().grid;
        match slot {
            None => *slot = Some(grid),
            Some(g) if *g != grid => return Err(CoreError::GridMismatch { run, reference: w }),
            Some(_) => {}
        }
    }
    let chunks = sources
        .iter()
        .zip(grids)
        .enumerate()
        .map(|(reference, (source, grid))| source.prepare(grid, reference))
        .collect::<CoreResult<Vec<_>>>()?;
    for (run, (&w, r)) in which.iter().zip(runs).enumerate() {
        let (got, first) = (r.stages_received(), sources[w].first());
        if got != first {
            return Err(CoreError::ChunkStart { run, got, first });
        }
    }
    Ok(chunks)
}
