//! `cube3` — the command line: parses, calls the crates, prints.

use clap::{Args, Parser, Subcommand};
use cube3_core::scene::{Scene, VolumeSource};
use cube3_rtl::fx::Quant;
use cube3_rtl::trilin::{self, Params, Trilin};
use cube3_sim::FrameOptions;
use cube3_sim::Model;
use cube3_sim::RenderOptions;
use cube3_vectors::bounds::{self, trilin_search_cost};
use cube3_vectors::hdlsim::{self, Sim};
use cube3_vectors::manifest::Manifest;
use cube3_vectors::VectorError;
use indicatif::{ProgressBar, ProgressStyle};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Units this build knows, with a one-line description.
const UNITS: &[(&str, &str)] = &[
    (
        "trilin",
        "sheared tri-linear interpolation (paper §3, Fig. 4)",
    ),
    ("abc6", "ABC gradient, 6-neighbourhood (§4)"),
    ("abc26", "ABC gradient, 26-neighbourhood (§4, Eq. 4)"),
    ("abc10", "ABC gradient, 10-neighbourhood (§4, Fig. 10)"),
    (
        "shade",
        "Phong shading from the ABC gradient, rsqrt-LUT normalization (§4)",
    ),
    ("classify", "opacity and colour LUT by density"),
    ("rpc_node", "one RPC compositing node (Eq. 1)"),
    (
        "rpc_op",
        "one RPC node of MIP / MinIP / x-ray / first opaque",
    ),
    ("rpc_tree", "an RPC compositing tree of n leaves"),
    ("template", "one step of the discrete-ray template (DDA)"),
    (
        "cfb_addr",
        "skewed CFB memory: module and address of a voxel",
    ),
];

#[derive(Parser)]
#[command(
    name = "cube3",
    version,
    about = "Bit-exact model of the Cube-3 volume rendering units, golden models and test vectors"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Export test vectors for a unit, list units, or check an RTL response file.
    Vectors(VectorsArgs),
    /// Print a unit's error bound and, where the input space allows, the exhaustive worst case.
    Bounds(BoundsArgs),
    /// Run every vector set in a directory through the reference Verilog (Icarus, Verilator).
    HdlSim(HdlSimArgs),
    /// Render a scene with one model to a PNG (and a JSON report).
    Render(RenderArgs),
    /// The paper's error measure between two images, and a difference image.
    Diff(DiffArgs),
    /// Milliseconds per frame and samples per second of each model.
    Bench(BenchArgs),
    /// Render the default scene with every model, write difference images, print errors and times.
    Demo(DemoArgs),
    /// The paper's section 6 experiments.
    #[command(subcommand)]
    Experiment(ExperimentCmd),
    /// What accuracy costs: rtl at every width / gradient combination and the golden models,
    /// error against time against area (CSV, Pareto plots).
    Sweep(SweepArgs),
    /// Modeled hardware time: cycles per frame for P pipelines at a clock, and how it scales with n.
    Hwtime {
        /// Scene (default: the built-in scene).
        #[arg(long)]
        scene: Option<PathBuf>,
        /// Parallel pipelines (Cube-3: one per beam voxel, n).
        #[arg(long, default_value_t = 512)]
        pipelines: usize,
        /// Pipeline and memory clock in MHz.
        #[arg(long, default_value_t = 8.0)]
        clock_mhz: f64,
        /// JSON instead of the table.
        #[arg(long)]
        json: bool,
    },
    /// Synthesize the reference Verilog with yosys at a few widths: cells and LUTs per unit.
    HdlArea {
        /// CSV output.
        #[arg(long, default_value = "out/area.csv")]
        out: PathBuf,
        /// Build directory.
        #[arg(long, default_value = "out/area-build")]
        work: PathBuf,
    },
}

#[derive(Subcommand)]
enum ExperimentCmd {
    /// Figures 12-13: Sheared3D (f64 and rtl) against VolRen and True3D, 0..90 degrees, shaded.
    Interpolation {
        /// Output directory (interpolation.csv, interpolation.png, the 45-degree images).
        #[arg(long)]
        out: PathBuf,
        /// Volume file (.nii / .nii.gz); default: the built-in CT-like phantom.
        #[arg(long)]
        volume: Option<PathBuf>,
        /// Extent of the built-in phantom.
        #[arg(long, value_delimiter = ',', default_value = "256,256,225")]
        dims: Vec<usize>,
        /// Image size (square).
        #[arg(long, default_value_t = 256)]
        size: usize,
        /// Angle step in degrees (0..=90).
        #[arg(long, default_value_t = 5.0)]
        step: f64,
    },
    /// Figures 14-15: 6/26/10-neighbourhood gradients against the analytic normal of a sphere.
    Gradients {
        /// Output directory (gradients.csv, gradients.png, gradients_maps.png).
        #[arg(long)]
        out: PathBuf,
        /// Extent of the cubic sphere volume.
        #[arg(long, default_value_t = 128)]
        size: usize,
    },
}

#[derive(Args)]
struct SweepArgs {
    /// Scene (default: the built-in scene).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Output directory (sweep.csv, pareto.png, area.png).
    #[arg(long)]
    out: PathBuf,
    /// TRILIN voxel bits (default: the volume's bits).
    #[arg(long, value_delimiter = ',')]
    voxel_bits: Option<Vec<u32>>,
    /// Weight bits.
    #[arg(long, value_delimiter = ',', default_value = "4,6,8,10")]
    weight_bits: Vec<u32>,
    /// TRILIN guard bits.
    #[arg(long, value_delimiter = ',', default_value = "0,2,4")]
    guard_bits: Vec<u32>,
    /// Gradient methods 6, 26, 10 (default: the scene's; only for scenes that read a gradient).
    #[arg(long, value_delimiter = ',')]
    gradient: Option<Vec<String>>,
    /// Golden models as rows of the same table.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "sheared-f64,true3d,volren"
    )]
    models: Vec<String>,
    /// Frames per configuration (median time).
    #[arg(long, default_value_t = 3)]
    frames: usize,
    /// Print the cheapest rtl configuration within this error against Sheared3D-f64 (%).
    #[arg(long)]
    target_error: Option<f64>,
    /// Do not synthesize (no yosys area columns).
    #[arg(long)]
    no_area: bool,
}

#[derive(Args)]
struct DemoArgs {
    /// Output directory.
    #[arg(long, default_value = "out/demo")]
    out: PathBuf,
    /// Scene (default: the built-in scene).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Skip the two experiments (render and compare the scene only).
    #[arg(long)]
    no_experiments: bool,
}

#[derive(Args)]
struct RenderArgs {
    /// Scene file (TOML); default: the built-in scene (phantom 256x256x225, 70/45 degrees).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Volume file overriding the scene's (.nii or .nii.gz).
    #[arg(long)]
    volume: Option<PathBuf>,
    /// Rotation X,Y,Z in degrees overriding the scene's.
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    rotate: Option<Vec<f64>>,
    /// Model: rtl, sheared-f64, true3d, volren.
    #[arg(long, default_value = "rtl")]
    model: String,
    /// Output PNG.
    #[arg(long)]
    out: PathBuf,
    /// JSON report: model, image, samples, seconds, units that ran.
    #[arg(long)]
    report: Option<PathBuf>,
    /// Turn exact skipping off (for checking that it changes nothing).
    #[arg(long)]
    no_skip: bool,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
}

#[derive(Args)]
struct DiffArgs {
    /// Image A (PNG).
    a: PathBuf,
    /// Image B, the reference (PNG).
    b: PathBuf,
    /// Grey-scale difference image (PNG), scaled so the largest difference is white.
    #[arg(long)]
    out: Option<PathBuf>,
}

#[derive(Args)]
struct BenchArgs {
    /// Scene (default: the built-in scene with a 256^3 phantom).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Frames per model (the median is reported).
    #[arg(long, default_value_t = 5)]
    frames: usize,
    /// Models, comma separated (`rtl-mip`: the rtl model on the scene as a MIP).
    #[arg(
        long,
        default_value = "rtl,rtl-mip,sheared-f64,true3d,volren",
        value_delimiter = ','
    )]
    models: Vec<String>,
    /// Every frame brings a new volume (a time series; the built-in scene's
    /// phantom moves): its arrival is timed apart and excluded.
    #[arg(long)]
    dynamic: bool,
    /// The performance table: the built-in scene at these cubic phantom
    /// extents, static and dynamic, for each of --thread-counts.
    #[arg(long, value_delimiter = ',')]
    sizes: Option<Vec<usize>>,
    /// Thread counts of the performance table.
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    thread_counts: Vec<usize>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Also show where the rtl frame's time goes, stage by stage (median
    /// milliseconds per frame; the row stages summed over worker threads).
    #[arg(long)]
    stages: bool,
}

/// TRILIN parameters (defaults: the documented ones of `cube3_rtl::trilin`).
#[derive(Args, Clone)]
struct TrilinArgs {
    /// Voxel bits V, 1..=32.
    #[arg(long, default_value_t = trilin::DEFAULT_VOXEL_BITS)]
    voxel_bits: u32,
    /// Weight bits W, 1..=24.
    #[arg(long, default_value_t = trilin::DEFAULT_WEIGHT_BITS)]
    weight_bits: u32,
    /// Guard fraction bits G, 0..=min(24, 32-V).
    #[arg(long, default_value_t = trilin::DEFAULT_GUARD_BITS)]
    guard_bits: u32,
    /// Rounding of every stage: trunc, toward-zero, half-up, half-even.
    #[arg(long, default_value = "half-up")]
    quant: String,
    /// Rounding of the Z-lerps (overrides --quant).
    #[arg(long)]
    z_quant: Option<String>,
    /// Rounding of the X-lerps (overrides --quant).
    #[arg(long)]
    x_quant: Option<String>,
    /// Rounding of the Y-lerp (overrides --quant).
    #[arg(long)]
    y_quant: Option<String>,
}

