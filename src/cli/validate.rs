//! `swarmfield validate`: fly a scenario in the fast simulator and in the rapier2d co-simulation
//! and compare them, on the scenario's obstacles or on many random fields.

use super::common::{whole_u64, whole_usize, Format, ScenarioArgs};
use super::figures::FigureArgs;
use super::io::{out, outln};
use super::progress::{install_ctrlc, Bar};
use clap::Args;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use swarmfield::error::{Error, Result};
use swarmfield::output::ensure_dir;
use swarmfield::output::files::{write_resolved_scenario, RESOLVED_SCENARIO};
use swarmfield::output::validation::{
    write_contacts_csv, write_field_row, FieldsRun, FieldsValidationDoc, ValidationDoc,
    FIELDS_CSV_HEADER,
};
use swarmfield::physics::{
    validate_episode, validate_fields_each, PhysicsSettings, ValidateOptions,
};
use swarmfield::progress::Progress;
use swarmfield::report::validation::{fields_text, summary_text};

#[derive(Args, Debug)]
pub struct ValidateArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    /// Validate on N random obstacle fields (the scenario's [random_field] generator, else the
    /// default one of docs/model.md section 5) instead of the scenario's own obstacles.
    #[arg(long, value_name = "N", value_parser = whole_u64)]
    pub random_fields: Option<u64>,
    /// Master seed of the random fields; field k depends only on (seed, k).
    #[arg(long, requires = "random_fields", value_name = "S", value_parser = whole_u64)]
    pub seed: Option<u64>,
    /// Directory for the results: contacts.csv, trajectory.csv (the co-simulation) and
    /// validation.json; with --random-fields: fields.csv and validation.json.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Output format on stdout.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// Coefficient of restitution of the bodies, in [0, 1].
    #[arg(long, default_value_t = 0.5)]
    pub restitution: f64,
    /// Coulomb friction coefficient of the bodies (>= 0).
    #[arg(long, default_value_t = 0.3)]
    pub friction: f64,
    /// rapier solver substeps per step (1..=64).
    #[arg(long, default_value_t = 1, value_parser = whole_usize)]
    pub solver_iterations: usize,
    /// Turn rapier's continuous collision detection off.
    #[arg(long)]
    pub no_ccd: bool,
    /// Also draw the co-simulated flight into --out: path_map (with rapier's contacts marked),
    /// snapshots, velocity, spacing (SVG and PNG) and formation.gif. Single scenario only.
    #[arg(long, requires = "out", conflicts_with = "random_fields")]
    pub plot: bool,
    #[command(flatten)]
    pub figures: FigureArgs,
    /// Worker threads for --random-fields, 1 to 4 per core (at most 256) (default: one per
    /// core). Results do not depend on it.
    #[arg(long, value_name = "T", value_parser = whole_usize)]
    pub threads: Option<usize>,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

