//! `dps._dps`: the native half of the `dps` Python package (pyo3, built by maturin).
//!
//! Thin on purpose: every function calls what the `dps` command calls (`cli::prepare`,
//! `experiment::sim`, `cli::sweep`, `cli::eval`, `experiment::shard`) and hands back the same
//! JSON the command prints, which `dps/__init__.py` turns into dicts, DataFrames and graphs.
//! The GIL is released while an agent plays (`Python::detach`, pyo3's `allow_threads`), and
//! every failure, a panic included, is a `dps.DpsError`, never a crash of the interpreter.

use std::path::PathBuf;
use std::sync::Mutex;

use dps::agent::{Agent as RustAgent, Memory as RustMemory};
use dps::body::{Body, BodySpec};
use dps::cli::{AgentArgs, ErrorFormat, EvalArgs, Failure, SweepArgs, prepare};
use dps::experiment::memory_file::{self, Fingerprint};
use dps::experiment::run::{RunOptions, step_record};
use dps::experiment::shard::{self, Merged, Shard};
use dps::experiment::trace::Record;
use dps::model::{self, Effect, Scenario as RustScenario, Stage};
use dps::world::World as RustWorld;
use miette::Diagnostic;
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

create_exception!(
    _dps,
    DpsError,
    PyException,
    "A dps diagnostic: `code` (e.g. `dps::check::unknown_name`), `text` (rendered as `dps` \
     prints it), `spans` (file, line, column, offset, length, label) and `diagnostics` (every \
     one, when there are several)."
);

/// Everything that can go wrong, as the CLI would report it: a usage error or diagnostics.
type Error = Failure;

/// One diagnostic as a dict: code, message, rendered text, help and spans (its sources' too).
fn diagnostic_dict<'py>(py: Python<'py>, diag: &dyn Diagnostic) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item(
        "code",
        diag.code()
            .map(|c| c.to_string())
            .unwrap_or_else(|| "dps::error".into()),
    )?;
    d.set_item("message", diag.to_string())?;
    d.set_item(
        "text",
        dps::cli::render(diag, ErrorFormat::Plain, false, 100),
    )?;
    d.set_item("help", diag.help().map(|h| h.to_string()))?;
    let spans = PyList::empty(py);
    let mut current: Option<&dyn Diagnostic> = Some(diag);
    while let Some(dg) = current {
        if let Some(labels) = dg.labels() {
            for label in labels {
                let s = PyDict::new(py);
                s.set_item("offset", label.offset())?;
                s.set_item("length", label.len())?;
                s.set_item("label", label.label())?;
                let (mut file, mut line, mut column) = (None, None, None);
                if let Some(src) = dg.source_code()
                    && let Ok(c) = src.read_span(label.inner(), 0, 0)
                {
                    file = c.name().map(str::to_string);
                    line = Some(c.line() + 1);
                    column = Some(c.column() + 1);
                }
                s.set_item("file", file)?;
                s.set_item("line", line)?;
                s.set_item("column", column)?;
                spans.append(s)?;
            }
        }
        current = dg.diagnostic_source();
    }
    d.set_item("spans", spans)?;
    Ok(d)
}

/// The exception for an error: the first diagnostic's fields, and every diagnostic.
fn to_py(py: Python<'_>, error: Error) -> PyErr {
    let build = || -> PyResult<PyErr> {
        let dicts: Vec<Bound<'_, PyDict>> = match &error {
            Failure::Usage(msg) => {
                let d = PyDict::new(py);
                d.set_item("code", "dps::usage")?;
                d.set_item("message", msg)?;
                d.set_item("text", format!("error: {msg}\n"))?;
                d.set_item("help", None::<String>)?;
                d.set_item("spans", PyList::empty(py))?;
                vec![d]
            }
            Failure::Diagnostics(reports) => reports
                .iter()
                .map(|r| diagnostic_dict(py, r.as_ref()))
                .collect::<PyResult<_>>()?,
        };
        let first = dicts.first().cloned().unwrap_or_else(|| PyDict::new(py));
        let text: String = dicts
            .iter()
            .filter_map(|d| d.get_item("text").ok().flatten())
            .filter_map(|t| t.extract::<String>().ok())
            .collect();
        let err = DpsError::new_err(text.clone());
        let value = err.value(py);
        for key in ["code", "message", "help", "spans"] {
            value.setattr(key, first.get_item(key)?)?;
        }
        value.setattr("text", text)?;
        value.setattr("diagnostics", PyList::new(py, &dicts)?)?;
        Ok(err)
    };
    build().unwrap_or_else(|e| e)
}