impl TrilinArgs {
    fn unit(&self) -> Result<Trilin, VectorError> {
        let all = Quant::parse("quant", &self.quant)?;
        let q = |name: &'static str, o: &Option<String>| {
            o.as_deref().map_or(Ok(all), |s| Quant::parse(name, s))
        };
        let p = Params {
            voxel_bits: self.voxel_bits,
            weight_bits: self.weight_bits,
            guard_bits: self.guard_bits,
            z_quant: q("z_quant", &self.z_quant)?,
            x_quant: q("x_quant", &self.x_quant)?,
            y_quant: q("y_quant", &self.y_quant)?,
        };
        Ok(Trilin::new(p)?)
    }
}

#[derive(Args)]
#[command(args_conflicts_with_subcommands = true)]
struct VectorsArgs {
    #[command(subcommand)]
    sub: Option<VectorsSub>,
    /// Unit to export.
    #[arg(long)]
    unit: Option<String>,
    /// Random vectors (ignored when the input space is small enough to be exhaustive).
    #[arg(long, default_value_t = 1000)]
    count: usize,
    /// Seed of the random class.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output directory.
    #[arg(long)]
    out: Option<PathBuf>,
    /// List the units, one a line, with their port widths at default params.
    #[arg(long)]
    list: bool,
    /// Record the stimulus the unit sees while rendering this scene (trilin;
    /// the unit's widths come from the scene).
    #[arg(long)]
    from_scene: Option<PathBuf>,
    /// trilin: add the internal stage outputs (z00 z10 z01 z11 x0 x1) as expect fields;
    /// rpc_tree: every internal node, level by level.
    #[arg(long)]
    internal: bool,
    #[command(flatten)]
    trilin: TrilinArgs,
    /// ABC units: sample width S (the TRILIN V + G).
    #[arg(long, default_value_t = 20)]
    sample_bits: u32,
    /// ABC units: sample fraction bits G.
    #[arg(long, default_value_t = 4)]
    sample_frac: u32,
    /// rpc_node, rpc_tree: fraction bits A of opacity and colour (1.0 = 2^A).
    #[arg(long, default_value_t = cube3_rtl::classify::DEFAULT_ALPHA_BITS)]
    alpha_bits: u32,
    /// classify: LUT index bits L.
    #[arg(long, default_value_t = cube3_rtl::classify::DEFAULT_LUT_BITS)]
    lut_bits: u32,
    /// rpc_tree: leaves (a power of two, 2..=32).
    #[arg(long, default_value_t = 8)]
    leaves: u32,
    /// template: shear fraction bits S.
    #[arg(long, default_value_t = cube3_rtl::template::DEFAULT_SHEAR_BITS)]
    shear_bits: u32,
    /// template: slice index bits N (slices 0..2^N).
    #[arg(long, default_value_t = 9)]
    slice_bits: u32,
    /// rpc_op: the operator (max, min, sum, first).
    #[arg(long, default_value = "max")]
    op: String,
    /// prp: the base-plane row (default: the row with the most visible pixels).
    #[arg(long)]
    row: Option<usize>,
    /// shade: the ABC neighbourhood whose differences it reads (6, 26, 10).
    #[arg(long, default_value = "10")]
    gradient: String,
    /// shade: specular exponent (1..=128).
    #[arg(long, default_value_t = 16)]
    shininess: u32,
    /// shade: rsqrt table index bits R.
    #[arg(long, default_value_t = cube3_rtl::shade::DEFAULT_RSQRT_BITS)]
    rsqrt_bits: u32,
    /// cfb_addr: volume extent n = number of memory modules (2..=4096).
    #[arg(long, default_value_t = 256)]
    modules: u32,
}

impl VectorsArgs {
    /// The generic unit model named `unit` with these arguments.
    fn unit_model(&self, unit: &str) -> Result<Box<dyn cube3_vectors::unit::UnitModel>, Fail> {
        let q = Quant::parse("quant", &self.trilin.quant).map_err(VectorError::from)?;
        Ok(match unit {
            "abc6" | "abc26" | "abc10" => {
                let n = unit[3..].parse().expect("known names");
                let p = cube3_rtl::abc::Params {
                    sample_bits: self.sample_bits,
                    sample_frac: self.sample_frac,
                    weight_bits: self.trilin.weight_bits,
                    quant: q,
                };
                Box::new(cube3_vectors::unit::AbcUnit::new(n, p).map_err(VectorError::from)?)
            }
            "rpc_node" => Box::new(
                cube3_vectors::unit::RpcNodeUnit::new(self.alpha_bits, q)
                    .map_err(VectorError::from)?,
            ),
            "rpc_tree" => Box::new(
                cube3_vectors::unit::RpcTreeUnit::new(self.alpha_bits, q, self.leaves)
                    .map_err(VectorError::from)?
                    .with_internal(self.internal),
            ),
            "rpc_op" => {
                let op = cube3_rtl::rpc::NodeOp::parse(&self.op).ok_or_else(|| {
                    Fail(
                        2,
                        format!("--op {:?}: allowed max, min, sum, first", self.op),
                    )
                })?;
                Box::new(
                    cube3_vectors::unit::RpcOpUnit::new(op, self.sample_bits)
                        .map_err(VectorError::from)?,
                )
            }
            "template" => {
                let p = cube3_rtl::template::Params {
                    shear_bits: self.shear_bits,
                    weight_bits: self.trilin.weight_bits,
                };
                let unit = cube3_rtl::template::TemplateUnit::new(p).map_err(VectorError::from)?;
                let slice_bits = cube3_vectors::unit::checked_slice_bits(self.slice_bits)
                    .map_err(VectorError::from)?;
                Box::new(cube3_vectors::unit::TemplateUnitModel { unit, slice_bits })
            }
            "shade" => {
                let n26 = match self.gradient.as_str() {
                    "6" | "10" => false,
                    "26" => true,
                    g => return Err(Fail(2, format!("--gradient {g:?}: allowed 6, 26, 10"))),
                };
                let in_bits = self.sample_bits + if n26 { 5 } else { 1 };
                let in_frac = self.sample_frac + if n26 { 2 } else { 0 };
                let mut p = cube3_rtl::shade::Params::new(in_bits, in_frac, self.alpha_bits);
                p.rsqrt_bits = self.rsqrt_bits;
                Box::new(
                    cube3_vectors::unit::ShadeUnit::new(p, self.shininess)
                        .map_err(VectorError::from)?,
                )
            }
            "classify" => {
                let p = cube3_rtl::classify::Params {
                    sample_bits: self.sample_bits,
                    sample_frac: self.sample_frac,
                    lut_bits: self.lut_bits,
                    alpha_bits: self.alpha_bits,
                };
                Box::new(cube3_vectors::unit::ClassifyUnit::new(p).map_err(VectorError::from)?)
            }
            "cfb_addr" => {
                let cfb = cube3_rtl::cfb::CfbAddr::new(cube3_rtl::cfb::Params { n: self.modules })
                    .map_err(VectorError::from)?;
                Box::new(cube3_vectors::unit::CfbUnit { cfb })
            }
            u => {
                return Err(Fail(
                    2,
                    format!("unknown unit {u:?}: known units are {}", known_units()),
                ))
            }
        })
    }
}

#[derive(Subcommand)]
enum VectorsSub {
    /// Compare an RTL/FPGA response file with a set's expected values.
    Check {
        /// The set's manifest.
        #[arg(long)]
        manifest: PathBuf,
        /// The response file ($writememh format, one word per vector).
        #[arg(long)]
        response: PathBuf,
        /// Mismatches to print in full.
        #[arg(long, default_value_t = 10)]
        max: usize,
    },
}

#[derive(Args)]
struct BoundsArgs {
    /// Unit.
    #[arg(long, default_value = "trilin")]
    unit: String,
    /// Print the table of a few width choices instead of one parameter set.
    #[arg(long)]
    table: bool,
    #[command(flatten)]
    trilin: TrilinArgs,
}

#[derive(Args)]
struct HdlSimArgs {
    /// Directory with `<unit>.manifest.json` sets, in it or in its immediate subdirectories.
    #[arg(long)]
    vectors: PathBuf,
    /// Simulators, comma separated: icarus, verilator.
    #[arg(long, default_value = "icarus,verilator", value_delimiter = ',')]
    sim: Vec<String>,
    /// Build directory (default: VECTORS/hdl-build).
    #[arg(long)]
    work: Option<PathBuf>,
    /// Dump waveforms to WORK/SIM_SET.vcd (SIM: iverilog or verilator, SET: the vector set).
    #[arg(long)]
    vcd: bool,
}

/// A command's failure: a message and the exit code (1: mismatches found,
/// 2: bad input or a tool that could not run).
struct Fail(u8, String);

impl From<cube3_sim::SimError> for Fail {
    fn from(e: cube3_sim::SimError) -> Self {
        Fail(2, e.to_string())
    }
}

impl From<cube3_core::CoreError> for Fail {
    fn from(e: cube3_core::CoreError) -> Self {
        Fail(2, e.to_string())
    }
}

impl From<VectorError> for Fail {
    fn from(e: VectorError) -> Self {
        Fail(2, e.to_string())
    }
}

