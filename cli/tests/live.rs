//! `cube3 harness`, `cube3 dpi`, `cube3 hdl-fmax`, `hwtime --fmax` and
//! `hdl-sim --junit`: files as documented, clear errors on bad arguments,
//! nothing written then. (The DPI and cocotb regressions themselves run in
//! `make dpi` and `make cocotb`.)

use std::path::Path;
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

fn have(p: &str) -> bool {
    Command::new(p).arg("-V").output().is_ok()
}

#[test]
fn harness_writes_every_units_wrapper_and_it_compiles() {
    let d = tempfile::tempdir().unwrap();
    for unit in ["trilin", "shade", "classify", "rpc_tree", "persp_template"] {
        let out = d.path().join(unit);
        let o = cube3(&[
            "harness",
            "--unit",
            unit,
            "--stages",
            "3",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{unit}: {}", stderr(&o));
        let list = std::fs::read_to_string(out.join("sources.f")).unwrap();
        for f in [
            format!("{unit}_pipe.v"),
            format!("c3_{unit}_dpi.sv"),
            format!("tb_dpi_{unit}.sv"),
        ] {
            assert!(list.contains(&f), "{unit}: {list}");
            assert!(out.join(&f).is_file());
        }
        assert!(out.join(format!("{unit}.manifest.json")).is_file());
        let pipe = std::fs::read_to_string(out.join(format!("{unit}_pipe.v"))).unwrap();
        assert!(pipe.contains("parameter STAGES = 0") && pipe.contains("out_valid"));
        // The wrapper and the unit build under Icarus at two depths.
        if have("iverilog") {
            let srcs: Vec<String> = list
                .lines()
                .filter(|l| l.ends_with(".v"))
                .map(|l| out.join(l).display().to_string())
                .collect();
            for s in ["0", "3"] {
                let o = Command::new("iverilog")
                    .args(["-g2005", "-Wall", "-o"])
                    .arg(out.join("a.vvp"))
                    .arg("-s")
                    .arg(format!("{unit}_pipe"))
                    .arg("-P")
                    .arg(format!("{unit}_pipe.STAGES={s}"))
                    .args(&srcs)
                    .output()
                    .unwrap();
                assert!(o.status.success(), "{unit} STAGES={s}: {}", stderr(&o));
            }
        }
    }
}

#[test]
fn bad_live_arguments_are_clear_errors_and_write_nothing() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("x");
    let o = out.to_str().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (&["dpi", "--count", "0", "--out", o], "count"),
        (&["dpi", "--units", "nope", "--out", o], "nope"),
        (
            &["dpi", "--units", "trilin", "--stages", "99", "--out", o],
            "stages",
        ),
        (
            &[
                "dpi",
                "--units",
                "trilin",
                "--break-param",
                "QZ",
                "--out",
                o,
            ],
            "NAME=VALUE",
        ),
        (
            &["dpi", "--params", "{\"voxel_bits\":12}", "--out", o],
            "--units",
        ),
        (
            &[
                "dpi",
                "--units",
                "trilin",
                "--params",
                "{\"voxel_bits\":40}",
                "--out",
                o,
            ],
            "voxel_bits",
        ),
        (
            &["dpi", "--units", "trilin", "--jobs", "0", "--out", o],
            "jobs",
        ),
        (
            &[
                "harness",
                "--unit",
                "trilin",
                "--params",
                "{\"nope\":1}",
                "--out",
                o,
            ],
            "nope",
        ),
        (
            &["harness", "--unit", "trilin", "--params", "[1,", "--out", o],
            "JSON",
        ),
        (
            &[
                "harness",
                "--unit",
                "trilin",
                "--break-param",
                "NOPE=1",
                "--out",
                o,
            ],
            "NOPE",
        ),
        (
            &[
                "hdl-fmax", "--units", "trilin", "--device", "xc7", "--out", o,
            ],
            "xc7",
        ),
    ];
    for (args, what) in cases {
        let r = cube3(args);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {}", stderr(&r));
        assert!(stderr(&r).contains(what), "{args:?}: {}", stderr(&r));
        assert!(!stderr(&r).contains("panicked"), "{args:?}");
    }
    // The break-parameter case may have made the directory; the others must not.
    let _ = std::fs::remove_dir_all(&out);
    let r = cube3(&["dpi", "--count", "0", "--out", o]);
    assert_eq!(r.status.code(), Some(2));
    assert!(!out.exists());
}

