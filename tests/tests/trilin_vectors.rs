//! TRILIN vector sets: file format, manifest contract, determinism, atomic
//! writes, and the response checker.

use cube3_rtl::fx::Quant;
use cube3_rtl::trilin::{Params, Trilin};
use cube3_vectors::check::check;
use cube3_vectors::manifest::{read_hex, Manifest};
use cube3_vectors::trilin::generate;
use std::fs;
use std::path::Path;

fn export(p: Params, count: usize, seed: u64, dir: &Path) -> Manifest {
    let t = Trilin::new(p).unwrap();
    let set = generate(&t, count, seed).unwrap();
    let path = set.write(dir).unwrap();
    Manifest::read(&path).unwrap()
}

#[test]
fn trilin_vectors_default_manifest_contract() {
    let d = tempfile::tempdir().unwrap();
    let m = export(Params::default(), 300, 5, d.path());
    assert_eq!(m.unit, "trilin");
    assert_eq!(m.name, "trilin_v16_w8_g4_hu");
    assert_eq!(m.seed, 5);
    assert_eq!(m.bound_lsb["sample"], 1.5);
    assert!(m.version.starts_with("cube3 "));
    assert_eq!(m.stim.file, "trilin.stim.hex");
    assert_eq!(m.expect.file, "trilin.expect.hex");
    assert_eq!(m.stim.word_bits, 8 * 16 + 3 * 8);
    assert_eq!(m.stim.hex_digits, 38);
    let names: Vec<&str> = m.stim.fields.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(
        names,
        ["p000", "p100", "p010", "p110", "p001", "p101", "p011", "p111", "wz", "wx", "wy"]
    );
    // MSB-first: p000 on top, wy at bit 0.
    assert_eq!(m.stim.fields[0].lsb, 152 - 16);
    assert_eq!(m.stim.fields[10].lsb, 0);
    assert_eq!(m.stim.fields[8].frac_bits, 8);
    assert_eq!(m.expect.fields.len(), 1);
    let s = &m.expect.fields[0];
    assert_eq!(
        (s.name.as_str(), s.width, s.signed, s.lsb, s.frac_bits),
        ("sample", 20, false, 0, 4)
    );
    // Classes: corner first, then random with the count asked for.
    assert_eq!(m.classes[0].name, "corner");
    assert_eq!(m.classes[0].first, 0);
    let random = m.classes.iter().find(|c| c.name == "random").unwrap();
    assert_eq!(random.count, 300);
    assert_eq!(random.first + random.count, m.count);
    // Coverage saw ties in every stage of the corner class.
    for stage in ["z", "x", "y"] {
        assert!(
            m.coverage["corner"][stage].ties > 0,
            "no {stage} ties in corner class"
        );
    }
    // The params reproduce the unit.
    assert_eq!(m.params["z_quant"], "half-up");
}

#[test]
fn trilin_vectors_hex_files_are_readmemh_safe() {
    let d = tempfile::tempdir().unwrap();
    let m = export(
        Params {
            voxel_bits: 5,
            weight_bits: 3,
            guard_bits: 1,
            ..Default::default()
        },
        50,
        1,
        d.path(),
    );
    for spec in [&m.stim, &m.expect] {
        let text = fs::read_to_string(d.path().join(&spec.file)).unwrap();
        assert!(text.ends_with('\n'));
        assert!(!text.contains('_') && !text.contains('#'));
        let mut data = 0;
        for line in text.lines() {
            if line.starts_with("//") {
                continue;
            }
            assert_eq!(line.len(), spec.hex_digits, "line {line:?}");
            assert!(line
                .chars()
                .all(|c| c.is_ascii_hexdigit() && !c.is_ascii_uppercase()));
            data += 1;
        }
        assert_eq!(data, m.count);
        assert!(text.lines().next().unwrap().starts_with("// cube3"));
        assert!(text.contains("p000[") || text.contains("sample["));
    }
    // Each expect line is the rtl model's output for the stimulus line.
    let t = Trilin::new(Params {
        voxel_bits: 5,
        weight_bits: 3,
        guard_bits: 1,
        ..Default::default()
    })
    .unwrap();
    let stim = read_hex(&d.path().join(&m.stim.file), &m.stim, m.count).unwrap();
    let exp = read_hex(&d.path().join(&m.expect.file), &m.expect, m.count).unwrap();
    for (s, e) in stim.iter().zip(&exp) {
        let f: Vec<u32> = m.stim.unpack(s).into_iter().map(|x| x as u32).collect();
        let i = cube3_rtl::trilin::TrilinIn::from_fields(&f.try_into().unwrap());
        assert_eq!(m.expect.unpack(e)[0], t.eval(&i).sample as u64);
    }
}