fn main() -> ExitCode {
    // Like any Unix filter, end quietly when the reader of stdout goes away
    // (`cube3 … | head`) instead of panicking on a broken pipe.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE before any thread
    // starts; no handler is installed.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    // A frame allocates its large buffers anew (roots, base and view
    // images, a time series' volumes). By default glibc maps each block
    // over 128 KiB fresh from the kernel and unmaps it when freed, so every
    // frame faults all their pages in again (about 3 ms of a 256³ frame:
    // the `finish` stage of `cube3 bench --stages`). Serve them from the
    // heap and keep freed memory there instead.
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only changes allocator thresholds, before any thread
    // starts.
    unsafe {
        // 32 MiB: glibc's largest mmap threshold on 64-bit.
        libc::mallopt(libc::M_MMAP_THRESHOLD, 32 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, 256 << 20);
    }
    let cli = Cli::parse();
    // The instruction set is chosen once (`cube3_rtl::isa`); a CUBE3_ISA
    // this CPU cannot honour is an error here, not a silent fallback.
    if let Err(e) = cube3_rtl::isa::Isa::from_env() {
        eprintln!("cube3: error: {e}");
        return ExitCode::from(2);
    }
    let r = match cli.cmd {
        Cmd::Vectors(a) => cmd_vectors(a),
        Cmd::Bounds(a) => cmd_bounds(a),
        Cmd::HdlSim(a) => cmd_hdl_sim(a),
        Cmd::Render(a) => cmd_render(a),
        Cmd::Diff(a) => cmd_diff(a),
        Cmd::Bench(a) => cmd_bench(a),
        Cmd::Demo(a) => cmd_demo(a),
        Cmd::Sweep(a) => cmd_sweep(a),
        Cmd::Hwtime {
            scene,
            pipelines,
            clock_mhz,
            json,
        } => cmd_hwtime(&scene, pipelines, clock_mhz, json),
        Cmd::Experiment(ExperimentCmd::Gradients { out, size }) => {
            cmd_gradients(&out, size).map(|_| ())
        }
        Cmd::Experiment(ExperimentCmd::Interpolation {
            out,
            volume,
            dims,
            size,
            step,
        }) => cmd_interpolation(&out, volume.as_deref(), &dims, size, step).map(|_| ()),
        Cmd::HdlArea { out, work } => cmd_hdl_area(&out, &work),
    };
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(Fail(code, msg)) => {
            eprintln!("cube3: error: {msg}");
            ExitCode::from(code)
        }
    }
}

fn known_units() -> String {
    UNITS.iter().map(|u| u.0).collect::<Vec<_>>().join(", ")
}

fn cmd_vectors(a: VectorsArgs) -> Result<(), Fail> {
    if let Some(VectorsSub::Check {
        manifest,
        response,
        max,
    }) = a.sub
    {
        let r = cube3_vectors::check::check(&manifest, &response, max)?;
        for m in &r.first {
            println!("MISMATCH {} {m}", r.unit);
        }
        println!(
            "{}: {} vectors checked, {} passed, {} failed",
            r.name,
            r.count,
            r.count - r.failed,
            r.failed
        );
        return if r.failed == 0 {
            Ok(())
        } else {
            Err(Fail(
                1,
                format!("{} of {} vectors mismatch", r.failed, r.count),
            ))
        };
    }
    if a.list {
        let t = Trilin::new(Params::default()).map_err(VectorError::from)?;
        let ports = |fs: Vec<cube3_rtl::port::PortField>| {
            fs.iter()
                .map(|f| format!("{}:{}", f.name, f.width))
                .collect::<Vec<_>>()
                .join(" ")
        };
        println!(
            "{:<8} in: {}  out: {}",
            "trilin",
            ports(t.input_fields()),
            ports(t.output_fields())
        );
        for u in cube3_vectors::unit::UNITS {
            let m = a.unit_model(u)?;
            println!(
                "{:<8} in: {}  out: {}",
                u,
                ports(m.inputs()),
                ports(m.outputs())
            );
        }
        return Ok(());
    }
    let unit = a.unit.clone().ok_or_else(|| {
        Fail(
            2,
            format!("--unit is required (known units: {})", known_units()),
        )
    })?;
    let out = a
        .out
        .clone()
        .ok_or_else(|| Fail(2, "--out DIR is required".to_string()))?;
    match unit.as_str() {
        "trilin" => {
            let (t, set) = match &a.from_scene {
                Some(sp) => {
                    let scene = Scene::load(sp)?;
                    let vol = scene.volume.load()?;
                    let view = cube3_core::view::View::new(scene.rotate, vol.dims)?;
                    let p = cube3_sim::pipeline(&scene, &vol, FrameOptions::default())?;
                    let set = cube3_vectors::trilin::from_scene(&p, &vol, &view, a.count, a.seed)?;
                    (p.trilin, set)
                }
                None => {
                    let t = a.trilin.unit()?;
                    let set =
                        cube3_vectors::trilin::generate_with(&t, a.count, a.seed, a.internal)?;
                    (t, set)
                }
            };
            let path = set.write(&out)?;
            let m = &set.manifest;
            println!("{}: {} vectors -> {}", m.name, m.count, path.display());
            println!(
                "  {:<12} {:>8} {:>8}   ties z/x/y",
                "class", "first", "count"
            );
            for c in &m.classes {
                let cov = &m.coverage[&c.name];
                let t = |s: &str| cov.get(s).map_or(0, |c| c.ties);
                println!(
                    "  {:<12} {:>8} {:>8}   {}/{}/{}",
                    c.name,
                    c.first,
                    c.count,
                    t("z"),
                    t("x"),
                    t("y")
                );
            }
            println!(
                "  bound: {} LSB on sample ({} bits, {} fraction)",
                t.bound_lsb(),
                t.params().sample_bits(),
                t.params().guard_bits
            );
            Ok(())
        }
        "prp" => {
            let sp = a.from_scene.as_ref().ok_or_else(|| {
                Fail(
                    2,
                    "--unit prp needs --from-scene SCENE.toml (the whole pipeline of one projection ray plane)".into(),
                )
            })?;
            let scene = Scene::load(sp)?;
            let vol = scene.volume.load()?;
            let view = cube3_core::view::View::new(scene.rotate, vol.dims)?;
            let p = cube3_sim::pipeline(&scene, &vol, FrameOptions::default())?;
            let set = cube3_vectors::prp::prp_set(&p, &vol, &view, a.row)?;
            let path = set.write(&out)?;
            let mf = &set.manifest;
            println!(
                "{}: {} rays of row {} ({} beams) -> {}",
                mf.name,
                mf.count,
                mf.params["row"],
                mf.tables[0].count,
                path.display()
            );
            println!("  bound: {}", mf.bound_formula);
            Ok(())
        }
        u => {
            let set = match &a.from_scene {
                Some(sp) => {
                    let scene = Scene::load(sp)?;
                    let vol = scene.volume.load()?;
                    let view = cube3_core::view::View::new(scene.rotate, vol.dims)?;
                    let p = cube3_sim::pipeline(&scene, &vol, FrameOptions::default())?;
                    cube3_vectors::capture::from_scene(
                        u, &p, &vol, &view, a.count, a.seed, a.leaves,
                    )?
                }
                None => {
                    let m = a.unit_model(u)?;
                    cube3_vectors::unit::generate(m.as_ref(), a.count, a.seed)?
                }
            };
            let path = set.write(&out)?;
            let mf = &set.manifest;
            println!("{}: {} vectors -> {}", mf.name, mf.count, path.display());
            for c in &mf.classes {
                println!("  {:<12} {:>8} {:>8}", c.name, c.first, c.count);
            }
            println!("  bound (LSB): {:?}", mf.bound_lsb);
            Ok(())
        }
    }
}

fn progress_bar(len: u64, msg: &str) -> ProgressBar {
    let pb = ProgressBar::new(len);
    pb.set_style(
        ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} ({eta} left)")
            .expect("static template")
            .progress_chars("=> "),
    );
    pb.set_message(msg.to_string());
    pb
}

/// The bound and, where the search is affordable, the exhaustive worst case.
fn bound_row(t: &Trilin, show_progress: bool) -> (f64, Option<bounds::WorstCase>) {
    let cost = trilin_search_cost(t.params());
    let wc = (cost <= bounds::MAX_SEARCH).then(|| {
        if show_progress && cost > 1 << 26 {
            let pb = progress_bar(1 << t.params().weight_bits, "exhaustive search");
            let wc = bounds::trilin_worst_case_with_progress(t, &mut |d, _| pb.set_position(d));
            pb.finish_and_clear();
            wc
        } else {
            bounds::trilin_worst_case(t)
        }
    });
    (t.bound_lsb(), wc)
}

/// A TRILIN input as `name=0x..` pairs in port order.
fn fmt_input(i: &trilin::TrilinIn) -> String {
    const NAMES: [&str; 11] = [
        "p000", "p100", "p010", "p110", "p001", "p101", "p011", "p111", "wz", "wx", "wy",
    ];
    NAMES
        .iter()
        .zip(i.to_fields())
        .map(|(n, v)| format!("{n}={v:#x}"))
        .collect::<Vec<_>>()
        .join(" ")
}

