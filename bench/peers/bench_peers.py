"""cube3 against VolPack and VTK, side by side in one run (`make bench-peers`).

    python bench_peers.py --cube3 BIN --volpack BIN --out DIR [--rounds R] [--frames F] [--quick]

Volumes (256^3, 8-bit, written once into DIR as raw bytes, x fastest):
  marschner-lobb  cube3's built-in Marschner-Lobb signal (fM = 6, alpha = 0.25)
  phantom         cube3's built-in CT-like phantom
  sphere-noise    a solid sphere (radius 110) of uniform noise in 120..200,
                  in uniform noise 0..70 (transparent under the ramp), seed 1
  mri             nibabel's example4d.nii.gz, step 0 (a real EPI brain scan,
                  128 x 96 x 24 at 2 x 2 x 2.2 mm): resampled linearly to 1 mm
                  voxels of the 2 mm grid doubled (256 x 192 x 53), intensities
                  scaled to 0..255 at the 99.5th percentile, centred in 256^3
Scene: the paper's opacity ramp (0 below 80, 0.75 from 100), white,
Phong-lit (ambient 0.2, diffuse 0.7, specular 0.3, exponent 16), 256 x 256,
the view rotate = [70, 45, 0] (the paper's); MIP rows are unlit.

Renderers, each a separate process that loads the volume (excluded) and
renders F frames; the table's value is the median of every frame of every
round, the spread the range of the per-round medians. Rounds interleave
every renderer on every volume, so the machine's drift falls on all. A
second table pairs the ratios round by round (each round's median over
cube3's median in the same round) and gives their median and range: the
spread of a ratio, not of either side.
  cube3 rtl, 2 threads / 1 thread     `cube3 bench --models rtl --threads T`
  cube3 rtl MIP, 2 threads            `--models rtl-mip`
  cube3 rtl dynamic, 2 threads        `--dynamic` (built-in volumes only: a new
                                      volume every frame, its arrival excluded)
  VolPack raw + min-max octree        bench/peers/volpack_bench.c raw-octree (1 thread)
  VolPack preclassified               bench/peers/volpack_bench.c classified (1 thread)
  VTK fixed-point ray caster          bench/peers/vtk_bench.py, 2 threads, composite and MIP
  cube3 rtl / VTK in perspective      the lit scene with the eye 600 voxels from the
                                      centre (`eye_distance`; VTK `--eye 600`), 2 threads
Each renderer's per-volume preparation (VolPack's normals, octree or
classification, VTK's first-render encodings, cube3's transposed copy and
beam maxima: `prep_ms` of `cube3 bench`) is reported apart, as its own
column; cube3's dynamic frames make what they need every frame.

Writes DIR/peers.json (every frame of every run), DIR/peers.md (the
table), DIR/NAME-raw.toml, NAME-mip-raw.toml and NAME-persp-raw.toml
(each lit scene, its MIP and the lit scene in perspective with the eye 600
voxels from the centre, reading the raw file: for scripts/ab.py), and
prints the table.
"""
import argparse
import json
import pathlib
import statistics
import subprocess
import sys
import time

import numpy as np

N = 256
SIZE = 256
ROT = (70.0, 45.0, 0.0)
EYE = 600.0


def scene_text(raw: pathlib.Path | None, builtin: str | None, mip: bool,
               eye: float | None = None) -> str:
    if builtin:
        vol = f'[volume]\nsource = "{builtin}"\ndims = [{N}, {N}, {N}]\nbits = 8\n'
    else:
        vol = f'[volume]\nsource = "raw"\npath = "{raw}"\ndims = [{N}, {N}, {N}]\nvoxel_type = "u8"\n'
    body = f"""
[view]
rotate = [{ROT[0]}, {ROT[1]}, {ROT[2]}]
{f'eye_distance = {eye}' if eye else ''}

[image]
size = [{SIZE}, {SIZE}]

[render]
projection = "{'mip' if mip else 'composite'}"

[transfer]
opacity = [[0, 0], [80, 0], [100, 0.75], [255, 0.75]]
color = [[0, 1, 1, 1]]
"""
    if not mip:
        body += """
[lighting]
enabled = true
ambient = 0.2
diffuse = 0.7
specular = 0.3
shininess = 16
light = [0.4, 0.5, 1.0]

[gradient]
method = "10"
"""
    return vol + body