/// Run `f`, a panic included, as a `Result` (a panic is dps's bug: reported, never a crash).
fn guarded<T>(f: impl FnOnce() -> Result<T, Error>) -> Result<T, Error> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(panic) => {
            let msg = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown panic".into());
            Err(Failure::Diagnostics(vec![miette::miette!(
                code = "dps::internal",
                help = "this is a bug in dps; please report it with the input that caused it",
                "internal error: {msg}"
            )]))
        }
    }
}

/// Release the GIL while `f` runs (other Python threads go on), and catch its panics.
fn detached<T: Send>(py: Python<'_>, f: impl FnOnce() -> Result<T, Error> + Send) -> PyResult<T> {
    py.detach(|| guarded(f)).map_err(|e| to_py(py, e))
}

fn usage(msg: String) -> Error {
    Failure::Usage(msg)
}

fn agent_args(
    seed: u64,
    weights: Option<String>,
    excitation: Option<String>,
    set: Vec<String>,
    memory_in: Option<PathBuf>,
    accept_mismatched_memory: bool,
) -> AgentArgs {
    AgentArgs {
        seed,
        weights,
        excitation,
        set,
        memory_in,
        accept_mismatched_memory,
    }
}

fn shard_of(spec: Option<&str>) -> Result<Option<Shard>, Error> {
    spec.map(|s| Shard::parse(s).map_err(|e| usage(format!("shard: {e}"))))
        .transpose()
}

/// A checked scenario (`dps.load`).
#[pyclass(module = "dps._dps", frozen)]
struct Scenario {
    inner: RustScenario,
}

/// What an agent learned, with the fingerprint of the body and bootstrap schemas it was
/// learned with (as `--memory-out` saves it).
#[pyclass(module = "dps._dps", frozen)]
#[derive(Clone)]
struct Memory {
    memory: RustMemory,
    fingerprint: Fingerprint,
}

/// One finished run: its trace records, the agent's memory and its schema graph.
#[pyclass(module = "dps._dps", frozen)]
struct Run {
    records: Vec<String>,
    memory: Memory,
    graph: String,
    summary: String,
}

/// The simulated world of a scenario, stepped by hand (the Gymnasium environment).
#[pyclass(module = "dps._dps")]
struct World {
    scenario: RustScenario,
    world: Mutex<RustWorld>,
}

/// A Dev-PSchema agent that plays in a `World` one execution at a time.
#[pyclass(module = "dps._dps")]
struct Agent {
    agent: Mutex<RustAgent>,
    /// The body it was made for (its memory's fingerprint).
    spec: BodySpec,
    executed: Mutex<u32>,
}

fn simulator_spec(scenario: &RustScenario) -> BodySpec {
    Body::spec(&RustWorld::new(scenario, 0)).clone()
}

/// A memory loaded with the same checks as `--memory-in`.
fn read_memory(
    scenario: &RustScenario,
    args: &AgentArgs,
    config: &dps::agent::config::AgentConfig,
) -> Result<Option<RustMemory>, Error> {
    match &args.memory_in {
        Some(path) => Ok(Some(prepare::read_memory(
            path,
            scenario,
            config,
            args.accept_mismatched_memory,
        )?)),
        None => Ok(None),
    }
}