fn cmd_bounds(a: BoundsArgs) -> Result<(), Fail> {
    if a.unit == "shade" {
        // Default pipeline widths: 8-bit voxels, G = 4, 10-neighbourhood
        // differences (S + 1 = 13 bits, 4 fraction bits), A = 12.
        let p = cube3_rtl::shade::Params::new(13, 4, 12);
        let rows = bounds::shade_table(p, 16, 20_000, 1).map_err(VectorError::from)?;
        println!("SHADE |colour - f64 twin| in output LSBs (2^-12), 20000 random views/directions/lights/leaves per row,");
        println!("Phong 0.2/0.7/0.3, exponent 16, defaults: coef_frac 14, grad_frac 6, light_frac 14, R 12, P 18");
        println!(
            "{:>10} {:>12} {:>12} {:>12}",
            "|g| (du/vox)", "bound", "worst", "mean"
        );
        for r in &rows {
            println!(
                "{:>10} {:>12.2} {:>12.2} {:>12.3}",
                r.mag, r.bound_lsb, r.worst_lsb, r.mean_lsb
            );
        }
        return Ok(());
    }
    if a.unit != "trilin" {
        return Err(Fail(
            2,
            format!(
                "unknown unit {:?}: known units are {}",
                a.unit,
                known_units()
            ),
        ));
    }
    if a.table {
        println!("TRILIN error bound |sample - exact| (output LSB = 2^-G), and the exhaustive worst case where the search is affordable");
        println!("  worst: exhaustive worst case over every input; corners: largest error of the corner vector class");
        println!(
            "{:<22} {:>9} {:>11} {:>11} {:>11} {:>8}  status",
            "params", "bound", "bound(vox)", "worst", "corners", "inputs"
        );
        let sets: &[(u32, u32, u32, Quant)] = &[
            (4, 3, 0, Quant::HalfUp),
            (4, 3, 1, Quant::HalfEven),
            (6, 4, 2, Quant::HalfUp),
            (5, 4, 3, Quant::Trunc),
            (4, 3, 2, Quant::HalfUp),
            (4, 3, 2, Quant::HalfEven),
            (4, 3, 2, Quant::Trunc),
            (4, 3, 4, Quant::HalfUp),
            (8, 8, 4, Quant::HalfUp),
            (16, 8, 4, Quant::HalfUp),
            (16, 8, 0, Quant::HalfUp),
            (16, 8, 8, Quant::Trunc),
            (12, 10, 6, Quant::HalfEven),
        ];
        for &(v, w, g, q) in sets {
            let t = Trilin::new(Params::uniform(v, w, g, q)).map_err(VectorError::from)?;
            let (b, wc) = bound_row(&t, true);
            let corners = cube3_vectors::trilin::corner_cases(&t)
                .iter()
                .map(|i| bounds::trilin_error_scaled(&t, i).abs())
                .max()
                .unwrap_or(0) as f64
                / ((3 * w) as f64).exp2();
            let (worst, status) = match &wc {
                Some(wc) => (
                    format!("{:.6}", wc.max_abs_lsb()),
                    if (wc.max_abs_lsb() - b).abs() < 1e-12 {
                        "attained"
                    } else {
                        "below bound"
                    },
                ),
                None => (
                    "-".into(),
                    if (corners - b).abs() < 1e-12 {
                        "attained by a corner vector"
                    } else {
                        "search too large"
                    },
                ),
            };
            println!(
                "{:<22} {:>9.6} {:>11.6} {:>11} {:>11.6} {:>8}  {}",
                t.params().tag().trim_start_matches("trilin_"),
                b,
                b / (g as f64).exp2(),
                worst,
                corners,
                format!("2^{}", 8 * v + 3 * w),
                status
            );
        }
        return Ok(());
    }
    let t = a.trilin.unit()?;
    let p = *t.params();
    let [iz, ix, iy] = t.stage_intervals_lsb();
    let [kz, kx, ky] = t.dropped_bits();
    let (lo, hi) = t.error_interval_lsb();
    println!("unit trilin: {}", p.tag());
    println!(
        "  sample: {} bits unsigned, {} fraction bits (LSB = 2^-{})",
        p.sample_bits(),
        p.guard_bits,
        p.guard_bits
    );
    println!(
        "  bound formula: |sample - exact| <= {}",
        cube3_vectors::trilin::BOUND_FORMULA
    );
    println!("  bits dropped per stage: z {kz}, x {kx}, y {ky}");
    println!(
        "  rtl - exact per stage (LSB): z [{}, {}] + x [{}, {}] + y [{}, {}] = [{lo}, {hi}]",
        iz.0, iz.1, ix.0, ix.1, iy.0, iy.1
    );
    println!(
        "  bound: {} LSB = {} voxel units",
        t.bound_lsb(),
        t.bound_lsb() / (p.guard_bits as f64).exp2()
    );
    let cost = trilin_search_cost(&p);
    let (_, wc) = bound_row(&t, true);
    match wc {
        Some(wc) => {
            println!("  exhaustive search over all 2^{} inputs (separable search, {} steps):", wc.input_space_bits, cost);
            println!("    max rtl - exact = {:+.6} LSB at {}", wc.max_err_lsb, fmt_input(&wc.max_input));
            println!("    min rtl - exact = {:+.6} LSB at {}", wc.min_err_lsb, fmt_input(&wc.min_input));
            let status = if (wc.max_abs_lsb() - t.bound_lsb()).abs() < 1e-12 {
                "the bound is attained".to_string()
            } else {
                format!("worst case {:.6} LSB is below the bound by {:.6} LSB", wc.max_abs_lsb(), t.bound_lsb() - wc.max_abs_lsb())
            };
            println!("  worst |rtl - exact| = {:.6} LSB; {status}", wc.max_abs_lsb());
        }
        None => println!(
            "  exhaustive search skipped: it takes {} steps, above the limit of 2^{} (try smaller widths)",
            if cost == u128::MAX { "more than 2^120".to_string() } else { cost.to_string() },
            bounds::MAX_SEARCH.trailing_zeros()
        ),
    }
    Ok(())
}

/// The vector sets in `dir` and in its immediate subdirectories (one set
/// per unit and directory), build directories excluded.
fn manifests_in(dir: &Path) -> Result<Vec<PathBuf>, Fail> {
    let list = |d: &Path| -> Result<Vec<PathBuf>, Fail> {
        let rd = std::fs::read_dir(d).map_err(|e| Fail(2, format!("{}: {e}", d.display())))?;
        Ok(rd.filter_map(|e| e.ok().map(|e| e.path())).collect())
    };
    let is_manifest = |p: &PathBuf| {
        p.file_name()
            .and_then(|n| n.to_str())
            .is_some_and(|n| n.ends_with(".manifest.json"))
    };
    let mut v = Vec::new();
    for p in list(dir)? {
        if p.is_dir() && p.file_name().is_some_and(|n| n != "hdl-build") {
            v.extend(list(&p)?.into_iter().filter(is_manifest));
        } else if is_manifest(&p) {
            v.push(p);
        }
    }
    v.sort();
    if v.is_empty() {
        return Err(Fail(
            2,
            format!(
                "{}: no *.manifest.json vector sets found (in it or its subdirectories)",
                dir.display()
            ),
        ));
    }
    Ok(v)
}

fn cmd_hdl_sim(a: HdlSimArgs) -> Result<(), Fail> {
    let sims: Vec<Sim> = a
        .sim
        .iter()
        .map(|s| Sim::parse(s))
        .collect::<Result<_, _>>()?;
    let in_ci = std::env::var("CI").is_ok_and(|v| v == "true");
    let manifests = manifests_in(&a.vectors)?;
    let work = a.work.unwrap_or_else(|| a.vectors.join("hdl-build"));
    let mut rows = Vec::new();
    let mut bad = 0;
    for sim in sims {
        if !sim.available() {
            if in_ci {
                return Err(Fail(
                    2,
                    format!(
                        "{} is not installed, and CI=true: HDL tests must run in CI",
                        sim.name()
                    ),
                ));
            }
            println!(
                "SKIP {}: not installed (apt-get install -y iverilog verilator)",
                sim.name()
            );
            rows.push((
                sim.name().to_string(),
                "-".to_string(),
                "skipped".to_string(),
            ));
            continue;
        }
        for m in &manifests {
            let mf = Manifest::read(m)?;
            if mf.unit == "prp" {
                println!(
                    "SKIP {} {}: the whole-pipeline set has no reference Verilog; check an RTL's response with cube3 vectors check",
                    sim.name(),
                    mf.name
                );
                continue;
            }
            let name = mf.name;
            let vcd = a
                .vcd
                .then(|| work.join(format!("{}_{name}.vcd", sim.name())));
            if let Some(parent) = vcd.as_ref().and_then(|v| v.parent()) {
                std::fs::create_dir_all(parent)
                    .map_err(|e| Fail(2, format!("{}: {e}", parent.display())))?;
            }
            let o = hdlsim::run(m, sim, &work, vcd.as_deref())?;
            for l in o.log.lines().filter(|l| l.starts_with("MISMATCH")) {
                println!("{l}");
            }
            let status = if o.ok() {
                "ok".to_string()
            } else {
                bad += 1;
                format!(
                    "FAIL (testbench {} failed, response check {} failed)",
                    o.failed, o.response_failed
                )
            };
            rows.push((
                sim.name().to_string(),
                o.name.clone(),
                format!("{} passed, {} failed  {status}", o.passed, o.failed),
            ));
        }
    }
    println!("{:<10} {:<28} result", "simulator", "vector set");
    for (s, n, r) in &rows {
        println!("{s:<10} {n:<28} {r}");
    }
    let ran = rows.iter().filter(|r| r.2 != "skipped").count();
    println!("hdl-sim: {} passed, {} failed", ran - bad, bad);
    if bad > 0 {
        return Err(Fail(1, format!("{bad} simulation(s) failed")));
    }
    Ok(())
}

fn thread_pool(threads: Option<usize>) -> Result<rayon::ThreadPool, Fail> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(t) = threads {
        if t == 0 || t > 256 {
            return Err(Fail(
                2,
                format!("--threads {t} is out of range: allowed 1..=256"),
            ));
        }
        b = b.num_threads(t);
    }
    b.build().map_err(|e| Fail(2, format!("thread pool: {e}")))
}

fn load_scene(path: &Option<PathBuf>) -> Result<Scene, Fail> {
    Ok(match path {
        Some(p) => Scene::load(p)?,
        None => Scene::builtin_default(),
    })
}

