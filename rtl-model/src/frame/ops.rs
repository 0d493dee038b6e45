//! Per-unit operation counts and per-stage times of one frame.

use super::*;

/// Per-unit operation counts of one frame.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Ops {
    /// Unit name → operations.
    pub units: BTreeMap<&'static str, u64>,
    /// Samples skipped exactly (outside the volume).
    pub samples_skipped: u64,
    /// RPC nodes skipped exactly.
    pub nodes_skipped: u64,
    /// Where the frame's time went, nanoseconds by stage (see
    /// [`Frame::ops`]): `transpose` (or `beams`, the beam maxima of data
    /// that needs no transpose), `rows` (with the roots' conversion to
    /// pixels), `finish` are wall-clock; `fetch`, `maxima`, `trilin`,
    /// `project` are summed over the worker threads running the rows.
    pub stage_ns: BTreeMap<&'static str, u64>,
}

impl Ops {
    pub(super) fn add(&mut self, o: &Ops) {
        for (k, v) in &o.units {
            *self.units.entry(k).or_insert(0) += v;
        }
        self.samples_skipped += o.samples_skipped;
        self.nodes_skipped += o.nodes_skipped;
        for (k, v) in &o.stage_ns {
            *self.stage_ns.entry(k).or_insert(0) += v;
        }
    }
    /// Add the time since `t0` to `stage`.
    #[inline(always)]
    pub(super) fn lap(&mut self, stage: &'static str, t0: Instant) {
        self.lap_to(stage, t0);
    }
    /// [`Ops::lap`], returning now.
    #[inline(always)]
    pub(super) fn lap_to(&mut self, stage: &'static str, t0: Instant) -> Instant {
        let now = Instant::now();
        *self.stage_ns.entry(stage).or_insert(0) += (now - t0).as_nanos() as u64;
        now
    }
    pub(super) fn count(&mut self, unit: &'static str, n: u64) {
        *self.units.entry(unit).or_insert(0) += n;
    }
}