fn write(p: &Path, s: &str) {
    std::fs::write(p, s).unwrap();
}

#[test]
fn hwtime_takes_the_clock_from_an_fmax_csv() {
    let d = tempfile::tempdir().unwrap();
    let csv = d.path().join("fmax.csv");
    write(
        &csv,
        "unit,params,stages,device,luts,ffs,dsps,brams,fmax_mhz,status\n\
         trilin,V=16,0,up5k,4023,174,0,0,5.10,ok\n\
         trilin,V=16,2,up5k,4038,215,0,0,7.25,ok\n\
         classify,S=12,0,up5k,150,60,0,0,60.00,ok\n\
         trilin,V=16,0,ecp5-25k,5152,174,0,0,15.30,ok\n",
    );
    let o = cube3(&["hwtime", "--fmax", csv.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("clock 7.2 MHz") && e.contains("limited by trilin at 2 stages"),
        "{e}"
    );
    assert!(e.contains("not measured"), "{e}");
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(j["scene"].is_object());
    let o = cube3(&[
        "hwtime",
        "--fmax",
        csv.to_str().unwrap(),
        "--device",
        "ecp5-25k",
    ]);
    assert!(stderr(&o).contains("clock 15.3 MHz"), "{}", stderr(&o));
    // Malformed files are clear errors.
    write(&csv, "unit,params\nx\n");
    let o = cube3(&["hwtime", "--fmax", csv.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("hdl-fmax CSV"), "{}", stderr(&o));
    write(
        &csv,
        "unit,params,stages,device,luts,ffs,dsps,brams,fmax_mhz,status\ntrilin,V=16,0,up5k,1,1,0,0,NaN,ok\n",
    );
    let o = cube3(&["hwtime", "--fmax", csv.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("fmax_mhz"), "{}", stderr(&o));
    let o = cube3(&[
        "hwtime",
        "--fmax",
        d.path().join("none.csv").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn hdl_sim_writes_a_junit_report() {
    if !have("iverilog") {
        assert!(std::env::var("CI").is_err(), "iverilog is required in CI");
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let v = d.path().join("v");
    let o = cube3(&[
        "vectors",
        "--unit",
        "rpc_node",
        "--count",
        "50",
        "--seed",
        "1",
        "--out",
        v.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let j = d.path().join("r/junit.xml");
    let o = cube3(&[
        "hdl-sim",
        "--vectors",
        v.to_str().unwrap(),
        "--sim",
        "icarus",
        "--junit",
        j.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let x = std::fs::read_to_string(&j).unwrap();
    assert!(
        x.contains("<testsuite name=\"cube3 hdl-sim\" tests=\"1\" failures=\"0\""),
        "{x}"
    );
    assert!(x.contains("classname=\"hdl-sim.icarus\""), "{x}");
}

#[test]
fn sharded_sets_merge_into_the_unsharded_counts() {
    let d = tempfile::tempdir().unwrap();
    let p = |s: &str| d.path().join(s).display().to_string();
    let whole = cube3(&[
        "vectors",
        "--unit",
        "trilin",
        "--count",
        "300",
        "--seed",
        "4",
        "--out",
        &p("w"),
    ]);
    assert!(whole.status.success(), "{}", stderr(&whole));
    for k in 0..3 {
        let o = cube3(&[
            "vectors",
            "--unit",
            "trilin",
            "--count",
            "300",
            "--seed",
            "4",
            "--shard",
            &format!("{k}/3"),
            "--out",
            &p(&format!("s{k}")),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    // Deterministic: the same shard again is byte-identical.
    let again = cube3(&[
        "vectors",
        "--unit",
        "trilin",
        "--count",
        "300",
        "--seed",
        "4",
        "--shard",
        "1/3",
        "--out",
        &p("again"),
    ]);
    assert!(again.status.success());
    let read = |s: &str| std::fs::read(d.path().join(s)).unwrap();
    assert_eq!(read("s1/trilin.stim.hex"), read("again/trilin.stim.hex"));
    assert_ne!(read("s1/trilin.stim.hex"), read("s2/trilin.stim.hex"));
    let o = cube3(&[
        "vectors",
        "merge",
        "--out",
        &p("m"),
        &p("s0"),
        &p("s1"),
        &p("s2"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let count = |s: &str| -> u64 {
        let v: serde_json::Value =
            serde_json::from_slice(&read(&format!("{s}/trilin.manifest.json"))).unwrap();
        v["count"].as_u64().unwrap()
    };
    assert_eq!(count("m"), count("w"));
    // The merged set checks against its own expect file.
    let o = cube3(&[
        "vectors",
        "check",
        "--manifest",
        &p("m/trilin.manifest.json"),
        "--response",
        &p("m/trilin.expect.hex"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Bad shards and merges are clear errors; nothing is written.
    for (args, what) in [
        (
            vec![
                "vectors",
                "--unit",
                "trilin",
                "--shard",
                "3/3",
                "--out",
                &p("x"),
            ],
            "K/N",
        ),
        (
            vec!["vectors", "merge", "--out", &p("x"), &p("s1"), &p("s1")],
            "twice",
        ),
        (
            vec!["vectors", "merge", "--out", &p("x"), &p("s1"), &p("none")],
            "none",
        ),
    ] {
        let o = cube3(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(stderr(&o).contains(what), "{args:?}: {}", stderr(&o));
        assert!(!d.path().join("x").exists(), "{args:?}");
    }
}

#[test]
fn sweep_writes_the_frame_rate_at_each_rows_measured_clock() {
    let d = tempfile::tempdir().unwrap();
    let csv = d.path().join("fmax.csv");
    write(
        &csv,
        "unit,params,stages,device,luts,ffs,dsps,brams,fmax_mhz,status\n\
         trilin,V=16 W=8 G=4 QZ=2 QX=2 QY=2,0,up5k,4023,174,0,0,5.10,ok\n\
         trilin,V=12 W=8 G=4 QZ=2 QX=2 QY=2,2,up5k,3000,150,0,0,6.50,ok\n\
         classify,S=16,0,up5k,150,60,0,0,4.00,ok\n",
    );
    let out = d.path().join("sw");
    let o = cube3(&[
        "sweep",
        "--out",
        out.to_str().unwrap(),
        "--voxel-bits",
        "12,16",
        "--weight-bits",
        "8",
        "--guard-bits",
        "4,2",
        "--models",
        "",
        "--frames",
        "1",
        "--no-area",
        "--fmax",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let hw = std::fs::read_to_string(out.join("sweep-hw.csv")).unwrap();
    let rows: Vec<Vec<&str>> = hw.lines().skip(1).map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 4, "{hw}");
    // V=12 G=4: TRILIN reaches 6.5 MHz but CLASSIFY only 4: CLASSIFY limits.
    let r = rows.iter().find(|r| r[1] == "12" && r[3] == "4").unwrap();
    assert_eq!((r[6], r[7]), ("4.00", "classify"), "{hw}");
    // G=2 has no TRILIN row: no clock, and it says so.
    let r = rows.iter().find(|r| r[1] == "16" && r[3] == "2").unwrap();
    assert_eq!((r[6], r[11]), ("", "trilin"), "{hw}");
    // A malformed file is an error before anything runs.
    write(&csv, "nope\n");
    let o = cube3(&[
        "sweep",
        "--out",
        d.path().join("x").to_str().unwrap(),
        "--fmax",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!d.path().join("x").exists());
}
