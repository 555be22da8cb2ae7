//! Command-line definitions only: flags are parsed here and resolved into settings by the
//! command modules in `commands/`.
//!
//! Each stage's subcommands sit in their own section, so that stages can grow independently.

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

/// splashlab: dense-suspension droplet impacts, from high-speed video and particle simulation to
/// splash onsets and restored energy.
#[derive(Debug, Parser)]
#[command(name = "splashlab", version, about, long_about = None)]
pub struct Cli {
    /// No progress bars or chatter on stderr (results and errors are still printed).
    #[arg(long, short, global = true)]
    pub quiet: bool,

    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands, in pipeline order.
#[derive(Debug, Subcommand)]
pub enum Command {
    // ---- physics: the ground floor
    /// Dimensionless numbers, contact and lubrication time scales and the time-step limit for a
    /// particle, a liquid and an impact speed.
    Numbers(NumbersArgs),
    // ---- video input
    /// What a recording says about itself: size, frames, rate, bit depth, levels (like ffprobe).
    Info(InfoArgs),
    /// Convert a recording to a 16-bit TIFF stack, a folder of 16-bit PNGs or a .cine file.
    Convert(ConvertArgs),
    // ---- analysis
    /// Analyse one impact recording: centre of mass, h(t), impact speed, E_p/E_k, ejected
    /// particles; writes frames.csv, ejecta.csv, summary.json, overlays, an h(t) plot and
    /// review.html (the frames with what the analysis saw, to check it).
    Analyze(AnalyzeArgs),
    /// Analyse many recordings listed in a manifest, in parallel, into outcomes.csv and an
    /// index.html of the runs' review pages.
    Batch(BatchArgs),
    /// Render a synthetic impact video with known truth (a scene TOML) and its truth table.
    Synth(SynthArgs),
    // ---- simulation
    /// Validate a scene file and print it resolved: materials, dimensionless numbers, effects on
    /// and off with the reasons, the time step and what limits it.
    Check(CheckArgs),
    /// Run a scene: timeseries.csv, summary.json and VTP snapshots in --out.
    Simulate(SimulateArgs),
    // ---- fitting
    /// Splash onsets per particle and liquid from an outcomes table: N_S/N per speed, the
    /// paper's bracket as U*, We_p*, St*, and a logistic fit of P(splash | U) with a 95 % interval.
    Onset(OnsetArgs),
    // ---- sweeps and calibration
    /// Many independent runs from one sweep file: plan them, run a share (here or as a SLURM
    /// array task), collect the results into one table.
    #[command(subcommand)]
    Sweep(SweepCommand),
    /// Fit the capillary parameters α (and s_c) so that the simulated splash onsets match
    /// target onsets (We_p* = 14 at high St by default).
    Calibrate(CalibrateArgs),
    // ---- reports
    /// The comparison report: experiment beside simulation as an HTML page with SVG plots and the
    /// CSV of every plotted series.
    Compare(CompareArgs),
    // ---- studies and demo
    /// What accuracy costs in time: a ladder of settings against a reference, the table and a
    /// plot of error against wall time with the Pareto front.
    Tradeoff(TradeoffArgs),
    /// The main job end to end on data the project ships, written as the comparison report.
    Demo(DemoArgs),
}

// ================================================================ physics

/// `splashlab numbers`.
#[derive(Debug, Args)]
pub struct NumbersArgs {
    /// Particle type from the materials (P1, P2, P3 or a user's own).
    #[arg(long)]
    pub particle: Option<String>,
    /// Liquid from the materials (water, glycerol-85wt, silicone-oil-1055, ...).
    #[arg(long)]
    pub liquid: Option<String>,
    /// Impact speed U (m/s).
    #[arg(long, required_unless_present = "speed_m_s", conflicts_with = "speed_m_s")]
    pub impact_speed_m_s: Option<f64>,
    /// The old name of --impact-speed-m-s, still accepted with a warning.
    #[arg(long, hide = true)]
    pub speed_m_s: Option<f64>,
    /// Wall-drag factor β ∈ [0, 1] for the wall Stokes number.
    #[arg(long, default_value_t = 1.0)]
    pub beta: f64,
    /// Packing fraction φ of the suspension.
    #[arg(long, default_value_t = 0.59)]
    pub phi: f64,
    /// Young's modulus for the contact time (Pa); default: the particle's simulation modulus.
    #[arg(long)]
    pub youngs_pa: Option<f64>,
    /// Particle radius (m), instead of or over the particle type's.
    #[arg(long)]
    pub radius_m: Option<f64>,
    /// Particle density (kg/m³), instead of or over the particle type's.
    #[arg(long)]
    pub density_kg_m3: Option<f64>,
    /// Liquid viscosity (Pa·s), instead of or over the liquid's.
    #[arg(long)]
    pub viscosity_pa_s: Option<f64>,
    /// Liquid surface tension (N/m), instead of or over the liquid's.
    #[arg(long)]
    pub surface_tension_n_m: Option<f64>,
    /// Extra materials file laid over the shipped one.
    #[arg(long)]
    pub materials: Option<PathBuf>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

// ================================================================ video input

/// `splashlab info`.
#[derive(Debug, Args)]
pub struct InfoArgs {
    /// A .cine file, a TIFF stack, a GIF animation or a folder of numbered images.
    pub video: PathBuf,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Output formats of `splashlab convert`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ConvertFormat {
    /// A multi-page 16-bit grey TIFF stack.
    Tiff,
    /// A folder of 16-bit grey PNGs (frame_000000.png, ...) with video.json.
    Png,
    /// Phantom .cine, 16-bit unpacked.
    Cine,
    /// Phantom .cine, packed 10-bit (12-bit values through the camera's table).
    CinePacked10,
}

/// `splashlab convert`.
#[derive(Debug, Args)]
pub struct ConvertArgs {
    /// The recording to read.
    pub video: PathBuf,
    /// Where to write: a .tif/.tiff file gives a TIFF stack, a .cine file a 16-bit .cine,
    /// anything else a folder of PNGs (unless --format says otherwise).
    pub out: PathBuf,
    /// Frames to convert, as 0-based indices: `A..B` (B excluded), `A..=B`, `A..` or `..B`.
    #[arg(long)]
    pub frames: Option<String>,
    /// Map black..white to 0..65535 as the camera software's TIFF export does.
    #[arg(long)]
    pub normalize: bool,
    /// Output format, instead of guessing from OUT's extension.
    #[arg(long, value_enum)]
    pub format: Option<ConvertFormat>,
}

// ================================================================ analysis

/// `splashlab analyze`.
#[derive(Debug, Args)]
pub struct AnalyzeArgs {
    /// The recording: a .cine file, a TIFF stack, or a folder of numbered images.
    pub video: PathBuf,
    /// Which way the camera looks: `side` gives the bounce, `bottom` the splash.
    #[arg(long, value_enum)]
    pub view: splashlab::analysis::View,
    /// Object-space scale (µm per pixel); the file does not carry it.
    #[arg(long)]
    pub scale_um_per_px: f64,
    /// Frame rate (frames/s), over the file's.
    #[arg(long)]
    pub fps: Option<f64>,
    /// Side views: the first image row of the plate (found from the background if not given).
    #[arg(long)]
    pub plate_row: Option<u32>,
    /// Threshold as a relative darkness in (0, 1): a pixel belongs to an object where it is at
    /// least this fraction darker than the background (default: Otsu's method, 16-bit).
    #[arg(long)]
    pub threshold: Option<f64>,
    /// Centre of mass weighting.
    #[arg(long, value_enum, default_value_t = splashlab::analysis::CentroidMode::Area)]
    pub centroid: splashlab::analysis::CentroidMode,
    /// Analyse only this region, X0,Y0,X1,Y1 in pixels (ends excluded): one drop of several in
    /// view. Without it the analysis follows the drop that reaches the plate.
    #[arg(long)]
    pub roi: Option<splashlab::analysis::Roi>,
    /// The background from an image of the empty scene (PNG, TIFF, BMP, JPEG, or a recording whose
    /// per-pixel median is taken). Default: the recording's empty leading frames, or else its own
    /// frames, in which a moving drop covers each pixel only for a while.
    #[arg(long, conflicts_with = "background_frames")]
    pub background: Option<PathBuf>,
    /// The background from frames A..B of the recording (0-based, B excluded), known to be empty.
    #[arg(long, value_name = "A..B")]
    pub background_frames: Option<String>,
    /// Write an overlay PNG every N frames (0: only at the events).
    #[arg(long, default_value_t = 10)]
    pub overlay_every: usize,
    /// Particle type from the materials, for the droplet's potential energy (alone: a dry drop,
    /// air between the grains).
    #[arg(long)]
    pub particle: Option<String>,
    /// Liquid from the materials, for the droplet's potential energy (alone: a drop of liquid).
    #[arg(long)]
    pub liquid: Option<String>,
    /// Packing fraction φ of the suspension, for the droplet's potential energy.
    #[arg(long, default_value_t = 0.59)]
    pub phi: f64,
    /// Drop radius (m) for the droplet's potential energy (default: from its area in the video).
    #[arg(long)]
    pub drop_radius_m: Option<f64>,
    /// Extra materials file laid over the shipped one.
    #[arg(long)]
    pub materials: Option<PathBuf>,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
}

/// The manifest's columns, for `batch --help` (the full table: docs/tables.md).
const BATCH_MANIFEST_HELP: &str = "\
Manifest columns (a header row, any order; empty cells mean not given):
  video             required: the recording, relative to the manifest's folder or absolute
  view              required: side or bottom
  scale_um_per_px   required: object-space scale (µm/px)
  run_id            a unique name for the run (default: the video's file stem; two rows with the
                    same stem need run_id, and are refused before any run without it)
  fps               frame rate (frames/s), when the file has none or it is wrong
  particle, liquid  names from the materials (P1, P2, P3, water, silicone-oil-1055, ...); onset
                    groups runs by them, so give them (or the numbers below) for every row
  radius_m, particle_density_kg_m3, viscosity_pa_s, surface_tension_n_m, liquid_density_kg_m3
                    numbers over the named particle's and liquid's
  packing_fraction  φ for the droplet's E_p (default 0.59)
  impact_speed_m_s  U where the view cannot measure it (bottom views), e.g. from the release height
  plate_row, threshold, roi, background, background_frames
                    as analyze's --plate-row, --threshold, --roi, --background, --background-frames

Run ids: a row's `run_id` cell, else its video's file stem (films/p2_1.cine is p2_1). Two rows
with the same id are refused, naming both lines.

Checked before any run: a row whose recording (or background image) does not exist or whose
value is not valid is refused (exit 2, every such row named, nothing run). A row that lacks what
onset and compare need (a particle and a liquid with their numbers, an impact speed for a bottom
view) is analysed, with a warning first.

Example:
  run_id,video,view,scale_um_per_px,particle,liquid
  p2-w-1,films/p2_water_1.cine,side,20,P2,water";

/// `splashlab batch`.
#[derive(Debug, Args)]
#[command(after_long_help = BATCH_MANIFEST_HELP)]
pub struct BatchArgs {
    /// Manifest CSV: one row per recording (its columns: `splashlab batch --help`).
    pub manifest: PathBuf,
    /// Output folder: outcomes.csv, index.html, runs/RUN_ID/, and the cache that lets a rerun
    /// skip unchanged runs.
    #[arg(long)]
    pub out: PathBuf,
    /// Extra materials file laid over the shipped one.
    #[arg(long)]
    pub materials: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
}

/// `splashlab synth`.
#[derive(Debug, Args)]
pub struct SynthArgs {
    /// Scene TOML: a `[camera]` table (the synthetic camera) and a `[drop]` table (the
    /// ballistic drop and its outcome).
    pub scene: PathBuf,
    /// Output folder: the video, truth.csv and the scene as used.
    #[arg(long)]
    pub out: PathBuf,
    /// Video format: cine (16-bit), cine-packed10, tiff or png (a folder of PNGs).
    #[arg(long, default_value = "tiff")]
    pub format: String,
    /// Override a scene field, e.g. `--set drop.impact_speed_m_s=0.8` (repeatable).
    #[arg(long = "set")]
    pub set: Vec<String>,
}

// ================================================================ simulation

/// `splashlab check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Override a scene field by its dotted path, e.g. --set drop.impact_speed_m_s=2 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Extra materials file laid over the shipped one.
    #[arg(long)]
    pub materials: Option<PathBuf>,
    /// Print the resolved scene as JSON.
    #[arg(long)]
    pub json: bool,
    /// Accept a scene larger than this machine seems able to run (memory, or more than 30 days
    /// of steps): the same as --set run.allow_huge=true.
    #[arg(long)]
    pub allow_huge: bool,
}

/// `splashlab simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Output folder, replaced whole in one step when the run succeeded (an existing one must hold
    /// an earlier run's summary.json or be empty).
    #[arg(long)]
    pub out: PathBuf,
    /// Override a scene field by its dotted path, e.g. --set liquid.viscosity_pa_s=0.5 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Accept a scene larger than this machine seems able to run (memory, or more than 30 days
    /// of steps): the same as --set run.allow_huge=true.
    #[arg(long)]
    pub allow_huge: bool,
    /// Worker threads (default: one per core); results are the same for any count.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Extra materials file laid over the shipped one.
    #[arg(long)]
    pub materials: Option<PathBuf>,
    /// PNG pictures (particles coloured by vertical velocity, clipped at ±0.1 U₀) at these times,
    /// comma-separated, in t/t₀ (`0.5,1,2.5`) or in seconds with an `s` suffix (`2e-5s`); written
    /// to OUT/pictures/.
    #[arg(long, value_name = "LIST")]
    pub snapshot_times: Option<String>,
    /// Film the run through the synthetic camera: OUT/render.cine (or --render-file) and
    /// OUT/render_truth.csv, with free-fall frames before the impact so `splashlab analyze` can
    /// read it.
    #[arg(long, value_enum)]
    pub render: Option<splashlab::view::View>,
    /// Frame rate of the film (frames/s).
    #[arg(long, default_value_t = 6200.0)]
    pub render_fps: f64,
    /// Scale of the film (µm per pixel).
    #[arg(long, default_value_t = 20.0)]
    pub render_um_per_px: f64,
    /// File name of the film in OUT: .cine (16-bit), .tif (TIFF stack) or a folder of PNGs.
    #[arg(long, default_value = "render.cine")]
    pub render_file: String,
}

// ================================================================ fitting

/// `splashlab onset`.
#[derive(Debug, Args)]
pub struct OnsetArgs {
    /// The outcomes table (`splashlab batch` writes it): one row per run.
    pub outcomes: PathBuf,
    /// Output folder: onsets.csv, probabilities.csv, one plot (SVG + CSV) per particle and liquid.
    #[arg(long)]
    pub out: PathBuf,
    /// Runs whose speeds are within this relative tolerance of a level's slowest run count as one
    /// speed level.
    #[arg(long, default_value_t = 0.03)]
    pub speed_tolerance: f64,
    /// Origin of the runs for plot labels when the table has no `origin` column: `measured`, or
    /// `synthetic` for runs analysed from the synthetic camera.
    #[arg(long, default_value = "measured")]
    pub origin: String,
}

// ================================================================ sweeps and calibration

/// `splashlab sweep ...`.
#[derive(Debug, Subcommand)]
pub enum SweepCommand {
    /// Validate a sweep file and write the manifest of its cases (DIR/manifest.json).
    Plan(SweepPlanArgs),
    /// Run the unfinished cases of a planned sweep (one share with --shard, or the SLURM array
    /// task's share when SLURM_ARRAY_TASK_ID is set; all cases on all cores otherwise).
    Run(SweepRunArgs),
    /// Merge the finished cases into DIR/results.csv; fails naming any missing or failed case.
    Collect(SweepCollectArgs),
    /// Measure the simulated splash onset of a calibration file's scene at a given α and s_c.
    Onset(SweepOnsetArgs),
    /// The restored energy and bounces of a finished simulator sweep, point by point over the
    /// seeds (median, range, bounced runs, D/d): OUT/NAME.csv and a plot against --x, OUT/NAME.svg.
    Map(SweepMapArgs),
}

/// `splashlab sweep plan`.
#[derive(Debug, Args)]
pub struct SweepPlanArgs {
    /// The sweep file (TOML).
    pub sweep: PathBuf,
    /// The sweep folder to create.
    #[arg(long)]
    pub out: PathBuf,
}

/// `splashlab sweep run`.
#[derive(Debug, Args)]
pub struct SweepRunArgs {
    /// The sweep folder (made by `sweep plan`).
    pub dir: PathBuf,
    /// Run share I of N (I from 0): the cases at positions I, I+N, I+2N, ...
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Cases at once (default: one per core).
    #[arg(long)]
    pub jobs: Option<usize>,
}

/// `splashlab sweep collect`.
#[derive(Debug, Args)]
pub struct SweepCollectArgs {
    /// The sweep folder.
    pub dir: PathBuf,
}

/// `splashlab sweep map`.
#[derive(Debug, Args)]
pub struct SweepMapArgs {
    /// The sweep folder (every planned case finished).
    pub dir: PathBuf,
    /// The swept parameter on the plot's x axis (a dotted scene path, e.g. liquid.stokes); the
    /// other parameters make one line each.
    #[arg(long)]
    pub x: String,
    /// Output folder (other files in it stay).
    #[arg(long)]
    pub out: PathBuf,
    /// File name stem: OUT/NAME.csv and OUT/NAME.svg.
    #[arg(long, default_value = "bounce_map")]
    pub name: String,
    /// The plot's title (default: the base scene's file name and the sweep folder's name).
    #[arg(long)]
    pub title: Option<String>,
}

/// `splashlab sweep onset`.
#[derive(Debug, Args)]
pub struct SweepOnsetArgs {
    /// A calibration file (its scene, We_p values, seeds and first target are used).
    pub calibration: PathBuf,
    /// Bridge strength α.
    #[arg(long)]
    pub alpha: f64,
    /// Bridge rupture distance s_c / r_p (default: the file's s_c_over_r).
    #[arg(long)]
    pub s_c_over_r: Option<f64>,
    /// Which target's condition (0 = the first).
    #[arg(long, default_value_t = 0)]
    pub target: usize,
    /// Output folder: the sweep, onset.json and onset.csv.
    #[arg(long)]
    pub out: PathBuf,
    /// Cases at once (default: one per core).
    #[arg(long)]
    pub jobs: Option<usize>,
}

/// `splashlab calibrate`.
#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// The calibration file (TOML).
    pub calibration: PathBuf,
    /// Output folder: calibration.json, trace.csv, convergence.svg, evaluations/.
    #[arg(long)]
    pub out: PathBuf,
    /// Cases at once on this machine (default: one per core).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Run each evaluation's cases as a SLURM array of this many tasks (sbatch --wait).
    #[arg(long, value_name = "TASKS")]
    pub slurm: Option<usize>,
    /// Extra argument for sbatch (repeatable), e.g. --sbatch-arg=--partition=short.
    #[arg(long = "sbatch-arg", allow_hyphen_values = true)]
    pub sbatch_args: Vec<String>,
}