#[test]
fn trilin_vectors_same_seed_identical_other_seed_differs() {
    let (a, b, c) = (
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
    );
    let p = Params {
        voxel_bits: 12,
        weight_bits: 6,
        guard_bits: 2,
        z_quant: Quant::HalfEven,
        x_quant: Quant::Trunc,
        y_quant: Quant::HalfUp,
    };
    export(p, 200, 42, a.path());
    export(p, 200, 42, b.path());
    export(p, 200, 43, c.path());
    for f in [
        "trilin.stim.hex",
        "trilin.expect.hex",
        "trilin.manifest.json",
    ] {
        assert_eq!(
            fs::read(a.path().join(f)).unwrap(),
            fs::read(b.path().join(f)).unwrap(),
            "{f} differs for the same seed"
        );
    }
    assert_ne!(
        fs::read(a.path().join("trilin.stim.hex")).unwrap(),
        fs::read(c.path().join("trilin.stim.hex")).unwrap()
    );
}

#[test]
fn trilin_vectors_exhaustive_when_small() {
    let d = tempfile::tempdir().unwrap();
    // 8·2 + 3·1 = 19 bits: every input is enumerated.
    let m = export(
        Params {
            voxel_bits: 2,
            weight_bits: 1,
            guard_bits: 0,
            ..Default::default()
        },
        10,
        1,
        d.path(),
    );
    let ex = m
        .classes
        .iter()
        .find(|c| c.name == "exhaustive")
        .expect("exhaustive class");
    assert_eq!(ex.count, 1 << 19);
    assert!(m.classes.iter().all(|c| c.name != "random"));
    assert!(m.classes.iter().any(|c| c.name == "worst-case"));
}

#[test]
fn trilin_vectors_failed_write_leaves_no_file() {
    let d = tempfile::tempdir().unwrap();
    let t = Trilin::new(Params::default()).unwrap();
    let mut set = generate(&t, 20, 1).unwrap();
    // Corrupt the last expected value so it no longer fits its field: the
    // expect file cannot be packed, and nothing may be written.
    let last = set.expect.len() - 1;
    set.expect[last][0] = 1 << 20;
    let err = set.write(d.path()).unwrap_err().to_string();
    assert!(err.contains("sample"), "{err}");
    assert_eq!(
        fs::read_dir(d.path()).unwrap().count(),
        0,
        "files left behind"
    );
    // An output path under a regular file fails cleanly too.
    let f = d.path().join("file");
    fs::write(&f, "x").unwrap();
    assert!(generate(&t, 5, 1).unwrap().write(&f.join("sub")).is_err());
}

#[test]
fn trilin_check_reports_mismatches_decoded() {
    let d = tempfile::tempdir().unwrap();
    let m = export(Params::default(), 20, 3, d.path());
    let mpath = d.path().join("trilin.manifest.json");
    let exp = fs::read_to_string(d.path().join("trilin.expect.hex")).unwrap();
    // Identical response: no mismatch.
    let resp = d.path().join("resp.hex");
    fs::write(&resp, &exp).unwrap();
    let r = check(&mpath, &resp, 10).unwrap();
    assert_eq!((r.count, r.failed), (m.count, 0));
    // Change one value by +1 LSB: reported with class, inputs and difference.
    let mut lines: Vec<String> = exp.lines().map(String::from).collect();
    let idx = lines.iter().position(|l| !l.starts_with("//")).unwrap() + 3;
    let v = u64::from_str_radix(&lines[idx], 16).unwrap();
    lines[idx] = format!("{:05x}", v ^ 1);
    fs::write(&resp, lines.join("\n") + "\n").unwrap();
    let r = check(&mpath, &resp, 10).unwrap();
    assert_eq!(r.failed, 1);
    let mm = &r.first[0];
    assert_eq!(mm.index, 3);
    assert_eq!(mm.class, "corner");
    assert_eq!(mm.field, "sample");
    assert_eq!(mm.diff_lsb.abs(), 1);
    let text = mm.to_string();
    assert!(
        text.contains("p000=") && text.contains("wy=") && text.contains("expected"),
        "{text}"
    );
    // Malformed line and wrong count are errors, not mismatches.
    lines[idx] = "zzzzz".into();
    fs::write(&resp, lines.join("\n") + "\n").unwrap();
    let e = check(&mpath, &resp, 10).unwrap_err().to_string();
    assert!(e.contains("not a hex digit"), "{e}");
    lines.pop();
    lines[idx] = format!("{v:05x}");
    fs::write(&resp, lines.join("\n") + "\n").unwrap();
    let e = check(&mpath, &resp, 10).unwrap_err().to_string();
    assert!(
        e.contains("holds") && e.contains("the manifest says"),
        "{e}"
    );
}
