"""cube3: the bit-exact Cube-3 unit models as a live reference model.

    import cube3, numpy as np
    out = cube3.eval("trilin", {"weight_bits": 8}, {"p000": a, ..., "wy": w})
    out["sample"]                       # numpy uint64, one per stimulus

Port names and parameter keys are the vector manifests' (``cube3 vectors
--list``, docs/vectors.md); missing parameters take the defaults of
``cube3 vectors --unit U``. Values are raw port bit patterns (two's
complement in the port width for signed ports). Evaluation runs in Rust
with the GIL released, on all cores. See docs/testbench.md.
"""

import json as _json

import numpy as _np

from . import _cube3

__all__ = [
    "Unit",
    "eval",
    "unit",
    "units",
    "default_params",
    "read_manifest",
    "read_vectors",
    "render",
    "version",
]

_cache = {}


def _params_json(params):
    if params is None:
        return ""
    if isinstance(params, str):
        return params
    if not isinstance(params, dict):
        raise TypeError(f"params must be a dict of manifest params keys, not {type(params).__name__}")
    return _json.dumps(params, sort_keys=True)


class Unit:
    """One unit at one parameter set (reuse it to skip re-parsing params)."""

    def __init__(self, name, params=None):
        self._u = _cube3.Unit(name, _params_json(params))
        self.name = self._u.name
        self.params = _json.loads(self._u.params_json)
        self.inputs = [f[0] for f in self._u.inputs]
        self.outputs = [f[0] for f in self._u.outputs]
        #: name -> (width, signed, frac_bits, lsb) for every input and output field
        self.fields = {f[0]: tuple(f[1:]) for f in self._u.inputs + self._u.outputs}

    def _columns(self, inputs):
        if not isinstance(inputs, dict):
            raise TypeError("inputs must be a dict of input port name -> array")
        unknown = sorted(set(inputs) - set(self.inputs))
        if unknown:
            raise ValueError(f"{self.name}: unknown input(s) {', '.join(unknown)}; its inputs are {', '.join(self.inputs)}")
        missing = [k for k in self.inputs if k not in inputs]
        if missing:
            raise ValueError(f"{self.name}: missing input(s) {', '.join(missing)}")
        arrays = [_np.asarray(inputs[k]) for k in self.inputs]
        shape = _np.broadcast_shapes(*[a.shape for a in arrays])
        cols = []
        for k, a in zip(self.inputs, arrays):
            if a.dtype.kind == "b" or a.dtype.kind not in "iu":
                raise ValueError(f"{self.name}: input {k} must be integers, not {a.dtype}")
            if a.dtype.kind == "i" and a.size and a.min() < 0:
                raise ValueError(f"{self.name}: input {k} has negative values; pass raw bit patterns (two's complement in the port width)")
            cols.append(_np.ascontiguousarray(_np.broadcast_to(a, shape), dtype=_np.uint64).ravel())
        return cols, shape

    def eval(self, inputs):
        """Outputs (dict of uint64 arrays, the inputs' broadcast shape) of
        stimuli given as a dict of input port name -> integer array."""
        cols, shape = self._columns(inputs)
        outs = self._u.eval_columns(cols)
        return {k: o.reshape(shape) for k, o in zip(self.outputs, outs)}

    def valid(self, inputs):
        """Whether each stimulus is legal (in width and in the unit's domain)."""
        cols, shape = self._columns(inputs)
        return self._u.valid_columns(cols).reshape(shape)

    def random(self, n, seed=1):
        """n stimuli from the unit's constrained-random generator."""
        return dict(zip(self.inputs, self._u.random(int(n), int(seed))))

    def pack(self, values, which="outputs"):
        """Pack per-field arrays into words laid out as the vector files
        (Python ints, MSB-first fields; any width)."""
        names = self.outputs if which == "outputs" else self.inputs
        cols = [_np.asarray(values[k], dtype=_np.uint64).ravel() for k in names]
        n = len(cols[0]) if cols else 0
        words = [0] * n
        for k, c in zip(names, cols):
            lsb = self.fields[k][3]
            for i in range(n):
                words[i] |= int(c[i]) << lsb
        return words

    def unpack(self, words, which="inputs"):
        """Split words (Python ints) into per-field uint64 arrays."""
        names = self.inputs if which == "inputs" else self.outputs
        out = {}
        for k in names:
            w, _, _, lsb = self.fields[k]
            m = (1 << w) - 1
            out[k] = _np.array([(int(x) >> lsb) & m for x in words], dtype=_np.uint64)
        return out

    def __repr__(self):
        return f"cube3.Unit({self.name!r}, {self.params!r})"


def unit(name, params=None):
    """A cached Unit (same name and params: same object)."""
    key = (name, _params_json(params))
    u = _cache.get(key)
    if u is None:
        u = _cache[key] = Unit(name, params)
    return u


def eval(unit_name, params, inputs):
    """cube3.eval(unit, params, inputs) -> dict of output arrays.

    unit: a registry name ("trilin", "shade", ...); params: dict of the
    manifest's params keys (None or missing keys: the defaults); inputs:
    dict of input port name -> integer array (broadcast together)."""
    return unit(unit_name, params).eval(inputs)


def units():
    """The registry's unit names."""
    return list(_cube3.units())


def default_params(name):
    """A unit's default parameters (the manifest params of cube3 vectors --unit)."""
    return _json.loads(_cube3.default_params_json(name))


def read_manifest(path):
    """A vector set's manifest as a dict (validated)."""
    return _json.loads(_cube3.read_vectors(str(path))[0])


def read_vectors(path):
    """(manifest, stim, expect): the manifest dict and dicts of field name ->
    uint64 array decoded from the set's hex files."""
    m, s, e = _cube3.read_vectors(str(path))
    m = _json.loads(m)
    stim = {f["name"]: c for f, c in zip(m["stim"]["fields"], s)}
    expect = {f["name"]: c for f, c in zip(m["expect"]["fields"], e)}
    return m, stim, expect


def render(scene=None, model="rtl", volume=None, rotate=None, eye_distance=None, skip=True, report=False):
    """Render a scene (TOML path; None: the built-in scene) with a model
    ("rtl", "volren", ... as cube3 render --model): an (H, W, 3) float64
    array in [0, 1]; with report=True, (image, report dict)."""
    img, rep = _cube3.render(
        None if scene is None else str(scene),
        model,
        None if volume is None else str(volume),
        None if rotate is None else [float(x) for x in rotate],
        None if eye_distance is None else float(eye_distance),
        bool(skip),
    )
    return (img, _json.loads(rep)) if report else img


def version():
    """The library's version."""
    return _cube3.version()
