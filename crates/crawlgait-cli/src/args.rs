//! Command-line flags. Angles are typed in degrees here and converted once, in the commands.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

use crate::config::{ColladaUpAxis, ElbowDistanceSetting};

/// Design, optimize, check and export "Projected Profile" crawl gaits for humanoid robots.
#[derive(Debug, Parser)]
#[command(name = "crawlgait", version, about, long_about = None)]
pub struct Cli {
    /// No progress bars (they are drawn only when standard error is a terminal anyway).
    #[arg(long, global = true)]
    pub quiet: bool,
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Describe a robot model: joints, limits, mass, centre of mass, frames.
    Robot(RobotArgs),
    /// Draft a robot profile from a robot's URDF (legs, arms, pitch joints, contact points) for
    /// you to review.
    Profile(ProfileArgs),
    /// Build the pseudo-static torque table over the (theta3, theta4, alpha) grid, or compare two.
    Table(TableCommand),
    /// Optimize the closed-chain phase: nominal and optimized torque cost and violations.
    Optimize(OptimizeCommand),
    /// The main job: table, optimization and outputs into a folder, with a summary.
    Run(Box<RunCommand>),
    /// Compute one full-body closed-chain crawl pose from (theta3, theta4, alpha).
    Pose(PoseArgs),
    /// Measure the speed of the pipeline's stages on this machine.
    Bench(BenchCommand),
    /// The whole crawl cycle from a gait file, checked frame by frame and exported.
    Gait(GaitCommand),
    /// Play a motion file on the robot in the physics engine and measure it.
    Simulate(SimulateCommand),
    /// How far claimed joint torques at one pose are from every statically consistent torque
    /// vector (gravity balanced by contact forces within their friction cones).
    Statics(StaticsArgs),
    /// Write the HTML report of a run folder (one self-contained file, no network).
    Report(ReportCommand),
    /// Map where the robot's closed chain is feasible over (theta3, theta4, alpha) and the
    /// toe-to-elbow distance, and suggest a grid and distance for it.
    Feasibility(FeasibilityArgs),
}

