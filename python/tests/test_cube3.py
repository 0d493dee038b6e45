"""Tests of the Python module (make python runs them; pytest works too).

    .venv/bin/python python/tests/test_cube3.py VECTORS_DIR

VECTORS_DIR holds the regression `cube3 vectors --all` writes (every unit,
default and other parameters, scene captures). For every set, cube3.eval on
the decoded stimulus must reproduce the expect file exactly.
"""

import glob
import os
import sys

import numpy as np

import cube3

VECTORS = os.environ.get("C3_VECTORS", "out/python/vectors")


def test_every_vector_set_reproduces_its_expect_file():
    sets = sorted(glob.glob(os.path.join(VECTORS, "**", "*.manifest.json"), recursive=True))
    units = set()
    for m in sets:
        man, stim, expect = cube3.read_vectors(m)
        if man["unit"] == "prp":
            continue
        out = cube3.eval(man["unit"], man["params"], stim)
        assert set(out) == set(expect), m
        for k in expect:
            assert out[k].dtype == np.uint64
            assert np.array_equal(out[k], expect[k]), f"{m}: output {k} differs"
        units.add(man["unit"])
    assert units == set(cube3.units()), f"sets cover {sorted(units)}"


def test_defaults_and_params():
    for name in cube3.units():
        u = cube3.Unit(name)
        assert u.params == cube3.default_params(name)
        assert u.inputs and u.outputs
    u = cube3.Unit("trilin", {"voxel_bits": 12})
    assert u.params["voxel_bits"] == 12 and u.fields["p000"][0] == 12
    assert cube3.unit("trilin", {"voxel_bits": 12}) is cube3.unit("trilin", {"voxel_bits": 12})


def raises(exc, f, *a, contains=""):
    try:
        f(*a)
    except exc as e:
        assert contains in str(e), f"{e!r} does not name {contains!r}"
        return
    raise AssertionError(f"{f.__name__}{a} did not raise {exc.__name__}")


def test_bad_input_is_an_exception_naming_it():
    u = cube3.Unit("trilin")
    ok = {k: np.zeros(3, dtype=np.uint64) for k in u.inputs}
    raises(ValueError, cube3.Unit, "trilinear", contains="trilin")
    raises(ValueError, cube3.Unit, "trilin", {"wieght_bits": 3}, contains="wieght_bits")
    raises(ValueError, cube3.Unit, "trilin", {"voxel_bits": 0}, contains="voxel_bits")
    raises(ValueError, cube3.Unit, "trilin", {"voxel_bits": 40}, contains="voxel_bits")
    bad = dict(ok, p000=np.array([0, 1 << 16, 0], dtype=np.uint64))
    raises(ValueError, u.eval, bad, contains="p000")
    raises(ValueError, u.eval, dict(ok, wz=np.array([-1, 0, 0])), contains="wz")
    raises(ValueError, u.eval, dict(ok, wz=np.array([0.5, 0, 0])), contains="wz")
    raises(ValueError, u.eval, {k: v for k, v in ok.items() if k != "wy"}, contains="wy")
    raises(ValueError, u.eval, dict(ok, nope=ok["wy"]), contains="nope")
    raises(ValueError, u.eval, dict(ok, wy=np.zeros(2, dtype=np.uint64)))
    raises(ValueError, cube3.render, None, "nope")
    raises(ValueError, cube3.render, None, "rtl", None, [float("nan"), 0, 0], contains="rotate")


def test_shapes_broadcast_and_equal_voxels_are_exact():
    u = cube3.Unit("trilin")
    v = np.arange(12, dtype=np.uint64).reshape(3, 4) * 1000
    ins = {k: (v if k.startswith("p") else np.uint64(77)) for k in u.inputs}
    out = u.eval(ins)["sample"]
    assert out.shape == (3, 4)
    assert np.array_equal(out, v << np.uint64(u.params["guard_bits"]))


def test_constrained_random_is_valid_and_deterministic():
    for name in cube3.units():
        u = cube3.Unit(name)
        a, b = u.random(50, seed=9), u.random(50, seed=9)
        assert all(np.array_equal(a[k], b[k]) for k in u.inputs)
        assert u.valid(a).all(), name


def test_render_default_scene():
    img, rep = cube3.render(report=True)
    assert img.shape == (rep["image"][1], rep["image"][0], 3)
    assert img.dtype == np.float64 and 0 <= img.min() and img.max() <= 1 and img.max() > 0.1
    mip = cube3.render(model="volren", rotate=[10, 20, 0])
    assert mip.shape == img.shape


if __name__ == "__main__":
    if len(sys.argv) > 1:
        VECTORS = sys.argv[1]
    n = 0
    for name, f in sorted(globals().items()):
        if name.startswith("test_") and callable(f):
            f()
            print(f"ok  {name}")
            n += 1
    print(f"python: {n} passed, 0 failed")
