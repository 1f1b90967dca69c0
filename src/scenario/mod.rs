//! Scenarios: the TOML file format, its validation into a checked [`Scenario`], the controller
//! presets and the built-in default (the paper's known environment).

pub mod file;
pub mod preset;

pub use preset::Preset;

use crate::model::{
    ControllerConfig, Formation, Graph, Obstacle, Params, PhysParams, SimSettings, Weights,
};
use crate::real::{Real, V2};
use crate::tune::fields::FieldSpec;
use file::ScenarioFile;
use std::path::Path;

/// The paper's known environment (Tables 2-4, de-duplicated), embedded in the binary.
pub const DEFAULT_SCENARIO: &str = include_str!("../../scenarios/paper_known.toml");
pub const DEFAULT_NAME: &str = "<built-in paper_known.toml>";

/// A scenario that cannot be used: one line naming the file, the field and what is allowed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{file}: {field}: {msg}")]
pub struct ScenarioError {
    pub file: String,
    pub field: String,
    pub msg: String,
}

/// One UAV of a checked scenario (m, m/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Uav {
    pub start: [f64; 2],
    pub velocity: [f64; 2],
    pub target: [f64; 2],
    pub offset: [f64; 2],
}

/// An obstacle of a checked scenario (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObstacleSpec {
    pub center: [f64; 2],
    pub radius: f64,
}

/// A validated scenario: every number finite and in range, graph connected and symmetric.
#[derive(Debug, Clone)]
pub struct Scenario {
    pub name: String,
    pub description: String,
    /// Where it came from (path or the built-in name), for messages.
    pub source: String,
    pub sim: SimSettings,
    pub phys: PhysParams,
    pub controller: ControllerConfig,
    /// The preset the controller was built from, if any.
    pub preset: Option<Preset>,
    pub graph: Graph,
    pub uavs: Vec<Uav>,
    pub obstacles: Vec<ObstacleSpec>,
    pub random_field: Option<FieldSpec>,
    /// Non-fatal findings of the loader (e.g. duplicate obstacles dropped).
    pub warnings: Vec<String>,
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.len() - before.rfind('\n').map(|p| p + 1).unwrap_or(0) + 1;
    (line, col)
}

/// `uav[0].start` -> `uav[1].start`: messages number UAVs and obstacles from 1 like the paper.
fn one_based(path: &str) -> String {
    let mut out = String::with_capacity(path.len());
    let mut rest = path;
    while let Some(open) = rest.find('[') {
        out.push_str(&rest[..=open]);
        rest = &rest[open + 1..];
        let close = rest.find(']').unwrap_or(rest.len());
        match rest[..close].parse::<usize>() {
            Ok(k) => out.push_str(&(k + 1).to_string()),
            Err(_) => out.push_str(&rest[..close]),
        }
        rest = &rest[close..];
    }
    out.push_str(rest);
    out
}

/// One line for a TOML or type error: the field path when known, else line and column.
fn toml_error(
    text: &str,
    source: &str,
    path: Option<String>,
    e: &toml::de::Error,
) -> ScenarioError {
    let at = e.span().map(|s| {
        let (l, c) = line_col(text, s.start);
        format!("line {l}, column {c}")
    });
    let field = match (path.filter(|p| !p.is_empty() && p != "."), at) {
        (Some(p), Some(at)) => format!("{p} ({at})"),
        (Some(p), None) => p,
        (None, Some(at)) => at,
        (None, None) => "(syntax)".to_string(),
    };
    let msg = e.message().replace('\n', " ").trim().to_string();
    ScenarioError {
        file: source.to_string(),
        field,
        msg,
    }
}

struct Checker<'a> {
    file: &'a str,
}