fn write_file(
    dir: &Path,
    name: &str,
    f: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> Result<()> {
    swarmfield::output::files::write_atomic(&dir.join(name), f)
}

fn json_text(v: &impl serde::Serialize) -> String {
    serde_json::to_string_pretty(v).expect("json")
}

pub fn run(a: ValidateArgs) -> Result<()> {
    let physics = PhysicsSettings {
        restitution: a.restitution,
        friction: a.friction,
        solver_iterations: a.solver_iterations,
        ccd: !a.no_ccd,
    };
    physics.check()?;
    if let Some(t) = a.threads {
        swarmfield::tune::cpu::check_threads(t).map_err(Error::Usage)?;
    }
    let sc = a.scenario.load()?;
    let _out = super::common::lock_out(a.out.as_deref())?;
    match a.random_fields {
        None => single(&a, &sc, physics),
        Some(0) => Err(Error::Usage("--random-fields must be at least 1".into())),
        Some(n) => {
            let spec = sc.field_spec();
            let most = swarmfield::physics::max_validation_fields(&spec);
            if n > most {
                return Err(Error::Usage(format!(
                    "--random-fields {n} is too large: at most {most} fields of {} obstacles fit the {} MiB their rows may take (the report lists every field)",
                    spec.count,
                    swarmfield::physics::FIELD_ROWS_MEMORY_BUDGET >> 20
                )));
            }
            many(&a, &sc, physics, n)
        }
    }
}

fn single(
    a: &ValidateArgs,
    sc: &swarmfield::scenario::Scenario,
    physics: PhysicsSettings,
) -> Result<()> {
    let figure_opts = a.figures.options()?;
    let opts = ValidateOptions {
        physics,
        keep_traces: a.out.is_some(),
        noise_key: 0,
    };
    let v = validate_episode(sc, &sc.obstacles, &opts)?;
    let doc = ValidationDoc::new(sc, &v, &physics);
    if let Some(dir) = &a.out {
        ensure_dir(dir)?;
        write_file(dir, "contacts.csv", |w| write_contacts_csv(&v.contacts, w))?;
        let trace = v.cosim_trace.as_ref().expect("traces kept for --out");
        write_file(dir, "trajectory.csv", |w| trace.write_csv(w))?;
        write_file(dir, "validation.json", |w| {
            std::io::Write::write_all(w, json_text(&doc).as_bytes())
        })?;
        write_resolved_scenario(dir, sc)?;
        if a.plot {
            use swarmfield::report::figures::{self, Flight, COSIMULATION};
            let marks = figures::contact_marks(sc, &v);
            let flight = Flight::new(sc, trace, &v.cosim)
                .with_simulator(COSIMULATION)
                .with_contacts(&marks);
            figures::flight_figures(dir, &flight, &figure_opts)?;
        }
    }
    match a.format {
        Format::Json => outln!("{}", json_text(&doc))?,
        Format::Text => {
            out!("{}", summary_text(sc, &v))?;
            if let Some(dir) = &a.out {
                let d = dir.display();
                outln!("wrote {d}/contacts.csv, {d}/trajectory.csv, {d}/validation.json and {d}/{RESOLVED_SCENARIO}")?;
                if a.plot {
                    outln!("{}", super::figures::wrote_line(dir, &a.figures))?;
                }
            }
        }
    }
    Ok(())
}

fn many(
    a: &ValidateArgs,
    sc: &swarmfield::scenario::Scenario,
    physics: PhysicsSettings,
    n: u64,
) -> Result<()> {
    let spec = sc.field_spec();
    let seed = a.seed.unwrap_or(0);
    let opts = ValidateOptions {
        physics,
        keep_traces: false,
        noise_key: 0,
    };
    let stop = Arc::new(AtomicBool::new(false));
    install_ctrlc(&stop, "field", "the fields validated so far are reported");
    let pb = Bar::counting(!a.quiet, "fields");
    pb.add_length(n);
    let pool = {
        let mut b = rayon::ThreadPoolBuilder::new();
        if let Some(t) = a.threads {
            b = b.num_threads(t);
        }
        b.build()
            .map_err(|e| Error::Backend(format!("thread pool: {e}")))?
    };
    // fields.csv grows as fields finish (like a sweep's candidates.csv), so a killed run keeps
    // every finished row; validation.json, a summary, is written at the end.
    let mut csv = match &a.out {
        Some(dir) => {
            ensure_dir(dir)?;
            write_resolved_scenario(dir, sc)?;
            let p = dir.join("fields.csv");
            let mut w = swarmfield::output::rundir::Appender::create(&p)?;
            w.line(FIELDS_CSV_HEADER);
            w.commit()?;
            Some(w)
        }
        None => None,
    };
    let t0 = std::time::Instant::now();
    let mut rows = Vec::new();
    let res = pool.install(|| {
        validate_fields_each(sc, &spec, seed, n, &opts, &|| pb.inc(1), &stop, &mut |r| {
            if let Some(w) = csv.as_mut() {
                let mut row = Vec::new();
                write_field_row(&mut row, &r).expect("a row in memory");
                w.push(&row);
                w.commit()?;
            }
            rows.push(r);
            Ok(())
        })
    });
    pb.finish();
    res?;
    let run = FieldsRun {
        sc,
        seed,
        requested: n,
        physics: &physics,
        seconds: t0.elapsed().as_secs_f64(),
        threads: pool.current_num_threads(),
    };
    let doc = FieldsValidationDoc::new(&run, &rows);
    if let Some(dir) = &a.out {
        write_file(dir, "validation.json", |w| {
            std::io::Write::write_all(w, json_text(&doc).as_bytes())
        })?;
    }
    match a.format {
        Format::Json => outln!("{}", json_text(&doc))?,
        Format::Text => {
            out!("{}", fields_text(&run, &rows))?;
            if let Some(dir) = &a.out {
                let d = dir.display();
                outln!("wrote {d}/fields.csv, {d}/validation.json and {d}/{RESOLVED_SCENARIO}")?;
            }
        }
    }
    if (rows.len() as u64) < n {
        return Err(Error::Interrupted(format!(
            "{} of {n} fields validated; the table covers those",
            rows.len()
        )));
    }
    Ok(())
}
