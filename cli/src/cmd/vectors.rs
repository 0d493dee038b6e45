//! `cube3 vectors`: export a unit's vector set (synthetic, or captured from a scene), list the units, check a response file.

use crate::*;

pub(crate) fn cmd_vectors(a: VectorsArgs) -> Result<(), Fail> {
    if let Some(VectorsSub::Check {
        manifest,
        response,
        max,
    }) = a.sub
    {
        let r = cube3_vectors::check::check(&manifest, &response, max)?;
        for m in &r.first {
            println!("MISMATCH {} {m}", r.unit);
        }
        println!(
            "{}: {} vectors checked, {} passed, {} failed",
            r.name,
            r.count,
            r.count - r.failed,
            r.failed
        );
        return if r.failed == 0 {
            Ok(())
        } else {
            Err(Fail(
                1,
                format!("{} of {} vectors mismatch", r.failed, r.count),
            ))
        };
    }
    if let Some(VectorsSub::Merge { out, inputs }) = &a.sub {
        return merge_shards(out, inputs);
    }
    let shard = match &a.shard {
        Some(s) => {
            let sh = cube3_vectors::shard::Shard::parse(s)?;
            if a.from_scene.is_some() && !a.all {
                return Err(Fail(
                    2,
                    "--shard is for synthetic sets: a scene capture is one set".into(),
                ));
            }
            sh
        }
        None => cube3_vectors::shard::Shard::ONE,
    };
    if a.list {
        let ports = |fs: Vec<cube3_rtl::port::PortField>| {
            fs.iter()
                .map(|f| format!("{}:{}", f.name, f.width))
                .collect::<Vec<_>>()
                .join(" ")
        };
        let f = cube3_vectors::registry::Flags::default();
        for u in cube3_vectors::registry::UNITS {
            let m = (u.from_flags)(&f)?;
            println!(
                "{:<8} in: {}  out: {}",
                u.name,
                ports(m.inputs()),
                ports(m.outputs())
            );
        }
        return Ok(());
    }
    if a.all {
        return regression(&a, shard);
    }
    let unit = a.unit.clone().ok_or_else(|| {
        Fail(
            2,
            format!("--unit is required (known units: {})", known_units()),
        )
    })?;
    let out = a
        .out
        .clone()
        .ok_or_else(|| Fail(2, "--out DIR is required".to_string()))?;
    match unit.as_str() {
        "trilin" => {
            let (t, set) = match &a.from_scene {
                Some(sp) => {
                    let (vol, cast, p) = scene_frame(sp, a.region)?;
                    let set =
                        cube3_vectors::capture::trilin_from_cast(&p, &vol, &cast, a.count, a.seed)?;
                    (p.trilin, set)
                }
                None => {
                    let t = a.trilin.unit()?;
                    let set = cube3_vectors::registry::find("trilin")?.generate(
                        &a.flags(),
                        shard.share(a.count),
                        shard.seed(a.seed),
                    )?;
                    // TRILIN always has a random class: no shard is empty.
                    let set = cube3_vectors::shard::shard_set(set, shard)
                        .ok_or_else(|| Fail(2, "trilin: empty shard".into()))?;
                    (t, set)
                }
            };
            let path = set.write(&out)?;
            let m = &set.manifest;
            println!("{}: {} vectors -> {}", m.name, m.count, path.display());
            println!(
                "  {:<12} {:>8} {:>8}   ties z/x/y",
                "class", "first", "count"
            );
            for c in &m.classes {
                let cov = m.coverage.get(&c.name).cloned().unwrap_or_default();
                let t = |s: &str| cov.get(s).map_or(0, |c| c.ties);
                println!(
                    "  {:<12} {:>8} {:>8}   {}/{}/{}",
                    c.name,
                    c.first,
                    c.count,
                    t("z"),
                    t("x"),
                    t("y")
                );
            }
            println!(
                "  bound: {} LSB on sample ({} bits, {} fraction)",
                t.bound_lsb(),
                t.params().sample_bits(),
                t.params().guard_bits
            );
            Ok(())
        }
        "prp" => {
            let sp = a.from_scene.as_ref().ok_or_else(|| {
                Fail(
                    2,
                    "--unit prp needs --from-scene SCENE.toml (the whole pipeline of one projection ray plane)".into(),
                )
            })?;
            let (vol, cast, p) = scene_frame(sp, a.region)?;
            let set = cube3_vectors::prp::prp_set_cast(&p, &vol, &cast, a.row)?;
            let path = set.write(&out)?;
            let mf = &set.manifest;
            println!(
                "{}: {} rays of row {} ({} beams) -> {}",
                mf.name,
                mf.count,
                mf.params["row"],
                mf.tables[0].count,
                path.display()
            );
            println!("  bound: {}", mf.bound_formula);
            Ok(())
        }
        u => {
            let set = match &a.from_scene {
                Some(sp) => {
                    let (vol, cast, p) = scene_frame(sp, a.region)?;
                    cube3_vectors::capture::from_cast(
                        u, &p, &vol, &cast, a.count, a.seed, a.leaves,
                    )?
                }
                None => {
                    let info = cube3_vectors::registry::find(u)?;
                    let set =
                        info.generate(&a.flags(), shard.share(a.count), shard.seed(a.seed))?;
                    match cube3_vectors::shard::shard_set(set, shard) {
                        Some(s) => s,
                        None => {
                            println!(
                                "{u}: shard {}/{} holds no vectors (the set is exhaustive, in shard 0); nothing written",
                                shard.index, shard.count
                            );
                            return Ok(());
                        }
                    }
                }
            };
            let path = set.write(&out)?;
            let mf = &set.manifest;
            println!("{}: {} vectors -> {}", mf.name, mf.count, path.display());
            for c in &mf.classes {
                println!("  {:<12} {:>8} {:>8}", c.name, c.first, c.count);
            }
            println!("  bound (LSB): {:?}", mf.bound_lsb);
            Ok(())
        }
    }
}

