//! `cube3 bounds`: TRILIN's bound table with the exhaustive worst case, and SHADE's stated bound against the measured error.

use crate::*;

/// The bound and, where the search is affordable, the exhaustive worst case.
pub(crate) fn bound_row(t: &Trilin, show_progress: bool) -> (f64, Option<bounds::WorstCase>) {
    let cost = trilin_search_cost(t.params());
    let wc = (cost <= bounds::MAX_SEARCH).then(|| {
        if show_progress && cost > 1 << 26 {
            let pb = progress_bar(1 << t.params().weight_bits, "exhaustive search");
            let wc = bounds::trilin_worst_case_with_progress(t, &mut |d, _| pb.set_position(d));
            pb.finish_and_clear();
            wc
        } else {
            bounds::trilin_worst_case(t)
        }
    });
    (t.bound_lsb(), wc)
}

/// A TRILIN input as `name=0x..` pairs in port order.
pub(crate) fn fmt_input(i: &trilin::TrilinIn) -> String {
    const NAMES: [&str; 11] = [
        "p000", "p100", "p010", "p110", "p001", "p101", "p011", "p111", "wz", "wx", "wy",
    ];
    NAMES
        .iter()
        .zip(i.to_fields())
        .map(|(n, v)| format!("{n}={v:#x}"))
        .collect::<Vec<_>>()
        .join(" ")
}

