//! `crawlgait report`: the HTML report of a run folder; `crawlgait run` writes it too.
//!
//! Reads `settings.toml`, `gait.json`, `checks.json`, `torque-table.bin` and, when present,
//! `sim.json`; rebuilds from the settings and the gait what the files do not hold (the body
//! placements of the cycle's frames, the best nominal gait's closed-chain phase), checks that
//! the rebuilt cycle is the one `checks.json` checked, renders the page in memory and writes it
//! atomically: a missing or corrupt file is an error naming it, and no report is written.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use crawlgait_core::gait::cycle::build_cycle;
use crawlgait_core::gait::spline::Parameterization;
use crawlgait_core::statics::table::TorqueTable;
use crawlgait_core::units::deg_to_rad;
use crawlgait_report::{ChecksFile, GaitFile, ReportInput, SimFile};

use super::setup;
use crate::args::{CrawlModelChoice, ReportCommand, RobotChoice};
use crate::config::RunConfig;
use crate::config::{Origins, Resolved};

/// What [`write_report`] wrote.
pub struct Written {
    /// The report file.
    pub path: PathBuf,
    /// Its size (bytes).
    pub bytes: usize,
}

fn read(dir: &Path, name: &str) -> Result<String> {
    let path = dir.join(name);
    crawlgait_core::io::read_text(&path).with_context(|| format!("reading {}", path.display()))
}

/// How the page links the run's `settings.toml`: by its name when the page is in the run
/// folder, else by its absolute path.
fn settings_href(dir: &Path, out: &Path) -> String {
    let canonical = |p: &Path| std::fs::canonicalize(p).ok();
    let out_dir = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    match (canonical(dir), canonical(out_dir)) {
        (Some(a), Some(b)) if a == b => "settings.toml".into(),
        (Some(a), _) => format!("file://{}", a.join("settings.toml").display()),
        _ => dir.join("settings.toml").display().to_string(),
    }
}