/// `crawlgait feasibility`.
#[derive(Debug, Args)]
pub struct FeasibilityArgs {
    /// The robot.
    #[command(flatten)]
    pub robot: RobotChoice,
    /// The robot profile: `nao` (embedded) or a path to a TOML file (default nao for the
    /// embedded Nao; required for a URDF path).
    #[arg(long, value_name = "nao|PATH.toml")]
    pub profile: Option<String>,
    /// Grid spacing of theta3, theta4 and alpha in degrees (0.5 to 30, default 5).
    #[arg(long, value_name = "DEG", default_value_t = 5.0)]
    pub step: f64,
    /// The least feasible share of the suggested grid box (0 to 1, default 0.95).
    #[arg(long, value_name = "S", default_value_t = 0.95)]
    pub min_share: f64,
    /// Map this toe-to-elbow distance only (m), instead of searching the most feasible one.
    #[arg(long, value_name = "M")]
    pub elbow_distance: Option<f64>,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Also write the output to this file.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// The physics settings a user may change (the rest are in `crawlgait_sim::SimSettings`, with
/// their defaults and sources).
#[derive(Debug, Args, Clone, Default)]
pub struct PhysicsArgs {
    /// Motor torque limits are this multiple of the URDF effort (default 1).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub effort_scale: Option<f64>,
    /// Engine time step in seconds (default 0.001).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub time_step: Option<f64>,
    /// The engine's servo stiffness per N m of effort (1/rad, default 20): to play a motion
    /// on servos stiffer or softer than its targets were made for (`--servo-gain`).
    #[arg(long, value_name = "G", allow_negative_numbers = true)]
    pub engine_servo_gain: Option<f64>,
    /// The engine's solver iterations per step (1 to 100, default 4: rapier's substeps, each of
    /// which rebuilds the robot's mass matrix). Fewer run faster and less accurately (README,
    /// "Speed of the engine").
    #[arg(long, value_name = "N")]
    pub solver_iterations: Option<usize>,
    /// Rotor inertia added to every joint (kg m^2, default 0, at most 1): a geared motor's
    /// reflected inertia, which URDFs leave out. The engine needs it for a URDF whose joint moves
    /// no mass (Romeo's hand joints drive finger links without `<inertial>`).
    #[arg(long, value_name = "KG_M2", allow_negative_numbers = true)]
    pub armature: Option<f64>,
}

/// `crawlgait simulate`.
#[derive(Debug, Args)]
pub struct SimulateCommand {
    /// The robot.
    #[command(flatten)]
    pub robot: RobotChoice,
    /// A robot profile whose frames and collision shapes complete the robot's model (needed
    /// for a URDF whose collision meshes are not shipped, e.g. the official Nao URDF with
    /// `--profile nao`).
    #[arg(long, value_name = "nao|PATH.toml")]
    pub profile: Option<String>,
    /// The motion: a crawlgait trajectory JSON file (`cycle.json` of `crawlgait run`, or
    /// `crawlgait gait --format json`).
    #[arg(long, value_name = "FILE")]
    pub motion: PathBuf,
    /// Cycles to play (default 20).
    #[arg(long, value_name = "N")]
    pub cycles: Option<usize>,
    /// Friction coefficient of the floor and the robot: one value or a comma-separated list,
    /// each simulated (in parallel) and reported (default 0.4,0.7,1.0).
    #[arg(long, value_name = "MU[,MU...]")]
    pub friction: Option<String>,
    /// Physics settings.
    #[command(flatten)]
    pub physics: PhysicsArgs,
    /// Write the measurements (every run) to this JSON file.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Print the measurements as JSON instead of a summary.
    #[arg(long)]
    pub json: bool,
}

/// `crawlgait report`.
#[derive(Debug, Args)]
pub struct ReportCommand {
    /// The folder `crawlgait run` wrote.
    #[arg(long, value_name = "DIR")]
    pub run: PathBuf,
    /// The report file (default DIR/report.html).
    #[arg(long, value_name = "FILE.html")]
    pub out: Option<PathBuf>,
    /// Cycles the animation and the torso path show one after another (1 to 20).
    #[arg(long, default_value_t = 3)]
    pub cycles: usize,
}

/// Grid and statics settings of the torque table.
#[derive(Debug, Args, Clone, Default)]
pub struct TableArgs {
    /// theta3 axis MIN:MAX:STEP in degrees (default -5:45:2.5, the seed's Table 1).
    #[arg(long, allow_hyphen_values = true)]
    pub theta3: Option<String>,
    /// theta4 axis MIN:MAX:STEP in degrees (default -30:15:2.5).
    #[arg(long, allow_hyphen_values = true)]
    pub theta4: Option<String>,
    /// alpha axis MIN:MAX:STEP in degrees (default -90:-30:2.5).
    #[arg(long, allow_hyphen_values = true)]
    pub alpha: Option<String>,
    /// Friction coefficient of every contact (default 0.5).
    #[arg(long, allow_negative_numbers = true)]
    pub friction: Option<f64>,
    /// Joint weights of the torque objective, `JOINT=W,JOINT=W` (default: the seed's 1, 1, 1, 5 for
    /// ankle, knee, hip, shoulder pitch; see the statics module for the others).
    #[arg(long)]
    pub weights: Option<String>,
}

/// `crawlgait table`.
#[derive(Debug, Args)]
pub struct TableCommand {
    /// The robot.
    #[command(flatten)]
    pub model: CrawlModelChoice,
    /// Grid and statics.
    #[command(flatten)]
    pub table: TableArgs,
    /// Output file: `.csv` (for people) or `.bin` (compact, loads back bit-exactly).
    #[arg(long, default_value = "crawlgait-table.csv")]
    pub out: PathBuf,
    /// Compare two tables (ours or the thesis's V-REP format) instead of building one: B's
    /// torques by their distance to the statically consistent set at B's own poses under each
    /// sign convention (with --robot, --friction as for building), then value by value, then
    /// each table's optimum on the other's.
    #[arg(long, num_args = 2, value_names = ["A", "B"])]
    pub compare: Option<Vec<PathBuf>>,
    /// How the torques are found: `quasi-static` (default: the minimum-effort balance of
    /// gravity by the contacts) or `settle` (the thesis's method: each pose held on the floor by
    /// the servos in the physics engine for 1 s, about 1 s of CPU a pose; give a coarse grid),
    /// compared with the quasi-static table on the same grid.
    #[arg(
        long,
        default_value = "quasi-static",
        value_name = "quasi-static|settle"
    )]
    pub method: String,
}