pub(crate) fn cmd_bounds(a: BoundsArgs) -> Result<(), Fail> {
    if a.unit == "shade" {
        // Default pipeline widths: 8-bit voxels, G = 4, 10-neighbourhood
        // differences (S + 1 = 13 bits, 4 fraction bits), A = 12.
        let p = cube3_rtl::shade::Params::new(13, 4, 12);
        let trials = 5_000;
        let rows = bounds::shade_table(p, 16, trials, a.shade_seed).map_err(VectorError::from)?;
        println!("SHADE |colour - f64 twin| in output LSBs (2^-12), {trials} random views/gradient directions/lights/leaves per row (seed {}), then a climb from the worst,", a.shade_seed);
        println!("Phong 0.2/0.7/0.3, exponent 16, defaults: coef_frac 14, grad_frac 6, light_frac 14, R 12, P 18");
        println!("stated: the largest per-input bound (cube3_rtl::shade::Shade::bound_lsb) over the row's inputs; measured: the largest error");
        println!(
            "{:>12} {:>12} {:>10} {:>10} {:>9} {:>15}  status",
            "|g| (du/vox)", "n.H", "stated", "measured", "mean", "stated/measured"
        );
        let mut bad = 0;
        for r in &rows {
            let ratio = r.ratio();
            let ok = r.worst_lsb <= r.bound_lsb && ratio <= 2.0;
            bad += usize::from(!ok);
            println!(
                "{:>12} {:>12} {:>10.2} {:>10.2} {:>9.3} {:>15.2}  {}",
                r.mag,
                format!("{:.2}..{:.2}", r.nh_lo, r.nh_hi),
                r.bound_lsb,
                r.worst_lsb,
                r.mean_lsb,
                ratio,
                if r.worst_lsb > r.bound_lsb {
                    "EXCEEDED"
                } else if ratio > 2.0 {
                    "loose"
                } else {
                    "ok"
                }
            );
        }
        if bad > 0 {
            return Err(Fail(
                1,
                format!(
                    "{bad} of {} rows exceed the bound or are looser than 2x",
                    rows.len()
                ),
            ));
        }
        return Ok(());
    }
    if a.unit == "rpc" {
        return rpc_table();
    }
    if a.unit != "trilin" {
        return Err(Fail(
            2,
            format!(
                "bounds --unit {:?}: the units with a bound table are trilin, shade and rpc (every unit: {})",
                a.unit,
                known_units()
            ),
        ));
    }
    if a.table {
        println!("TRILIN error bound |sample - exact| (output LSB = 2^-G), and the exhaustive worst case where the search is affordable");
        println!("  worst: exhaustive worst case over every input; corners: largest error of the corner vector class");
        println!(
            "{:<22} {:>9} {:>11} {:>11} {:>11} {:>8}  status",
            "params", "bound", "bound(vox)", "worst", "corners", "inputs"
        );
        let sets: &[(u32, u32, u32, Quant)] = &[
            (4, 3, 0, Quant::HalfUp),
            (4, 3, 1, Quant::HalfEven),
            (6, 4, 2, Quant::HalfUp),
            (5, 4, 3, Quant::Trunc),
            (4, 3, 2, Quant::HalfUp),
            (4, 3, 2, Quant::HalfEven),
            (4, 3, 2, Quant::Trunc),
            (4, 3, 4, Quant::HalfUp),
            (8, 8, 4, Quant::HalfUp),
            (16, 8, 4, Quant::HalfUp),
            (16, 8, 0, Quant::HalfUp),
            (16, 8, 8, Quant::Trunc),
            (12, 10, 6, Quant::HalfEven),
        ];
        for &(v, w, g, q) in sets {
            let t = Trilin::new(Params::uniform(v, w, g, q)).map_err(VectorError::from)?;
            let (b, wc) = bound_row(&t, true);
            let corners = cube3_vectors::trilin::corner_cases(&t)
                .iter()
                .map(|i| bounds::trilin_error_scaled(&t, i).abs())
                .max()
                .unwrap_or(0) as f64
                / ((3 * w) as f64).exp2();
            let (worst, status) = match &wc {
                Some(wc) => (
                    format!("{:.6}", wc.max_abs_lsb()),
                    if (wc.max_abs_lsb() - b).abs() < 1e-12 {
                        "attained"
                    } else {
                        "below bound"
                    },
                ),
                None => (
                    "-".into(),
                    if (corners - b).abs() < 1e-12 {
                        "attained by a corner vector"
                    } else {
                        "search too large"
                    },
                ),
            };
            println!(
                "{:<22} {:>9.6} {:>11.6} {:>11} {:>11.6} {:>8}  {}",
                t.params().tag().trim_start_matches("trilin_"),
                b,
                b / (g as f64).exp2(),
                worst,
                corners,
                format!("2^{}", 8 * v + 3 * w),
                status
            );
        }
        return Ok(());
    }
    let t = a.trilin.unit()?;
    let p = *t.params();
    let [iz, ix, iy] = t.stage_intervals_lsb();
    let [kz, kx, ky] = t.dropped_bits();
    let (lo, hi) = t.error_interval_lsb();
    println!("unit trilin: {}", p.tag());
    println!(
        "  sample: {} bits unsigned, {} fraction bits (LSB = 2^-{})",
        p.sample_bits(),
        p.guard_bits,
        p.guard_bits
    );
    println!(
        "  bound formula: |sample - exact| <= {}",
        cube3_vectors::trilin::BOUND_FORMULA
    );
    println!("  bits dropped per stage: z {kz}, x {kx}, y {ky}");
    println!(
        "  rtl - exact per stage (LSB): z [{}, {}] + x [{}, {}] + y [{}, {}] = [{lo}, {hi}]",
        iz.0, iz.1, ix.0, ix.1, iy.0, iy.1
    );
    println!(
        "  bound: {} LSB = {} voxel units",
        t.bound_lsb(),
        t.bound_lsb() / (p.guard_bits as f64).exp2()
    );
    let cost = trilin_search_cost(&p);
    let (_, wc) = bound_row(&t, true);
    match wc {
        Some(wc) => {
            println!("  exhaustive search over all 2^{} inputs (separable search, {} steps):", wc.input_space_bits, cost);
            println!("    max rtl - exact = {:+.6} LSB at {}", wc.max_err_lsb, fmt_input(&wc.max_input));
            println!("    min rtl - exact = {:+.6} LSB at {}", wc.min_err_lsb, fmt_input(&wc.min_input));
            let status = if (wc.max_abs_lsb() - t.bound_lsb()).abs() < 1e-12 {
                "the bound is attained".to_string()
            } else {
                format!("worst case {:.6} LSB is below the bound by {:.6} LSB", wc.max_abs_lsb(), t.bound_lsb() - wc.max_abs_lsb())
            };
            println!("  worst |rtl - exact| = {:.6} LSB; {status}", wc.max_abs_lsb());
        }
        None => println!(
            "  exhaustive search skipped: it takes {} steps, above the limit of 2^{} (try smaller widths)",
            if cost == u128::MAX { "more than 2^120".to_string() } else { cost.to_string() },
            bounds::MAX_SEARCH.trailing_zeros()
        ),
    }
    Ok(())
}