/// `cube3 vectors --all --out DIR`: every unit's regression sets
/// (`DIR/<set>`), then the traffic of the units the scene's frame runs
/// (`DIR/scene_<unit>`), each with its own manifest; ends with a table.
fn regression(a: &VectorsArgs, shard: cube3_vectors::shard::Shard) -> Result<(), Fail> {
    let out = a
        .out
        .clone()
        .ok_or_else(|| Fail(2, "--out DIR is required".to_string()))?;
    let units = cube3_vectors::registry::UNITS;
    let scene_path = a
        .from_scene
        .clone()
        .unwrap_or_else(|| PathBuf::from("scenes/phantom.toml"));
    // Everything that can fail on input is checked before anything is written.
    let (vol, cast, p) = scene_frame(&scene_path, a.region)?;
    let sets: usize = units
        .iter()
        .map(|u| u.regression.len() + u.scene as usize)
        .sum();
    let bar = progress_bar(sets as u64, "vectors");
    let mut rows = Vec::new();
    for u in units {
        for r in u.regression {
            let mut f = cube3_vectors::registry::Flags::default();
            (r.flags)(&mut f);
            let set = u.generate(&f, shard.share(r.count), shard.seed(r.seed))?;
            let Some(set) = cube3_vectors::shard::shard_set(set, shard) else {
                bar.inc(1);
                continue;
            };
            set.write(&out.join(r.dir))?;
            rows.push((
                r.dir.to_string(),
                set.manifest.name.clone(),
                set.manifest.count,
            ));
            bar.inc(1);
        }
    }
    // The scene captures are one set each: shard 0's.
    for u in units.iter().filter(|u| u.scene && shard.index == 0) {
        let (count, seed) = (500, 1);
        let set = if u.name == "trilin" {
            cube3_vectors::capture::trilin_from_cast(&p, &vol, &cast, count, seed)?
        } else {
            cube3_vectors::capture::from_cast(u.name, &p, &vol, &cast, count, seed, 8)?
        };
        let dir = format!("scene_{}", u.name);
        set.write(&out.join(&dir))?;
        rows.push((dir, set.manifest.name.clone(), set.manifest.count));
        bar.inc(1);
    }
    bar.finish_and_clear();
    println!("{:<20} {:<32} {:>7}", "set", "name", "vectors");
    for (d, n, c) in &rows {
        println!("{d:<20} {n:<32} {c:>7}");
    }
    if shard.count > 1 {
        println!(
            "{} sets -> {} (shard {}/{})",
            rows.len(),
            out.display(),
            shard.index,
            shard.count
        );
    } else {
        println!("{} sets -> {}", rows.len(), out.display());
    }
    Ok(())
}

