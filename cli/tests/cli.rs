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