impl Checker<'_> {
    fn err(&self, field: impl Into<String>, msg: impl Into<String>) -> ScenarioError {
        ScenarioError {
            file: self.file.to_string(),
            field: field.into(),
            msg: msg.into(),
        }
    }
    fn finite(&self, field: &str, x: f64) -> Result<f64, ScenarioError> {
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.err(field, format!("must be a finite number, got {x}")))
        }
    }
    fn positive(&self, field: &str, x: f64) -> Result<f64, ScenarioError> {
        self.finite(field, x)?;
        if x > 0.0 {
            Ok(x)
        } else {
            Err(self.err(field, format!("must be > 0, got {x}")))
        }
    }
    fn nonneg(&self, field: &str, x: f64) -> Result<f64, ScenarioError> {
        self.finite(field, x)?;
        if x >= 0.0 {
            Ok(x)
        } else {
            Err(self.err(field, format!("must be >= 0, got {x}")))
        }
    }
    fn point(&self, field: &str, p: [f64; 2]) -> Result<[f64; 2], ScenarioError> {
        if p.iter().all(|v| v.is_finite()) {
            Ok(p)
        } else {
            Err(self.err(
                field,
                format!(
                    "must be two finite numbers [x, y], got [{}, {}]",
                    p[0], p[1]
                ),
            ))
        }
    }
}

impl Scenario {
    /// The built-in default scenario.
    pub fn default_paper() -> Self {
        Self::from_toml(DEFAULT_SCENARIO, DEFAULT_NAME).expect("built-in scenario is valid")
    }

