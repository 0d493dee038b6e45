"""Real scans for the tests (issue 17, 18): the MRI volume nibabel ships as
test data (anatomical.nii: 33 x 41 x 25, big-endian int16 with negative
voxels, 2 mm isotropic), copied into OUT with nibabel's own decoding of it
(OUT/anatomical.i16: little-endian int16, x fastest) so the Rust test can
check cube3's reader against nibabel's, voxel for voxel; and nibabel's
two-slice MR DICOM series (OUT/dicom-mr); and its two anisotropic 4D
files (NIfTI-1 and NIfTI-2) with nibabel's voxels and zooms.

    python real_scans.py OUT
"""
import json
import pathlib
import shutil
import sys

import nibabel
import numpy as np


def main() -> int:
    out = pathlib.Path(sys.argv[1])
    out.mkdir(parents=True, exist_ok=True)
    data = pathlib.Path(nibabel.__file__).parent / "tests" / "data"
    src = data / "anatomical.nii"
    shutil.copyfile(src, out / "anatomical.nii")
    img = nibabel.load(str(src))
    a = np.asarray(img.dataobj)
    # x fastest: Fortran order of the (x, y, z) array.
    a.astype("<i2").ravel(order="F").tofile(out / "anatomical.i16")
    meta = {
        "file": "anatomical.nii",
        "shape": list(a.shape),
        "zooms": [float(z) for z in img.header.get_zooms()],
        "min": int(a.min()),
        "max": int(a.max()),
        "nibabel": nibabel.__version__,
        "axcodes": "".join(nibabel.aff2axcodes(img.affine)),
        "sform_code": int(img.header["sform_code"]),
        "qform_code": int(img.header["qform_code"]),
    }
    (out / "anatomical.json").write_text(json.dumps(meta, indent=1))
    # A float32 volume (21 x 26 x 22, 4 mm), and nibabel's values of it.
    f = "reoriented_anat_moved.nii"
    shutil.copyfile(data / f, out / f)
    np.asarray(nibabel.load(str(data / f)).dataobj, dtype="<f4").ravel(order="F").tofile(out / "reoriented.f32")
    # Anisotropic 4D files: example4d.nii.gz (NIfTI-1, 128 x 96 x 24 x 2,
    # int16, 2 x 2 x 2.2 mm) and example_nifti2.nii.gz (NIfTI-2, 32 x 20 x
    # 12 x 2), with nibabel's voxels (<i2, x fastest, frame after frame) and
    # zooms.
    for f, stem in (("example4d.nii.gz", "example4d"), ("example_nifti2.nii.gz", "example_nifti2")):
        shutil.copyfile(data / f, out / f)
        im = nibabel.load(str(data / f))
        np.asarray(im.dataobj).astype("<i2").ravel(order="F").tofile(out / f"{stem}.i16")
        (out / f"{stem}.json").write_text(json.dumps({
            "shape": list(im.shape),
            "zooms": [float(z) for z in im.header.get_zooms()[:3]],
        }))
    # A two-slice Siemens MR series (1.797 mm pixels, slices 3 mm apart).
    dcm = out / "dicom-mr"
    dcm.mkdir()
    for f in ("0.dcm", "1.dcm"):
        shutil.copyfile(data / f, dcm / f)
    print(f"real scans: {src} {a.shape} int16 {a.min()}..{a.max()} -> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
