//! Modeled hardware time of a Cube-3 frame (`cube3 hwtime`, `docs/hwtime.md`).
//!
//! The model, from §5 of the paper and the units' datapaths:
//! - **Memory.** The CFB has `n` modules; one access delivers a beam of `n`
//!   voxels conflict-free. A projection fetches every (row, slice) beam of
//!   the volume once — PRP `j` reads row `v0 + j + Y[s]` of slice `s`, a
//!   bijection between base rows and volume rows for each slice — so a frame
//!   is `n_v · n_w` beam accesses (`O(n²)`), one per clock.
//! - **Pipelines.** `P` parallel TRILIN → ABC → SHADE → CLASSIFY → RPC
//!   pipelines, each taking one ray sample per clock. Per slice the
//!   hardware interpolates the samples whose eight voxels touch the volume —
//!   about `(n_u + 1)(n_v + 1)` per slice whatever the view, counted exactly
//!   from the template — the samples of a PRP's beams; the rest of a base
//!   plane ray is transparent padding of the RPC tree, not pipeline work.
//! - **Frame cycles** = `max(beam accesses, ⌈samples / P⌉)` + the pipeline
//!   latency: the template step, TRILIN's three lerp stages, with a gradient
//!   one PRP of buffering (the ABC needs the plane above: `n_w · ⌈w_b / P⌉`
//!   cycles) plus ABC (2) and SHADE (6), CLASSIFY (1) and the RPC tree
//!   (`log2 n_pad` node levels). Stages are one clock each as in the
//!   reference Verilog's combinational units registered once per stage.
//! - Host work (warp, display) overlaps the next frame and is not counted.

use cube3_core::view::View;
use serde::Serialize;

/// One modeled frame.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct HwTime {
    /// Volume extent.
    pub dims: [usize; 3],
    /// Parallel pipelines.
    pub pipelines: usize,
    /// Clock in MHz.
    pub clock_mhz: f64,
    /// Beam accesses per frame.
    pub beams: u64,
    /// Ray samples per frame.
    pub samples: u64,
    /// Pipeline latency in cycles.
    pub latency: u64,
    /// Cycles per frame.
    pub cycles: u64,
    /// Which limit sets the rate: `memory` or `pipelines`.
    pub bound_by: &'static str,
    /// Milliseconds per frame.
    pub ms: f64,
    /// Frames per second.
    pub fps: f64,
}

/// Model one frame of `view` (of a volume of `dims`) with `pipelines`
/// pipelines at `clock_mhz`; `gradient`: the scene reads a gradient (ABC
/// and SHADE in the pipeline).
pub fn model(
    view: &View,
    pipelines: usize,
    clock_mhz: f64,
    gradient: bool,
) -> Result<HwTime, String> {
    if pipelines == 0 || pipelines > 1 << 20 {
        return Err(format!("pipelines = {pipelines}: allowed 1..=1048576"));
    }
    if !(clock_mhz.is_finite() && clock_mhz > 0.0 && clock_mhz <= 10_000.0) {
        return Err(format!("clock_mhz = {clock_mhz}: allowed (0, 10000]"));
    }
    let [wb, hb] = view.base_size();
    let nw = view.n[2];
    let beams = (view.n[1] * nw) as u64;
    let samples = live_samples(view);
    let _ = (wb, hb);
    let p = pipelines as u64;
    let npad = nw.next_power_of_two() as u64;
    let mut latency = 1 + 3 + 1 + npad.trailing_zeros() as u64;
    if gradient {
        latency += nw as u64 * (wb as u64).div_ceil(p) + 2 + 6;
    }
    let work = samples.div_ceil(p);
    let (cycles_core, bound_by) = if beams >= work {
        (beams, "memory")
    } else {
        (work, "pipelines")
    };
    let cycles = cycles_core + latency;
    let ms = cycles as f64 / (clock_mhz * 1e3);
    Ok(HwTime {
        dims: view.dims,
        pipelines,
        clock_mhz,
        beams,
        samples,
        latency,
        cycles,
        bound_by,
        ms,
        fps: 1e3 / ms,
    })
}

/// Samples whose neighbourhood touches the volume (the frame's TRILIN-live
/// samples), from the f64 template.
pub fn live_samples(view: &View) -> u64 {
    let tp = cube3_golden::template::eval(view.dx, view.dy, view.offset, view.n[2]);
    let [wb, hb] = view.base_size();
    let [u0, v0] = view.base_origin();
    let count = |n: usize, start: i64, len: usize, a: i64, b: i64| -> u64 {
        // Rays k with [start + k + min(a, b), start + k + 1 + max(a, b)] ∩ [0, n).
        (0..len as i64)
            .filter(|&k| start + k + 1 + a.max(b) >= 0 && start + k + a.min(b) < n as i64)
            .count() as u64
    };
    (0..view.n[2])
        .map(|s| {
            let (a, b) = (tp[s], tp[s + 1]);
            count(view.n[0], u0, wb, a.x, b.x) * count(view.n[1], v0, hb, a.y, b.y)
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_view_is_n_squared_beams_and_n_cubed_samples() {
        let v = View::new([0.0; 3], [64, 64, 64]).unwrap();
        let h = model(&v, 64, 10.0, false).unwrap();
        assert_eq!(h.beams, 64 * 64);
        // Axis view: the base plane is the volume's face, every sample live.
        assert_eq!(h.samples, 64 * 64 * 64);
        assert_eq!(h.cycles, 64 * 64 + h.latency);
        // Fewer pipelines than beam voxels: the pipelines set the rate.
        let h8 = model(&v, 8, 10.0, false).unwrap();
        assert_eq!(h8.bound_by, "pipelines");
        assert_eq!(h8.cycles - h8.latency, 64 * 64 * 64 / 8);
        // An oblique view interpolates about (n + 1)² samples per slice, not
        // the whole (larger) base plane.
        let o = View::new([70.0, 45.0, 0.0], [64, 64, 64]).unwrap();
        let ho = model(&o, 64, 10.0, false).unwrap();
        let [wb, hb] = o.base_size();
        assert!(ho.samples < (wb * hb * 64) as u64 / 2);
        assert!(
            ho.samples >= 64 * 64 * 64 && ho.samples <= 66 * 66 * 64,
            "{}",
            ho.samples
        );
        assert!(model(&v, 0, 10.0, false).is_err());
        assert!(model(&v, 8, f64::NAN, false).is_err());
    }
}