/// An in-process memory given to a run: refused, as `--memory-in` refuses a file, when it was
/// learned with another body or other bootstrap schemas (unless accepted).
fn check_memory(
    memory: &Memory,
    scenario: &RustScenario,
    config: &dps::agent::config::AgentConfig,
    accept: bool,
) -> Result<(), Error> {
    let spec = simulator_spec(scenario);
    let ours = Fingerprint::new(&spec, &config.bootstrap);
    if !accept && memory.fingerprint != ours {
        let differences: String = memory
            .fingerprint
            .differences(&ours)
            .iter()
            .map(|d| format!("\n  - {d}"))
            .collect();
        return Err(prepare::MemoryError::Mismatch {
            path: "<memory>".into(),
            differences,
        }
        .into());
    }
    if !accept && let Err(reason) = memory_file::validate(&memory.memory, &spec) {
        return Err(prepare::MemoryError::Invalid {
            path: "<memory>".into(),
            reason,
        }
        .into());
    }
    Ok(())
}

fn stages_named(scenario: &RustScenario, names: &[String]) -> Result<Vec<Stage>, Error> {
    dps::cli::run::selected_stages(&scenario.stages, names)
}

fn stage_named<'a>(scenario: &'a RustScenario, name: &str) -> Result<&'a Stage, Error> {
    scenario
        .stages
        .iter()
        .find(|s| s.name == name)
        .ok_or_else(|| {
            let known: Vec<String> = scenario
                .stages
                .iter()
                .map(|s| format!("`{}`", s.name))
                .collect();
            usage(format!(
                "the scenario has no stage `{name}`; its stages are {}",
                if known.is_empty() {
                    "none".into()
                } else {
                    known.join(", ")
                }
            ))
        })
}

#[pymethods]
impl Scenario {
    /// The file it was loaded from.
    #[getter]
    fn path(&self) -> String {
        self.inner.path.display().to_string()
    }

    /// The experiment's stage names, in order.
    #[getter]
    fn stages(&self) -> Vec<String> {
        self.inner.stages.iter().map(|s| s.name.clone()).collect()
    }

    /// The stages as JSON: name, limit, whether it has an `until` goal.
    fn stages_json(&self) -> String {
        let stages: Vec<serde_json::Value> = self
            .inner
            .stages
            .iter()
            .map(|s| {
                serde_json::json!({"name": s.name, "limit": s.limit, "goal": s.until.is_some()})
            })
            .collect();
        serde_json::Value::Array(stages).to_string()
    }

    /// The body the simulator gives the agent: actions with their parameters, property ranges.
    fn spec_json(&self) -> String {
        serde_json::to_string(&simulator_spec(&self.inner)).unwrap_or_default()
    }

    /// Every sensor (declared or emitted by a rule) and its fields: name, type, range, noise.
    fn sensors_json(&self) -> String {
        let field = |f: &model::FieldDef| {
            let ty = if f.noise.is_some_and(|n| n > 0.0) {
                // Noise makes any number a float.
                "float".to_string()
            } else {
                match f.value.ty {
                    model::Ty::Symbol => "symbol",
                    model::Ty::Int => "int",
                    model::Ty::Float => "float",
                    model::Ty::Bool => "bool",
                    model::Ty::Position => "position",
                    model::Ty::Entity => "entity",
                }
                .to_string()
            };
            serde_json::json!({"name": f.name, "type": ty, "range": f.range})
        };
        let mut sensors: Vec<serde_json::Value> = self
            .inner
            .world
            .sensors
            .iter()
            .map(|s| {
                serde_json::json!({
                    "name": s.name,
                    "body": s.body,
                    "fields": s.fields.iter().map(field).collect::<Vec<_>>(),
                })
            })
            .collect();
        for r in &self.inner.world.rules {
            for e in &r.effects {
                if let Effect::Emit { sensor, fields, .. } = e {
                    sensors.push(serde_json::json!({
                        "name": sensor,
                        "body": false,
                        "emitted": true,
                        "fields": fields.iter().map(field).collect::<Vec<_>>(),
                    }));
                }
            }
        }
        serde_json::Value::Array(sensors).to_string()
    }

