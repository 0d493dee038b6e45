//! A frame from start to finish: template, transpose or beam maxima, rows in
//! parallel chunks on per-worker scratch, the instruction-set dispatch of the
//! row loops, and the frame's result.

use super::*;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, OnceLock};

/// Base rows per chunk of a frame with a gradient (each chunk restarts the
/// three-plane window: two planes more than its rows).
const SHADED_CHUNK: usize = 32;

impl Pipeline {
    /// Render the base-plane image of `vol` for `view`.
    pub fn render(&self, vol: &Volume, view: &View) -> Frame {
        self.render_rays(vol, view, self.template_for(view), None, None)
    }

    /// [`Pipeline::render`] of a volume whose view-independent structures
    /// ([`Prepared`]: the x/y-transposed copy and the beam maxima) were
    /// computed once, for the frames of a static volume: the same frame,
    /// bit for bit, without the `transpose` or `beams` stage. `prep` must
    /// have been made from `vol` as it is now (debug builds check); one of
    /// other dimensions is ignored.
    pub fn render_prepared(&self, vol: &Volume, prep: &Prepared, view: &View) -> Frame {
        debug_assert!(
            !prep.fits(vol) || *prep == Prepared::new(vol, self.options.isa),
            "a Prepared of another volume"
        );
        let prep = prep.fits(vol).then_some(prep);
        self.render_rays(vol, view, self.template_for(view), None, prep)
    }

    /// Render the base-plane image of region `reg` of a perspective view:
    /// the same frame with the rays of its PERSP_TEMPLATE (de-fanned PRP
    /// fetch, relative X/Y weights). Beam skipping is off (it reasons about
    /// parallel beams; it changes only `prp_fetch`); every other shortcut
    /// is exact here as well (tested).
    pub fn render_region(&self, vol: &Volume, reg: &Region) -> Frame {
        self.render_region_with(vol, reg, self.persp_template_for(reg))
    }

    /// [`Pipeline::render_region`] with a given template (`pt` must have
    /// `wb + 1` X rays, `hb + 2` Y rays and `n_w` slices): with every slope
    /// equal it is the parallel frame, bit for bit (tested).
    pub fn render_region_with(&self, vol: &Volume, reg: &Region, pt: PerspTemplate) -> Frame {
        self.region_frame(vol, reg, pt, None)
    }

    fn region_frame(
        &self,
        vol: &Volume,
        reg: &Region,
        pt: PerspTemplate,
        prep: Option<&Prepared>,
    ) -> Frame {
        let tp = Template {
            dx_q: 0,
            dy_q: 0,
            offset: pt.offset,
            steps: Vec::new(),
        };
        self.render_rays(vol, &reg.view, tp, Some((reg, pt)), prep)
    }

    /// Every region of a perspective view, in its order.
    pub fn render_perspective(&self, vol: &Volume, p: &Perspective) -> Vec<Frame> {
        p.regions
            .iter()
            .map(|r| self.render_region(vol, r))
            .collect()
    }

    /// [`Pipeline::render_perspective`] reading `prep` (made from `vol` as
    /// it is now, as for [`Pipeline::render_prepared`]): the same frames,
    /// bit for bit, without the `transpose` or `beams` stage in any region.
    pub fn render_perspective_prepared(
        &self,
        vol: &Volume,
        prep: &Prepared,
        p: &Perspective,
    ) -> Vec<Frame> {
        debug_assert!(
            !prep.fits(vol) || *prep == Prepared::new(vol, self.options.isa),
            "a Prepared of another volume"
        );
        let prep = prep.fits(vol).then_some(prep);
        p.regions
            .iter()
            .map(|r| self.region_frame(vol, r, self.persp_template_for(r), prep))
            .collect()
    }