fn cmd_render(a: RenderArgs) -> Result<(), Fail> {
    let mut scene = load_scene(&a.scene)?;
    if let Some(v) = &a.volume {
        scene.volume = VolumeSource::from_path(v)?;
    }
    if let Some(r) = &a.rotate {
        if r.len() != 3 {
            return Err(Fail(
                2,
                format!("--rotate takes X,Y,Z (3 angles), got {} values", r.len()),
            ));
        }
        for (k, x) in r.iter().enumerate() {
            if !x.is_finite() {
                return Err(Fail(2, format!("--rotate: angle {k} = {x} is not finite")));
            }
        }
        scene.rotate = [r[0], r[1], r[2]];
    }
    let model = Model::parse(&a.model)?;
    let pool = thread_pool(a.threads)?;
    if let Some(n) = scene.frames {
        return render_series(&scene, n, model, &pool, &a);
    }
    let vol = scene.volume.load()?;
    let r = pool.install(|| {
        cube3_sim::render(&scene, &vol, model, &RenderOptions::with_skip(!a.no_skip))
    })?;
    let json = serde_json::to_string_pretty(&r.report).map_err(|e| Fail(2, e.to_string()))? + "\n";
    r.image.save_png(&a.out)?;
    if let Some(p) = &a.report {
        cube3_core::write_atomic(p, json.as_bytes())?;
    }
    println!(
        "{} {}x{}: {} samples in {:.1} ms -> {}",
        r.report.model,
        r.report.image[0],
        r.report.image[1],
        r.report.samples,
        r.report.seconds * 1e3,
        a.out.display()
    );
    println!("  {:<10} {:>14}", "unit", "ops");
    for (k, v) in &r.report.units {
        println!("  {k:<10} {:>14}", v.ops);
    }
    Ok(())
}

/// A dynamic scene: every time step is a new volume (built or read anew,
/// its arrival timed apart), rendered from raw voxels; one PNG per step
/// (`OUT_0000.png`, …) and an animated PNG at `OUT`.
fn render_series(
    scene: &Scene,
    n: usize,
    model: Model,
    pool: &rayon::ThreadPool,
    a: &RenderArgs,
) -> Result<(), Fail> {
    let stem = a.out.with_extension("");
    let pb = progress_bar(n as u64, "time steps");
    let (mut images, mut steps) = (Vec::with_capacity(n), Vec::with_capacity(n));
    let mut last = None;
    for t in 0..n {
        let t0 = std::time::Instant::now();
        let vol = scene.volume_at(t)?;
        let arrival = t0.elapsed().as_secs_f64();
        let r = pool.install(|| {
            cube3_sim::render(scene, &vol, model, &RenderOptions::with_skip(!a.no_skip))
        })?;
        let path = PathBuf::from(format!("{}_{t:04}.png", stem.display()));
        r.image.save_png(&path)?;
        steps.push(serde_json::json!({"t": t, "seconds": r.report.seconds, "arrival_seconds": arrival, "samples": r.report.samples, "image": path.display().to_string()}));
        images.push(r.image.clone());
        last = Some(r);
        pb.inc(1);
    }
    pb.finish_and_clear();
    cube3_core::image::save_apng(&a.out, &images, 100)?;
    let last = last.expect("n >= 1");
    let mut secs: Vec<f64> = steps.iter().filter_map(|s| s["seconds"].as_f64()).collect();
    let med = median(&mut secs);
    if let Some(p) = &a.report {
        let mut rep = serde_json::to_value(&last.report).map_err(|e| Fail(2, e.to_string()))?;
        rep["seconds"] = serde_json::json!(med);
        rep["frames"] = serde_json::json!(steps);
        let json = serde_json::to_string_pretty(&rep).map_err(|e| Fail(2, e.to_string()))? + "\n";
        cube3_core::write_atomic(p, json.as_bytes())?;
    }
    println!(
        "{} {}x{}: {n} time steps, median {:.1} ms per frame (volume arrival excluded) -> {} (animated) and {}_0000.png ...",
        last.report.model,
        last.report.image[0],
        last.report.image[1],
        med * 1e3,
        a.out.display(),
        stem.display()
    );
    println!(
        "{:>6} {:>12} {:>12} {:>12}",
        "step", "arrival ms", "frame ms", "samples"
    );
    for st in &steps {
        println!(
            "{:>6} {:>12.1} {:>12.1} {:>12}",
            st["t"].as_u64().unwrap_or(0),
            st["arrival_seconds"].as_f64().unwrap_or(0.0) * 1e3,
            st["seconds"].as_f64().unwrap_or(0.0) * 1e3,
            st["samples"].as_u64().unwrap_or(0)
        );
    }
    Ok(())
}

