//! Vector sets of every registered unit (`cube3_vectors::registry`):
//! contract, determinism, manifest round trip, the docs' unit table, and the
//! reference Verilog under both simulators (a corrupted line fails); plus
//! the RPC node's and tree's twin bounds.

use cube3_rtl::abc::Params as AbcParams;
use cube3_rtl::classify::Params as ClassifyParams;
use cube3_rtl::fx::Quant;
use cube3_vectors::hdlsim::{self, Sim};
use cube3_vectors::manifest::Manifest;
use cube3_vectors::unit::{generate, AbcUnit, ClassifyUnit, RpcNodeUnit, RpcTreeUnit, UnitModel};
use std::fs;

/// Every registered unit at each of its test parameter sets: the tests
/// below cover a unit by its registry entry alone.
fn units() -> Vec<Box<dyn UnitModel>> {
    cube3_vectors::registry::UNITS
        .iter()
        .flat_map(|u| (u.test_models)())
        .collect()
}

/// Every registered unit has test models, a regression set, Verilog whose
/// module is named after it, and a manifest round trip: a unit rebuilt
/// from its own manifest's params is the same unit (same tag, ports and
/// expected values).
#[test]
fn registry_entries_are_complete_and_round_trip() {
    use cube3_vectors::registry::{find, Flags, UNITS};
    let mut names = std::collections::BTreeSet::new();
    for info in UNITS {
        assert!(names.insert(info.name), "{} registered twice", info.name);
        assert!(std::ptr::eq(find(info.name).unwrap(), *info));
        let models = (info.test_models)();
        assert!(!models.is_empty(), "{}: no test models", info.name);
        assert!(
            !info.regression.is_empty(),
            "{}: no regression set",
            info.name
        );
        let (file, text) = info.verilog[0];
        assert_eq!(file, format!("{}.v", info.name));
        assert!(
            text.contains(&format!("module {}", info.name)),
            "{file} does not define module {}",
            info.name
        );
        let dflt = (info.from_flags)(&Flags::default()).unwrap();
        for u in models.iter().chain([&dflt]) {
            assert_eq!(u.name(), info.name);
            for d in u.verilog_deps() {
                assert!(
                    cube3_vectors::registry::source(d).is_some(),
                    "{}: no {d}",
                    info.name
                );
            }
            let again = (info.from_params)(&u.params_json()).unwrap();
            assert_eq!(again.tag(), u.tag());
            assert_eq!(again.inputs(), u.inputs());
            assert_eq!(again.outputs(), u.outputs());
            let set = generate(u.as_ref(), 50, 3).unwrap();
            for (x, y) in set.stim.iter().zip(&set.expect) {
                assert_eq!(
                    &again.eval(x),
                    y,
                    "{}: rebuilt unit differs on {x:x?}",
                    u.tag()
                );
            }
        }
    }
    assert!(find("nope").is_err());
}

/// The unit table of docs/vectors.md lists exactly the registered units,
/// each with its Verilog module file.
#[test]
fn docs_unit_table_matches_the_registry() {
    let doc =
        fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/vectors.md")).unwrap();
    let start = doc
        .find("| unit | parameters (flags) | Verilog | bound |")
        .expect("unit table");
    let rows: Vec<&str> = doc[start..]
        .lines()
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .collect();
    let documented: Vec<String> = rows
        .iter()
        .map(|r| {
            r.split('|')
                .nth(1)
                .unwrap()
                .trim()
                .trim_matches('`')
                .to_string()
        })
        .collect();
    let registered: Vec<String> = cube3_vectors::registry::UNITS
        .iter()
        .map(|u| u.name.to_string())
        .collect();
    assert_eq!(
        documented, registered,
        "docs/vectors.md unit table vs the registry"
    );
    for (r, info) in rows.iter().zip(cube3_vectors::registry::UNITS) {
        assert!(
            r.contains(&format!("`{}`", info.verilog[0].0)),
            "docs/vectors.md row of {} does not name {}",
            info.name,
            info.verilog[0].0
        );
        let flags = format!("`{}`", info.flags.replace('|', "\\|"));
        assert!(
            r.contains(&flags),
            "docs/vectors.md row of {} does not list {flags}",
            info.name
        );
    }
}

fn sims() -> Vec<Sim> {
    cube3_tests::available_sims()
}

#[test]
fn unit_vectors_contract_and_determinism() {
    for u in units() {
        let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
        let pa = generate(u.as_ref(), 200, 9)
            .unwrap()
            .write(a.path())
            .unwrap();
        generate(u.as_ref(), 200, 9)
            .unwrap()
            .write(b.path())
            .unwrap();
        let m = Manifest::read(&pa).unwrap();
        assert_eq!(m.unit, u.name());
        assert_eq!(m.classes[0].name, "corner");
        assert!(m
            .classes
            .iter()
            .any(|c| c.name == "random" || c.name == "exhaustive"));
        if ["abc10", "rpc_node"].contains(&m.unit.as_str()) {
            let total: u64 = m
                .coverage
                .values()
                .flat_map(|c| c.values())
                .map(|c| c.roundings)
                .sum();
            let ties: u64 = m
                .coverage
                .values()
                .flat_map(|c| c.values())
                .map(|c| c.ties)
                .sum();
            assert!(total > 0, "{}: no rounding coverage recorded", m.name);
            assert!(ties > 0, "{}: no rounding tie exercised", m.name);
        }
        for f in m.expect.fields.iter().map(|f| f.name.as_str()) {
            assert!(m.bound_lsb.contains_key(f), "{}: no bound for {f}", m.name);
        }
        for f in fs::read_dir(a.path()).unwrap() {
            let f = f.unwrap().file_name();
            assert_eq!(
                fs::read(a.path().join(&f)).unwrap(),
                fs::read(b.path().join(&f)).unwrap(),
                "{:?} differs",
                f
            );
        }
    }
}