/// The gait and cost settings.
#[derive(Debug, Args, Clone)]
pub struct GaitArgs {
    /// Spline parameterization: seed12 (the seed's), code9 (the original code's) or spline.
    #[arg(long, default_value = "seed12")]
    pub parameterization: String,
    /// alpha at the start of the closed-chain phase (deg; default the profile's stroke: the
    /// Nao's -45 deg, since the seed's -30 deg puts its AnklePitch beyond its limit for every
    /// (theta3, theta4) of the table: see the README).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub alpha_start: Option<f64>,
    /// alpha at the end (deg; default the profile's stroke: the Nao's -88 deg, since the seed's
    /// -90 deg needs ElbowRoll beyond its -88.5 deg limit).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub alpha_end: Option<f64>,
    /// Duration T of the closed-chain phase (s).
    #[arg(long, default_value_t = 1.0)]
    pub duration: f64,
    /// Samples of the trapezoidal rule over [0, T].
    #[arg(long, default_value_t = 101)]
    pub samples: usize,
    /// K, the knots per angle of the spline parameterization (2 to 64; the others ignore it).
    #[arg(long, default_value_t = 5, allow_negative_numbers = true)]
    pub knots: usize,
    /// Weights, C_v and the joint-limit indicator.
    #[command(flatten)]
    pub cost: CostFlags,
}

/// The cost's weights and indicators, shared by `optimize` and `run` (unset: the defaults, or
/// for `run` the config file's values).
#[derive(Debug, Args, Clone)]
pub struct CostFlags {
    /// Cost weights of the ankle, knee, hip and shoulder pitch squared torques, `A,K,H,S`
    /// (default the seed's 1,1,1,5).
    #[arg(long, value_name = "A,K,H,S", allow_hyphen_values = true)]
    pub torque_weights: Option<String>,
    /// C_v, the cost penalty per second of violation (default 1e5).
    #[arg(long, allow_negative_numbers = true)]
    pub violation_constant: Option<f64>,
    /// Whether every joint must stay within its URDF limits in the cost (default true).
    #[arg(long, value_name = "true|false")]
    pub joint_limits: Option<bool>,
}