/// `cube3 bounds --unit rpc`: the compositing bound against the tree and
/// sequential compositing (docs/compositing.md).
fn rpc_table() -> Result<(), Fail> {
    use cube3_rtl::fx::Quant;
    let mut jobs: Vec<(String, Box<dyn Fn() -> bounds::CompositeRow + Send + Sync>)> = Vec::new();
    for q in [Quant::HalfUp, Quant::Trunc] {
        for (a, n) in [
            (2u32, 2usize),
            (2, 4),
            (3, 2),
            (3, 4),
            (4, 2),
            (4, 3),
            (6, 2),
        ] {
            jobs.push((
                format!("exhaustive A={a} n={n}"),
                Box::new(move || bounds::composite_exhaustive(a, n, q)),
            ));
        }
    }
    for n in [64usize, 256, 512, 1024] {
        for al in [1u32, 2, 3, 41] {
            jobs.push((
                format!("slab n={n}"),
                Box::new(move || bounds::composite_slab(12, n, al, Quant::HalfUp)),
            ));
        }
    }
    for n in [64usize, 1024] {
        for amax in [4u32, 64, 4096] {
            jobs.push((
                format!("random n={n}"),
                Box::new(move || bounds::composite_random(12, n, amax, 2000, 1, Quant::HalfUp)),
            ));
        }
    }
    let pb = progress_bar(jobs.len() as u64, "compositing");
    let rows: Vec<bounds::CompositeRow> = {
        use rayon::prelude::*;
        jobs.par_iter()
            .map(|(_, f)| {
                let r = f();
                pb.inc(1);
                r
            })
            .collect()
    };
    pb.finish_and_clear();
    println!("Compositing |fixed - f64 Eq. 1| on the same leaves, output LSBs (2^-A): alpha and the largest colour channel");
    println!("tree: the RPC tree (the paper's order); seq: front-to-back with the same node; ray: the largest per-ray bound");
    println!("(cube3_rtl::rpc::bound); closed: the closed forms at the case's largest colour; used: the largest error / per-ray bound (<= 1 holds)");
    println!(
        "{:<18} {:>2} {:>7} {:>4} {:>7}  {:>13} {:>15} {:>13} {:>15} {:>17} {:>17} {:>5}",
        "case",
        "A",
        "quant",
        "n",
        "rays",
        "tree a / C",
        "seq a / C",
        "tree ray",
        "seq ray",
        "tree closed",
        "seq closed",
        "used"
    );
    let mut bad = 0;
    for r in &rows {
        let f = |x: [f64; 2]| format!("{:.2} / {:.2}", x[0], x[1]);
        let held = r.used <= 1.0 + 1e-9
            && r.tree[0] <= r.tree_closed[0] + 1e-9
            && r.tree[1] <= r.tree_closed[1] + 1e-9
            && r.seq[0] <= r.seq_closed[0] + 1e-9
            && r.seq[1] <= r.seq_closed[1] + 1e-9;
        bad += usize::from(!held);
        println!(
            "{:<18} {:>2} {:>7} {:>4} {:>7}  {:>13} {:>15} {:>13} {:>15} {:>17} {:>17} {:>5.2}{}",
            r.case,
            r.alpha_bits,
            r.quant.name(),
            r.leaves,
            r.rays,
            f(r.tree),
            f(r.seq),
            f(r.tree_ray),
            f(r.seq_ray),
            f(r.tree_closed),
            f(r.seq_closed),
            r.used,
            if held { "" } else { "  EXCEEDED" }
        );
    }
    if bad > 0 {
        return Err(Fail(1, format!("{bad} rows exceed a bound")));
    }
    Ok(())
}