    /// Loads and validates a scenario file.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError {
            file: name.clone(),
            field: "(file)".into(),
            msg: format!("cannot read: {e}"),
        })?;
        Self::from_toml(&text, &name)
    }

    /// Parses and validates scenario text; `source` names it in messages.
    pub fn from_toml(text: &str, source: &str) -> Result<Self, ScenarioError> {
        let de =
            toml::de::Deserializer::parse(text).map_err(|e| toml_error(text, source, None, &e))?;
        let raw: ScenarioFile = serde_path_to_error::deserialize(de).map_err(|e| {
            let path = one_based(&e.path().to_string());
            toml_error(text, source, Some(path), e.inner())
        })?;
        Self::from_file(raw, source)
    }

    /// Validates a parsed file.
    pub fn from_file(raw: ScenarioFile, source: &str) -> Result<Self, ScenarioError> {
        let ck = Checker { file: source };
        let mut warnings = Vec::new();

        let mut sim = SimSettings::default();
        if let Some(s) = &raw.sim {
            if let Some(v) = s.dt {
                sim.dt = ck.positive("sim.dt", v)?;
            }
            if let Some(v) = s.t_max {
                sim.t_max = ck.positive("sim.t_max", v)?;
            }
            if let Some(v) = s.arrival_tolerance {
                sim.arrival_tolerance = ck.positive("sim.arrival_tolerance", v)?;
            }
            if let Some(v) = s.velocity_clamp {
                sim.velocity_clamp = v;
            }
            if let Some(v) = s.trap_window {
                sim.trap_window = ck.nonneg("sim.trap_window", v)?;
            }
        }
        if sim.dt >= sim.t_max {
            return Err(ck.err(
                "sim.dt",
                format!("must be smaller than sim.t_max ({})", sim.t_max),
            ));
        }
        if sim.dt > 0.05 {
            return Err(ck.err("sim.dt", format!("{} s is too coarse: the closed loop needs dt < 0.06 s (MODEL.md 1); use <= 0.05", sim.dt)));
        }

        let mut ph = PhysParams::default();
        if let Some(p) = &raw.params {
            macro_rules! set {
                ($f:ident, $check:ident) => {
                    if let Some(v) = p.$f {
                        ph.$f = ck.$check(concat!("params.", stringify!($f)), v)?;
                    }
                };
            }
            set!(k, nonneg);
            set!(m, nonneg);
            set!(d0, positive);
            set!(beta, nonneg);
            set!(p0, positive);
            set!(mu, nonneg);
            set!(k_c, nonneg);
            set!(vmax, positive);
            set!(alpha, nonneg);
            set!(alpha_v, nonneg);
            set!(mass, positive);
            set!(obstacle_radius, positive);
            set!(detection_radius, positive);
            set!(body_radius, positive);
            set!(d_eps, positive);
            set!(a_cap, positive);
        }

        let c = raw.controller.clone().unwrap_or_default();
        let mut ctl = ControllerConfig::default();
        let preset = c.preset.or(Some(Preset::IapfOptimal));
        if let Some(pr) = preset {
            pr.apply(&mut ctl);
        }
        macro_rules! opt {
            ($f:ident) => {
                if let Some(v) = c.$f {
                    ctl.$f = v;
                }
            };
            ($f:ident, $check:ident) => {
                if let Some(v) = c.$f {
                    ctl.$f = ck.$check(concat!("controller.", stringify!($f)), v)?;
                }
            };
        }
        opt!(repulsion);
        opt!(escape);
        opt!(inter_uav);
        opt!(fc_everywhere);
        opt!(fc_smooth);
        opt!(escape_gv);
        opt!(tie_break);
        opt!(tie_break_ref);
        opt!(stall_fallback);
        opt!(escape_target_term);
        opt!(kappa_t, nonneg);
        opt!(theta_in_deg, positive);
        opt!(theta_out_deg, positive);
        opt!(stall_window, positive);
        opt!(stall_distance, positive);
        opt!(stall_exit_distance, positive);
        if let Some(v) = c.wp {
            ctl.weights.wp = ck.nonneg("controller.wp", v)?;
        }
        if let Some(v) = c.wv {
            ctl.weights.wv = ck.nonneg("controller.wv", v)?;
        }
        if let Some(v) = c.wc {
            ctl.weights.wc = ck.positive("controller.wc", v)?;
        }
        if ctl.theta_in_deg >= 90.0 {
            return Err(ck.err("controller.theta_in_deg", "must be below 90 degrees"));
        }
        if ctl.theta_out_deg < ctl.theta_in_deg || ctl.theta_out_deg >= 90.0 {
            return Err(ck.err(
                "controller.theta_out_deg",
                format!(
                    "must be >= theta_in_deg ({}) and below 90 degrees (hysteresis)",
                    ctl.theta_in_deg
                ),
            ));
        }
        let explicit = c.repulsion.is_some()
            || c.escape.is_some()
            || c.inter_uav.is_some()
            || c.wp.is_some()
            || c.wv.is_some()
            || c.wc.is_some();
        let preset = if explicit { None } else { preset };

        // UAVs.
        if raw.uav.is_empty() {
            return Err(ck.err(
                "uav",
                "no UAVs: give at least one [[uav]] table with start and target",
            ));
        }
        let given_offsets = raw.uav.iter().filter(|u| u.offset.is_some()).count();
        if given_offsets != 0 && given_offsets != raw.uav.len() {
            return Err(ck.err(
                "uav.offset",
                "give an offset for every UAV or for none (then they are derived from the starts)",
            ));
        }
        let s0 = raw.uav[0].start.0;
        let mut uavs = Vec::with_capacity(raw.uav.len());
        for (i, u) in raw.uav.iter().enumerate() {
            let f = |name: &str| format!("uav[{}].{name}", i + 1);
            let start = ck.point(&f("start"), u.start.0)?;
            let target = ck.point(&f("target"), u.target.0)?;
            let velocity = ck.point(
                &f("velocity"),
                u.velocity.map(|p| p.0).unwrap_or([1.0, 1.0]),
            )?;
            let offset = match u.offset {
                Some(o) => ck.point(&f("offset"), o.0)?,
                None => [start[0] - s0[0], start[1] - s0[1]],
            };
            uavs.push(Uav {
                start,
                velocity,
                target,
                offset,
            });
        }
        let n = uavs.len();
        if n > 64 {
            return Err(ck.err("uav", format!("{n} UAVs; at most 64 are supported")));
        }

        // Graph.
        let g = raw.graph.clone().unwrap_or_default();
        let graph = match (&g.family, &g.adjacency) {
            (Some(_), Some(_)) => {
                return Err(ck.err("graph", "give either family or adjacency, not both"))
            }
            (_, Some(rows)) => {
                if rows.len() != n {
                    return Err(ck.err(
                        "graph.adjacency",
                        format!("has {} rows but the scenario has {n} UAVs", rows.len()),
                    ));
                }
                Graph::from_rows(rows).map_err(|e| ck.err("graph.adjacency", e.to_string()))?
            }
            (fam, None) => {
                let fam = fam.clone().unwrap_or_else(|| {
                    if n == 4 {
                        "paper".into()
                    } else {
                        "complete".into()
                    }
                });
                Graph::family(&fam, n).map_err(|e| ck.err("graph.family", e.to_string()))?
            }
        };

        // Obstacles.
        let mut obstacles: Vec<ObstacleSpec> = Vec::with_capacity(raw.obstacle.len());
        for (o, ob) in raw.obstacle.iter().enumerate() {
            let f = |name: &str| format!("obstacle[{}].{name}", o + 1);
            let center = ck.point(&f("center"), ob.center.0)?;
            let radius = ck.positive(&f("radius"), ob.radius.unwrap_or(ph.obstacle_radius))?;
            let spec = ObstacleSpec { center, radius };
            if let Some(k) = obstacles.iter().position(|q| *q == spec) {
                if !raw.allow_duplicates.unwrap_or(false) {
                    warnings.push(format!(
                        "obstacle[{}] duplicates obstacle[{}] at ({}, {}); dropped (set allow_duplicates = true to keep it)",
                        o + 1,
                        k + 1,
                        center[0],
                        center[1]
                    ));
                    continue;
                }
                warnings.push(format!(
                    "obstacle[{}] duplicates obstacle[{}]; kept (allow_duplicates = true)",
                    o + 1,
                    k + 1
                ));
            }
            obstacles.push(spec);
        }
        if obstacles.len() > 64 {
            return Err(ck.err(
                "obstacle",
                format!("{} obstacles; at most 64 are supported", obstacles.len()),
            ));
        }
        for (i, u) in uavs.iter().enumerate() {
            for (o, ob) in obstacles.iter().enumerate() {
                let touch = ob.radius + ph.body_radius;
                for (what, p) in [("start", u.start), ("target", u.target)] {
                    let d = ((p[0] - ob.center[0]).powi(2) + (p[1] - ob.center[1]).powi(2)).sqrt();
                    if d <= touch {
                        return Err(ck.err(
                            format!("uav[{}].{what}", i + 1),
                            format!(
                                "({}, {}) is inside obstacle {} (centre ({}, {}), radius {} + body radius {}); it must be more than {touch} m from the centre",
                                p[0], p[1], o + 1, ob.center[0], ob.center[1], ob.radius, ph.body_radius
                            ),
                        ));
                    }
                }
            }
        }
        for i in 0..n {
            for j in (i + 1)..n {
                let a = uavs[i].start;
                let b = uavs[j].start;
                if ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt() <= 2.0 * ph.body_radius {
                    return Err(ck.err(
                        format!("uav[{}].start", j + 1),
                        format!("overlaps uav[{}].start (bodies touch)", i + 1),
                    ));
                }
            }
        }

        // Random-field block.
        let random_field = match &raw.random_field {
            None => None,
            Some(rf) => {
                let variant = rf.variant.clone().unwrap_or_else(|| "default".into());
                let mut spec = FieldSpec::variant(&variant).ok_or_else(|| {
                    ck.err(
                        "random_field.variant",
                        format!("unknown variant `{variant}`; allowed: default, dense"),
                    )
                })?;
                if let Some(v) = rf.count {
                    spec.count = v;
                }
                if let Some(v) = rf.radius {
                    spec.radius = ck.positive("random_field.radius", v)?;
                }
                if let Some(v) = rf.region_min {
                    spec.region_min = ck.point("random_field.region_min", v.0)?;
                }
                if let Some(v) = rf.region_max {
                    spec.region_max = ck.point("random_field.region_max", v.0)?;
                }
                if let Some(v) = rf.min_clearance {
                    spec.min_clearance = ck.nonneg("random_field.min_clearance", v)?;
                }
                if let Some(v) = rf.min_separation {
                    spec.min_separation = ck.nonneg("random_field.min_separation", v)?;
                }
                if let Some(v) = rf.on_path_distance {
                    spec.on_path_distance = ck.nonneg("random_field.on_path_distance", v)?;
                }
                if let Some(v) = rf.max_tries {
                    spec.max_tries = v.max(1);
                }
                if !(spec.region_min[0] < spec.region_max[0]
                    && spec.region_min[1] < spec.region_max[1])
                {
                    return Err(ck.err(
                        "random_field.region_max",
                        "must be above region_min in both coordinates",
                    ));
                }
                Some(spec)
            }
        };

        Ok(Scenario {
            name: raw.name.clone().unwrap_or_else(|| source.to_string()),
            description: raw.description.clone().unwrap_or_default(),
            source: source.to_string(),
            sim,
            phys: ph,
            controller: ctl,
            preset,
            graph,
            uavs,
            obstacles,
            random_field,
            warnings,
        })
    }

    /// Replaces the controller variant by a preset, keeping the detector settings.
    pub fn with_preset(mut self, p: Preset) -> Self {
        p.apply(&mut self.controller);
        self.preset = Some(p);
        self
    }

    /// Overrides the consensus weights.
    pub fn with_weights(mut self, w: Weights) -> Self {
        self.controller.weights = w;
        self
    }

    /// Label of the controller for reports.
    pub fn controller_label(&self) -> String {
        let w = self.controller.weights;
        match self.preset {
            Some(p) if w == p.config().weights => p.name().to_string(),
            Some(p) => format!("{} (wp={}, wv={}, wc={})", p.name(), w.wp, w.wv, w.wc),
            None => format!("custom (wp={}, wv={}, wc={})", w.wp, w.wv, w.wc),
        }
    }

    pub fn n(&self) -> usize {
        self.uavs.len()
    }

    pub fn starts(&self) -> Vec<[f64; 2]> {
        self.uavs.iter().map(|u| u.start).collect()
    }

    pub fn targets(&self) -> Vec<[f64; 2]> {
        self.uavs.iter().map(|u| u.target).collect()
    }

    pub fn params<T: Real>(&self) -> Params<T> {
        Params::new(&self.sim, &self.phys, &self.controller)
    }

    pub fn formation<T: Real>(&self) -> Formation<T> {
        let offsets: Vec<_> = self.uavs.iter().map(|u| u.offset).collect();
        Formation::new(&self.graph, &offsets, &self.targets())
    }

    pub fn obstacles<T: Real>(&self) -> Vec<Obstacle<T>> {
        self.obstacles
            .iter()
            .map(|o| Obstacle::of(o.center, o.radius))
            .collect()
    }

    pub fn x0<T: Real>(&self) -> Vec<V2<T>> {
        self.uavs.iter().map(|u| V2::of(u.start)).collect()
    }

    pub fn v0<T: Real>(&self) -> Vec<V2<T>> {
        self.uavs.iter().map(|u| V2::of(u.velocity)).collect()
    }

    /// T_max in steps.
    pub fn max_steps(&self) -> u32 {
        (self.sim.t_max / self.sim.dt).round() as u32
    }

    /// Trap window in steps (0 disables the trap test).
    pub fn trap_steps(&self) -> u32 {
        (self.sim.trap_window / self.sim.dt).round() as u32
    }
}