/// `crawlgait optimize`.
#[derive(Debug, Args)]
pub struct OptimizeCommand {
    /// The robot.
    #[command(flatten)]
    pub model: CrawlModelChoice,
    /// Grid and statics (when the table is built).
    #[command(flatten)]
    pub table: TableArgs,
    /// Gait and cost.
    #[command(flatten)]
    pub gait: GaitArgs,
    /// A torque table file (ours, CSV or binary, or the thesis's V-REP format); default: build ours.
    /// Also `--table FILE`.
    #[arg(long = "table-file", visible_alias = "table", value_name = "FILE")]
    pub table_file: Option<PathBuf>,
    /// ga (MATLAB ga's defaults, the seed's) or cmaes.
    #[arg(long, default_value = "cmaes")]
    pub optimizer: String,
    /// RNG seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Stop after about this many cost evaluations (the GA usually stops earlier by its own rule;
    /// CMA-ES with IPOP restarts would otherwise run to millions).
    #[arg(long, default_value_t = 200_000)]
    pub max_evaluations: u64,
    /// The GA's population (default 200, MATLAB's for more than 5 variables) or CMA-ES's lambda
    /// for its first run (default 4 + floor(3 ln n), doubled at each restart); 2 to 1000000 for
    /// the GA, 2 to 1000 for CMA-ES.
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    pub population: Option<usize>,
    /// CMA-ES's initial step size, a fraction of each parameter's range in [1e-9, 1] (default 0.3);
    /// cmaes only.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub sigma0: Option<f64>,
    /// Write the gait (spline parameters, sampled trajectory, history) to this JSON file.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// `crawlgait run`. Every setting is an `Option` here: unset flags leave the value of the config
/// file (or the default) alone. Each flag's key is in `crate::config::FLAG_KEYS`.
#[derive(Debug, Args)]
pub struct RunCommand {
    /// Settings file (TOML; see examples/crawlgait.toml). Flags given override its keys.
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
    /// An embedded robot name (`nao`) or a path to a URDF file (default nao).
    #[arg(long)]
    pub robot: Option<String>,
    /// Whether to replace each physically invalid inertia tensor of the URDF by the nearest
    /// valid one (default false; see `crawlgait robot --help`).
    #[arg(long, value_name = "true|false")]
    pub repair_inertia: Option<bool>,
    /// Whether a link whose collision meshes cannot be found or read gets the box of its mass
    /// and inertia (default false).
    #[arg(long, value_name = "true|false")]
    pub shapes_from_inertia: Option<bool>,
    /// What a COLLADA collision mesh's <up_axis> does (default ignore; see `crawlgait robot
    /// --help`).
    #[arg(long, value_enum)]
    pub collada_up_axis: Option<ColladaUpAxis>,
    /// The robot profile: `nao` (embedded) or a path to a TOML file. Defaults to `nao` for the
    /// embedded Nao; required when --robot is a URDF path.
    #[arg(long, value_name = "nao|PATH.toml")]
    pub profile: Option<String>,
    /// Horizontal toe-to-elbow distance d_e in metres, `auto` (the default): searched with the
    /// gait, each candidate with its own table, or `middle`: the middle of the interval over
    /// which every Table 1 pose closes with its joints above the floor (see `crawlgait pose` for
    /// the body's clearance there).
    #[arg(long, value_name = "M|auto|middle", allow_negative_numbers = true)]
    pub elbow_distance: Option<ElbowDistanceSetting>,
    /// Grid and statics.
    #[command(flatten)]
    pub table: TableArgs,
    /// Spline parameterization: seed12 (the seed's, default), code9 (the original code's) or
    /// spline.
    #[arg(long)]
    pub parameterization: Option<String>,
    /// alpha at the start of the closed-chain phase (deg, default -45). The seed's -30 deg puts
    /// the Nao's AnklePitch beyond its limit for every (theta3, theta4) of the table.
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub alpha_start: Option<f64>,
    /// alpha at the end (deg, default -88); the seed's -90 deg needs ElbowRoll beyond its
    /// -88.5 deg limit.
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub alpha_end: Option<f64>,
    /// Duration T of the closed-chain phase (s, default 1).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Samples of the trapezoidal rule over [0, T] (default 101).
    #[arg(long)]
    pub samples: Option<usize>,
    /// K, the knots per angle of the spline parameterization (default 5; 2 to 64).
    #[arg(long, allow_negative_numbers = true)]
    pub knots: Option<usize>,
    /// Weights, C_v and the joint-limit indicator.
    #[command(flatten)]
    pub cost: CostFlags,
    /// ga or cmaes (default cmaes).
    #[arg(long)]
    pub optimizer: Option<String>,
    /// RNG seed (default 1).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Stop the optimizer after about this many cost evaluations (default 100000).
    #[arg(long)]
    pub max_evaluations: Option<u64>,
    /// The GA's population (default 200) or CMA-ES's lambda for its first run (default
    /// 4 + floor(3 ln n)); 2 to 1000000 (GA) or 1000 (CMA-ES).
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    pub population: Option<usize>,
    /// CMA-ES's initial step size, a fraction of each parameter's range in [1e-9, 1] (default
    /// 0.3); cmaes only.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub sigma0: Option<f64>,
    /// Duration of the closed-chain stroke in the cycle (s; default the parameterization's T).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub stroke_duration: Option<f64>,
    /// Duration of the whole cycle (s; default forward distance / target speed).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub cycle_duration: Option<f64>,
    /// Speed the default cycle duration aims at (m/s, default 0.0435).
    #[arg(long, value_name = "M_S", allow_negative_numbers = true)]
    pub target_speed: Option<f64>,
    /// Sample rate of the cycle and its exports (Hz, default 50: NAOqi's motion loop).
    #[arg(long, value_name = "HZ", allow_negative_numbers = true)]
    pub rate: Option<f64>,
    /// How high toes and forearms are lifted when they move (m, default 0.02).
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub lift_clearance: Option<f64>,
    /// The shortest segment besides the stroke (s, default 0.3).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub min_segment: Option<f64>,
    /// Whether to slow a segment whose joints would exceed their velocity limits (default true).
    #[arg(long, value_name = "true|false")]
    pub respect_velocity_limits: Option<bool>,
    /// Whether to slow a segment whose torques with inertia would exceed the effort limits
    /// (default true).
    #[arg(long, value_name = "true|false")]
    pub respect_torque_limits: Option<bool>,
    /// The height the resting poses should stay within (m, default 0.22: the Nao's profile
    /// limit); the resting poses within it are preferred.
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub max_height: Option<f64>,
    /// The servo stiffness per N m of effort (1/rad) the exported joint targets are made for:
    /// each motor is sent its planned angle plus its planned torque over this times its effort,
    /// so that it sags onto the plan (default 20, crawlgait-sim's servo; 0 sends the planned
    /// angles).
    #[arg(long, value_name = "G", allow_negative_numbers = true)]
    pub servo_gain: Option<f64>,
    /// Export formats, comma-separated: json, csv, naoqi, ros2, webots (default all).
    #[arg(long, value_name = "F,F")]
    pub formats: Option<String>,
    /// Number of cycles exported (default 1).
    #[arg(long)]
    pub cycles: Option<usize>,
    /// Output folder (default: a new `crawlgait-out-N` folder in the working directory).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Skip the physics check (by default the cycle is played in the engine and `sim.json`
    /// written).
    #[arg(long)]
    pub no_simulate: bool,
    /// Cycles the physics check plays (default 20).
    #[arg(long, value_name = "N")]
    pub sim_cycles: Option<usize>,
    /// The physics check's frictions, one or a comma-separated list (default 0.4,0.7,1.0).
    #[arg(long, value_name = "MU[,MU...]")]
    pub sim_friction: Option<String>,
    /// The physics check's settings.
    #[command(flatten)]
    pub physics: PhysicsArgs,
    /// Do not write `report.html` (`crawlgait report --run DIR` writes it later).
    #[arg(long)]
    pub no_report: bool,
}

/// Which robot to load.
#[derive(Debug, Args, Clone)]
pub struct RobotChoice {
    /// An embedded robot name (`nao`) or a path to a URDF file.
    #[arg(long, default_value = "nao")]
    pub robot: String,
    /// Replace each physically invalid inertia tensor of the URDF by the nearest valid one (a
    /// note states each change); without it such a tensor is a note, and an error where a result
    /// depends on it (simulation, the torque check with inertia).
    #[arg(long)]
    pub repair_inertia: bool,
    /// Give a link whose collision meshes cannot be found or read the box of its mass and
    /// inertia (a note names each).
    #[arg(long)]
    pub shapes_from_inertia: bool,
    /// What a COLLADA collision mesh's <up_axis> does: `ignore` (the default, as rviz, Pinocchio
    /// and Gazebo read meshes) or `z-up` (rotated so the declared up axis is +z; example-robot-data's
    /// iCub meshes need it).
    #[arg(long, value_enum, default_value_t = ColladaUpAxis::Ignore)]
    pub collada_up_axis: ColladaUpAxis,
}

/// `crawlgait robot`.
#[derive(Debug, Args)]
pub struct RobotArgs {
    /// The robot.
    #[command(flatten)]
    pub robot: RobotChoice,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Also write the output to this file.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// `crawlgait profile`.
#[derive(Debug, Args)]
pub struct ProfileArgs {
    /// The robot.
    #[command(flatten)]
    pub robot: RobotChoice,
    /// Print the draft and its findings as JSON instead of the profile's TOML.
    #[arg(long)]
    pub json: bool,
    /// Write the output to this file (atomically) instead of printing it.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

/// Which crawl model: the robot, its profile and the toe-to-elbow distance.
#[derive(Debug, Args, Clone)]
pub struct CrawlModelChoice {
    /// The robot.
    #[command(flatten)]
    pub robot: RobotChoice,
    /// The robot profile: `nao` (embedded) or a path to a TOML file. Defaults to `nao` for the
    /// embedded Nao; required when --robot is a URDF path.
    #[arg(long, value_name = "nao|PATH.toml")]
    pub profile: Option<String>,
    /// Horizontal toe-to-elbow distance d_e in metres. Default: the middle of the interval over
    /// which every pose of the profile's `[grid]` (the Nao's: the seed's Table 1, theta3
    /// -5..45, theta4 -30..15, alpha -90..-30 deg, step 2.5) closes with its joints above the
    /// floor (on the Nao no d_e keeps every collision shape out of the floor: `crawlgait pose`
    /// says how deep), or, for a profile without a grid, the d_e its feasibility map suggests;
    /// `middle` says so explicitly. `optimize` also takes `auto`: the distance searched with the
    /// gait, each candidate with its own table (the default of `crawlgait run`).
    #[arg(long, value_name = "M|middle", allow_negative_numbers = true)]
    pub elbow_distance: Option<ElbowDistanceSetting>,
}

/// The closed-chain pose parameters, in degrees.
#[derive(Debug, Clone, Copy)]
pub struct PoseAnglesDeg {
    /// Knee planar angle theta3 in degrees, in [-180, 180].
    pub theta3_deg: f64,
    /// Hip planar angle theta4 in degrees, in [-180, 180].
    pub theta4_deg: f64,
    /// Humerus angle below the floor alpha in degrees, in [-180, 0).
    pub alpha_deg: f64,
}

/// How a command reports: text or JSON, on stdout and optionally to a file.
#[derive(Debug, Args, Clone)]
pub struct OutputChoice {
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Also write the output to this file.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

/// `crawlgait pose`.
#[derive(Debug, Args)]
pub struct PoseArgs {
    /// Knee planar angle theta3 in degrees, in [-180, 180].
    #[arg(
        long = "theta3",
        value_name = "DEG",
        allow_negative_numbers = true,
        required_unless_present = "batch",
        conflicts_with = "batch"
    )]
    pub theta3_deg: Option<f64>,
    /// Hip planar angle theta4 in degrees, in [-180, 180].
    #[arg(
        long = "theta4",
        value_name = "DEG",
        allow_negative_numbers = true,
        required_unless_present = "batch",
        conflicts_with = "batch"
    )]
    pub theta4_deg: Option<f64>,
    /// Humerus angle below the floor alpha in degrees, in [-180, 0).
    #[arg(
        long = "alpha",
        value_name = "DEG",
        allow_negative_numbers = true,
        required_unless_present = "batch",
        conflicts_with = "batch"
    )]
    pub alpha_deg: Option<f64>,
    /// Pose many: read one `theta3, theta4, alpha[, d_e]` per line (degrees, and metres for the
    /// optional elbow distance; CSV, or JSON lines with `theta3_deg`, `theta4_deg`, `alpha_deg`
    /// and `elbow_distance_m`) from FILE or `-` (stdin), and write one JSON object per line.
    #[arg(long, value_name = "FILE|-", conflicts_with = "svg")]
    pub batch: Option<PathBuf>,
    /// The crawl model.
    #[command(flatten)]
    pub model: CrawlModelChoice,
    /// Write a side view of the pose (SVG) to this file.
    #[arg(long, value_name = "FILE")]
    pub svg: Option<PathBuf>,
    /// Output format and file.
    #[command(flatten)]
    pub output: OutputChoice,
}

