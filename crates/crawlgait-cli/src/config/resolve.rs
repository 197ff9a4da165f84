//! Resolving the settings of a run (defaults < file < flags) and checking every value, with the
//! origin of each (flag, file and key, or default) in the error.

use std::collections::BTreeSet;
use std::path::PathBuf;

use anyhow::{Context, Result, anyhow};
use crawlgait_core::export::ExportFormat;
use crawlgait_core::gait::cost::MAX_VIOLATION_CONSTANT;
use crawlgait_core::gait::design::OptimizerKind;
use crawlgait_core::gait::spline::MAX_KNOTS;

use super::{FLAG_KEYS, RunConfig};
use crate::args::RunCommand;

/// Where a key's value came from, for error messages.
#[derive(Debug, Clone)]
pub struct Origins {
    /// The config file, if any.
    pub file: Option<PathBuf>,
    /// Keys set in the file.
    pub file_keys: BTreeSet<String>,
    /// Keys set by flags.
    pub flag_keys: BTreeSet<String>,
}

impl Origins {
    /// `--flag`, `FILE: K` or `default K`.
    pub fn of(&self, key: &str) -> String {
        if self.flag_keys.contains(key) {
            let flag = FLAG_KEYS
                .iter()
                .find(|(_, k)| *k == key)
                .map_or(key, |(f, _)| f);
            format!("--{flag}")
        } else if let (Some(file), true) = (&self.file, self.file_keys.contains(key)) {
            format!("{}: {key}", file.display())
        } else {
            format!("default {key}")
        }
    }
}

/// The settings of a run: resolved, validated, with where each came from.
#[derive(Debug, Clone)]
pub struct Resolved {
    /// The settings.
    pub config: RunConfig,
    /// Their origins.
    pub origins: Origins,
}

/// Defaults, then `--config`, then the flags given; validated.
pub fn resolve(flags: &RunCommand) -> Result<Resolved> {
    let (mut config, file_keys) = match &flags.config {
        Some(path) => RunConfig::load(path)?,
        None => (RunConfig::default(), BTreeSet::new()),
    };
    let flag_keys = config.apply_flags(flags)?;
    let resolved = Resolved {
        config,
        origins: Origins {
            file: flags.config.clone(),
            file_keys,
            flag_keys,
        },
    };
    resolved.validate()?;
    Ok(resolved)
}

impl Resolved {
    fn bad(&self, key: &str, value: impl std::fmt::Display, why: &str) -> anyhow::Error {
        anyhow!("{} = {value}: {why}", self.origins.of(key))
    }

