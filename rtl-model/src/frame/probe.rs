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
        let geo = Geo::new(
            Voxels::Wide(&vol.data),
            [1, nx as i64, (nx * ny) as i64],
            view,
            &tp,
        );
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
        let tp = self.template_for(view);
        let [wb, _] = view.base_size();
        let nw = view.n[2];
        let [nx, ny, _] = vol.dims;
        let geo = Geo::new(
            Voxels::Wide(&vol.data),
            [1, nx as i64, (nx * ny) as i64],
            view,
            &tp,
        );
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
            let st = tp.steps[s];
            let input = TrilinIn {
                p000: sc.cur[f] as u32,
                p100: sc.cur[f + 1] as u32,
                p010: sc.up[f] as u32,
                p110: sc.up[f + 1] as u32,
                p001: sc.cur[b] as u32,
                p101: sc.cur[b + 1] as u32,
                p011: sc.up[b] as u32,
                p111: sc.up[b + 1] as u32,
                wz: tp.offset,
                wx: st.wx,
                wy: st.wy,
            };
            out[k] = (input, sc.samples[s * wb + r]);
        }
        out
    }
}
