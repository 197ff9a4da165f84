//! Building the library's settings from flags: the crawl model, the table, the cost.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{Context, Result, bail};
use crawlgait_core::gait::cost::{CostModel, MAX_VIOLATION_CONSTANT};
use crawlgait_core::gait::spline::{Code9, GaitParameterization, MAX_KNOTS, NaturalSpline, Seed12};
use crawlgait_core::kinematics::crawl_model::CrawlModel;
use crawlgait_core::statics::grid::{Grid3, GridAxis};
use crawlgait_core::statics::quasi_static::StaticsSettings;
use crawlgait_core::statics::quasi_static::settings::DEFAULT_FRICTION_COEFFICIENT;
use crawlgait_core::statics::table::TorqueTable;
use crawlgait_core::statics::table_builder::{build_torque_table, build_torque_table_to_binary};
use crawlgait_core::units::deg_to_rad;

use crate::args::{CrawlModelChoice, GaitArgs, TableArgs};
use crate::config::{AxisDeg, CostSection, parse_weights};

/// The crawl model from `--robot`, `--profile` and `--elbow-distance`, with the reachable
/// interval when the distance was computed.
pub fn crawl_model(args: &CrawlModelChoice) -> Result<(CrawlModel, Option<(f64, f64)>)> {
    let loaded = super::load_crawl_model(args)?;
    Ok((loaded.model, loaded.reachable_elbow_distance))
}

/// Parses `MIN:MAX:STEP` in degrees into a grid axis in radians.
pub fn axis(name: &str, spec: &str) -> Result<GridAxis> {
    Ok(AxisDeg::parse_flag(&format!("--{name}"), spec)?.to_axis(name)?)
}

/// The grid from `--theta3`, `--theta4`, `--alpha` (degrees); each axis not given is the
/// profile's (the Nao's: the seed's Table 1; a profile without a `[grid]` has the one its
/// feasibility map gave it when the model was loaded), Table 1 for a profile with none.
pub fn grid(args: &TableArgs, model: &CrawlModel) -> Result<Grid3> {
    let all_given = args.theta3.is_some() && args.theta4.is_some() && args.alpha.is_some();
    let default = if all_given {
        Grid3::table1()
    } else {
        default_grid(model)?
    };
    let t3 = args
        .theta3
        .as_deref()
        .map(|s| axis("theta3", s))
        .transpose()?
        .unwrap_or(default.theta3);
    let t4 = args
        .theta4
        .as_deref()
        .map(|s| axis("theta4", s))
        .transpose()?
        .unwrap_or(default.theta4);
    let a = args
        .alpha
        .as_deref()
        .map(|s| axis("alpha", s))
        .transpose()?
        .unwrap_or(default.alpha);
    Ok(Grid3::new(t3, t4, a))
}

/// The model's profile grid. A profile loaded without a `[grid]` has the one its feasibility
/// map gave it; where the map suggested none (the note said why), there is no default.
pub fn default_grid(model: &CrawlModel) -> Result<Grid3> {
    profile_grid(model)?.grid3().context("the profile's [grid]")
}

fn profile_grid(model: &CrawlModel) -> Result<crawlgait_core::kinematics::profile::ProfileGrid> {
    model.profile.grid.with_context(|| {
        format!(
            "profile {:?} has no [grid] and the robot's feasibility map suggested none at this \
             toe-to-elbow distance (the note above says why): give --theta3, --theta4 and \
             --alpha (and --alpha-start, --alpha-end for a gait)",
            model.profile.name
        )
    })
}

/// The model's profile stroke: alpha at its start and end (deg).
pub fn default_stroke_deg(model: &CrawlModel) -> Result<[f64; 2]> {
    Ok(profile_grid(model)?.stroke_alpha_deg)
}

/// The statics settings from `--friction` and `--weights`.
pub fn statics_settings(model: &CrawlModel, args: &TableArgs) -> Result<StaticsSettings> {
    let weights = match &args.weights {
        Some(spec) => parse_weights("--weights", spec)?,
        None => BTreeMap::new(),
    };
    statics_settings_from(
        model,
        args.friction.unwrap_or(DEFAULT_FRICTION_COEFFICIENT),
        &weights,
    )
}

/// The statics settings: the robot's defaults with this friction coefficient and these joint
/// weights (by joint name) in place of the defaults.
pub fn statics_settings_from(
    model: &CrawlModel,
    friction: f64,
    weights: &BTreeMap<String, f64>,
) -> Result<StaticsSettings> {
    let mut settings = StaticsSettings::new(&model.robot);
    settings.friction_coefficient = friction;
    for (name, weight) in weights {
        let j = model
            .robot
            .joint_id(name)
            .with_context(|| format!("joint weight {name} = {weight}"))?;
        settings.joint_weights[j] = *weight;
    }
    settings
        .validate(&model.robot)
        .context("checking the statics settings")?;
    Ok(settings)
}

/// Builds our table with a progress bar.
pub fn build_table(model: &CrawlModel, args: &TableArgs, quiet: bool) -> Result<TorqueTable> {
    let grid = grid(args, model)?;
    let settings = statics_settings(model, args)?;
    build_table_with(model, &grid, &settings, quiet)
}

