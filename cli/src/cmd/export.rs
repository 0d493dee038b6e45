//! `cube3 export-volume`: a scene's volume as a file other tools read.

use crate::{load_scene, Fail};
use std::path::{Path, PathBuf};

pub(crate) fn cmd_export_volume(scene: &Option<PathBuf>, out: &Path) -> Result<(), Fail> {
    let s = load_scene(scene)?;
    let v = s.volume_at(0)?;
    let name = out.to_string_lossy().to_string();
    let ext = |e: &str| name.ends_with(e);
    if ext(".nii") {
        cube3_core::volume::write_nifti(out, &v)?;
    } else if ext(".nrrd") || ext(".nhdr") {
        cube3_core::formats::write_nrrd(out, &v, false, ext(".nhdr"))?;
    } else if ext(".mha") || ext(".mhd") {
        cube3_core::formats::write_metaimage(out, &v, false, ext(".mhd"))?;
    } else if ext(".raw") {
        let bytes: Vec<u8> = if v.bits == 8 {
            v.data.iter().map(|x| x as u8).collect()
        } else {
            v.data.iter().flat_map(|x| x.to_le_bytes()).collect()
        };
        cube3_core::write_atomic(out, &bytes)?;
    } else {
        return Err(Fail(
            2,
            format!(
                "{name}: the extension picks the format: .nii, .nrrd, .nhdr, .mha, .mhd or .raw"
            ),
        ));
    }
    let [x, y, z] = v.dims;
    println!(
        "{name}: {x} x {y} x {z} voxels, {}, spacing {:?}",
        if v.bits == 8 { "u8" } else { "u16le" },
        v.spacing
    );
    Ok(())
}