def make_volumes(out: pathlib.Path, cube3: str) -> dict:
    vols = {}
    for name, builtin in (("marschner-lobb", "marschner-lobb"), ("phantom", "phantom")):
        raw = out / f"{name}.raw"
        sc = out / f"{name}-export.toml"
        sc.write_text(scene_text(None, builtin, False))
        if not raw.exists():
            subprocess.run([cube3, "export-volume", "--scene", str(sc), "--out", str(raw)], check=True,
                           stdout=subprocess.DEVNULL)
        vols[name] = (raw, builtin)
    raw = out / "sphere-noise.raw"
    if not raw.exists():
        rng = np.random.default_rng(1)
        c = (N - 1) / 2.0
        z, y, x = np.meshgrid(*(np.arange(N) - c,) * 3, indexing="ij")
        inside = x * x + y * y + z * z <= 110.0 ** 2
        v = np.where(inside, rng.uniform(120, 200, (N,) * 3), rng.uniform(0, 70, (N,) * 3))
        v.astype(np.uint8).tofile(raw)
    vols["sphere-noise"] = (raw, None)
    raw = out / "mri.raw"
    if not raw.exists():
        import nibabel
        src = pathlib.Path(nibabel.__file__).parent / "tests" / "data" / "example4d.nii.gz"
        img = nibabel.load(str(src))
        a = np.asarray(img.dataobj)[..., 0].astype(np.float64)  # (x, y, z)
        zooms = [float(z) for z in img.header.get_zooms()[:3]]

        def resample(a, axis, step_in, step_out, n_out):
            xs = np.arange(a.shape[axis]) * step_in
            xo = np.arange(n_out) * step_out
            a = np.moveaxis(a, axis, -1)
            flat = a.reshape(-1, a.shape[-1])
            res = np.stack([np.interp(xo, xs, r) for r in flat])
            return np.moveaxis(res.reshape(a.shape[:-1] + (n_out,)), -1, axis)

        for axis in range(3):
            extent = (a.shape[axis] - 1) * zooms[axis]
            a = resample(a, axis, zooms[axis], 1.0, int(extent) + 1)
        hi = np.percentile(a, 99.5)
        a = np.clip(a / hi * 255.0, 0, 255)
        vol = np.zeros((N, N, N))
        sx, sy, sz = (min(N, s) for s in a.shape)
        ox, oy, oz = ((N - s) // 2 for s in (sx, sy, sz))
        vol[ox:ox + sx, oy:oy + sy, oz:oz + sz] = a[:sx, :sy, :sz]
        # x fastest: Fortran order of the (x, y, z) array.
        vol.astype(np.uint8).ravel(order="F").tofile(raw)
    vols["mri"] = (raw, None)
    return vols


def run_json(cmd: list) -> dict:
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit(f"bench_peers: {' '.join(cmd)} failed ({p.returncode}): {p.stderr.strip()[-800:]}")
    line = [ln for ln in p.stdout.splitlines() if ln.startswith("{")][-1]
    return json.loads(line)


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cube3", required=True)
    ap.add_argument("--volpack", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--frames", type=int, default=5)
    ap.add_argument("--quick", action="store_true", help="one round of 2 frames (a smoke test)")
    a = ap.parse_args()
    if a.quick:
        a.rounds, a.frames = 1, 2
    out = pathlib.Path(a.out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    vols = make_volumes(out, a.cube3)
    here = pathlib.Path(__file__).parent
    F = str(a.frames)
    rx, ry, rz = (str(r) for r in ROT)

    def cube3(scene, models, threads, dynamic=False):
        cmd = [a.cube3, "bench", "--scene", str(scene), "--models", models, "--frames", F,
               "--threads", str(threads), "--json"]
        if dynamic:
            cmd.append("--dynamic")
        j = run_json(cmd)
        m = j["models"][0]
        return {"prep_ms": m.get("prep_ms", 0.0), "frame_ms": m["frames_ms"]}

    renderers = []
    for name, (raw, builtin) in vols.items():
        lit = out / f"{name}.toml"
        lit.write_text(scene_text(raw, builtin, False))
        mip = out / f"{name}-mip.toml"
        mip.write_text(scene_text(raw, builtin, True))
        # The same scene reading the raw file (for build-against-build runs
        # with scripts/ab.py: no generation between frames).
        (out / f"{name}-raw.toml").write_text(scene_text(raw, None, False))
        (out / f"{name}-mip-raw.toml").write_text(scene_text(raw, None, True))
        (out / f"{name}-persp-raw.toml").write_text(scene_text(raw, None, False, EYE))
        dims = [str(N)] * 3
        renderers += [
            (name, "cube3 rtl 2T", lambda s=lit: cube3(s, "rtl", 2)),
            (name, "cube3 rtl 1T", lambda s=lit: cube3(s, "rtl", 1)),
            (name, "cube3 MIP 2T", lambda s=mip: cube3(s, "rtl", 2)),
            (name, "VolPack octree 1T", lambda r=raw: run_json(
                [a.volpack, "raw-octree", str(r), *dims, str(SIZE), rx, ry, rz, F])),
            (name, "VolPack preclassified 1T", lambda r=raw: run_json(
                [a.volpack, "classified", str(r), *dims, str(SIZE), rx, ry, rz, F])),
            (name, "VTK 2T", lambda r=raw: run_json(
                [sys.executable, str(here / "vtk_bench.py"), str(r), *dims, str(SIZE), rx, ry, rz, F, "2",
                 "composite"])),
            (name, "VTK MIP 2T", lambda r=raw: run_json(
                [sys.executable, str(here / "vtk_bench.py"), str(r), *dims, str(SIZE), rx, ry, rz, F, "2",
                 "mip"])),
            (name, "cube3 persp 2T", lambda s=out / f"{name}-persp-raw.toml": cube3(s, "rtl", 2)),
            (name, "VTK persp 2T", lambda r=raw: run_json(
                [sys.executable, str(here / "vtk_bench.py"), "--eye", str(EYE), str(r), *dims, str(SIZE),
                 rx, ry, rz, F, "2", "composite"])),
        ]
        if builtin:
            renderers.append((name, "cube3 rtl dynamic 2T", lambda s=lit: cube3(s, "rtl", 2, True)))
    results = {}
    t0 = time.time()
    total = a.rounds * len(renderers)
    done = 0
    for r in range(a.rounds):
        for vol, who, fn in renderers:
            res = fn()
            results.setdefault((vol, who), []).append(res)
            done += 1
            print(f"\r[{done}/{total}] round {r + 1}: {vol} {who}{' ' * 20}", end="", file=sys.stderr, flush=True)
    print(f"\rbench-peers: {total} runs in {time.time() - t0:.0f} s{' ' * 40}", file=sys.stderr)

    def med(vol, who):
        runs = results.get((vol, who))
        if not runs:
            return None
        allf = [f for x in runs for f in x["frame_ms"]]
        per = [statistics.median(x["frame_ms"]) for x in runs]
        prep = statistics.median(x["prep_ms"] for x in runs)
        return statistics.median(allf), min(per), max(per), prep

    def paired(vol, who, ref):
        # Per-round ratios of round medians: who's over ref's.
        a, b = results.get((vol, who)), results.get((vol, ref))
        if not a or not b:
            return []
        return [statistics.median(x["frame_ms"]) / statistics.median(y["frame_ms"]) for x, y in zip(a, b)]

    cols = ["cube3 rtl 2T", "cube3 rtl 1T", "VolPack octree 1T", "VolPack preclassified 1T", "VTK 2T",
            "cube3 MIP 2T", "VTK MIP 2T", "cube3 rtl dynamic 2T", "cube3 persp 2T", "VTK persp 2T"]
    bases = ("cube3 rtl 2T", "cube3 MIP 2T", "cube3 persp 2T")

    def ref_of(c):
        return "cube3 MIP 2T" if "MIP" in c else "cube3 persp 2T" if "persp" in c else "cube3 rtl 2T"

    lines = []
    lines.append(f"rounds {a.rounds} x frames {a.frames}; ms per frame: median (range of round medians); "
                 "x = the peer's time over cube3 rtl 2T (MIP: over cube3 MIP 2T; perspective: over "
                 "cube3 persp 2T); > 1 means cube3 is faster")
    lines.append("")
    lines.append("| volume | " + " | ".join(cols) + " |")
    lines.append("|---" * (len(cols) + 1) + "|")
    for vol in vols:
        cells = []
        for c in cols:
            m = med(vol, c)
            if m is None:
                cells.append("—")
                continue
            s = f"{m[0]:.1f} ({m[1]:.1f}–{m[2]:.1f})"
            ref = med(vol, ref_of(c))
            if c not in bases:
                s += f" {m[0] / ref[0]:.2f}x" if "cube3" not in c else f" {m[0] / ref[0]:.2f} of 2T"
            cells.append(s)
        lines.append(f"| {vol} | " + " | ".join(cells) + " |")
    lines.append("")
    lines.append("The same ratios paired round by round (each round's median over cube3's in the same round, "
                 "seconds apart): median (range) over the rounds; the machine's drift from minute to minute "
                 "falls on both sides of each ratio")
    lines.append("")
    rcols = [c for c in cols if c not in bases]
    lines.append("| volume | " + " | ".join(rcols) + " |")
    lines.append("|---" * (len(rcols) + 1) + "|")
    for vol in vols:
        cells = []
        for c in rcols:
            ratios = paired(vol, c, ref_of(c))
            if not ratios:
                cells.append("—")
                continue
            unit = " of 2T" if "cube3" in c else "x"
            cells.append(f"{statistics.median(ratios):.2f}{unit} ({min(ratios):.2f}–{max(ratios):.2f})")
        lines.append(f"| {vol} | " + " | ".join(cells) + " |")
    lines.append("")
    lines.append("Per-volume preparation, ms (median): its own column, paid once per static volume and every "
                 "frame of a dynamic one")
    lines.append("")
    lines.append("| volume | VolPack octree (normals + octree) | VolPack preclassified (normals + classification) "
                 "| VTK (first render over a frame) | VTK MIP | cube3 (transposed copy + beam maxima, 2T) |")
    lines.append("|---|---|---|---|---|---|")
    for vol in vols:
        p = [med(vol, c)[3] for c in ("VolPack octree 1T", "VolPack preclassified 1T", "VTK 2T", "VTK MIP 2T",
                                      "cube3 rtl 2T")]
        lines.append(f"| {vol} | " + " | ".join(f"{x:.0f}" for x in p) + " |")
    lines.append("")
    lines.append("What cube3 rtl does per frame (`cube3 render --report`, composite lit): samples on the "
                 "rays, those TRILIN interpolated, those ABC + SHADE shaded, compositing nodes")
    lines.append("")
    lines.append("| volume | ray samples | interpolated | shaded | RPC nodes | shaded / ray samples "
                 "| interpolated / shaded |")
    lines.append("|---|---|---|---|---|---|---|")
    for vol in vols:
        rep = out / f"{vol}-report.json"
        subprocess.run([a.cube3, "render", "--scene", str(out / f"{vol}.toml"), "--model", "rtl", "--out",
                        str(out / f"{vol}-cube3.png"), "--report", str(rep)], check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        r = json.loads(rep.read_text())
        u = {k: v["ops"] for k, v in r["units"].items()}
        lines.append(f"| {vol} | {r['samples'] / 1e6:.1f} M | {u.get('trilin', 0) / 1e6:.2f} M | "
                     f"{u.get('shade', 0) / 1e6:.2f} M | {u.get('rpc', 0) / 1e6:.2f} M | "
                     f"{100 * u.get('shade', 0) / max(1, r['samples']):.1f} % | "
                     f"{u.get('trilin', 0) / max(1, u.get('shade', 0)):.1f} |")
    text = "\n".join(lines)
    print(text)
    (out / "peers.md").write_text(text + "\n")
    (out / "peers.json").write_text(json.dumps(
        {f"{v} | {w}": runs for (v, w), runs in results.items()}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