fn cmd_diff(a: DiffArgs) -> Result<(), Fail> {
    let ia = cube3_core::image::Rgb::load_png(&a.a)?;
    let ib = cube3_core::image::Rgb::load_png(&a.b)?;
    let m = cube3_core::image::error_measure(&ia, &ib)?;
    println!(
        "relative Euclidean RGB error: {:.4} % of the largest distance (mean |A-B| / sqrt(3))",
        m.pct_of_max
    );
    println!(
        "alternative normalisation:    {:.4} % of the reference's mean RGB length",
        m.pct_of_reference
    );
    println!(
        "largest pixel distance:       {:.4} (of sqrt(3) = 1.7321)",
        m.max_distance
    );
    if let Some(out) = &a.out {
        let (img, scale) = cube3_core::image::difference_image(&ia, &ib)?;
        img.save_png(out)?;
        println!(
            "difference image (white = distance {:.4}) -> {}",
            1.0 / scale,
            out.display()
        );
    }
    Ok(())
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// `cube3 bench --sizes …`: every model, static and dynamic, per extent and
/// thread count, in one table (docs/performance.md).
fn cmd_bench_table(a: &BenchArgs, sizes: &[usize]) -> Result<(), Fail> {
    if a.scene.is_some() {
        return Err(Fail(
            2,
            "--sizes uses the built-in scene; drop --scene".into(),
        ));
    }
    if a.frames == 0 {
        return Err(Fail(2, "--frames must be at least 1".into()));
    }
    let mut rows = Vec::new();
    let total = sizes.len() * a.thread_counts.len() * 2 * a.models.len() * a.frames;
    let pb = progress_bar(total as u64, "frames");
    for &n in sizes {
        if !(8..=1024).contains(&n) {
            return Err(Fail(2, format!("--sizes {n}: allowed 8..=1024")));
        }
        let mut scene = Scene::builtin_default();
        scene.volume = VolumeSource::Phantom {
            dims: [n; 3],
            bits: 8,
        };
        let static_vol = scene.volume.load()?;
        for &t in &a.thread_counts {
            let pool = thread_pool(Some(t))?;
            for dynamic in [false, true] {
                for m in &a.models {
                    let mut sc = scene.clone();
                    let model = if m == "rtl-mip" {
                        sc.projection = cube3_core::scene::Projection::Mip;
                        sc.lighting = None;
                        Model::Rtl
                    } else {
                        Model::parse(m)?
                    };
                    if dynamic {
                        sc.frames = Some(a.frames);
                    }
                    let (mut times, mut samples) = (Vec::new(), 0u64);
                    for f in 0..a.frames {
                        let owned;
                        let vol = if dynamic {
                            owned = sc.volume_at(f)?;
                            &owned
                        } else {
                            &static_vol
                        };
                        let r = pool.install(|| {
                            cube3_sim::render(&sc, vol, model, &RenderOptions::default())
                        })?;
                        times.push(r.report.seconds);
                        samples = r.report.samples;
                        pb.inc(1);
                    }
                    let med = median(&mut times);
                    rows.push((n, t, dynamic, m.clone(), med * 1e3, samples as f64 / med));
                }
            }
        }
    }
    pb.finish_and_clear();
    if a.json {
        let v: Vec<serde_json::Value> = rows
            .iter()
            .map(|(n, t, d, m, ms, sps)| serde_json::json!({"size": n, "threads": t, "dynamic": d, "model": m, "ms_per_frame": ms, "samples_per_s": sps}))
            .collect();
        println!("{}", serde_json::json!({"frames": a.frames, "rows": v}));
        return Ok(());
    }
    println!(
        "built-in scene (phantom n^3, lit, 256x256), median of {} frames; dynamic: a new volume every frame, arrival excluded",
        a.frames
    );
    println!(
        "{:>6} {:>8} {:<12} {:>12} {:>12} {:>14} {:>14}",
        "n", "threads", "model", "static ms", "dynamic ms", "static Ms/s", "ns / voxel"
    );
    for (n, t, d, m, ms, sps) in rows.iter().filter(|r| !r.2) {
        let dy = rows
            .iter()
            .find(|r| r.0 == *n && r.1 == *t && r.2 && r.3 == *m)
            .map(|r| r.4)
            .unwrap_or(f64::NAN);
        let _ = d;
        println!(
            "{:>6} {:>8} {:<12} {:>12.1} {:>12.1} {:>14.1} {:>14.2}",
            n,
            t,
            m,
            ms,
            dy,
            sps / 1e6,
            ms * 1e6 / (*n as f64).powi(3)
        );
    }
    Ok(())
}

fn cmd_bench(a: BenchArgs) -> Result<(), Fail> {
    if let Some(sizes) = a.sizes.clone() {
        return cmd_bench_table(&a, &sizes);
    }
    let mut scene = match &a.scene {
        Some(p) => Scene::load(p)?,
        None => {
            let mut s = Scene::builtin_default();
            s.volume = VolumeSource::Phantom {
                dims: [256, 256, 256],
                bits: 8,
            };
            s
        }
    };
    if a.frames == 0 {
        return Err(Fail(2, "--frames must be at least 1".into()));
    }
    if a.dynamic && scene.frames.is_none() {
        scene.frames = Some(a.frames);
    }
    // (row name, model, scene)
    let mut runs: Vec<(String, Model, Scene)> = Vec::new();
    for m in &a.models {
        if m == "rtl-mip" {
            let mut s = scene.clone();
            s.projection = cube3_core::scene::Projection::Mip;
            s.lighting = None;
            s.gradient_opacity = None;
            runs.push((m.clone(), Model::Rtl, s));
        } else {
            runs.push((m.clone(), Model::parse(m)?, scene.clone()));
        }
    }
    let pool = thread_pool(a.threads)?;
    let static_vol = if a.dynamic {
        None
    } else {
        Some(scene.volume.load()?)
    };
    let dims = match &static_vol {
        Some(v) => v.dims,
        None => scene.volume_at(0)?.dims,
    };
    let mut rows = Vec::new();
    for (name, m, sc) in &runs {
        let pb = progress_bar(a.frames as u64, name);
        let (mut times, mut arrivals) = (Vec::new(), Vec::new());
        let mut stages: BTreeMap<String, Vec<f64>> = BTreeMap::new();
        let mut samples = 0;
        for t in 0..a.frames {
            let owned;
            let vol = match &static_vol {
                Some(v) => v,
                None => {
                    let t0 = std::time::Instant::now();
                    owned = sc.volume_at(t % sc.frames.unwrap_or(1).max(1))?;
                    arrivals.push(t0.elapsed().as_secs_f64());
                    &owned
                }
            };
            let r = pool.install(|| cube3_sim::render(sc, vol, *m, &RenderOptions::default()))?;
            times.push(r.report.seconds);
            for (k, ms) in &r.report.stages_ms {
                stages.entry(k.clone()).or_default().push(*ms);
            }
            samples = r.report.samples;
            pb.inc(1);
        }
        pb.finish_and_clear();
        let t = median(&mut times);
        let arr = if arrivals.is_empty() {
            0.0
        } else {
            median(&mut arrivals)
        };
        let stages: BTreeMap<String, f64> = stages
            .into_iter()
            .map(|(k, mut v)| (k, median(&mut v)))
            .collect();
        rows.push((name.clone(), t * 1e3, samples as f64 / t, arr * 1e3, stages));
    }
    if a.json {
        let models: Vec<serde_json::Value> = rows
            .iter()
            .map(|(m, ms, sps, arr, st)| {
                let mut v =
                    serde_json::json!({"model": m, "ms_per_frame": ms, "samples_per_s": sps});
                if a.dynamic {
                    v["arrival_ms"] = serde_json::json!(arr);
                }
                if a.stages && !st.is_empty() {
                    v["stages_ms"] = serde_json::json!(st);
                }
                v
            })
            .collect();
        println!(
            "{}",
            serde_json::json!({ "threads": pool.current_num_threads(), "frames": a.frames, "dynamic": a.dynamic, "dims": dims, "models": models })
        );
    } else {
        println!(
            "{} {:?} volume{}, {}x{} image, {} threads, median of {} frames",
            scene.origin,
            dims,
            if a.dynamic {
                ", a new volume every frame (arrival excluded)"
            } else {
                ""
            },
            scene.size[0],
            scene.size[1],
            pool.current_num_threads(),
            a.frames
        );
        println!(
            "{:<12} {:>12} {:>16} {:>12}",
            "model", "ms/frame", "Msamples/s", "arrival ms"
        );
        for (m, ms, sps, arr, _) in &rows {
            let arr = if a.dynamic {
                format!("{arr:.1}")
            } else {
                "-".into()
            };
            println!("{m:<12} {ms:>12.1} {:>16.1} {arr:>12}", sps / 1e6);
        }
        if a.stages {
            print_stages(&rows);
        }
    }
    Ok(())
}

/// A `cube3 bench` row: model, ms per frame, samples per second, arrival
/// ms, stage ms (rtl).
type BenchRow = (String, f64, f64, f64, BTreeMap<String, f64>);

/// The rtl rows' stage table of `cube3 bench --stages`.
fn print_stages(rows: &[BenchRow]) {
    // Wall-clock stages, then the row work summed over threads.
    const WALL: [&str; 5] = ["transpose", "beams", "rows", "finish", "warp"];
    const THREADS: [&str; 4] = ["fetch", "maxima", "trilin", "project"];
    println!();
    println!("where the rtl frame's time goes (median ms per frame)");
    print!("{:<12}", "model");
    for k in WALL {
        print!(" {k:>10}");
    }
    print!("  |");
    for k in THREADS {
        print!(" {k:>10}");
    }
    println!();
    for (m, _, _, _, st) in rows.iter().filter(|r| !r.4.is_empty()) {
        print!("{m:<12}");
        for k in WALL {
            print!(" {:>10.1}", st.get(k).copied().unwrap_or(0.0));
        }
        print!("  |");
        for k in THREADS {
            print!(" {:>10.1}", st.get(k).copied().unwrap_or(0.0));
        }
        println!();
    }
    println!("(left: wall-clock; right: thread time within `rows`, summed over worker threads)");
}

fn cmd_demo(a: DemoArgs) -> Result<(), Fail> {
    let scene = load_scene(&a.scene)?;
    let vol = scene.volume.load()?;
    std::fs::create_dir_all(&a.out).map_err(|e| Fail(2, format!("{}: {e}", a.out.display())))?;
    println!(
        "scene {}: {:?} {}-bit volume, rotate {:?}, {}x{} image, {}",
        scene.origin,
        vol.dims,
        vol.bits,
        scene.rotate,
        scene.size[0],
        scene.size[1],
        scene.projection.name()
    );
    let pb = progress_bar(Model::ALL.len() as u64, "rendering");
    let mut frames = Vec::new();
    for m in Model::ALL {
        let r = cube3_sim::render(&scene, &vol, m, &RenderOptions::default())?;
        r.image.save_png(&a.out.join(format!("{}.png", m.name())))?;
        frames.push((m, r));
        pb.inc(1);
    }
    pb.finish_and_clear();
    let img = |m: Model| &frames.iter().find(|f| f.0 == m).expect("rendered").1.image;
    println!(
        "{:<12} {:>10} {:>12} {:>14} {:>14} {:>14}",
        "model", "ms/frame", "samples", "vs volren %", "vs true3d %", "vs sheared %"
    );
    for (m, r) in &frames {
        let e = |other: Model| -> Result<String, Fail> {
            Ok(if other == *m {
                "-".to_string()
            } else {
                format!(
                    "{:.4}",
                    cube3_core::image::error_measure(&r.image, img(other))?.pct_of_max
                )
            })
        };
        println!(
            "{:<12} {:>10.1} {:>12} {:>14} {:>14} {:>14}",
            m.name(),
            r.report.seconds * 1e3,
            r.report.samples,
            e(Model::VolRen)?,
            e(Model::True3D)?,
            e(Model::ShearedF64)?
        );
    }
    for (a_m, b_m) in [
        (Model::ShearedF64, Model::VolRen),
        (Model::ShearedF64, Model::True3D),
        (Model::Rtl, Model::ShearedF64),
    ] {
        let (d, _) = cube3_core::image::difference_image(img(a_m), img(b_m))?;
        let p = a
            .out
            .join(format!("diff_{}_vs_{}.png", a_m.name(), b_m.name()));
        d.save_png(&p)?;
    }
    println!("error: mean per-pixel RGB distance as % of the largest (sqrt 3); images and difference images in {}", a.out.display());
    let rtl = &frames[0].1.report;
    println!(
        "units that ran (rtl): {}",
        rtl.units
            .iter()
            .map(|(k, v)| format!("{k} {}", v.ops))
            .collect::<Vec<_>>()
            .join(", ")
    );
    if !a.no_experiments {
        println!();
        println!("section 6.1 (Figures 12-13), every 15 degrees on the default phantom (full run: cube3 experiment interpolation --out DIR):");
        let interp = cmd_interpolation(
            &a.out.join("interpolation"),
            None,
            &[256, 256, 225],
            256,
            15.0,
        )?;
        println!();
        println!("section 6.2 (Figures 14-15), sphere in 128^3:");
        let grads = cmd_gradients(&a.out.join("gradients"), 128)?;
        println!();
        println!("headlines beside the paper:");
        println!(
            "  6.1  {}",
            cube3_sim::experiment::interpolation_headline(&interp)
        );
        println!(
            "  6.2  {}",
            cube3_sim::experiment::gradients_headline(&grads)
        );
    }
    Ok(())
}

fn cmd_sweep(a: SweepArgs) -> Result<(), Fail> {
    use cube3_sim::sweep::{self, SweepSpec};
    if a.frames == 0 {
        return Err(Fail(2, "--frames must be at least 1".into()));
    }
    let scene = load_scene(&a.scene)?;
    if let Some(t) = a.target_error {
        if !(t.is_finite() && t >= 0.0) {
            return Err(Fail(2, format!("--target-error {t}: a percentage >= 0")));
        }
    }
    let vol = scene.volume_at(0)?;
    let gradients = match &a.gradient {
        None => vec![scene.gradient_method],
        Some(list) => list
            .iter()
            .map(|g| match g.as_str() {
                "6" => Ok(cube3_core::gradient::Method::N6),
                "26" => Ok(cube3_core::gradient::Method::N26),
                "10" => Ok(cube3_core::gradient::Method::N10),
                x => Err(Fail(2, format!("--gradient {x:?}: allowed 6, 26, 10"))),
            })
            .collect::<Result<_, _>>()?,
    };
    if a.gradient.is_some() && !scene.needs_gradient() {
        return Err(Fail(
            2,
            "--gradient: the scene reads no gradient (enable [lighting] or [gradient] opacity)"
                .into(),
        ));
    }
    let golden = a
        .models
        .iter()
        .filter(|m| !m.is_empty())
        .map(|m| match Model::parse(m)? {
            Model::Rtl => Err(Fail(
                2,
                "--models lists golden models; rtl rows come from the width lists".into(),
            )),
            g => Ok(g),
        })
        .collect::<Result<Vec<_>, _>>()?;
    let spec = SweepSpec {
        voxel_bits: a.voxel_bits.clone().unwrap_or(vec![vol.bits]),
        weight_bits: a.weight_bits.clone(),
        guard_bits: a.guard_bits.clone(),
        gradients,
        golden,
        frames: a.frames,
    };
    for (name, list) in [
        ("voxel-bits", &spec.voxel_bits),
        ("weight-bits", &spec.weight_bits),
        ("guard-bits", &spec.guard_bits),
    ] {
        if list.is_empty() {
            return Err(Fail(2, format!("--{name} needs at least one value")));
        }
    }
    std::fs::create_dir_all(&a.out).map_err(|e| Fail(2, format!("{}: {e}", a.out.display())))?;
    let use_area = !a.no_area && cube3_vectors::hdlarea::yosys_available();
    let work = a.out.join("area-build");
    let mut cache: std::collections::BTreeMap<String, Option<(u64, u64)>> = Default::default();
    let mut area = |module: &str, params: &[(&str, i64)]| -> Option<(u64, u64)> {
        if !use_area {
            return None;
        }
        let key = format!("{module} {params:?}");
        if let Some(v) = cache.get(&key) {
            return *v;
        }
        let files: &[&str] = match module {
            "trilin" => &["trilin.v", "c3_lerp.v", "c3_round.v"],
            "abc10" => &["abc10.v", "c3_lerp.v", "c3_round.v"],
            "abc6" => &["abc6.v"],
            _ => &["abc26.v"],
        };
        let dir = work.join(key.replace([' ', '[', ']', '(', ')', ',', '"'], "_"));
        let v = cube3_vectors::hdlarea::synthesize(&dir, module, files, params)
            .ok()
            .map(|r| (r.cells, r.luts));
        cache.insert(key, v);
        v
    };
    let configs = spec.voxel_bits.len()
        * spec.weight_bits.len()
        * spec.guard_bits.len()
        * if scene.needs_gradient() {
            spec.gradients.len()
        } else {
            1
        }
        + spec.golden.len();
    let pb = progress_bar(configs as u64, "configurations");
    let rows = sweep::run(&scene, &vol, &spec, &mut area, &mut |d, _| {
        pb.set_position(d as u64)
    })?;
    pb.finish_and_clear();
    cube3_core::write_atomic(&a.out.join("sweep.csv"), sweep::to_csv(&rows).as_bytes())?;
    let pts: Vec<cube3_sim::plot::Point> = rows
        .iter()
        .map(|r| {
            (
                r.ms_per_frame,
                r.err_vs_sheared_pct,
                r.label(),
                r.pareto_time,
            )
        })
        .collect();
    cube3_sim::plot::scatter_chart(
        &a.out.join("pareto.png"),
        "Error against time per frame (red: Pareto front)",
        "ms per frame",
        "error vs Sheared3D-f64 (% of max RGB distance)",
        &pts,
    )
    .map_err(|e| Fail(2, format!("plot: {e}")))?;
    let apts: Vec<cube3_sim::plot::Point> = rows
        .iter()
        .filter_map(|r| {
            r.cells()
                .map(|c| (c as f64, r.err_vs_sheared_pct, r.label(), r.pareto_area))
        })
        .collect();
    if !apts.is_empty() {
        cube3_sim::plot::scatter_chart(
            &a.out.join("area.png"),
            "Error against TRILIN + ABC cells, yosys synth_ice40 (red: Pareto front)",
            "cells",
            "error vs Sheared3D-f64 (%)",
            &apts,
        )
        .map_err(|e| Fail(2, format!("plot: {e}")))?;
    }
    println!(
        "{:<12} {:>4} {:>4} {:>4} {:>4} {:>9} {:>10} {:>9} {:>8} {:>8} {:>10} {:>8} {:>8} {:>6}",
        "model",
        "V",
        "W",
        "G",
        "grad",
        "ms",
        "vs f64 %",
        "PSNR",
        "max LSB",
        "vs VR %",
        "TRILIN",
        "ABC",
        "front",
        ""
    );
    let o = |x: Option<u32>| x.map(|v| v.to_string()).unwrap_or("-".into());
    for r in &rows {
        println!(
            "{:<12} {:>4} {:>4} {:>4} {:>4} {:>9.1} {:>10.4} {:>9.1} {:>8.0} {:>8.3} {:>10} {:>8} {:>8} {:>6}",
            r.model,
            o(r.voxel_bits),
            o(r.weight_bits),
            o(r.guard_bits),
            r.gradient.clone().unwrap_or("-".into()),
            r.ms_per_frame,
            r.err_vs_sheared_pct,
            r.psnr_vs_sheared_db,
            r.maxabs_vs_sheared_lsb,
            r.err_vs_volren_pct,
            r.trilin_area.map(|x| x.0.to_string()).unwrap_or("-".into()),
            r.abc_area.map(|x| x.0.to_string()).unwrap_or("-".into()),
            if r.pareto_time { "time" } else { "" },
            if r.pareto_area { "area" } else { "" }
        );
    }
    println!(
        "Pareto-optimal (error against time): {}",
        rows.iter()
            .filter(|r| r.pareto_time)
            .map(|r| r.label())
            .collect::<Vec<_>>()
            .join("; ")
    );
    if rows.iter().any(|r| r.cells().is_some()) {
        println!(
            "Pareto-optimal (error against cells): {}",
            rows.iter()
                .filter(|r| r.pareto_area)
                .map(|r| r.label())
                .collect::<Vec<_>>()
                .join("; ")
        );
    } else {
        println!(
            "no area columns ({})",
            if a.no_area {
                "--no-area"
            } else {
                "yosys is not installed: apt-get install -y yosys"
            }
        );
    }
    if let Some(t) = a.target_error {
        match sweep::cheapest(&rows, t) {
            Some(r) => println!(
                "cheapest within {t} %: {} ({:.4} %, {:.1} ms{})",
                r.label(),
                r.err_vs_sheared_pct,
                r.ms_per_frame,
                r.cells()
                    .map(|c| format!(", {c} cells"))
                    .unwrap_or_default()
            ),
            None => println!("no rtl configuration is within {t} % of Sheared3D-f64"),
        }
    }
    println!(
        "wrote {}/sweep.csv, pareto.png{}",
        a.out.display(),
        if apts.is_empty() { "" } else { ", area.png" }
    );
    Ok(())
}

fn cmd_hwtime(
    scene: &Option<PathBuf>,
    pipelines: usize,
    clock_mhz: f64,
    json: bool,
) -> Result<(), Fail> {
    use cube3_sim::hwtime::model;
    let sc = load_scene(scene)?;
    let dims = match &sc.volume {
        VolumeSource::Sphere { dims, .. }
        | VolumeSource::MarschnerLobb { dims, .. }
        | VolumeSource::Phantom { dims, .. }
        | VolumeSource::Raw { dims, .. } => *dims,
        other => other.load()?.dims,
    };
    let grad = sc.needs_gradient();
    let view = cube3_core::view::View::new(sc.rotate, dims)?;
    let this = model(&view, pipelines, clock_mhz, grad).map_err(|e| Fail(2, e))?;
    let mut scale = Vec::new();
    for n in [128usize, 256, 512, 1024] {
        let v = cube3_core::view::View::new(sc.rotate, [n; 3])?;
        for p in [n, pipelines] {
            scale.push(model(&v, p, clock_mhz, grad).map_err(|e| Fail(2, e))?);
        }
        let axis = cube3_core::view::View::new([0.0; 3], [n; 3])?;
        scale.push(model(&axis, n, clock_mhz, grad).map_err(|e| Fail(2, e))?);
    }
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({"scene": this, "scaling": scale}))
                .map_err(|e| Fail(2, e.to_string()))?
        );
        return Ok(());
    }
    let row = |h: &cube3_sim::hwtime::HwTime, view: &str| {
        println!(
            "{:>16} {:>12} {:>9} {:>12} {:>14} {:>10} {:>12} {:>10} {:>9.2} {:>8.1}",
            format!("{:?}", h.dims),
            view,
            h.pipelines,
            h.beams,
            h.samples,
            h.latency,
            h.cycles,
            h.bound_by,
            h.ms,
            h.fps
        );
    };
    println!(
        "scene {} (gradient: {}), {clock_mhz} MHz; model in docs/hwtime.md",
        sc.origin, grad
    );
    println!(
        "{:>16} {:>12} {:>9} {:>12} {:>14} {:>10} {:>12} {:>10} {:>9} {:>8}",
        "volume",
        "view",
        "pipelines",
        "beams",
        "samples",
        "latency",
        "cycles",
        "bound by",
        "ms",
        "fps"
    );
    let rot = format!("{:?}", sc.rotate);
    row(&this, &rot);
    println!("scaling with n (cubic volumes):");
    for h in &scale {
        let v = if h.samples == (h.dims[0] as u64).pow(3) {
            "axis".to_string()
        } else {
            rot.clone()
        };
        row(h, &v);
    }
    Ok(())
}

