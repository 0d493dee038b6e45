use super::*;
use cube3_vectors::live::get_bits32;
use cube3_vectors::registry::{Flags, UNITS};

fn cstr(s: &str) -> CString {
    CString::new(s).unwrap()
}

fn last() -> String {
    // SAFETY: c3_last_error returns a valid NUL-terminated string.
    unsafe { CStr::from_ptr(c3_last_error()) }
        .to_string_lossy()
        .into_owned()
}

fn new(unit: &str, params: &str) -> Result<*mut c3_unit, (C3Status, String)> {
    let (u, p) = (cstr(unit), cstr(params));
    let mut out = std::ptr::null_mut();
    // SAFETY: valid strings and a writable out pointer.
    match unsafe { c3_unit_new(u.as_ptr(), p.as_ptr(), &mut out) } {
        C3Status::C3_OK => Ok(out),
        s => Err((s, last())),
    }
}

#[test]
fn header_is_current() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let cfg = cbindgen::Config::from_file(dir.join("cbindgen.toml")).unwrap();
    let mut text = Vec::new();
    cbindgen::Builder::new()
        .with_crate(dir)
        .with_config(cfg)
        .generate()
        .expect("cbindgen")
        .write(&mut text);
    let text = String::from_utf8(text).unwrap();
    let path = dir.join("include/cube3.h");
    if std::env::var_os("CUBE3_BLESS").is_some() {
        std::fs::write(&path, &text).unwrap();
    }
    let have = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        have == text,
        "ffi/include/cube3.h is out of date: regenerate with CUBE3_BLESS=1 cargo test -p cube3-ffi header"
    );
}

/// Every unit through the C ABI, per field and packed, reproduces its
/// vector set's expect file.
#[test]
fn every_unit_matches_its_vector_set() {
    for info in UNITS {
        let set = info.generate(&Flags::default(), 100, 3).unwrap();
        let u = new(info.name, &set.manifest.params.to_string()).unwrap();
        // SAFETY: `u` is live until freed below.
        unsafe {
            assert_eq!(
                c3_unit_num_inputs(u) as usize,
                set.manifest.stim.fields.len()
            );
            assert_eq!(
                c3_unit_num_outputs(u) as usize,
                set.manifest.expect.fields.len()
            );
            assert_eq!(c3_unit_word_bits(u, 0), set.manifest.stim.word_bits);
            for (k, f) in set.manifest.expect.fields.iter().enumerate() {
                let (mut name, mut w, mut l) = (std::ptr::null(), 0, 0);
                assert_eq!(
                    c3_unit_field(u, 1, k as u32, &mut name, &mut w, &mut l),
                    C3Status::C3_OK
                );
                assert_eq!(CStr::from_ptr(name).to_str().unwrap(), f.name);
                assert_eq!((w, l), (f.width, f.lsb));
            }
            let p: serde_json::Value =
                serde_json::from_str(CStr::from_ptr(c3_unit_params(u)).to_str().unwrap()).unwrap();
            assert_eq!(p, set.manifest.params, "{}", info.name);
            let no = set.manifest.expect.fields.len();
            let ni = set.manifest.stim.fields.len();
            let mut flat_in = Vec::new();
            for (x, y) in set.stim.iter().zip(&set.expect) {
                let mut out = vec![0u64; no];
                assert_eq!(
                    c3_unit_eval(u, x.as_ptr(), x.len(), out.as_mut_ptr(), no),
                    C3Status::C3_OK
                );
                assert_eq!(&out, y, "{}", info.name);
                let w = set.manifest.stim.pack(x).unwrap();
                let mut chunks = vec![0u32; set.manifest.stim.word_bits.div_ceil(32) as usize];
                for f in &set.manifest.stim.fields {
                    set_bits32(&mut chunks, f.lsb, f.width, w.get(f.lsb, f.width));
                }
                let mut o = vec![0u32; set.manifest.expect.word_bits.div_ceil(32) as usize];
                assert_eq!(c3_dpi_eval(u, chunks.as_ptr(), o.as_mut_ptr()), 0);
                assert_eq!(c3_dpi_valid(u, chunks.as_ptr()), 1);
                let e = set.manifest.expect.pack(y).unwrap();
                for f in &set.manifest.expect.fields {
                    assert_eq!(get_bits32(&o, f.lsb, f.width), e.get(f.lsb, f.width));
                }
                flat_in.extend_from_slice(x);
            }
            let n = set.stim.len();
            let mut flat_out = vec![0u64; n * no];
            assert_eq!(
                c3_unit_eval_many(u, n, flat_in.as_ptr(), ni, flat_out.as_mut_ptr(), no),
                C3Status::C3_OK
            );
            assert_eq!(flat_out, set.expect.concat());
            // The constrained-random generator yields legal stimuli.
            let mut x = vec![0u64; ni];
            for seed in 0..20 {
                assert_eq!(c3_unit_random(u, seed, x.as_mut_ptr(), ni), C3Status::C3_OK);
                let mut out = vec![0u64; no];
                assert_eq!(
                    c3_unit_eval(u, x.as_ptr(), ni, out.as_mut_ptr(), no),
                    C3Status::C3_OK,
                    "{}: {}",
                    info.name,
                    last()
                );
            }
            c3_unit_free(u);
        }
    }
}

