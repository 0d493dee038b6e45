//! The reference Verilog passes the exported vectors under Icarus and
//! Verilator, and fails on a corrupted expected file. These tests run
//! whenever the simulators are installed and must run when CI=true.

use cube3_rtl::trilin::{Params, Trilin};
use cube3_vectors::hdlsim::{self, Sim};
use cube3_vectors::trilin::generate;
use std::fs;
use std::path::Path;

fn sims() -> Vec<Sim> {
    cube3_tests::available_sims()
}

fn export(p: Params, count: usize, dir: &Path) -> std::path::PathBuf {
    generate(&Trilin::new(p).unwrap(), count, 11)
        .unwrap()
        .write(dir)
        .unwrap()
}

// TRILIN's sets at its test parameters (default, G ≥ W with mixed rounding,
// 1-bit exhaustive, 32-bit voxels, internal stages) pass both simulators in
// the registry-driven `unit_vectors_pass_both_simulators_and_fail_on_corruption`.

#[test]
fn trilin_hdl_fails_on_corrupted_expect_line() {
    for sim in sims() {
        let d = tempfile::tempdir().unwrap();
        let m = export(Params::default(), 50, d.path());
        let path = d.path().join("trilin.expect.hex");
        let text = fs::read_to_string(&path).unwrap();
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        let idx = lines.iter().position(|l| !l.starts_with("//")).unwrap() + 7;
        let v = u64::from_str_radix(&lines[idx], 16).unwrap();
        lines[idx] = format!("{:05x}", v ^ 0x10);
        fs::write(&path, lines.join("\n") + "\n").unwrap();
        let o = hdlsim::run(&m, sim, &d.path().join("build"), None).unwrap();
        assert!(!o.ok(), "{}: a corrupted expect line passed", sim.name());
        assert!(
            !o.exit_ok,
            "{}: the simulator exited 0 on a mismatch",
            sim.name()
        );
        assert_eq!(o.failed, 1);
        assert_eq!(o.response_failed, 1);
        assert!(o.log.contains("MISMATCH trilin vector 7"), "{}", o.log);
    }
}

#[test]
fn trilin_hdl_rejects_malformed_line_before_simulating() {
    for sim in sims() {
        let d = tempfile::tempdir().unwrap();
        let m = export(Params::default(), 10, d.path());
        let path = d.path().join("trilin.stim.hex");
        let text = fs::read_to_string(&path)
            .unwrap()
            .replacen("\n0", "\n0_", 1);
        fs::write(&path, text).unwrap();
        let e = hdlsim::run(&m, sim, &d.path().join("build"), None)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("trilin.stim.hex") && e.contains("malformed"),
            "{e}"
        );
    }
}

/// yosys synthesizes a reference module and reports LUTs (runs when yosys
/// is installed; CI installs it).
#[test]
fn hdl_area_synthesizes_abc6() {
    let ci = std::env::var("CI").is_ok_and(|v| v == "true");
    if !cube3_vectors::hdlarea::yosys_available() {
        assert!(!ci, "yosys is not installed and CI=true");
        eprintln!("SKIP: yosys not installed");
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let small =
        cube3_vectors::hdlarea::synthesize(d.path(), "abc6", &["abc6.v"], &[("S", 4)]).unwrap();
    let big =
        cube3_vectors::hdlarea::synthesize(&d.path().join("b"), "abc6", &["abc6.v"], &[("S", 16)])
            .unwrap();
    assert!(small.luts > 0 && big.luts > small.luts, "{small:?} {big:?}");
    assert_eq!(small.params, "S=4");
}

/// With the internal stage outputs as expect fields, the testbench checks
/// every stage, and a wrong stage value is reported as that stage.
#[test]
fn trilin_hdl_internal_stages() {
    for sim in sims() {
        let d = tempfile::tempdir().unwrap();
        let t = Trilin::new(Params::default()).unwrap();
        let m = cube3_vectors::trilin::generate_with(&t, 100, 4, true)
            .unwrap()
            .write(d.path())
            .unwrap();
        let o = hdlsim::run(&m, sim, &d.path().join("build"), None).unwrap();
        assert!(o.ok(), "{}: {}", sim.name(), o.log);
        let man = cube3_vectors::manifest::Manifest::read(&m).unwrap();
        let names: Vec<&str> = man.expect.fields.iter().map(|f| f.name.as_str()).collect();
        assert_eq!(names, ["z00", "z10", "z01", "z11", "x0", "x1", "sample"]);
        // Flip the low bit of x1 in vector 3.
        let x1 = man
            .expect
            .fields
            .iter()
            .find(|f| f.name == "x1")
            .unwrap()
            .lsb;
        let path = d.path().join("trilin.expect.hex");
        let text = fs::read_to_string(&path).unwrap();
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        let idx = lines.iter().position(|l| !l.starts_with("//")).unwrap() + 3;
        let v = u128::from_str_radix(&lines[idx], 16).unwrap() ^ (1u128 << x1);
        lines[idx] = format!("{v:0w$x}", w = man.expect.hex_digits);
        fs::write(&path, lines.join("\n") + "\n").unwrap();
        let o = hdlsim::run(&m, sim, &d.path().join("build2"), None).unwrap();
        assert!(!o.ok() && o.failed == 1);
        assert!(
            o.log.contains("MISMATCH trilin vector 3:") && o.log.contains("x1="),
            "{}",
            o.log
        );
        let r = cube3_vectors::check::check(&m, &o.response, 5).unwrap();
        assert_eq!(r.first[0].field, "x1");
    }
}
