//! Probes of one frame for capture and tests: a PRP buffer as fetched, the
//! template, which samples TRILIN evaluates, and the TRILIN traffic of a
//! scene.

use super::*;

impl Pipeline {
    /// The PRP buffer of base row `j` exactly as the frame fetches it:
    /// `(n_w + 1) × (w_b + 1)` voxels, one beam per slice (the last all
    /// zero), beam `s` = row `v0 + j + Y[s]` of slice `s` from
    /// `u0 + X[s]` on, 0 outside the volume.
    pub fn prp_buffer(&self, vol: &Volume, view: &View, j: usize) -> Vec<u16> {
        let tp = self.template_for(view);
        let [wb, _] = view.base_size();
        let [nx, ny, _] = vol.dims;
        let geo = Geo::new(Voxels::of(vol), [1, nx as i64, (nx * ny) as i64], view, &tp);
        let mut buf = vec![0u16; (view.n[2] + 1) * (wb + 1)];
        geo.fetch(j, &mut buf, None, &mut Ops::default());
        buf
    }

    /// The template `render` uses for `view`.
    pub fn template_for(&self, view: &View) -> Template {
        let tu = &self.template;
        tu.eval(
            tu.quantize_shear(view.dx),
            tu.quantize_shear(view.dy),
            tu.quantize_offset(view.offset),
            view.n[2],
        )
    }

    /// Whether the frame runs TRILIN for sample `s` of ray `r` in PRP row `j`
    /// (with skipping on and no visible-density skipping: its neighbourhood
    /// touches the volume).
    pub fn trilin_live(&self, view: &View, tp: &Template, j: usize, s: usize, r: usize) -> bool {
        let [wb, hb] = view.base_size();
        // The live tests read no voxels.
        let geo = Geo::new(Voxels::Wide(&[]), [0; 3], view, tp);
        if j >= hb || s >= view.n[2] || r >= wb || !geo.rows_live(j, s) {
            return false;
        }
        let (lo, hi) = geo.live_range(s);
        (lo..hi).contains(&r)
    }

    /// Whether the whole eight-voxel neighbourhood of sample `(r, s)` of
    /// base row `j` is inside the volume (MinIP's "inside" flag).
    pub fn sample_inside(&self, view: &View, tp: &Template, j: usize, s: usize, r: usize) -> bool {
        Geo::new(Voxels::Wide(&[]), [0; 3], view, tp).inside(j, s, r)
    }

    /// Capture the TRILIN stimulus of the samples `picks` (PRP row `j`,
    /// slice `s`, ray `r`) from the frame's own PRP buffers — the words the
    /// unit is fed while rendering — together with the sample the frame's
    /// plane computation produces for them.
    pub fn capture_trilin(
        &self,
        vol: &Volume,
        view: &View,
        picks: &[(usize, usize, usize)],
    ) -> Vec<(TrilinIn, u32)> {
        self.capture_cast(vol, &self.cast(view), picks)
    }

    /// [`Pipeline::capture_trilin`] for the rays of any [`Cast`] (a
    /// parallel view or a perspective region).
    pub fn capture_cast(
        &self,
        vol: &Volume,
        cast: &Cast,
        picks: &[(usize, usize, usize)],
    ) -> Vec<(TrilinIn, u32)> {
        let [wb, _] = cast.size;
        let nw = cast.nw();
        let [nx, ny, _] = vol.dims;
        let geo = cast.geo(Voxels::of(vol), [1, nx as i64, (nx * ny) as i64]);
        let npad = nw.next_power_of_two();
        let mut sc = Scratch::new(nw, wb, npad, wb_blocks(wb));
        let mut ops = Ops::default();
        let cols = wb + 1;
        let mut order: Vec<usize> = (0..picks.len()).collect();
        order.sort_by_key(|&k| picks[k]);
        let mut out = vec![(TrilinIn::default(), 0u32); picks.len()];
        let mut loaded = None;
        for k in order {
            let (j, s, r) = picks[k];
            if loaded != Some(j) {
                geo.fetch(j, &mut sc.cur, None, &mut ops);
                geo.fetch(j + 1, &mut sc.up, None, &mut ops);
                let out_plane = PlaneOut {
                    samples: &mut sc.samples,
                    bmax: &mut sc.bmax,
                    vmask: &mut sc.vmask,
                    live: &mut sc.live,
                    mip: &mut sc.mip,
                };
                self.interpolate_plane(
                    &geo,
                    j,
                    &sc.cur,
                    &sc.up,
                    Select::All,
                    false,
                    out_plane,
                    &mut ops,
                );
                loaded = Some(j);
            }
            let (f, b) = (s * cols + r, (s + 1) * cols + r);
            let (wx, wy) = cast.weights(j, s, r);
            let input = TrilinIn {
                p000: sc.cur[f] as u32,
                p100: sc.cur[f + 1] as u32,
                p010: sc.up[f] as u32,
                p110: sc.up[f + 1] as u32,
                p001: sc.cur[b] as u32,
                p101: sc.cur[b + 1] as u32,
                p011: sc.up[b] as u32,
                p111: sc.up[b + 1] as u32,
                wz: cast.wz(),
                wx,
                wy,
            };
            out[k] = (input, sc.samples[s * wb + r]);
        }
        out
    }