/// Writes the report of the run folder `dir` to `out`, showing `cycles` cycles.
pub fn write_report(dir: &Path, out: &Path, cycles: usize) -> Result<Written> {
    if !(1..=20).contains(&cycles) {
        bail!("--cycles {cycles}: give 1 to 20");
    }
    if !dir.is_dir() {
        bail!(
            "{}: not a folder (give the folder crawlgait run wrote)",
            dir.display()
        );
    }
    let settings_path = dir.join("settings.toml");
    let settings_toml = read(dir, "settings.toml")?;
    let (config, file_keys) = RunConfig::parse(&settings_toml)
        .with_context(|| format!("in {}", settings_path.display()))?;
    let resolved = Resolved {
        config,
        origins: Origins {
            file: Some(settings_path.clone()),
            file_keys,
            flag_keys: Default::default(),
        },
    };
    resolved.validate()?;
    let settings = &resolved.config;
    let in_file = |name: &str| format!("in {}", dir.join(name).display());
    let gait = GaitFile::parse(&read(dir, "gait.json")?).with_context(|| in_file("gait.json"))?;
    let checks =
        ChecksFile::parse(&read(dir, "checks.json")?).with_context(|| in_file("checks.json"))?;
    let sim = if dir.join("sim.json").exists() {
        Some(SimFile::parse(&read(dir, "sim.json")?).with_context(|| in_file("sim.json"))?)
    } else {
        None
    };
    let table_path = dir.join("torque-table.bin");
    let table = TorqueTable::load(&table_path)
        .with_context(|| format!("loading {}", table_path.display()))?;

    let loaded = super::load_crawl_model(&CrawlModelChoice {
        robot: RobotChoice {
            robot: settings.robot.robot.clone(),
            repair_inertia: settings.robot.repair_inertia,
            shapes_from_inertia: settings.robot.shapes_from_inertia,
            collada_up_axis: settings.robot.collada_up_axis,
        },
        profile: settings.robot.profile.clone(),
        // The distance the gait was designed for, as gait.json records it (a searched one is
        // known only there); files written before it was recorded have it in the settings.
        elbow_distance: match (gait.elbow_distance_m, settings.robot.elbow_distance_m) {
            (Some(d), _) => Some(crate::config::ElbowDistanceSetting::Metres(d)),
            (None, Some(crate::config::ElbowDistanceSetting::Auto)) => bail!(
                "{}: the settings search the elbow distance, but field 'elbow_distance_m' (the \
                 chosen one) is missing",
                dir.join("gait.json").display()
            ),
            (None, other) => other,
        },
    })
    .with_context(|| format!("the robot of {}", settings_path.display()))?;
    let model = &loaded.model;
    let cost = setup::cost_model_from(model, &table, &settings.cost)
        .with_context(|| format!("the cost of {}", settings_path.display()))?;
    let (Some(theta3), Some(theta4)) = (gait.nominal.theta3_deg, gait.nominal.theta4_deg) else {
        bail!(
            "{}: nominal.theta3_deg or nominal.theta4_deg missing",
            dir.join("gait.json").display()
        );
    };
    let nominal_parameters = cost
        .parameterization
        .nominal_parameters(deg_to_rad(theta3), deg_to_rad(theta4));
    let nominal = cost
        .sampled_gait(model, &nominal_parameters)
        .context("sampling the best nominal gait")?;
    gait.parameterization.validate().with_context(|| {
        format!(
            "{}: field 'parameterization'",
            dir.join("gait.json").display()
        )
    })?;
    if gait.parameters.len() != gait.parameterization.dimension() {
        bail!(
            "{}: field 'parameters' has {} values; its parameterization takes {}",
            dir.join("gait.json").display(),
            gait.parameters.len(),
            gait.parameterization.dimension()
        );
    }
    let cycle = build_cycle(
        model,
        &gait.parameterization,
        &gait.parameters,
        &settings.cycle,
    )
    .context("rebuilding the crawl cycle from gait.json and settings.toml")?;
    // The rebuilt motion must be the one checks.json checked (export.cycles cycles).
    let exported = cycle.repeat(settings.export.cycles)?;
    if exported.frames.len() != checks.frames_checked {
        bail!(
            "{}: frames_checked is {}, but the cycle rebuilt from gait.json and settings.toml has \
             {} frames: the files are not of one run",
            dir.join("checks.json").display(),
            checks.frames_checked,
            exported.frames.len()
        );
    }
    let input = ReportInput {
        run_name: dir
            .canonicalize()
            .ok()
            .and_then(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
            .unwrap_or_else(|| dir.display().to_string()),
        settings_href: settings_href(dir, out),
        settings_toml,
        model,
        gait,
        nominal,
        checks,
        cycle: &cycle,
        cycles_shown: cycles,
        table: &table,
        torque_weights: cost
            .torque_joints
            .iter()
            .cloned()
            .zip(cost.settings.weights)
            .collect(),
        sim,
    };
    let page = crawlgait_report::render(&input).context("drawing the report")?;
    super::write_file(out, page.as_bytes())?;
    Ok(Written {
        path: out.to_path_buf(),
        bytes: page.len(),
    })
}

/// [`write_report`] behind a progress spinner; returns what it wrote and the seconds it took.
fn write_timed(dir: &Path, out: &Path, cycles: usize) -> Result<(Written, f64)> {
    let started = Instant::now();
    let bar = crate::progress::spinner("writing the report", false);
    let written = write_report(dir, out, cycles);
    bar.finish_and_clear();
    Ok((written?, started.elapsed().as_secs_f64()))
}

/// Writes `dir/report.html` (three cycles) and prints where: what `crawlgait run` calls last.
pub fn report_line(dir: &Path) -> Result<()> {
    let (written, seconds) = write_timed(dir, &dir.join("report.html"), 3)?;
    println!(
        "  report: {} ({:.0} kB in {seconds:.2} s; crawlgait report --run DIR writes it again)",
        written.path.display(),
        written.bytes as f64 / 1e3,
    );
    Ok(())
}

/// Runs the command.
pub fn run(args: &ReportCommand) -> Result<()> {
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.run.join("report.html"));
    let (written, seconds) = write_timed(&args.run, &out, args.cycles)?;
    println!(
        "report: {} ({:.0} kB in {seconds:.2} s)",
        written.path.display(),
        written.bytes as f64 / 1e3,
    );
    Ok(())
}