/// `cube3 vectors merge --out DIR IN...`: every input's sets, matched by
/// their path relative to the input, merged (all read and checked before
/// anything is written).
fn merge_shards(out: &Path, inputs: &[PathBuf]) -> Result<(), Fail> {
    use cube3_vectors::shard;
    let mut groups: BTreeMap<PathBuf, Vec<PathBuf>> = BTreeMap::new();
    for d in inputs {
        for m in manifests_in(d)? {
            let rel = m.strip_prefix(d).unwrap_or(&m).to_path_buf();
            groups.entry(rel).or_default().push(m);
        }
    }
    let mut merged = Vec::new();
    for (rel, ms) in &groups {
        let sets = ms
            .iter()
            .map(|m| shard::read_set(m))
            .collect::<Result<Vec<_>, _>>()?;
        merged.push((rel.clone(), ms.len(), shard::merge(sets)?));
    }
    println!("{:<48} {:>6} {:>8}", "set", "shards", "vectors");
    for (rel, n, set) in &merged {
        let dir = out.join(rel.parent().unwrap_or(Path::new("")));
        set.write(&dir)?;
        println!("{:<48} {n:>6} {:>8}", rel.display(), set.manifest.count);
    }
    println!("{} sets -> {}", merged.len(), out.display());
    Ok(())
}

/// The frame of the scene at `path` whose traffic a capture records: its
/// volume, view and rtl pipeline (the precision warnings printed first).
fn scene_frame(
    path: &Path,
    region: Option<usize>,
) -> Result<
    (
        cube3_core::volume::Volume,
        cube3_rtl::frame::Cast,
        cube3_rtl::frame::Pipeline,
    ),
    Fail,
> {
    let scene = Scene::load(path)?;
    let vol = scene.volume.load()?;
    check_frame_memory(&scene, &vol, 1)?;
    warn_precision(&scene, &vol)?;
    let p = cube3_sim::pipeline(&scene, &vol, FrameOptions::default())?;
    let cast = match scene.eye_distance {
        None => {
            if region.is_some() {
                return Err(Fail(
                    2,
                    "--region is for perspective scenes ([view] eye_distance)".into(),
                ));
            }
            p.cast(&scene.view_of(&vol)?)
        }
        Some(l) => {
            let pv = scene.perspective_of(&vol, l)?;
            let n = pv.regions.len();
            let k = match region {
                Some(k) if k < n => k,
                Some(k) => {
                    return Err(Fail(
                        2,
                        format!("--region {k}: the view has {n} region(s), 0..{n}"),
                    ))
                }
                None => (0..n)
                    .max_by_key(|&k| pv.regions[k].size[0] * pv.regions[k].size[1])
                    .unwrap_or(0),
            };
            let r = &pv.regions[k];
            let label = format!(
                "rotate {:?} eye_distance {l} region {} of {n} (base plane {})",
                scene.rotate,
                k,
                ["x", "y", "z"][r.view.axes[2]]
            );
            p.cast_region(r, label)
        }
    };
    Ok((vol, cast, p))
}