/// Builds our table with a progress bar, written to the binary file `path` as it is built
/// ([`build_torque_table_to_binary`]).
pub fn build_table_to_binary(
    model: &CrawlModel,
    args: &TableArgs,
    quiet: bool,
    path: &Path,
) -> Result<TorqueTable> {
    let grid = grid(args, model)?;
    let settings = statics_settings(model, args)?;
    let bar = table_bar(&grid, quiet);
    let table = build_torque_table_to_binary(
        model,
        &grid,
        &settings,
        &|done| bar.set_position(done as u64),
        path,
    )
    .with_context(|| format!("building the torque table into {path:?}"))?;
    bar.finish_and_clear();
    Ok(table)
}

fn table_bar(grid: &Grid3, quiet: bool) -> indicatif::ProgressBar {
    crate::progress::bar(
        grid.len() as u64,
        "torque table {bar:40} {pos}/{len} poses {elapsed}",
        quiet,
    )
}

/// Builds our table on `grid` with `settings`, with a progress bar unless `quiet`.
pub fn build_table_with(
    model: &CrawlModel,
    grid: &Grid3,
    settings: &StaticsSettings,
    quiet: bool,
) -> Result<TorqueTable> {
    let bar = table_bar(grid, quiet);
    let table = build_torque_table(model, grid, settings, &|done| bar.set_position(done as u64))
        .context("building the torque table")?;
    bar.finish_and_clear();
    Ok(table)
}

/// Loads a table file, or builds ours when none is given.
pub fn table(
    model: &CrawlModel,
    file: Option<&Path>,
    args: &TableArgs,
    quiet: bool,
) -> Result<TorqueTable> {
    match file {
        Some(path) => TorqueTable::load(path).with_context(|| format!("loading table {path:?}")),
        None => build_table(model, args, quiet),
    }
}

/// The parameterization and cost from the gait flags (the other cost settings at their
/// defaults).
pub fn cost_model(model: &CrawlModel, table: &TorqueTable, args: &GaitArgs) -> Result<CostModel> {
    let defaults = CostSection::default();
    // The flags' checks (`run` checks the same settings by config key in `config::resolve`).
    if !(2..=MAX_KNOTS).contains(&args.knots) {
        bail!(
            "--knots {}: give 2 to {MAX_KNOTS} knots per angle",
            args.knots
        );
    }
    if let Some(cv) = args
        .cost
        .violation_constant
        .filter(|cv| !(*cv >= 0.0 && *cv <= MAX_VIOLATION_CONSTANT))
    {
        bail!(
            "--violation-constant {cv:?}: give a number between 0 and {MAX_VIOLATION_CONSTANT:e}"
        );
    }
    let torque_weights = match &args.cost.torque_weights {
        Some(spec) => {
            let weights = crate::config::parse_torque_weights(spec)?;
            if let Some(w) = weights.iter().find(|w| !(w.is_finite() && **w >= 0.0)) {
                bail!("--torque-weights {spec:?}: weight {w} must be finite and >= 0");
            }
            weights
        }
        None => defaults.torque_weights,
    };
    let section = CostSection {
        parameterization: args.parameterization.clone(),
        alpha_start_deg: match args.alpha_start {
            Some(a) => a,
            None => default_stroke_deg(model)?[0],
        },
        alpha_end_deg: match args.alpha_end {
            Some(a) => a,
            None => default_stroke_deg(model)?[1],
        },
        duration_s: args.duration,
        samples: args.samples,
        knots: args.knots,
        torque_weights,
        violation_constant: args
            .cost
            .violation_constant
            .unwrap_or(defaults.violation_constant),
        joint_limits: args.cost.joint_limits.unwrap_or(defaults.joint_limits),
    };
    cost_model_from(model, table, &section)
}

/// The parameterization and cost from the `[cost]` settings (alpha in degrees, converted here).
pub fn cost_model_from(
    model: &CrawlModel,
    table: &TorqueTable,
    section: &CostSection,
) -> Result<CostModel> {
    let (alpha_start, alpha_end) = (section.alpha_start_deg, section.alpha_end_deg);
    let start = deg_to_rad(alpha_start);
    let end = deg_to_rad(alpha_end);
    if !(alpha_start.is_finite() && alpha_end.is_finite())
        || alpha_end >= alpha_start
        || alpha_start > 0.0
        || alpha_end < -180.0
    {
        bail!(
            "--alpha-start {alpha_start} --alpha-end {alpha_end}: alpha must decrease from start to end within [-180, 0] degrees"
        );
    }
    let duration = section.duration_s;
    if !(duration.is_finite() && duration > 0.0) {
        bail!("--duration {duration}: give a positive number of seconds");
    }
    let range = |a: &GridAxis| [a.min, a.max()];
    let parameterization = match section.parameterization.as_str() {
        "seed12" => GaitParameterization::Seed12(Seed12 {
            alpha_start_rad: start,
            alpha_end_rad: end,
            duration_s: duration,
            theta3_range_rad: range(&table.grid.theta3),
            theta4_range_rad: range(&table.grid.theta4),
        }),
        "code9" => GaitParameterization::Code9(Code9 {
            alpha_start_rad: start,
            alpha_end_rad: end,
            duration_s: duration,
            ..Code9::default()
        }),
        "spline" => GaitParameterization::NaturalSpline(NaturalSpline {
            knots: section.knots,
            alpha_start_rad: start,
            alpha_end_rad: end,
            duration_s: duration,
            theta3_range_rad: range(&table.grid.theta3),
            theta4_range_rad: range(&table.grid.theta4),
        }),
        other => bail!("--parameterization {other:?}: choose seed12, code9 or spline"),
    };
    CostModel::new(model, table, parameterization, section.to_cost_settings())
        .context("setting up the cost")
}