impl PoseArgs {
    /// The single pose's angles (`None` with --batch).
    pub fn angles(&self) -> Option<PoseAnglesDeg> {
        Some(PoseAnglesDeg {
            theta3_deg: self.theta3_deg?,
            theta4_deg: self.theta4_deg?,
            alpha_deg: self.alpha_deg?,
        })
    }
}

impl StaticsArgs {
    /// The pose's angles.
    pub fn angles(&self) -> PoseAnglesDeg {
        PoseAnglesDeg {
            theta3_deg: self.theta3_deg,
            theta4_deg: self.theta4_deg,
            alpha_deg: self.alpha_deg,
        }
    }
}

/// `crawlgait statics`.
#[derive(Debug, Args)]
pub struct StaticsArgs {
    /// Knee planar angle theta3 in degrees, in [-180, 180].
    #[arg(long = "theta3", value_name = "DEG", allow_negative_numbers = true)]
    pub theta3_deg: f64,
    /// Hip planar angle theta4 in degrees, in [-180, 180].
    #[arg(long = "theta4", value_name = "DEG", allow_negative_numbers = true)]
    pub theta4_deg: f64,
    /// Humerus angle below the floor alpha in degrees, in [-180, 0).
    #[arg(long = "alpha", value_name = "DEG", allow_negative_numbers = true)]
    pub alpha_deg: f64,
    /// The crawl model.
    #[command(flatten)]
    pub model: CrawlModelChoice,
    /// Claimed motor torques `JOINT=NM,JOINT=NM` (e.g. `RKneePitch=0.8,RHipPitch=-0.3`); without
    /// it, only our minimum-effort statics of the pose are printed.
    #[arg(long, value_name = "JOINT=NM,...", allow_hyphen_values = true)]
    pub torques: Option<String>,
    /// Friction coefficient of every contact (default 0.5).
    #[arg(long, allow_negative_numbers = true)]
    pub friction: Option<f64>,
    /// Output format and file.
    #[command(flatten)]
    pub output: OutputChoice,
}

/// `crawlgait bench`.
#[derive(Debug, Args)]
pub struct BenchCommand {
    /// Repeat the small measurements this many times (median reported).
    #[arg(long, default_value_t = 5)]
    pub repeats: usize,
}

/// `crawlgait gait`.
#[derive(Debug, Args)]
pub struct GaitCommand {
    /// The robot.
    #[command(flatten)]
    pub model: CrawlModelChoice,
    /// A gait file written by `crawlgait optimize --out` or `crawlgait run` (gait.json).
    #[arg(long)]
    pub gait: PathBuf,
    /// Number of cycles.
    #[arg(long, default_value_t = 1)]
    pub cycles: usize,
    /// Sample rate (Hz); 50 Hz is NAOqi's motion loop.
    #[arg(long, default_value_t = 50.0)]
    pub rate: f64,
    /// json, csv, naoqi (a runnable Python script), ros2 (JointTrajectory YAML) or webots (.motion).
    #[arg(long)]
    pub format: String,
    /// Output file.
    #[arg(long)]
    pub out: PathBuf,
}