    /// The PERSP_TEMPLATE of region `reg` (slopes quantized to the
    /// template's `S` bits, the region's offset and sub-pixel start to `W`
    /// bits).
    pub fn persp_template_for(&self, reg: &Region) -> PerspTemplate {
        let pu = PerspTemplateUnit::new(*self.template.params())
            .expect("the template's parameters were validated");
        let (su, sv) = reg.slopes();
        let q = |v: Vec<f64>| {
            v.into_iter()
                .map(|a| pu.quantize_slope(a))
                .collect::<Vec<_>>()
        };
        pu.eval_from(
            &q(su),
            &q(sv),
            reg.shift.map(|d| pu.quantize_start(d)),
            pu.quantize_offset(reg.view.offset),
            reg.view.n[2],
        )
    }

    fn render_rays(
        &self,
        vol: &Volume,
        view: &View,
        tp: Template,
        persp: Option<(&Region, PerspTemplate)>,
        prep: Option<&Prepared>,
    ) -> Frame {
        let [wb, hb] = match &persp {
            Some((r, _)) => r.size,
            None => view.base_size(),
        };
        let nw = view.n[2];
        // The beams of a PRP run along u. When u is not the volume's
        // contiguous axis (major axis x, u = y), the frame first copies the
        // voxels with x and y exchanged (a blocked transpose, counted in the
        // frame's time), so that every beam is a contiguous run, as the CFB's
        // skewed memory delivers a beam in one access.
        let [nx, ny, _] = vol.dims;
        let mut timing = Ops::default();
        let t = Instant::now();
        let mut guard: Option<Transposed> = None;
        // Compositing with skipping picks blocks by their voxels: a beam
        // whose largest voxel (one maximum per beam, found while the voxels
        // are transposed, or in a pass of its own) is below the first
        // visible density is never worth fetching unless a picked block
        // reads it (`Scratch::plan_beams`).
        let vis = self.visible_from();
        let skip_beams = vis.is_some() && self.options.beam_skip;
        // The transpose's reach in planes of v: PRPs ±d at slices ±d lie
        // within ±2d rows of a fetched beam in parallel (the template's Y
        // steps by at most one a slice); in perspective adjacent PRPs are
        // up to `gap` rows apart and a row steps by up to `step` a slice
        // (more than 1 only on the apron), so ±d·(gap + step).
        let row_reach = match &persp {
            Some((_, pt)) => {
                let (mut gap, mut step) = (1, 1);
                for s in 0..=pt.n {
                    for j in 0..pt.y.rays() {
                        if j + 1 < pt.y.rays() {
                            gap = gap.max(1 + pt.y.step(s, j + 1) - pt.y.step(s, j));
                        }
                        if s < pt.n {
                            step = step.max((pt.y.step(s + 1, j) - pt.y.step(s, j)).abs());
                        }
                    }
                }
                (gap + step) as usize
            }
            None => 2,
        };
        let isa = self.options.isa;
        let mut beams = Vec::new();
        let prepared_xy = prep
            .and_then(|p| p.xy.as_ref())
            .filter(|_| view.axes[0] == 1 && nx > 1);
        let (data, strides): (Voxels, [i64; 3]) = if let Some((copy, _)) = prepared_xy {
            let data = match copy {
                Transposed::Wide(b) => Voxels::Wide(b),
                Transposed::Narrow(b) => Voxels::Narrow(b),
            };
            (data, [ny as i64, 1, (nx * ny) as i64])
        } else if view.axes[0] == 1 && nx > 1 {
            let take = |pool: &'static std::sync::Mutex<Vec<u8>>| {
                pool.lock()
                    .map(|mut g| std::mem::take(&mut *g))
                    .unwrap_or_default()
            };
            // Skipping beams, only the columns a PRP may fetch are copied.
            let skip = vis.filter(|_| skip_beams).map(|th| {
                let d = if self.gradient().is_some() {
                    REACH_SHADED
                } else {
                    REACH_PLAIN
                };
                (th, d, d * row_reach)
            });
            let poison = crate::fx::mask(vol.bits) as u16;
            // 8-bit voxels are copied in 8 bits; should a voxel not fit (its
            // beam maximum tells), the copy is made again in 16.
            let mut copy = None;
            if vol.bits <= 8 {
                let mut buf = take(&TRANSPOSE_BUF8);
                transpose_xy(isa, vol, &mut buf, &mut beams, skip, poison as u8);
                if beams.iter().all(|&m| m <= u8::MAX as u16) {
                    copy = Some(Transposed::Narrow(buf));
                } else if let Ok(mut pool) = TRANSPOSE_BUF8.lock() {
                    *pool = buf;
                }
            }
            let copy = copy.unwrap_or_else(|| {
                let mut buf = TRANSPOSE_BUF
                    .lock()
                    .map(|mut g| std::mem::take(&mut *g))
                    .unwrap_or_default();
                transpose_xy(isa, vol, &mut buf, &mut beams, skip, poison);
                Transposed::Wide(buf)
            });
            timing.lap("transpose", t);
            let data = match guard.insert(copy) {
                Transposed::Wide(b) => Voxels::Wide(b),
                Transposed::Narrow(b) => Voxels::Narrow(b),
            };
            (data, [ny as i64, 1, (nx * ny) as i64])
        } else {
            if skip_beams && prep.is_none() {
                row_beams(Voxels::of(vol), nx, &mut beams);
                timing.lap("beams", t);
            }
            (Voxels::of(vol), [1, nx as i64, (nx * ny) as i64])
        };
        let beams: &[u16] = match (prep, prepared_xy) {
            (_, Some((_, b))) => b,
            (Some(p), None) => &p.rows,
            (None, None) => &beams,
        };
        let mut geo = match &persp {
            Some((reg, pt)) => Geo::new_persp(data, strides, reg, &tp, pt),
            None => Geo::new(data, strides, view, &tp),
        };
        if let RtlProjection::Composite { classify, .. } = &self.projection {
            geo.first_visible = classify.first_visible_sample();
        }
        if skip_beams {
            geo.beams = Some(beams);
            geo.poison = crate::fx::mask(vol.bits) as u16;
        }
        let geo = geo;
        let npad = nw.next_power_of_two();
        // PRPs in chunks; each chunk slides a pair of buffers down its rows.
        // Scratch buffers are per worker thread, kept between frames.
        let chunk = 16usize;
        let nb = wb.div_ceil(BLOCK);
        // Compositing with skipping: a sample never exceeds the largest of
        // its eight voxels (times 2^G), so where every voxel a block of rays
        // reads is below the first visible density, the block's samples
        // classify as transparent whatever their value: TRILIN is not run
        // there and the samples are 0 (also transparent). Exact.
        if let RtlProjection::Composite {
            classify,
            quant,
            gradient: Some(gs),
            ..
        } = &self.projection
        {
            let quant = *quant;
            // A gradient reads the neighbouring samples: TRILIN skips only
            // blocks none of whose samples is a visible sample or the
            // gradient neighbour of one (`Select::Needed`).
            let gv = gs.setup(view);
            let t = Instant::now();
            let order = vis.map(|th| geo.chunk_order(hb, SHADED_CHUNK, th));
            let (raw, pixels, results) = self.run_chunks(
                vol,
                [wb, hb],
                SHADED_CHUNK,
                ([nw, wb, npad, nb], true),
                order,
                |rows, sc| {
                    #[cfg(target_arch = "x86_64")]
                    if let Some(tok) = isa.avx2() {
                        // SAFETY: the token proves the CPU has the features.
                        return unsafe {
                            self.shaded_rows_avx2(
                                tok, &geo, gs, classify, quant, &gv, rows, hb, sc, npad,
                            )
                        };
                    }
                    self.shaded_rows(None, &geo, gs, classify, quant, &gv, rows, hb, sc, npad)
                },
            );
            timing.lap("rows", t);
            let pt = persp.map(|p| p.1);
            return self.finish(raw, pixels, results, timing, [wb, hb], (tp, pt), guard);
        }
        let t = Instant::now();
        let (raw, pixels, results) = self.run_chunks(
            vol,
            [wb, hb],
            chunk,
            ([nw, wb, npad, nb], false),
            None,
            |rows, sc| {
                #[cfg(target_arch = "x86_64")]
                if let Some(tok) = isa.avx2() {
                    // SAFETY: the token proves the CPU has the features.
                    return unsafe { self.plain_rows_avx2(tok, &geo, rows, sc, vis, npad) };
                }
                self.plain_rows(None, &geo, rows, sc, vis, npad)
            },
        );
        timing.lap("rows", t);
        let pt = persp.map(|p| p.1);
        self.finish(raw, pixels, results, timing, [wb, hb], (tp, pt), guard)
    }

    /// Run `rows` for every chunk of `chunk` base rows in parallel (each
    /// with its worker's [`Scratch`] for `key`), and write each chunk's
    /// roots, and their pixels, into its part of the frame's roots and base
    /// image: the workers do it while the roots are in their cache.
    ///
    /// With `order` (a permutation of the chunks, heaviest first:
    /// [`Geo::chunk_order`]) and more than one worker, each worker draws the
    /// next chunk of `order` when it is free (longest first, the greedy
    /// schedule), so that a volume whose content sits in a few middle
    /// chunks keeps every worker busy; otherwise rayon splits the chunks in
    /// index order. Each chunk writes only its own rows, so the frame is
    /// the same bit for bit whichever worker runs a chunk, and when.
    pub(super) fn run_chunks(
        &self,
        vol: &Volume,
        [wb, hb]: [usize; 2],
        chunk: usize,
        (key, window): ([usize; 4], bool),
        order: Option<Vec<usize>>,
        rows: impl Fn(std::ops::Range<usize>, &mut Scratch) -> (Vec<[u64; 4]>, Ops) + Sync,
    ) -> (Vec<[u64; 4]>, Vec<[f64; 3]>, Vec<Ops>) {
        let n = wb * hb;
        let (mut raw, mut pixels) = (Vec::with_capacity(n), Vec::with_capacity(n));
        raw.par_extend(rayon::iter::repeat_n([0u64; 4], n));
        pixels.par_extend(rayon::iter::repeat_n([0.0f64; 3], n));
        let to_rgb = self.to_rgb(vol, key[0]);
        let step = (chunk * wb).max(1);
        let one = |c: usize, r: &mut [[u64; 4]], p: &mut [[f64; 3]]| {
            with_scratch(key, window, |sc| {
                let (roots, ops) = rows(c * chunk..((c + 1) * chunk).min(hb), sc);
                r.copy_from_slice(&roots);
                for (x, v) in p.iter_mut().zip(&roots) {
                    *x = to_rgb(v);
                }
                ops
            })
        };
        let workers = rayon::current_num_threads().min(hb.div_ceil(chunk.max(1)));
        let Some(order) = order.filter(|_| workers > 1) else {
            let ops = raw
                .par_chunks_mut(step)
                .zip(pixels.par_chunks_mut(step))
                .enumerate()
                .map(|(c, (r, p))| one(c, r, p))
                .collect();
            return (raw, pixels, ops);
        };
        // Each chunk's rows of the roots and the base image, taken by the
        // worker that draws the chunk.
        type Part<'a> = Mutex<Option<(&'a mut [[u64; 4]], &'a mut [[f64; 3]])>>;
        let parts: Vec<Part> = raw
            .chunks_mut(step)
            .zip(pixels.chunks_mut(step))
            .map(|p| Mutex::new(Some(p)))
            .collect();
        let done: Vec<OnceLock<Ops>> = parts.iter().map(|_| OnceLock::new()).collect();
        debug_assert!({
            let mut o = order.clone();
            o.sort_unstable();
            o == (0..parts.len()).collect::<Vec<_>>()
        });
        let next = AtomicUsize::new(0);
        let draw = |c: usize| {
            let part = parts.get(c)?.lock().ok()?.take();
            part.map(|(r, p)| done[c].set(one(c, r, p)))
        };
        (0..workers).into_par_iter().for_each(|_| {
            while let Some(&c) = order.get(next.fetch_add(1, Ordering::Relaxed)) {
                draw(c);
            }
        });
        // `order` only schedules: a chunk it left out (or named twice) is
        // run here, so every chunk runs exactly once whatever it holds.
        (0..parts.len()).into_par_iter().for_each(|c| {
            draw(c);
        });
        drop(parts);
        let ops = done
            .into_iter()
            .map(|o| o.into_inner().unwrap_or_default())
            .collect();
        (raw, pixels, ops)
    }

    /// Rows `rows` of a frame without a gradient: a pair of PRP buffers
    /// slides down the rows; each row is interpolated, then projected.
    #[inline(always)]
    pub(super) fn plain_rows(
        &self,
        tok: Option<Avx2>,
        geo: &Geo,
        rows: std::ops::Range<usize>,
        sc: &mut Scratch,
        vis: Option<u32>,
        npad: usize,
    ) -> (Vec<[u64; 4]>, Ops) {
        let mut ops = Ops::default();
        let mip = self.options.skip && matches!(self.projection, RtlProjection::Mip);
        sc.hot_tag = [None; HOT_SLOTS];
        let t = Instant::now();
        // A block of plane `p` is picked from beams `s, s + 1` of PRPs `p,
        // p + 1` (`Select::Visible`): `d` = 1.
        let planned = sc.plan_beams(geo, rows.start, vis, REACH_PLAIN);
        let (need, hot) = (&sc.beam_need[..], &sc.beam_hot[..]);
        geo.fetch(rows.start, &mut sc.cur, planned.then_some(need), &mut ops);
        let t = ops.lap_to("fetch", t);
        if vis.is_some() || mip {
            beam_maxima(
                tok,
                &sc.cur,
                geo,
                rows.start,
                planned.then_some(hot),
                &mut sc.cur_max,
            );
            ops.lap("maxima", t);
        }
        let mut out = Vec::with_capacity(rows.len() * geo.wb);
        for j in rows {
            let t = Instant::now();
            let planned = sc.plan_beams(geo, j + 1, vis, REACH_PLAIN);
            let (need, hot) = (&sc.beam_need[..], &sc.beam_hot[..]);
            geo.fetch(j + 1, &mut sc.up, planned.then_some(need), &mut ops);
            let t = ops.lap_to("fetch", t);
            if vis.is_some() || mip {
                beam_maxima(
                    tok,
                    &sc.up,
                    geo,
                    j + 1,
                    planned.then_some(hot),
                    &mut sc.up_max,
                );
                ops.lap("maxima", t);
            }
            let sel = match vis {
                Some(t) => Select::Visible {
                    t,
                    cmax: &sc.cur_max,
                    umax: &sc.up_max,
                },
                None if mip => Select::Mip {
                    tok,
                    g: self.trilin.params().guard_bits,
                    cmax: &sc.cur_max,
                    umax: &sc.up_max,
                },
                None => Select::All,
            };
            let out_plane = PlaneOut {
                samples: &mut sc.samples,
                bmax: &mut sc.bmax,
                vmask: &mut sc.vmask,
                live: &mut sc.live,
                mip: &mut sc.mip,
            };
            let t = Instant::now();
            self.interpolate_plane(
                geo,
                j,
                &sc.cur,
                &sc.up,
                sel,
                self.sparse(),
                out_plane,
                &mut ops,
            );
            let t = ops.lap_to("trilin", t);
            self.project_plane(geo, j, sc, npad, &mut out, &mut ops);
            ops.lap("project", t);
            std::mem::swap(&mut sc.cur, &mut sc.up);
            std::mem::swap(&mut sc.cur_max, &mut sc.up_max);
        }
        (out, ops)
    }

    /// The smallest voxel value (data units) a visible sample's
    /// neighbourhood must reach, when compositing with skipping: a sample
    /// never exceeds the largest of its eight voxels times `2^G`, so a block
    /// whose voxels are all below this holds only transparent samples.
    pub(super) fn visible_from(&self) -> Option<u32> {
        let g = self.trilin.params().guard_bits;
        match &self.projection {
            RtlProjection::Composite { classify, .. } if self.options.skip => {
                Some(classify.first_visible_sample())
                    .filter(|&t| t > 0 && t != u32::MAX)
                    .map(|t| t.div_ceil(1 << g))
            }
            _ => None,
        }
    }

    /// Whether a frame without a gradient may leave the samples outside
    /// each slice's live rays (and, compositing, of blocks that cannot be
    /// visible) unwritten: its projection reads only those (exact: a dead
    /// sample is 0, which MIP, x-ray and MinIP ignore and compositing
    /// skips). First opaque keeps the zeros (a 0 sample meets a 0 threshold).
    pub(super) fn sparse(&self) -> bool {
        self.options.skip && !matches!(self.projection, RtlProjection::FirstOpaque { .. })
    }

    /// [`Pipeline::plain_rows`] compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,bmi1,bmi2,lzcnt,popcnt")]
    pub(super) fn plain_rows_avx2(
        &self,
        tok: Avx2,
        geo: &Geo,
        rows: std::ops::Range<usize>,
        sc: &mut Scratch,
        vis: Option<u32>,
        npad: usize,
    ) -> (Vec<[u64; 4]>, Ops) {
        self.plain_rows(Some(tok), geo, rows, sc, vis, npad)
    }

    /// [`Pipeline::shaded_rows`] compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,bmi1,bmi2,lzcnt,popcnt")]
    #[allow(clippy::too_many_arguments)]
    pub(super) fn shaded_rows_avx2(
        &self,
        tok: Avx2,
        geo: &Geo,
        gs: &GradientStage,
        classify: &Classify,
        quant: Quant,
        gv: &GradView,
        rows: std::ops::Range<usize>,
        hb: usize,
        sc: &mut Scratch,
        npad: usize,
    ) -> (Vec<[u64; 4]>, Ops) {
        self.shaded_rows(Some(tok), geo, gs, classify, quant, gv, rows, hb, sc, npad)
    }

    #[allow(clippy::too_many_arguments)]
    pub(super) fn finish(
        &self,
        raw: Vec<[u64; 4]>,
        pixels: Vec<[f64; 3]>,
        results: Vec<Ops>,
        timing: Ops,
        [wb, hb]: [usize; 2],
        (tp, persp): (Template, Option<PerspTemplate>),
        guard: Option<Transposed>,
    ) -> Frame {
        let t = Instant::now();
        let mut ops = timing;
        match &persp {
            Some(p) => ops.count(
                "persp_template",
                ((p.x.rays() + p.y.rays()) * (p.n + 1)) as u64,
            ),
            None => ops.count("template", tp.steps.len() as u64),
        }
        for o in &results {
            ops.add(o);
        }
        match guard {
            Some(Transposed::Wide(buf)) => {
                if let Ok(mut pool) = TRANSPOSE_BUF.lock() {
                    *pool = buf;
                }
            }
            Some(Transposed::Narrow(buf)) => {
                if let Ok(mut pool) = TRANSPOSE_BUF8.lock() {
                    *pool = buf;
                }
            }
            None => {}
        }
        ops.lap("finish", t);
        Frame {
            base: BaseImage {
                size: [wb, hb],
                pixels,
                raw,
            },
            ops,
            template: tp,
            persp,
        }
    }

    /// A ray's root as an RGB pixel in `[0, 1]`.
    pub(super) fn to_rgb(&self, vol: &Volume, nw: usize) -> impl Fn(&[u64; 4]) -> [f64; 3] + Sync {
        let g = self.trilin.params().guard_bits;
        let full = vol.max_value() as f64 * (g as f64).exp2();
        // `None`: compositing, colour channels over the fixed-point 1.0;
        // otherwise the value over its full scale.
        let (one, scale) = match &self.projection {
            RtlProjection::Composite { tree_bits, .. } => (Some((*tree_bits as f64).exp2()), 0.0),
            RtlProjection::Xray => (None, nw as f64 * full),
            _ => (None, full),
        };
        move |p| match one {
            Some(one) => [p[1] as f64 / one, p[2] as f64 / one, p[3] as f64 / one],
            None => [(p[0] as f64 / scale).min(1.0); 3],
        }
    }
}