    /// Run the experiment's stages (all, or `stages`) as `dps run` does.
    #[pyo3(signature = (seed=0, weights=None, excitation=None, set=Vec::new(), stages=Vec::new(), memory=None, memory_path=None, accept_mismatched_memory=false, candidates=true))]
    #[allow(clippy::too_many_arguments)]
    fn run(
        &self,
        py: Python<'_>,
        seed: u64,
        weights: Option<String>,
        excitation: Option<String>,
        set: Vec<String>,
        stages: Vec<String>,
        memory: Option<PyRef<'_, Memory>>,
        memory_path: Option<PathBuf>,
        accept_mismatched_memory: bool,
        candidates: bool,
    ) -> PyResult<Run> {
        let scenario = &self.inner;
        let memory: Option<Memory> = memory.map(|m| m.clone());
        detached(py, move || {
            if scenario.stages.is_empty() {
                return Err(dps::cli::run::NoStages {
                    file: scenario.path.display().to_string(),
                }
                .into());
            }
            let args = agent_args(
                seed,
                weights,
                excitation,
                set,
                memory_path,
                accept_mismatched_memory,
            );
            let config = prepare::configure(scenario, &args)?;
            let mut scenario = scenario.clone();
            scenario.stages = stages_named(&scenario, &stages)?;
            let memory = match memory {
                Some(m) => {
                    check_memory(&m, &scenario, &config, accept_mismatched_memory)?;
                    Some(m.memory)
                }
                None => read_memory(&scenario, &args, &config)?,
            };
            let mut world = RustWorld::new(&scenario, seed);
            let spec = Body::spec(&world).clone();
            let mut agent = match memory {
                Some(m) => RustAgent::with_memory(config, spec.clone(), m),
                None => RustAgent::new(config, spec.clone()),
            };
            let options = RunOptions {
                candidates,
                stop: None,
            };
            // The trace's header record first, as `dps run --trace` writes it.
            let header = dps::experiment::trace::header(
                &scenario,
                agent.config(),
                "simulator",
                args.memory_in.as_deref(),
                agent.memory().time(),
            );
            let mut records =
                vec![serde_json::to_string(&Record::Header(header)).unwrap_or_default()];
            let mut ends = Vec::new();
            let failure = dps::experiment::run::run_stages(
                &scenario.stages,
                &mut agent,
                &mut world,
                &options,
                &mut |r| {
                    records.push(serde_json::to_string(r).unwrap_or_default());
                    if let Record::StageEnd(e) = r {
                        ends.push(e.clone());
                    }
                },
            )
            .err();
            let graph = dps::output::dot::to_json(&agent.graph());
            let summary = dps::cli::run::summary(&agent, &ends);
            let run = Run {
                records,
                memory: Memory {
                    fingerprint: prepare::fingerprint(&spec, &agent),
                    memory: agent.memory().clone(),
                },
                graph,
                summary,
            };
            Ok((run, failure))
        })
        .and_then(|(run, failure)| match failure {
            None => Ok(run),
            // What was learned up to the failure is not lost: the exception carries the run.
            Some(e) => {
                let err = to_py(py, Failure::from(e));
                err.value(py).setattr("partial_run", Py::new(py, run)?)?;
                Err(err)
            }
        })
    }

    /// The world in its initial state, to step by hand.
    #[pyo3(signature = (seed=0))]
    fn world(&self, seed: u64) -> World {
        World {
            world: Mutex::new(RustWorld::new(&self.inner, seed)),
            scenario: self.inner.clone(),
        }
    }