// ================================================================ reports

/// `splashlab compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// The outcomes table of the experiment (or of analysed synthetic-camera videos).
    #[arg(long)]
    pub experiment: PathBuf,
    /// Onsets from `splashlab onset`; computed from the outcomes when not given.
    #[arg(long)]
    pub onsets: Option<PathBuf>,
    /// Simulation run folders or sweep folders (run folders one or two levels down).
    #[arg(long, num_args = 1.., required = true)]
    pub simulation: Vec<PathBuf>,
    /// A calibration result (`calibration.json`) to show with the report.
    #[arg(long)]
    pub calibration: Option<PathBuf>,
    /// Analysis run folders (`splashlab analyze` output with frames.csv) whose h(t) is shown.
    #[arg(long, num_args = 1..)]
    pub analysis: Vec<PathBuf>,
    /// Origin of the experiment's rows when the table has no `origin` column: `measured`, or
    /// `synthetic` for the synthetic camera. Synthetic data are never labelled measured.
    #[arg(long, default_value = "measured")]
    pub experiment_origin: String,
    /// Simulated runs whose h(t) and energy budget are shown (folder names); default: up to
    /// three spread over St.
    #[arg(long, num_args = 1..)]
    pub show: Vec<String>,
    /// Packing fraction φ for the bouncing bounds.
    #[arg(long, default_value_t = 0.59)]
    pub phi: f64,
    /// Output folder: index.html, plots (SVG) and their data (CSV).
    #[arg(long)]
    pub out: PathBuf,
}

// ================================================================ studies and demo

/// `splashlab tradeoff`.
#[derive(Debug, Args)]
pub struct TradeoffArgs {
    /// A scene whose numerics ladder to run (tradeoff.csv, tradeoff.svg); without it only the
    /// analysis ladder runs.
    pub scene: Option<PathBuf>,
    /// Override a scene field for every run of the ladder (dotted path, as for `simulate`), for
    /// example a smaller drop or a shorter run to keep the ladder quick.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Output folder: tradeoff.csv and tradeoff.svg (with a scene), analysis_tradeoff.csv and
    /// analysis_tradeoff.svg (each plot with its CSV).
    #[arg(long)]
    pub out: PathBuf,
    /// Noise seeds of the synthetic-camera videos of the analysis ladder (errors are means over
    /// them).
    #[arg(long, value_delimiter = ',', default_values_t = [1u64, 2, 3])]
    pub seeds: Vec<u64>,
}

/// `splashlab demo`.
#[derive(Debug, Args)]
pub struct DemoArgs {
    /// Output folder for the report (index.html) and the inputs it was made from.
    #[arg(long, default_value = "reports/demo")]
    pub out: PathBuf,
}