/// The RPC node against Eq. 1 in f64: within its stated bound per output.
#[test]
fn rpc_node_within_bound_of_f64_eq1() {
    for u in [
        RpcNodeUnit::new(12, Quant::HalfUp).unwrap(),
        RpcNodeUnit::new(8, Quant::Trunc).unwrap(),
        RpcNodeUnit::new(15, Quant::HalfEven).unwrap(),
    ] {
        let set = generate(&u, 5000, 3).unwrap();
        let one = (u.alpha_bits as f64).exp2();
        let bound = u.bound_lsb()["a"];
        for (x, y) in set.stim.iter().zip(&set.expect) {
            let t = 1.0 - x[0] as f64 / one;
            for k in 0..4 {
                let exact = x[k] as f64 / one + t * x[4 + k] as f64 / one;
                let got = y[k] as f64 / one;
                assert!(
                    ((got - exact) * one).abs() <= bound + 1e-9,
                    "{}: {x:?} -> {y:?}, channel {k}",
                    u.tag()
                );
                assert!(y[k] <= 1 << u.alpha_bits);
            }
            assert!(
                y[1..].iter().all(|&c| c <= y[0]),
                "premultiplied colour exceeds alpha: {y:?}"
            );
        }
    }
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "simulator-bound (~90 s); runs in make test's release pass and in make hdl-sim"
)]
fn unit_vectors_pass_both_simulators_and_fail_on_corruption() {
    for sim in sims() {
        // Icarus runs every unit at each of its test parameter sets;
        // Verilator (a C++ build of about five seconds a set) runs each
        // unit's first set here, and every unit's regression sets and
        // scene captures in `make hdl-sim` (`cube3 vectors --all`). Two
        // workers: the sets are independent.
        let models: Vec<Box<dyn UnitModel>> = cube3_vectors::registry::UNITS
            .iter()
            .flat_map(|u| {
                let all = (u.test_models)();
                let n = if sim == Sim::Verilator { 1 } else { all.len() };
                all.into_iter().take(n)
            })
            .collect();
        let next = std::sync::atomic::AtomicUsize::new(0);
        std::thread::scope(|sc| {
            for _ in 0..2 {
                sc.spawn(|| loop {
                    let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(u) = models.get(k) else { break };
                    let d = tempfile::tempdir().unwrap();
                    let m = generate(u.as_ref(), 300, 5)
                        .unwrap()
                        .write(d.path())
                        .unwrap();
                    let o = hdlsim::run(&m, sim, &d.path().join("build"), None).unwrap();
                    assert!(
                        o.ok(),
                        "{} {}: {} passed, {} failed\n{}",
                        sim.name(),
                        u.tag(),
                        o.passed,
                        o.failed,
                        o.log
                    );
                });
            }
        });
        // A corrupted expected line fails.
        let u = AbcUnit::new(
            10,
            AbcParams {
                sample_bits: 20,
                sample_frac: 4,
                weight_bits: 8,
                quant: Quant::HalfUp,
            },
        )
        .unwrap();
        let d = tempfile::tempdir().unwrap();
        let m = generate(&u, 50, 5).unwrap().write(d.path()).unwrap();
        let path = d.path().join("abc10.expect.hex");
        let text = fs::read_to_string(&path).unwrap();
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        let idx = lines.iter().position(|l| !l.starts_with("//")).unwrap() + 4;
        let c = lines[idx].pop().unwrap();
        lines[idx].push(if c == '0' { '1' } else { '0' });
        fs::write(&path, lines.join("\n") + "\n").unwrap();
        let o = hdlsim::run(&m, sim, &d.path().join("build"), None).unwrap();
        assert!(
            !o.ok() && !o.exit_ok && o.failed == 1,
            "{}: corrupted abc10 expect passed",
            sim.name()
        );
        assert!(o.log.contains("MISMATCH abc10 vector 4"), "{}", o.log);
    }
}