    /// A fresh agent configured as `run` would configure it (or from `memory`).
    #[pyo3(signature = (seed=0, weights=None, excitation=None, set=Vec::new(), memory=None, accept_mismatched_memory=false))]
    #[allow(clippy::too_many_arguments)]
    fn agent(
        &self,
        py: Python<'_>,
        seed: u64,
        weights: Option<String>,
        excitation: Option<String>,
        set: Vec<String>,
        memory: Option<PyRef<'_, Memory>>,
        accept_mismatched_memory: bool,
    ) -> PyResult<Agent> {
        let scenario = &self.inner;
        let memory: Option<Memory> = memory.map(|m| m.clone());
        detached(py, move || {
            let args = agent_args(seed, weights, excitation, set, None, false);
            let config = prepare::configure(scenario, &args)?;
            let spec = simulator_spec(scenario);
            let agent = match memory {
                Some(m) => {
                    check_memory(&m, scenario, &config, accept_mismatched_memory)?;
                    RustAgent::with_memory(config, spec.clone(), m.memory)
                }
                None => RustAgent::new(config, spec.clone()),
            };
            let executed = u32::try_from(agent.memory().time()).unwrap_or(u32::MAX);
            Ok(Agent {
                spec,
                agent: Mutex::new(agent),
                executed: Mutex::new(executed),
            })
        })
    }

    /// A memory saved by `--memory-out` / `Memory.save`, checked as `--memory-in` checks it.
    #[pyo3(signature = (path, accept_mismatched_memory=false))]
    fn load_memory(
        &self,
        py: Python<'_>,
        path: PathBuf,
        accept_mismatched_memory: bool,
    ) -> PyResult<Memory> {
        let scenario = &self.inner;
        detached(py, move || {
            let config = scenario.agent.clone();
            let memory = prepare::read_memory(&path, scenario, &config, accept_mismatched_memory)?;
            // Kept with its own fingerprint when it has one, so that a mismatch stays visible.
            let fingerprint = files_fingerprint(&path)
                .unwrap_or_else(|| Fingerprint::new(&simulator_spec(scenario), &config.bootstrap));
            Ok(Memory {
                memory,
                fingerprint,
            })
        })
    }

    fn __repr__(&self) -> String {
        format!("<dps.Scenario {}>", self.inner.path.display())
    }
}

/// The fingerprint saved in a memory file, if it has one.
fn files_fingerprint(path: &std::path::Path) -> Option<Fingerprint> {
    let text = dps::files::read_text_bounded(path, memory_file::MAX_MEMORY_BYTES)
        .ok()?
        .ok()?;
    memory_file::parse(&text).ok()?.fingerprint
}

#[pymethods]
impl Memory {
    /// Save as `--memory-out` does: atomically, never half-written.
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        detached(py, || {
            prepare::write_memory(&path, &self.memory, &self.fingerprint)
                .map_err(|e| Failure::from(*e))
        })
    }

    /// The memory file's JSON text.
    fn to_json(&self) -> PyResult<String> {
        memory_file::to_json(&self.memory, &self.fingerprint)
            .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))
    }

    /// Schemas in memory (bootstrap ones included).
    #[getter]
    fn schemas(&self) -> usize {
        self.memory.schemas().len()
    }

    #[getter]
    fn chains(&self) -> usize {
        self.memory.chains().len()
    }

    /// Executions the memory has seen (the paper's time steps).
    #[getter]
    fn time(&self) -> u64 {
        self.memory.time()
    }

    fn __repr__(&self) -> String {
        format!(
            "<dps.Memory {} schemas, {} chains, time {}>",
            self.memory.schemas().len(),
            self.memory.chains().len(),
            self.memory.time()
        )
    }
}

#[pymethods]
impl Run {
    /// Every trace record as a JSON line, as `dps run --trace` writes it.
    #[getter]
    fn records_json(&self) -> Vec<String> {
        self.records.clone()
    }

    #[getter]
    fn memory(&self) -> Memory {
        self.memory.clone()
    }

    /// The learned schema graph as `dps graph --format json --all` prints it.
    #[getter]
    fn graph_json(&self) -> String {
        self.graph.clone()
    }

    /// The summary `dps run` prints at the end.
    #[getter]
    fn summary(&self) -> String {
        self.summary.clone()
    }
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

#[pymethods]
impl World {
    /// What the sensors report now, as JSON (a list of {sensor, body, props}).
    fn perceive_json(&self, py: Python<'_>) -> PyResult<String> {
        let world = &self.world;
        detached(py, move || {
            let obs = Body::perceive(&mut *lock(world))?;
            Ok(serde_json::to_string(&obs).unwrap_or_default())
        })
    }

