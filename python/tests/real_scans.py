"""Real scans for the tests (issue 17, 18): the MRI volume nibabel ships as
test data (anatomical.nii: 33 x 41 x 25, big-endian int16 with negative
voxels, 2 mm isotropic), copied into OUT with nibabel's own decoding of it
(OUT/anatomical.i16: little-endian int16, x fastest) so the Rust test can
check cube3's reader against nibabel's, voxel for voxel; and nibabel's
two-slice MR DICOM series (OUT/dicom-mr).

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
    # A two-slice Siemens MR series (1.797 mm pixels, slices 3 mm apart).
    dcm = out / "dicom-mr"
    dcm.mkdir()
    for f in ("0.dcm", "1.dcm"):
        shutil.copyfile(data / f, dcm / f)
    print(f"real scans: {src} {a.shape} int16 {a.min()}..{a.max()} -> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