/// The RPC tree's root against front-to-back Eq. 1 in f64 on the same
/// leaves: within the tree bound of `cube3_rtl::rpc`.
#[test]
fn rpc_tree_within_bound_of_f64() {
    for u in [
        RpcTreeUnit::new(12, Quant::HalfUp, 8).unwrap(),
        RpcTreeUnit::new(12, Quant::Trunc, 32).unwrap(),
    ] {
        let set = generate(&u, 2000, 4).unwrap();
        let one = (u.node.alpha_bits as f64).exp2();
        let b = u.bound_lsb();
        for (x, y) in set.stim.iter().zip(&set.expect) {
            let (mut a, mut c) = (0.0f64, [0.0f64; 3]);
            for leaf in x.chunks_exact(4) {
                let t = 1.0 - a;
                for k in 0..3 {
                    c[k] += t * leaf[k + 1] as f64 / one;
                }
                a += t * leaf[0] as f64 / one;
            }
            assert!(
                (y[0] as f64 - a * one).abs() <= b["a"] + 1e-6,
                "{}: alpha {} vs {}",
                u.tag(),
                y[0],
                a * one
            );
            for k in 0..3 {
                assert!((y[k + 1] as f64 - c[k] * one).abs() <= b["r"] + 1e-6);
            }
        }
    }
}

/// The CLASSIFY set carries its table; corrupting one table entry makes the
/// simulation fail (the testbench reads the same table the model used).
#[test]
#[cfg_attr(debug_assertions, ignore = "simulator-bound; runs in the release pass")]
fn classify_table_is_part_of_the_set() {
    for sim in sims() {
        let u = ClassifyUnit::new(ClassifyParams {
            sample_bits: 12,
            sample_frac: 4,
            lut_bits: 12,
            alpha_bits: 12,
        })
        .unwrap();
        let d = tempfile::tempdir().unwrap();
        let m = generate(&u, 10, 1).unwrap().write(d.path()).unwrap();
        let man = Manifest::read(&m).unwrap();
        assert_eq!(man.tables.len(), 1);
        assert_eq!(man.tables[0].count, 4096);
        let path = d.path().join("classify.lut.hex");
        let text = fs::read_to_string(&path).unwrap();
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        // Entry for density 90 (sample 90·16 = 1440): visible, so it is exercised.
        let idx = lines.iter().position(|l| !l.starts_with("//")).unwrap() + 1440;
        let c = lines[idx].pop().unwrap();
        lines[idx].push(if c == '0' { '1' } else { '0' });
        fs::write(&path, lines.join("\n") + "\n").unwrap();
        let o = hdlsim::run(&m, sim, &d.path().join("build"), None).unwrap();
        assert!(!o.ok(), "{}: a corrupted table entry passed", sim.name());
    }
}

/// The RPC tree's internal nodes as expect fields: the root is the same as
/// without them, every internal node is the Eq. 1 node of its two children,
/// and a response differing in one internal node is reported by that
/// node's field name (the level that went wrong).
#[test]
fn rpc_tree_internal_levels_name_the_failing_node() {
    let plain = RpcTreeUnit::new(12, Quant::HalfUp, 8).unwrap();
    let int = plain.with_internal(true);
    assert_eq!(int.outputs().len(), 4 + 6 * 4);
    let a = generate(&plain, 100, 4).unwrap();
    let b = generate(&int, 100, 4).unwrap();
    assert_eq!(a.stim, b.stim);
    for (x, y) in a.expect.iter().zip(&b.expect) {
        assert_eq!(x[..], y[..4]);
    }
    // Level 2 node 0 combines level 1 nodes 0 and 1.
    let names: Vec<&str> = int.outputs().iter().map(|f| f.name).collect();
    let at = |n: &str| names.iter().position(|x| *x == n).unwrap();
    for e in &b.expect {
        let l = [at("v1_0a"), at("v1_0r"), at("v1_0g"), at("v1_0b")].map(|i| e[i] as u32);
        let r = [at("v1_1a"), at("v1_1r"), at("v1_1g"), at("v1_1b")].map(|i| e[i] as u32);
        let p = [at("v2_0a"), at("v2_0r"), at("v2_0g"), at("v2_0b")].map(|i| e[i]);
        let want = cube3_rtl::rpc::composite_node(l, r, 12, Quant::HalfUp);
        assert_eq!(p, want.map(|v| v as u64));
    }
    let d = tempfile::tempdir().unwrap();
    let m = b.write(d.path()).unwrap();
    let exp = d.path().join("rpc_tree.expect.hex");
    let text = fs::read_to_string(&exp).unwrap();
    let mf = Manifest::read(&m).unwrap();
    let f = mf.expect.fields.iter().find(|f| f.name == "v2_1g").unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let i = lines.iter().position(|l| !l.starts_with("//")).unwrap() + 7;
    // Flip the lowest bit of field v2_1g on that line.
    let mut digits: Vec<char> = lines[i].chars().collect();
    let pos = digits.len() - 1 - (f.lsb / 4) as usize;
    let v = digits[pos].to_digit(16).unwrap() ^ (1 << (f.lsb % 4));
    digits[pos] = std::char::from_digit(v, 16).unwrap();
    lines[i] = digits.into_iter().collect();
    let resp = d.path().join("resp.hex");
    fs::write(&resp, lines.join("\n") + "\n").unwrap();
    let r = cube3_vectors::check::check(&m, &resp, 10).unwrap();
    assert_eq!(r.failed, 1);
    assert_eq!(r.first[0].field, "v2_1g");
    assert_eq!(r.first[0].index, 7);
}