/// The §6.1 experiment; returns its rows (the demo prints the headline).
fn cmd_interpolation(
    out: &Path,
    volume: Option<&Path>,
    dims: &[usize],
    size: usize,
    step: f64,
) -> Result<Vec<cube3_sim::experiment::InterpolationRow>, Fail> {
    use cube3_sim::experiment::interpolation_at;
    if !(step.is_finite() && step > 0.0 && step <= 90.0) {
        return Err(Fail(2, format!("--step {step}: allowed (0, 90] degrees")));
    }
    if size == 0 || size > 4096 {
        return Err(Fail(2, format!("--size {size}: allowed 1..=4096")));
    }
    let source = match volume {
        Some(p) => VolumeSource::from_path(p)?,
        None => {
            let d: [usize; 3] = dims
                .try_into()
                .map_err(|_| Fail(2, format!("--dims needs three extents, got {dims:?}")))?;
            VolumeSource::Phantom { dims: d, bits: 8 }
        }
    };
    let vol = source.load()?;
    std::fs::create_dir_all(out).map_err(|e| Fail(2, format!("{}: {e}", out.display())))?;
    let n = (90.0 / step).floor() as usize;
    let angles: Vec<f64> = (0..=n).map(|k| k as f64 * step).collect();
    let pb = progress_bar(angles.len() as u64, "angles");
    let mut rows = Vec::new();
    let mut at45 = None;
    for &a in &angles {
        let (row, imgs) = interpolation_at(&vol, &source, a, [size, size])?;
        if (a - 45.0).abs() < 1e-9 {
            at45 = Some(imgs);
        }
        rows.push(row);
        pb.inc(1);
    }
    pb.finish_and_clear();
    let mut csv = String::from("angle,vs_volren_pct,vs_true3d_pct,rtl_vs_volren_pct,rtl_vs_true3d_pct,rtl_vs_sheared_pct,offset,ms_rtl,ms_sheared_f64,ms_true3d,ms_volren\n");
    for r in &rows {
        let v = r.values();
        let prec = [5, 5, 5, 5, 5, 4, 1, 1, 1, 1];
        let cols: Vec<String> = v
            .iter()
            .zip(prec)
            .map(|(x, p)| format!("{x:.p$}"))
            .collect();
        csv += &format!("{},{}\n", r.angle, cols.join(","));
    }
    cube3_core::write_atomic(&out.join("interpolation.csv"), csv.as_bytes())?;
    type Get = fn(&cube3_sim::experiment::InterpolationRow) -> f64;
    let curves: [(&str, Get); 4] = [
        ("Sheared3D-f64 vs VolRen", |r| r.vs_volren_pct),
        ("Sheared3D-f64 vs True3D", |r| r.vs_true3d_pct),
        ("rtl vs VolRen", |r| r.rtl_vs_volren_pct),
        ("rtl vs True3D", |r| r.rtl_vs_true3d_pct),
    ];
    let series: Vec<cube3_sim::plot::Series> = curves
        .iter()
        .map(|(n, f)| {
            (
                n.to_string(),
                rows.iter().map(|r| (r.angle, f(r))).collect(),
            )
        })
        .collect();
    cube3_sim::plot::line_chart(
        &out.join("interpolation.png"),
        &format!(
            "Sheared interpolation error, {:?} {}-bit, 70 deg + angle",
            vol.dims, vol.bits
        ),
        "rotation about the vertical axis (degrees)",
        "relative Euclidean RGB error (%)",
        &series,
    )
    .map_err(|e| Fail(2, format!("plot: {e}")))?;
    if let Some(imgs) = &at45 {
        for (m, img) in Model::ALL.iter().zip(imgs) {
            img.save_png(&out.join(format!("45_{}.png", m.name())))?;
        }
        for (a, b) in [(1usize, 3usize), (1, 2), (0, 3), (0, 1)] {
            let (d, _) = cube3_core::image::difference_image(&imgs[a], &imgs[b])?;
            d.save_png(&out.join(format!(
                "45_diff_{}_vs_{}.png",
                Model::ALL[a].name(),
                Model::ALL[b].name()
            )))?;
        }
    }
    println!(
        "{:>6} {:>10} {:>10} {:>10} {:>10} {:>10} {:>8} {:>8} {:>8} {:>8}",
        "angle",
        "vs volren",
        "vs true3d",
        "rtl:volren",
        "rtl:true3d",
        "rtl:f64",
        "ms rtl",
        "ms f64",
        "ms t3d",
        "ms volr"
    );
    for r in &rows {
        let v = r.values();
        let w = [10, 10, 10, 10, 10, 7, 8, 8, 8, 8];
        let prec = [4, 4, 4, 4, 4, 3, 1, 1, 1, 1];
        let cols: Vec<String> = (0..10)
            .map(|k| format!("{:>w$.p$}", v[k], w = w[k], p = prec[k]))
            .collect();
        println!("{:>6} {}", r.angle, cols.join(" "));
    }
    println!("{}", cube3_sim::experiment::interpolation_headline(&rows));
    println!(
        "wrote {0}/interpolation.csv, interpolation.png{1}",
        out.display(),
        if at45.is_some() {
            ", 45_*.png (images and difference images)"
        } else {
            ""
        }
    );
    Ok(rows)
}