#[test]
fn errors_are_codes_with_messages() {
    assert_eq!(new("nope", "").unwrap_err().0, C3Status::C3_BAD_UNIT);
    assert!(last().contains("trilin"), "{}", last());
    let (s, m) = new("trilin", "{\"voxel_bits\": 0}").unwrap_err();
    assert_eq!(s, C3Status::C3_BAD_UNIT);
    assert!(m.contains("voxel_bits"), "{m}");
    let (s, m) = new("trilin", "{\"voxel_bits\": 40}").unwrap_err();
    assert_eq!(s, C3Status::C3_BAD_UNIT);
    assert!(m.contains("voxel_bits"), "{m}");
    assert_eq!(new("trilin", "[1,").unwrap_err().0, C3Status::C3_BAD_UNIT);
    // SAFETY: null pointers are the point of the test; they are refused.
    unsafe {
        assert_eq!(
            c3_unit_new(std::ptr::null(), std::ptr::null(), std::ptr::null_mut()),
            C3Status::C3_BAD_ARGUMENT
        );
        let mut out = std::ptr::null_mut();
        assert_eq!(
            c3_unit_new(std::ptr::null(), std::ptr::null(), &mut out),
            C3Status::C3_BAD_ARGUMENT
        );
        assert!(out.is_null());
        assert_eq!(
            c3_unit_eval(
                std::ptr::null(),
                std::ptr::null(),
                0,
                std::ptr::null_mut(),
                0
            ),
            C3Status::C3_BAD_ARGUMENT
        );
        assert_eq!(
            c3_dpi_eval(std::ptr::null(), std::ptr::null(), std::ptr::null_mut()),
            1
        );
        assert!(c3_dpi_new(std::ptr::null(), std::ptr::null()).is_null());
        c3_unit_free(std::ptr::null_mut());
    }
    let u = new("trilin", "").unwrap();
    // SAFETY: `u` is live; buffers are sized as passed.
    unsafe {
        let ni = c3_unit_num_inputs(u) as usize;
        let mut x = vec![0u64; ni];
        x[0] = u64::MAX;
        let mut out = [0u64; 8];
        assert_eq!(
            c3_unit_eval(u, x.as_ptr(), ni, out.as_mut_ptr(), 8),
            C3Status::C3_BAD_INPUT
        );
        assert!(last().contains("does not fit"), "{}", last());
        x[0] = 0;
        assert_eq!(
            c3_unit_eval(u, x.as_ptr(), ni, out.as_mut_ptr(), 0),
            C3Status::C3_BAD_ARGUMENT
        );
        let w = [0u32; 1];
        let mut o = [0u32; 1];
        assert_eq!(
            c3_unit_eval_packed(u, w.as_ptr(), 1, o.as_mut_ptr(), 1),
            C3Status::C3_BAD_ARGUMENT
        );
        c3_unit_free(u);
    }
}
