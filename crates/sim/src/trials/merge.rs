//! Joining the shards of one study into the study an unsharded run
//! produces, streaming: each part's rows are read in study order and
//! merged by (trial index, controller order), so memory holds one row per
//! part and the summaries are fed the same sequence as the unsharded run
//! (bit-identical, no reordering of floating-point sums).

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use super::{
    Study, StudyEnd, StudyInfo, StudySink, SummaryBuilder, TrialRow, TrialsError, readable,
};
use crate::scenario::ControllerKind;

/// One part of a merge: its parameters, whether it finished, and its rows
/// in study order (trial index, then controller order).
#[derive(Debug)]
pub struct MergeSource<I> {
    /// The part's parameters.
    pub info: StudyInfo,
    /// Whether every run of the part finished.
    pub complete: bool,
    /// Its rows, in study order.
    pub rows: I,
}

/// Checks that `part` (position `part_no`) is of the same study as `first`.
fn check_same(first: &StudyInfo, part: &StudyInfo, part_no: usize) -> Result<(), TrialsError> {
    let mismatch = |field, first: String, other: String| TrialsError::Mismatch {
        field,
        first,
        other,
        part: part_no,
    };
    if part.fingerprint != first.fingerprint {
        return Err(mismatch(
            "scenario",
            format!("{} ({})", first.scenario, first.fingerprint),
            format!("{} ({})", part.scenario, part.fingerprint),
        ));
    }
    if part.seed != first.seed {
        return Err(mismatch(
            "seed",
            first.seed.to_string(),
            part.seed.to_string(),
        ));
    }
    if part.trials != first.trials {
        return Err(mismatch(
            "trials",
            first.trials.to_string(),
            part.trials.to_string(),
        ));
    }
    if part.controllers != first.controllers {
        let names =
            |c: &[ControllerKind]| c.iter().map(|c| c.as_str()).collect::<Vec<_>>().join(",");
        return Err(mismatch(
            "controllers",
            names(&first.controllers),
            names(&part.controllers),
        ));
    }
    if part.threshold != first.threshold {
        return Err(mismatch(
            "threshold",
            first.threshold.clone(),
            part.threshold.clone(),
        ));
    }
    if part.k.to_bits() != first.k.to_bits() {
        return Err(mismatch("k", readable(first.k), readable(part.k)));
    }
    Ok(())
}

/// Merges `parts` of one study into `sink`: the parts must agree on the
/// scenario fingerprint, seed, trial count, controllers, threshold and
/// `k`; no run may appear twice, and each part's rows must be in study
/// order. The merged study has `shard = None` and is `complete` when every
/// part is and every run of the study is present. Memory: one row per
/// part.
pub fn merge_streams<I, S>(parts: Vec<MergeSource<I>>, sink: &mut S) -> Result<StudyEnd, S::Error>
where
    I: Iterator<Item = Result<TrialRow, S::Error>>,
    S: StudySink,
{
    let first = parts.first().ok_or(TrialsError::Empty)?;
    for (position, part) in parts.iter().enumerate().skip(1) {
        check_same(&first.info, &part.info, position)?;
    }
    let mut info = first.info.clone();
    info.shard = None;
    let all_complete = parts.iter().all(|p| p.complete);
    sink.begin(&info)?;

    let order = |c: ControllerKind| info.controllers.iter().position(|x| *x == c);
    let mut sources: Vec<I> = parts.into_iter().map(|p| p.rows).collect();
    let mut heads: Vec<Option<TrialRow>> = Vec::with_capacity(sources.len());
    let mut heap = BinaryHeap::new();
    let key = |row: &TrialRow| (row.index, order(row.controller));
    for (part, source) in sources.iter_mut().enumerate() {
        let head = source.next().transpose()?;
        if let Some(row) = &head {
            heap.push(Reverse((key(row), part)));
        }
        heads.push(head);
    }
    let mut summary = SummaryBuilder::new(&info.controllers);
    let mut runs = 0u64;
    let mut last: Option<(u64, Option<usize>)> = None;
    while let Some(Reverse((row_key, part))) = heap.pop() {
        let Some(row) = heads[part].take() else {
            continue;
        };
        if last == Some(row_key) {
            return Err(TrialsError::Duplicate {
                index: row.index,
                controller: row.controller.as_str().to_string(),
            }
            .into());
        }
        last = Some(row_key);
        let next = sources[part].next().transpose()?;
        if let Some(next_row) = &next {
            let next_key = key(next_row);
            if next_key <= row_key {
                return Err(TrialsError::Unordered {
                    part,
                    index: next_row.index,
                    controller: next_row.controller.as_str().to_string(),
                }
                .into());
            }
            heap.push(Reverse((next_key, part)));
        }
        heads[part] = next;
        summary.add(&row);
        runs += 1;
        sink.row(&row)?;
    }
    let complete = all_complete && runs == info.runs();
    let summaries = summary.finish(&info.levels)?;
    Ok(StudyEnd {
        info,
        complete,
        runs,
        summaries,
        peak_buffered: heads.len(),
    })
}

impl Study {
    /// Joins shard outputs of one study in memory (see [`merge_streams`],
    /// which this uses after sorting each part's rows).
    pub fn merge(parts: Vec<Study>) -> Result<Study, TrialsError> {
        struct Collect(Vec<TrialRow>);
        impl StudySink for Collect {
            type Error = TrialsError;
            fn begin(&mut self, _: &StudyInfo) -> Result<(), TrialsError> {
                Ok(())
            }
            fn row(&mut self, row: &TrialRow) -> Result<(), TrialsError> {
                self.0.push(row.clone());
                Ok(())
            }
        }
        let sources = parts
            .into_iter()
            .map(|mut part| {
                let order = |c: ControllerKind| part.controllers.iter().position(|x| *x == c);
                let mut rows = std::mem::take(&mut part.rows);
                rows.sort_by_key(|r| (r.index, order(r.controller)));
                MergeSource {
                    info: part.info(),
                    complete: part.complete,
                    rows: rows.into_iter().map(Ok),
                }
            })
            .collect();
        let mut rows = Collect(Vec::new());
        let end = merge_streams(sources, &mut rows)?;
        Ok(end.info.into_study(end.complete, rows.0))
    }
}