/// The §6.2 experiment; returns its rows (the demo prints the headline).
fn cmd_gradients(out: &Path, size: usize) -> Result<Vec<cube3_sim::experiment::GradientRow>, Fail> {
    if !(8..=512).contains(&size) {
        return Err(Fail(2, format!("--size {size}: allowed 8..=512")));
    }
    use cube3_sim::experiment::{band, gradients_at};
    let dims = [size; 3];
    let vol = cube3_core::volume::builtin::sphere(dims, 8)?;
    let (c, r) = cube3_core::volume::builtin::sphere_geometry(dims);
    let centre = glam::DVec3::from_array(c);
    let threshold = 0.5 * vol.max_value() as f64;
    std::fs::create_dir_all(out).map_err(|e| Fail(2, format!("{}: {e}", out.display())))?;
    let angles: Vec<f64> = (0..=18).map(|k| 5.0 * k as f64).collect();
    let pb = progress_bar(angles.len() as u64, "angles");
    let mut rows = Vec::new();
    let mut maps = Vec::new();
    for &a in &angles {
        let (row, map) = gradients_at(&vol, centre, threshold, a);
        if (30.0..=60.0).contains(&a) {
            maps.push((a, map));
        }
        rows.push(row);
        pb.inc(1);
    }
    pb.finish_and_clear();
    let mut csv = String::from(
        "angle,err6_deg,err26_deg,err10_deg,err6_naive_deg,err26_naive_deg,rtl_err6_deg,rtl_err26_deg,rtl_err10_deg,points,major_axis\n",
    );
    for r in &rows {
        let cols: Vec<String> = r.values().iter().map(|v| format!("{v:.4}")).collect();
        csv += &format!(
            "{},{},{},{}\n",
            r.angle,
            cols.join(","),
            r.points,
            ["x", "y", "z"][r.major]
        );
    }
    cube3_core::write_atomic(&out.join("gradients.csv"), csv.as_bytes())?;
    let mut series: Vec<cube3_sim::plot::Series> = [
        (0, "6-neighbourhood"),
        (1, "26-neighbourhood"),
        (2, "10-neighbourhood"),
    ]
    .iter()
    .map(|&(k, n)| {
        (
            n.to_string(),
            rows.iter().map(|r| (r.angle, r.err_deg[k])).collect(),
        )
    })
    .collect();
    for (k, n) in [(0, "6, slant-blind"), (1, "26, slant-blind")] {
        series.push((
            n.to_string(),
            rows.iter().map(|r| (r.angle, r.naive_deg[k])).collect(),
        ));
    }
    cube3_sim::plot::line_chart(
        &out.join("gradients.png"),
        &format!("ABC gradients vs analytic normal, sphere r={r:.0} in {size}^3"),
        "rotation about the vertical axis (degrees)",
        "mean angular error (degrees)",
        &series,
    )
    .map_err(|e| Fail(2, format!("plot: {e}")))?;
    // Figure 14: rows 10 (top) and 26 (bottom), columns 30..60.
    let cw = maps.iter().map(|m| m.1.size[0]).max().unwrap_or(1);
    let ch = maps.iter().map(|m| m.1.size[1]).max().unwrap_or(1);
    let mut img = cube3_core::image::Rgb::new(cw * maps.len(), ch * 2);
    let grey = [0.25, 0.5, 0.75, 1.0];
    for (col, (_, m)) in maps.iter().enumerate() {
        for (row, k) in [(0usize, 2usize), (1, 1)] {
            for y in 0..m.size[1] {
                for x in 0..m.size[0] {
                    let e = m.err[x + m.size[0] * y][k];
                    if e.is_finite() {
                        img.data[(col * cw + x) + img.width * (row * ch + y)] = [grey[band(e)]; 3];
                    }
                }
            }
        }
    }
    img.save_png(&out.join("gradients_maps.png"))?;
    println!(
        "{:>6} {:>8} {:>8} {:>8} {:>10} {:>10} {:>8} {:>8} {:>8} {:>8} {:>6}",
        "angle",
        "err6",
        "err26",
        "err10",
        "6 blind",
        "26 blind",
        "rtl 6",
        "rtl 26",
        "rtl 10",
        "points",
        "major"
    );
    for r in &rows {
        let w = [8, 8, 8, 10, 10, 8, 8, 8];
        let cols: Vec<String> = r
            .values()
            .iter()
            .zip(w)
            .map(|(v, w)| format!("{v:>w$.3}"))
            .collect();
        println!(
            "{:>6} {} {:>8} {:>6}",
            r.angle,
            cols.join(" "),
            r.points,
            ["x", "y", "z"][r.major]
        );
    }
    println!("{}", cube3_sim::experiment::gradients_headline(&rows));
    println!("wrote {}/gradients.csv, gradients.png, gradients_maps.png (Figure 14: top 10, bottom 26, 30..60 degrees; bands <8.5, <20, <31.5, above)", out.display());
    Ok(rows)
}

fn cmd_hdl_area(out: &Path, work: &Path) -> Result<(), Fail> {
    use cube3_vectors::hdlarea;
    if !hdlarea::yosys_available() {
        return Err(Fail(
            2,
            "yosys is not installed (apt-get install -y yosys)".into(),
        ));
    }
    let configs = hdlarea::default_configs();
    let pb = progress_bar(configs.len() as u64, "synthesizing");
    let mut rows = Vec::new();
    for (k, (m, files, params)) in configs.iter().enumerate() {
        rows.push(hdlarea::synthesize(
            &work.join(format!("{k:02}_{m}")),
            m,
            files,
            params,
        )?);
        pb.inc(1);
    }
    pb.finish_and_clear();
    cube3_core::write_atomic(out, hdlarea::to_csv(&rows).as_bytes())?;
    println!(
        "{:<10} {:<22} {:>8} {:>8} {:>8}",
        "unit", "params", "cells", "LUT4", "carry"
    );
    for r in &rows {
        println!(
            "{:<10} {:<22} {:>8} {:>8} {:>8}",
            r.unit, r.params, r.cells, r.luts, r.carries
        );
    }
    println!(
        "yosys synth_ice40 (no DSP), combinational reference modules -> {}",
        out.display()
    );
    Ok(())
}