    /// Carry out one action written as `dps simulate --do` takes it (`reach 2 3`).
    fn act(&self, py: Python<'_>, action: String) -> PyResult<()> {
        let world = &self.world;
        detached(py, move || {
            let mut w = lock(world);
            let call = w.parse_action(&action).map_err(Failure::from)?;
            w.perform(&call).map_err(|p| Failure::from(*p))?;
            Ok(())
        })
    }

    /// Carry out a stage's operations at its start (`"start"`) or after an execution
    /// (`"after_each"`).
    fn apply_stage(&self, py: Python<'_>, stage: String, when: String) -> PyResult<()> {
        let (world, scenario) = (&self.world, &self.scenario);
        detached(py, move || {
            let s = stage_named(scenario, &stage)?;
            let ops = match when.as_str() {
                "start" => &s.on_start,
                "after_each" => &s.after_each,
                other => return Err(usage(format!("`{other}` is not `start` or `after_each`"))),
            };
            let mut w = lock(world);
            for op in ops {
                w.apply(op).map_err(|p| Failure::from(*p))?;
            }
            Ok(())
        })
    }

    /// Whether the stage's `until` condition holds now (`None` when it has none).
    fn holds(&self, py: Python<'_>, stage: String) -> PyResult<Option<bool>> {
        let (world, scenario) = (&self.world, &self.scenario);
        detached(py, move || {
            let s = stage_named(scenario, &stage)?;
            Ok(s.until.as_ref().map(|c| lock(world).holds(c)))
        })
    }

    /// The true state (entity → property → value) as JSON, as in a trace's `world`.
    fn state_json(&self) -> String {
        serde_json::to_string(&lock(&self.world).state()).unwrap_or_default()
    }

    /// The grid as text, as `dps simulate` draws it.
    fn render(&self) -> String {
        lock(&self.world).render()
    }
}

#[pymethods]
impl Agent {
    /// One execution (a schema or a whole chain) in `world`; its step record as JSON, with
    /// `stage` as the record's stage.
    #[pyo3(signature = (world, stage="gym".to_string(), candidates=false))]
    fn step(
        &self,
        py: Python<'_>,
        world: PyRef<'_, World>,
        stage: String,
        candidates: bool,
    ) -> PyResult<String> {
        let (agent, executed, w) = (&self.agent, &self.executed, &world.world);
        detached(py, move || {
            let mut agent = lock(agent);
            let mut w = lock(w);
            let mut n = lock(executed);
            let step =
                agent
                    .step(&mut *w)
                    .map_err(|source| dps::experiment::run::RunError::Body {
                        stage: stage.clone(),
                        step: *n + 1,
                        source,
                    })?;
            *n += 1;
            let record = step_record(&stage, *n, &step, w.state(), candidates);
            Ok(serde_json::to_string(&Record::Step(record)).unwrap_or_default())
        })
    }

    /// What the agent has learned so far.
    #[getter]
    fn memory(&self) -> Memory {
        let agent = lock(&self.agent);
        Memory {
            fingerprint: prepare::fingerprint(&self.spec, &agent),
            memory: agent.memory().clone(),
        }
    }