    /// The rays a frame of `view` casts.
    pub fn cast(&self, view: &View) -> Cast {
        Cast {
            view: view.clone(),
            origin: view.base_origin(),
            size: view.base_size(),
            template: self.template_for(view),
            persp: None,
            region: None,
            label: format!("rotate {:?}", view.rotate_deg),
        }
    }

    /// The rays the frame of perspective region `reg` casts (`label`
    /// names it in captured vector sets).
    pub fn cast_region(&self, reg: &Region, label: String) -> Cast {
        let pt = self.persp_template_for(reg);
        Cast {
            view: reg.view.clone(),
            origin: reg.origin,
            size: reg.size,
            template: Template {
                dx_q: 0,
                dy_q: 0,
                offset: pt.offset,
                steps: Vec::new(),
            },
            persp: Some(pt),
            region: Some(reg.clone()),
            label,
        }
    }

    /// [`Pipeline::trilin_live`] for a [`Cast`].
    pub fn cast_live(&self, cast: &Cast, j: usize, s: usize, r: usize) -> bool {
        let [wb, hb] = cast.size;
        let geo = cast.geo(Voxels::Wide(&[]), [0; 3]);
        if j >= hb || s >= cast.nw() || r >= wb || !geo.rows_live(j, s) {
            return false;
        }
        let (lo, hi) = geo.live_range(s);
        (lo..hi).contains(&r)
    }

    /// [`Pipeline::sample_inside`] for a [`Cast`].
    pub fn cast_inside(&self, cast: &Cast, j: usize, s: usize, r: usize) -> bool {
        cast.geo(Voxels::Wide(&[]), [0; 3]).inside(j, s, r)
    }

    /// [`Pipeline::prp_buffer`] for a [`Cast`].
    pub fn cast_prp_buffer(&self, vol: &Volume, cast: &Cast, j: usize) -> Vec<u16> {
        let [nx, ny, _] = vol.dims;
        let geo = cast.geo(Voxels::of(vol), [1, nx as i64, (nx * ny) as i64]);
        let mut buf = vec![0u16; (cast.nw() + 1) * (cast.size[0] + 1)];
        geo.fetch(j, &mut buf, None, &mut Ops::default());
        buf
    }
}

/// The rays one frame casts: a parallel view's template, or a perspective
/// region's PERSP_TEMPLATE, in the frame's permuted view ([`Pipeline::cast`],
/// [`Pipeline::cast_region`]). Probes and captures read frames through it.
#[derive(Debug, Clone)]
pub struct Cast {
    /// The frame's view (a region's frame for perspective).
    pub view: View,
    /// Base column and row of ray 0 and PRP 0.
    pub origin: [i64; 2],
    /// `[wb, hb]`.
    pub size: [usize; 2],
    /// The parallel template (perspective: only its offset).
    pub template: Template,
    /// A perspective region's template.
    pub persp: Option<PerspTemplate>,
    /// The perspective region.
    pub region: Option<Region>,
    /// A label for vector sets.
    pub label: String,
}

impl Cast {
    /// Slices.
    pub fn nw(&self) -> usize {
        self.view.n[2]
    }

    /// TRILIN's `wz` (the offset).
    pub fn wz(&self) -> u32 {
        self.template.offset
    }

    /// TRILIN's `wx, wy` for ray `r` of PRP `j` at slice `s`.
    pub fn weights(&self, j: usize, s: usize, r: usize) -> (u32, u32) {
        match &self.persp {
            Some(p) => (p.x.weight(s, r), p.y.weight(s, j)),
            None => (self.template.steps[s].wx, self.template.steps[s].wy),
        }
    }

    /// The permuted `(u, v)` of the voxel of ray `r` of PRP `j` at slice
    /// `s` (may lie outside the volume).
    pub fn beam_voxel(&self, j: usize, s: usize, r: usize) -> [i64; 2] {
        let [u0, v0] = self.origin;
        match &self.persp {
            Some(p) => [
                u0 + r as i64 + p.x.step(s, r) as i64,
                v0 + j as i64 + p.y.step(s, j) as i64,
            ],
            None => {
                let st = self.template.steps[s];
                [u0 + r as i64 + st.x as i64, v0 + j as i64 + st.y as i64]
            }
        }
    }

    pub(super) fn geo<'a>(&'a self, data: Voxels<'a>, strides: [i64; 3]) -> Geo<'a> {
        match (&self.region, &self.persp) {
            (Some(reg), Some(pt)) => Geo::new_persp(data, strides, reg, &self.template, pt),
            _ => Geo::new(data, strides, &self.view, &self.template),
        }
    }
}
