//! The `cube3` command line: behaviour as documented, clear errors on bad
//! input, no partial output.

use std::fs;
use std::process::{Command, Output};

fn cube3(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cube3"))
        .args(args)
        .output()
        .expect("run cube3")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn cli_vectors_writes_the_three_files() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("v");
    let o = cube3(&[
        "vectors",
        "--unit",
        "trilin",
        "--count",
        "64",
        "--seed",
        "9",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in [
        "trilin.stim.hex",
        "trilin.expect.hex",
        "trilin.manifest.json",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    assert!(stdout(&o).contains("trilin_v16_w8_g4_hu"));
    // Self-check: the expected file checks clean against itself, and a
    // response differing in one line exits 1 with a decoded mismatch.
    let m = out.join("trilin.manifest.json");
    let e = out.join("trilin.expect.hex");
    let o = cube3(&[
        "vectors",
        "check",
        "--manifest",
        m.to_str().unwrap(),
        "--response",
        e.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = fs::read_to_string(&e).unwrap();
    let bad = d.path().join("bad.hex");
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let last = lines.len() - 1;
    lines[last] = format!("{:05x}", u64::from_str_radix(&lines[last], 16).unwrap() ^ 2);
    fs::write(&bad, lines.join("\n") + "\n").unwrap();
    let o = cube3(&[
        "vectors",
        "check",
        "--manifest",
        m.to_str().unwrap(),
        "--response",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stdout(&o).contains("MISMATCH trilin vector") && stdout(&o).contains("(random)"),
        "{}",
        stdout(&o)
    );
}

#[test]
fn cli_bad_widths_are_clear_errors_and_write_nothing() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("v");
    let o_str = out.to_str().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (
            &["--voxel-bits", "0"],
            "voxel_bits = 0 is out of range: allowed 1..=32",
        ),
        (
            &["--voxel-bits", "40"],
            "voxel_bits = 40 is out of range: allowed 1..=32",
        ),
        (
            &["--weight-bits", "0"],
            "weight_bits = 0 is out of range: allowed 1..=24",
        ),
        (
            &["--guard-bits", "20"],
            "guard_bits = 20 is out of range: allowed 0..=16",
        ),
        (
            &["--quant", "nearest"],
            "quant = \"nearest\" is not a known mode",
        ),
        (
            &["--x-quant", "round"],
            "x_quant = \"round\" is not a known mode",
        ),
    ];
    for (extra, msg) in cases {
        let mut args = vec!["vectors", "--unit", "trilin", "--out", o_str];
        args.extend_from_slice(extra);
        let o = cube3(&args);
        assert_eq!(o.status.code(), Some(2), "{extra:?}");
        assert!(stderr(&o).contains(msg), "{extra:?}: {}", stderr(&o));
        assert!(!out.exists(), "{extra:?}: output directory created");
    }
    let o = cube3(&["vectors", "--unit", "nope", "--out", o_str]);
    assert!(
        stderr(&o).contains("unknown unit \"nope\""),
        "{}",
        stderr(&o)
    );
    let o = cube3(&["bounds", "--voxel-bits", "33"]);
    assert!(stderr(&o).contains("voxel_bits = 33"), "{}", stderr(&o));
}

#[test]
fn cli_check_rejects_malformed_manifest_and_response() {
    let d = tempfile::tempdir().unwrap();
    let m = d.path().join("trilin.manifest.json");
    fs::write(&m, "{ not json").unwrap();
    let o = cube3(&[
        "vectors",
        "check",
        "--manifest",
        m.to_str().unwrap(),
        "--response",
        m.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("trilin.manifest.json:1"),
        "{}",
        stderr(&o)
    );
    let o = cube3(&[
        "vectors",
        "check",
        "--manifest",
        "/nonexistent/m.json",
        "--response",
        "/nonexistent/r",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("/nonexistent/m.json"), "{}", stderr(&o));
}

#[test]
fn cli_bounds_prints_bound_and_exhaustive_worst_case() {
    let o = cube3(&[
        "bounds",
        "--unit",
        "trilin",
        "--voxel-bits",
        "4",
        "--weight-bits",
        "3",
        "--guard-bits",
        "2",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = stdout(&o);
    assert!(s.contains("bound: 1.5 LSB"), "{s}");
    assert!(s.contains("exhaustive search over all 2^41 inputs"), "{s}");
    assert!(s.contains("the bound is attained"), "{s}");
    let o = cube3(&["bounds", "--unit", "trilin"]);
    assert!(
        stdout(&o).contains("exhaustive search skipped"),
        "{}",
        stdout(&o)
    );
}

#[test]
fn cli_vectors_list_names_units_with_widths() {
    let o = cube3(&["vectors", "--list"]);
    assert!(o.status.success());
    let s = stdout(&o);
    let line = s.lines().next().unwrap();
    assert!(line.starts_with("trilin"), "{line}");
    assert!(
        line.contains("p000:16") && line.contains("wz:8") && line.contains("sample:20"),
        "{line}"
    );
}

fn tiny_scene(dir: &std::path::Path, extra: &str) -> std::path::PathBuf {
    let p = dir.join(format!("tiny{}.toml", extra.len()));
    fs::write(
        &p,
        format!("[volume]\nsource = \"phantom\"\ndims = [20, 18, 16]\n[view]\nrotate = [70, 45, 0]\n[image]\nsize = [32, 32]\n{extra}"),
    )
    .unwrap();
    p
}

#[test]
fn cli_render_writes_image_and_report() {
    let d = tempfile::tempdir().unwrap();
    let scene = tiny_scene(d.path(), "[render]\nprojection = \"mip\"\n");
    let png = d.path().join("a.png");
    let rep = d.path().join("a.json");
    let o = cube3(&[
        "render",
        "--scene",
        scene.to_str().unwrap(),
        "--model",
        "rtl",
        "--out",
        png.to_str().unwrap(),
        "--report",
        rep.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let r: serde_json::Value = serde_json::from_str(&fs::read_to_string(&rep).unwrap()).unwrap();
    assert_eq!(r["model"], "rtl");
    assert_eq!(r["image"], serde_json::json!([32, 32]));
    assert!(r["samples"].as_u64().unwrap() > 0);
    assert!(r["seconds"].as_f64().unwrap() > 0.0);
    let units = r["units"].as_object().unwrap();
    assert!(units.contains_key("trilin") && units.contains_key("rpc"));
    assert!(
        !units.contains_key("classify"),
        "MIP runs no classification: {units:?}"
    );
    // Every model renders; diff against volren prints the measure.
    for m in ["sheared-f64", "true3d", "volren"] {
        let p = d.path().join(format!("{m}.png"));
        let o = cube3(&[
            "render",
            "--scene",
            scene.to_str().unwrap(),
            "--model",
            m,
            "--out",
            p.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{m}: {}", stderr(&o));
    }
    let diff = d.path().join("d.png");
    let o = cube3(&[
        "diff",
        png.to_str().unwrap(),
        d.path().join("volren.png").to_str().unwrap(),
        "--out",
        diff.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("relative Euclidean RGB error"));
    assert!(diff.exists());
}

#[test]
fn cli_render_bad_input_is_a_clear_error_and_writes_nothing() {
    let d = tempfile::tempdir().unwrap();
    let png = d.path().join("out.png");
    let p = png.to_str().unwrap();
    let scene = tiny_scene(d.path(), "");
    let s = scene.to_str().unwrap();
    let o = cube3(&["render", "--scene", s, "--rotate", "nan,0,0", "--out", p]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("not finite"), "{}", stderr(&o));
    let o = cube3(&["render", "--scene", s, "--model", "raytracer", "--out", p]);
    assert!(stderr(&o).contains("unknown model"), "{}", stderr(&o));
    let bad = tiny_scene(d.path(), "[render]\nprojektion = \"mip\"\n");
    let o = cube3(&["render", "--scene", bad.to_str().unwrap(), "--out", p]);
    assert!(stderr(&o).contains("projektion"), "{}", stderr(&o));
    // A truncated raw volume.
    let raw = d.path().join("v.raw");
    fs::write(&raw, vec![1u8; 100]).unwrap();
    let rs = d.path().join("raw.toml");
    fs::write(
        &rs,
        "[volume]\nsource = \"raw\"\npath = \"v.raw\"\ndims = [8, 8, 8]\nvoxel_type = \"u8\"\n",
    )
    .unwrap();
    let o = cube3(&["render", "--scene", rs.to_str().unwrap(), "--out", p]);
    assert!(stderr(&o).contains("truncated"), "{}", stderr(&o));
    let o = cube3(&[
        "render",
        "--scene",
        s,
        "--volume",
        "/nonexistent/head.nii",
        "--out",
        p,
    ]);
    assert!(
        stderr(&o).contains("/nonexistent/head.nii"),
        "{}",
        stderr(&o)
    );
    assert!(!png.exists(), "an output image was written on error");
    // Malformed NRRD and MetaImage files: clear errors, exit 2, no image.
    for (name, text) in [
        ("bad.nrrd", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 8 8 8\nencoding: raw\n\nxyz"),
        ("bad.nhdr", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 8 8 8\nencoding: bzip2\ndata file: x.raw\n\n"),
        ("bad.mha", "NDims = 3\nDimSize = 8 8 8\nElementType = MET_UCHAR\nElementDataFile = LOCAL\nabc"),
        ("bad.mhd", "NDims = 3\nDimSize = 8 8 8\nElementType = MET_DOUBLE\nElementDataFile = x.raw\n"),
    ] {
        let f = d.path().join(name);
        fs::write(&f, text).unwrap();
        let o = cube3(&["render", "--scene", s, "--volume", f.to_str().unwrap(), "--out", p]);
        assert_eq!(o.status.code(), Some(2), "{name}: {}", stderr(&o));
        assert!(stderr(&o).contains(name), "{name}: {}", stderr(&o));
        assert!(!png.exists(), "{name}: an output image was written on error");
    }
    let o = cube3(&["render", "--scene", "/nonexistent/scene.toml", "--out", p]);
    assert!(
        stderr(&o).contains("/nonexistent/scene.toml"),
        "{}",
        stderr(&o)
    );
}

/// `cube3 bench` of one frame of `scene`, with `extra` arguments; must succeed.
fn bench1(scene: &std::path::Path, extra: &[&str]) -> Output {
    let mut args = vec!["bench", "--scene", scene.to_str().unwrap(), "--frames", "1"];
    args.extend(extra);
    let o = cube3(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    o
}

#[test]
fn cli_bench_json_has_a_row_per_model() {
    let d = tempfile::tempdir().unwrap();
    let scene = tiny_scene(d.path(), "");
    let o = bench1(&scene, &["--json"]);
    let v: serde_json::Value = serde_json::from_str(stdout(&o).trim()).unwrap();
    let models: Vec<&str> = v["models"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["model"].as_str().unwrap())
        .collect();
    assert_eq!(
        models,
        [
            "rtl",
            "rtl-mip",
            "rtl-persp",
            "sheared-f64",
            "true3d",
            "volren"
        ]
    );
    for m in v["models"].as_array().unwrap() {
        assert!(
            m["ms_per_frame"].as_f64().unwrap() > 0.0 && m["samples_per_s"].as_f64().unwrap() > 0.0
        );
    }
}

/// `bench --stages`: the rtl row says where its frame's time went — the
/// wall-clock stages are disjoint parts of the frame, so they sum to at
/// most its time; the golden rows have no stages.
#[test]
fn cli_bench_stages_account_for_the_rtl_frame() {
    let d = tempfile::tempdir().unwrap();
    let scene = tiny_scene(d.path(), "");
    let o = bench1(&scene, &["--models", "rtl,volren", "--stages", "--json"]);
    let v: serde_json::Value = serde_json::from_str(stdout(&o).trim()).unwrap();
    let rows = v["models"].as_array().unwrap();
    let st = rows[0]["stages_ms"].as_object().expect("rtl stages");
    for k in ["rows", "finish", "warp", "fetch", "trilin", "project"] {
        assert!(st[k].as_f64().unwrap() >= 0.0, "{k}: {st:?}");
    }
    let wall: f64 = ["transpose", "rows", "finish", "warp"]
        .iter()
        .filter_map(|k| st.get(*k).and_then(|x| x.as_f64()))
        .sum();
    let frame = rows[0]["ms_per_frame"].as_f64().unwrap();
    assert!(
        wall > 0.0 && wall <= frame,
        "stages {wall} ms, frame {frame} ms"
    );
    assert!(rows[1].get("stages_ms").is_none());
    // The table form names the stages.
    let o = bench1(&scene, &["--models", "rtl", "--stages"]);
    assert!(stdout(&o).contains("project"), "{}", stdout(&o));
}

#[test]
fn cli_experiment_interpolation_writes_csv_plot_and_45_degree_images() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("e");
    let o = cube3(&[
        "experiment",
        "interpolation",
        "--out",
        out.to_str().unwrap(),
        "--dims",
        "24,24,20",
        "--size",
        "32",
        "--step",
        "45",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = fs::read_to_string(out.join("interpolation.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    for c in [
        "angle",
        "vs_volren_pct",
        "vs_true3d_pct",
        "rtl_vs_volren_pct",
        "rtl_vs_true3d_pct",
    ] {
        assert!(header.contains(&c), "{header:?}");
    }
    assert_eq!(csv.lines().count(), 4, "header + 0, 45, 90");
    for f in [
        "interpolation.png",
        "45_rtl.png",
        "45_volren.png",
        "45_diff_sheared-f64_vs_volren.png",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    assert!(stdout(&o).contains("paper: below 1.3 %"), "{}", stdout(&o));
    let o = cube3(&[
        "experiment",
        "interpolation",
        "--out",
        out.to_str().unwrap(),
        "--step",
        "0",
    ]);
    assert!(
        !o.status.success() && stderr(&o).contains("--step"),
        "{}",
        stderr(&o)
    );
}

/// `--volume` with a 4D NIfTI file renders its time series: a PNG per step
/// and the animation.
#[test]
fn cli_render_of_a_4d_nifti_is_a_time_series() {
    let d = tempfile::tempdir().unwrap();
    let vols: Vec<_> = (0..3)
        .map(|t| cube3_core::volume::builtin::sphere_at([16, 16, 16], 8, t as f64 / 3.0).unwrap())
        .collect();
    let nii = d.path().join("s4d.nii");
    cube3_core::volume::write_nifti_series(&nii, &vols).unwrap();
    let out = d.path().join("a.png");
    let o = cube3(&[
        "render",
        "--volume",
        nii.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for t in 0..3 {
        assert!(d.path().join(format!("a_{t:04}.png")).exists(), "step {t}");
    }
    assert!(fs::read(&out).unwrap().windows(4).any(|w| w == b"acTL"));
}

#[test]
fn cli_dynamic_render_writes_every_step_and_an_animation_and_bench_times_it() {
    let d = tempfile::tempdir().unwrap();
    let scene = d.path().join("dyn.toml");
    fs::write(
        &scene,
        "[volume]\nsource = \"sphere\"\ndims = [24, 24, 24]\nframes = 3\n[image]\nsize = [32, 32]\n[lighting]\nenabled = true\n",
    )
    .unwrap();
    let out = d.path().join("anim.png");
    let rep = d.path().join("r.json");
    let o = cube3(&[
        "render",
        "--scene",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--report",
        rep.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for t in 0..3 {
        assert!(d.path().join(format!("anim_{t:04}.png")).exists());
    }
    let bytes = fs::read(&out).unwrap();
    assert!(
        bytes.windows(4).any(|w| w == b"acTL"),
        "not an animated PNG"
    );
    let r: serde_json::Value = serde_json::from_str(&fs::read_to_string(&rep).unwrap()).unwrap();
    assert_eq!(r["frames"].as_array().unwrap().len(), 3);
    assert!(r["units"]["abc"]["ops"].as_u64().unwrap() > 0);
    let o = cube3(&[
        "bench",
        "--scene",
        scene.to_str().unwrap(),
        "--dynamic",
        "--frames",
        "3",
        "--models",
        "rtl,rtl-mip",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let j: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(j["dynamic"], true);
    let rows = j["models"].as_array().unwrap();
    assert_eq!(rows[0]["model"], "rtl");
    assert_eq!(rows[1]["model"], "rtl-mip");
    assert!(rows[0]["ms_per_frame"].as_f64().unwrap() > 0.0);
    assert!(rows[0]["arrival_ms"].as_f64().is_some());
}

#[test]
fn cli_sweep_writes_table_and_plots_and_names_bad_input() {
    let d = tempfile::tempdir().unwrap();
    let scene = d.path().join("s.toml");
    fs::write(
        &scene,
        "[volume]\nsource = \"phantom\"\ndims = [20, 20, 18]\n[image]\nsize = [24, 24]\n[lighting]\nenabled = true\n",
    )
    .unwrap();
    let out = d.path().join("sw");
    let args = |extra: &[&str]| {
        let mut v = vec![
            "sweep",
            "--scene",
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--frames",
            "1",
            "--no-area",
        ];
        v.extend_from_slice(extra);
        cube3(&v)
    };
    let o = args(&[
        "--weight-bits",
        "4,8",
        "--guard-bits",
        "2",
        "--gradient",
        "6,10",
        "--models",
        "volren",
        "--target-error",
        "0.5",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = fs::read_to_string(out.join("sweep.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 4 + 1);
    assert!(out.join("pareto.png").exists());
    assert!(stdout(&o).contains("Pareto-optimal (error against time)"));
    assert!(stdout(&o).contains("within 0.5 %"), "{}", stdout(&o));
    let o = args(&["--gradient", "7"]);
    assert!(
        !o.status.success() && stderr(&o).contains("--gradient"),
        "{}",
        stderr(&o)
    );
    let o = args(&["--models", "rtl"]);
    assert!(
        !o.status.success() && stderr(&o).contains("golden"),
        "{}",
        stderr(&o)
    );
    let o = args(&["--weight-bits", "0"]);
    assert!(
        !o.status.success() && stderr(&o).contains("weight_bits"),
        "{}",
        stderr(&o)
    );
}

/// A vector count that would not fit in memory is refused before anything
/// is allocated or written, naming the count that would fit, for a
/// synthetic set of every unit and for a capture from a scene.
#[test]
fn cli_vector_count_beyond_memory_is_a_clear_error_and_writes_nothing() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("v");
    let o_str = out.to_str().unwrap();
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/phantom.toml");
    let units = stdout(&cube3(&["vectors", "--list"]));
    let mut runs: Vec<Vec<&str>> = units
        .lines()
        .map(|l| vec!["--unit", l.split_whitespace().next().unwrap()])
        .collect();
    runs.push(vec!["--unit", "trilin", "--from-scene", scene]);
    runs.push(vec!["--unit", "cfb_addr", "--from-scene", scene]);
    assert!(runs.len() >= 13, "{units}");
    for extra in runs {
        let mut args = vec!["vectors", "--count", "99999999999", "--out", o_str];
        args.extend(&extra);
        let o = cube3(&args);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {e}");
        assert!(
            e.contains("count = 99999999999") && e.contains("allowed count <="),
            "{extra:?}: {e}"
        );
        assert!(
            !e.contains("panicked") && !e.contains("memory allocation"),
            "{e}"
        );
        assert!(!out.exists(), "{extra:?} wrote {o_str}");
    }
}

/// A transfer function whose opacity the widths round to 0 is warned
/// about, naming the entry and the width that holds it; the report lists
/// it. The default scene has none.
#[test]
fn cli_render_warns_of_opacity_lost_to_the_widths() {
    let d = tempfile::tempdir().unwrap();
    let scene = d.path().join("slab.toml");
    fs::write(
        &scene,
        "[volume]\nsource = \"phantom\"\ndims = [24, 24, 24]\nbits = 8\n[image]\nsize = [32, 32]\n[transfer]\nopacity = [[0, 0.0001], [255, 0.0001]]\ncolor = [[0, 1, 1, 1]]\n",
    )
    .unwrap();
    let (png, rep) = (d.path().join("s.png"), d.path().join("s.json"));
    let o = cube3(&[
        "render",
        "--scene",
        scene.to_str().unwrap(),
        "--out",
        png.to_str().unwrap(),
        "--report",
        rep.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("warning: transfer.opacity[0] (density 0) = 1.000e-4 rounds to 0 at widths.alpha_bits = 12; widths.alpha_bits = 13 holds it"),
        "{e}"
    );
    let r: serde_json::Value = serde_json::from_str(&fs::read_to_string(&rep).unwrap()).unwrap();
    assert_eq!(r["warnings"][0]["suggest"], 13, "{r}");
    assert_eq!(r["warnings"][0]["ray"], 24, "{r}");
    let o = cube3(&[
        "render",
        "--out",
        png.to_str().unwrap(),
        "--report",
        rep.to_str().unwrap(),
    ]);
    assert!(
        o.status.success() && !stderr(&o).contains("warning"),
        "{}",
        stderr(&o)
    );
    let r: serde_json::Value = serde_json::from_str(&fs::read_to_string(&rep).unwrap()).unwrap();
    assert!(r.get("warnings").is_none(), "{r}");
}

/// Sizes are checked against memory before anything is allocated: on a
/// machine with 64 MiB available (CUBE3_MEMORY_AVAILABLE), a 2048² render,
/// a sweep and a vector count each fail naming what is too large, exit 2,
/// and write no output directory; the 64² default still renders.
#[test]
fn cli_sizes_are_checked_against_memory_and_write_nothing() {
    let d = tempfile::tempdir().unwrap();
    let scene = d.path().join("big.toml");
    std::fs::write(
        &scene,
        "[volume]\nsource = \"phantom\"\ndims = [32, 32, 32]\nbits = 8\n[image]\nsize = [2048, 2048]\n",
    )
    .unwrap();
    let small = d.path().join("small.toml");
    std::fs::write(
        &small,
        "[volume]\nsource = \"phantom\"\ndims = [32, 32, 32]\nbits = 8\n[image]\nsize = [64, 64]\n",
    )
    .unwrap();
    let run = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_cube3"))
            .args(args)
            .env("CUBE3_MEMORY_AVAILABLE", "64M")
            .output()
            .expect("run cube3")
    };
    let out = d.path().join("out");
    let o_img = out.join("x.png");
    let (s, img, sw) = (
        scene.to_str().unwrap(),
        o_img.to_str().unwrap(),
        out.join("sw"),
    );
    for (args, words) in [
        (
            vec!["render", "--scene", s, "--out", img],
            "image.size = [2048, 2048]",
        ),
        (
            vec!["sweep", "--scene", s, "--out", sw.to_str().unwrap()],
            "6 images held",
        ),
        (
            vec![
                "vectors",
                "--unit",
                "trilin",
                "--count",
                "10000000",
                "--out",
                sw.to_str().unwrap(),
            ],
            "count = 10000000",
        ),
    ] {
        let o = run(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(
            e.contains(words) && e.contains("memory available (0.1 GiB)"),
            "{e}"
        );
        assert!(!out.exists(), "{args:?} created {out:?}");
    }
    let o = run(&["render", "--scene", small.to_str().unwrap(), "--out", img]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(o_img.exists());
}

/// `cube3 hardcases`: a table and CSV/JSON for the cases asked for; an
/// unknown case is an argument error that writes nothing.
#[test]
fn cli_hardcases_prints_a_table_and_refuses_unknown_cases() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("hc");
    let o = cube3(&[
        "hardcases",
        "--cases",
        "45-degrees,saturating",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let t = String::from_utf8_lossy(&o.stdout);
    assert!(
        t.contains("Sheared3D-f64 / True3D") && t.contains("6 of 6 rows hold"),
        "{t}"
    );
    let csv = std::fs::read_to_string(out.join("hardcases.csv")).unwrap();
    assert_eq!(csv.lines().count(), 7, "{csv}");
    let bad = d.path().join("bad");
    let o = cube3(&[
        "hardcases",
        "--cases",
        "nope",
        "--out",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("known cases are slab, long-rays"),
        "{}",
        stderr(&o)
    );
    assert!(!bad.exists());
}