    /// The learned schema graph as JSON.
    fn graph_json(&self) -> String {
        dps::output::dot::to_json(&lock(&self.agent).graph())
    }
}

/// Load and check a scenario, as `dps check` does.
#[pyfunction]
fn load(py: Python<'_>, path: PathBuf) -> PyResult<Scenario> {
    detached(py, move || {
        model::load(&path)
            .map(|inner| Scenario { inner })
            .map_err(|d| Failure::Diagnostics(d.into()))
    })
}

/// Load and check a scenario from text (`name` is shown in diagnostics).
#[pyfunction]
fn load_str(py: Python<'_>, name: String, text: String) -> PyResult<Scenario> {
    detached(py, move || {
        model::load_str(&name, &text)
            .map(|inner| Scenario { inner })
            .map_err(|d| Failure::Diagnostics(d.into()))
    })
}

/// `dps sweep FILE --vary … --json` (with `shard`, its header first): the JSON lines.
#[pyfunction]
#[pyo3(signature = (path, vary, seed=0, weights=None, excitation=None, set=Vec::new(), memory_path=None, accept_mismatched_memory=false, candidates=false, shard=None))]
#[allow(clippy::too_many_arguments)]
fn sweep(
    py: Python<'_>,
    path: PathBuf,
    vary: Vec<String>,
    seed: u64,
    weights: Option<String>,
    excitation: Option<String>,
    set: Vec<String>,
    memory_path: Option<PathBuf>,
    accept_mismatched_memory: bool,
    candidates: bool,
    shard: Option<String>,
) -> PyResult<Vec<String>> {
    detached(py, move || {
        if vary.is_empty() {
            return Err(usage(
                "vary: give at least one axis, e.g. `similarity=0.5:0.9:0.1`".into(),
            ));
        }
        let args = SweepArgs {
            file: path,
            vary,
            json: true,
            candidates,
            plot: None,
            agent: agent_args(
                seed,
                weights,
                excitation,
                set,
                memory_path,
                accept_mismatched_memory,
            ),
            shard: shard_of(shard.as_deref())?,
        };
        let (scenario, axes, mut results) = dps::cli::sweep::points(&args)?;
        let text = dps::cli::sweep::json_output(&args, &scenario, &axes, &mut results)?;
        Ok(text.lines().map(str::to_string).collect())
    })
}

/// `dps eval FILES --seeds A..B --json` (with `shard`, its header first): the JSON lines.
#[pyfunction]
#[pyo3(signature = (paths, seeds="1..20".to_string(), weights=None, excitation=None, set=Vec::new(), vary=Vec::new(), jobs=None, shard=None))]
#[allow(clippy::too_many_arguments)]
fn eval(
    py: Python<'_>,
    paths: Vec<PathBuf>,
    seeds: String,
    weights: Option<String>,
    excitation: Option<String>,
    set: Vec<String>,
    vary: Vec<String>,
    jobs: Option<usize>,
    shard: Option<String>,
) -> PyResult<Vec<String>> {
    detached(py, move || {
        if paths.is_empty() {
            return Err(usage(
                "give at least one world (a .dps file or a folder)".into(),
            ));
        }
        let args = EvalArgs {
            files: paths,
            seeds: dps::cli::eval::parse_seeds(&seeds).map_err(|e| usage(format!("seeds: {e}")))?,
            weights,
            excitation,
            set,
            vary,
            json: true,
            plot: None,
            jobs,
            shard: shard_of(shard.as_deref())?,
        };
        let evaluation = dps::cli::eval::evaluate(&args)?;
        Ok(dps::cli::eval::json_output(&args, &evaluation)
            .lines()
            .map(str::to_string)
            .collect())
    })
}

/// `dps merge`: the shards' printed texts (`name`, text) merged into the unsharded `--json`
/// lines.
#[pyfunction]
fn merge(py: Python<'_>, shards: Vec<(String, String)>) -> PyResult<Vec<String>> {
    detached(py, move || {
        let mut read = Vec::new();
        for (name, text) in &shards {
            read.push(shard::read(name, text)?);
        }
        let text = match shard::merge(read)? {
            Merged::Sweep(lines) => return Ok(lines),
            Merged::Eval(e) => dps::cli::eval::json_lines(&e),
        };
        Ok(text.lines().map(str::to_string).collect())
    })
}

#[pymodule]
fn _dps(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("DpsError", m.py().get_type::<DpsError>())?;
    m.add_class::<Scenario>()?;
    m.add_class::<Memory>()?;
    m.add_class::<Run>()?;
    m.add_class::<World>()?;
    m.add_class::<Agent>()?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(load_str, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(eval, m)?)?;
    m.add_function(wrap_pyfunction!(merge, m)?)?;
    Ok(())
}