    /// Checks every value that can be checked without the robot (joint names are checked when
    /// the statics settings are built).
    pub fn validate(&self) -> Result<()> {
        let c = &self.config;
        let positive = |key: &str, v: f64| -> Result<()> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(self.bad(key, v, "must be a positive finite number"))
            }
        };
        let non_negative = |key: &str, v: f64| -> Result<()> {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(self.bad(key, v, "must be a finite number >= 0"))
            }
        };
        if c.robot.robot.trim().is_empty() {
            return Err(self.bad("robot.robot", "\"\"", "name a robot (nao) or a URDF file"));
        }
        if let Some(d) = c.robot.elbow_distance_m.and_then(|d| d.metres()) {
            positive("robot.elbow_distance_m", d)?;
        }
        for (key, name, axis) in [
            ("grid.theta3_deg", "theta3", &c.grid.theta3_deg),
            ("grid.theta4_deg", "theta4", &c.grid.theta4_deg),
            ("grid.alpha_deg", "alpha", &c.grid.alpha_deg),
        ] {
            let shown = format!(
                "{{ min = {}, max = {}, step = {} }}",
                axis.min, axis.max, axis.step
            );
            if !(axis.step.is_finite() && axis.step > 0.0) {
                return Err(self.bad(key, shown, "the step must be a positive number of degrees"));
            }
            if !(axis.min.is_finite() && axis.max.is_finite() && axis.min <= axis.max) {
                return Err(self.bad(key, shown, "min and max must be finite with min <= max"));
            }
            axis.to_axis(name)
                .map_err(|e| self.bad(key, shown, &e.to_string()))?;
        }
        positive(
            "statics.friction_coefficient",
            c.statics.friction_coefficient,
        )?;
        for (joint, w) in &c.statics.joint_weights {
            non_negative("statics.joint_weights", *w)
                .with_context(|| format!("the weight of joint {joint}"))?;
        }
        let cost = &c.cost;
        if !["seed12", "code9", "spline"].contains(&cost.parameterization.as_str()) {
            return Err(self.bad(
                "cost.parameterization",
                format!("{:?}", cost.parameterization),
                "choose seed12, code9 or spline",
            ));
        }
        let (start, end) = (cost.alpha_start_deg, cost.alpha_end_deg);
        if !(start.is_finite() && (-180.0..=0.0).contains(&start)) {
            return Err(self.bad(
                "cost.alpha_start_deg",
                start,
                "must be in [-180, 0] degrees",
            ));
        }
        if !(end.is_finite() && (-180.0..=0.0).contains(&end) && end < start) {
            return Err(self.bad(
                "cost.alpha_end_deg",
                end,
                &format!(
                    "alpha must decrease from start ({start} deg, {}) to end within [-180, 0] degrees",
                    self.origins.of("cost.alpha_start_deg")
                ),
            ));
        }
        positive("cost.duration_s", cost.duration_s)?;
        if !(2..=100_000).contains(&cost.samples) {
            return Err(self.bad("cost.samples", cost.samples, "must be between 2 and 100000"));
        }
        if !(2..=MAX_KNOTS).contains(&cost.knots) {
            return Err(self.bad(
                "cost.knots",
                cost.knots,
                &format!("must be between 2 and {MAX_KNOTS}"),
            ));
        }
        for w in cost.torque_weights {
            non_negative("cost.torque_weights", w)?;
        }
        non_negative("cost.violation_constant", cost.violation_constant)?;
        if cost.violation_constant > MAX_VIOLATION_CONSTANT {
            return Err(self.bad(
                "cost.violation_constant",
                cost.violation_constant,
                &format!("must be at most {MAX_VIOLATION_CONSTANT:e}"),
            ));
        }
        self.optimizer_kind()?;
        const TOML_MAX: u64 = i64::MAX as u64;
        if c.optimizer.seed > TOML_MAX {
            return Err(self.bad(
                "optimizer.seed",
                c.optimizer.seed,
                "must be at most 2^63 - 1 (it is written to settings.toml, whose integers are signed 64-bit)",
            ));
        }
        if !(1..=TOML_MAX).contains(&c.optimizer.max_evaluations) {
            return Err(self.bad(
                "optimizer.max_evaluations",
                c.optimizer.max_evaluations,
                "must be between 1 and 2^63 - 1",
            ));
        }
        match c.optimizer.tuning().validate(self.optimizer_kind()?) {
            Ok(()) => {}
            Err(crawlgait_core::Error::InvalidParameter {
                name,
                value,
                reason,
            }) => return Err(self.bad(&format!("optimizer.{name}"), value, &reason)),
            Err(e) => return Err(e.into()),
        }
        c.cycle.validate().map_err(|e| {
            let sources: BTreeSet<String> = FLAG_KEYS
                .iter()
                .filter(|(_, k)| k.starts_with("cycle."))
                .map(|(_, k)| self.origins.of(k))
                .filter(|o| !o.starts_with("default"))
                .collect();
            let sources: Vec<String> = sources.into_iter().collect();
            anyhow!(
                "[cycle] settings (set by: {}): {e}",
                if sources.is_empty() {
                    "defaults".to_string()
                } else {
                    sources.join(", ")
                }
            )
        })?;
        if c.export.formats.is_empty() {
            return Err(self.bad("export.formats", "[]", "name at least one format"));
        }
        let mut seen = BTreeSet::new();
        for name in &c.export.formats {
            let format: ExportFormat = name.parse().map_err(|e: crawlgait_core::Error| {
                self.bad("export.formats", format!("{name:?}"), &e.to_string())
            })?;
            if !seen.insert(format.name()) {
                return Err(self.bad("export.formats", format!("{name:?}"), "listed twice"));
            }
        }
        if !(1..=1000).contains(&c.export.cycles) {
            return Err(self.bad("export.cycles", c.export.cycles, "give 1 to 1000"));
        }
        Ok(())
    }

    /// The optimizer kind, with the key in the error.
    pub fn optimizer_kind(&self) -> Result<OptimizerKind> {
        self.config.optimizer_kind().map_err(|e| {
            self.bad(
                "optimizer.kind",
                format!("{:?}", self.config.optimizer.kind),
                &e.to_string(),
            )
        })
    }
}
