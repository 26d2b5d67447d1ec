//! A Rust mock of the paper's grid world, mirroring CONTRACT.md exactly, so the agent's tests
//! do not depend on the rules world. Observation order: visual in declaration order, touch,
//! proprioception, then emitted observations.
#![allow(dead_code)]

use dps::agent::config::{AgentConfig, BootstrapSchema, ExcitationModel, Weights};
use dps::body::{
    ActionCall, ActionSpec, Body, BodyError, BodySpec, Observation, ParamKind, ParamSpec,
    Performed, PropRange, Value,
};

#[derive(Clone, Debug)]
pub struct Object {
    pub name: String,
    pub colour: String,
    pub shape: String,
    pub feel: String,
    pub graspable: bool,
    pub x: i64,
    pub y: i64,
    pub present: bool,
    /// Arrival order in its cell (the top of a stack is the last to arrive).
    pub arrived: u64,
}

#[derive(Clone, Debug)]
pub struct Grid {
    pub w: i64,
    pub h: i64,
    pub hand: (i64, i64),
    pub grip: f64,
    pub held: Option<usize>,
    pub objects: Vec<Object>,
    pub emitted: Vec<Observation>,
    pub clock: u64,
    pub spec: BodySpec,
    /// Fail (as a lost connection would) on the n-th act call, counting from 1.
    pub fail_on_act: Option<u64>,
    pub acts: u64,
    pub log: Vec<String>,
}

pub fn obj(
    name: &str,
    colour: &str,
    shape: &str,
    feel: &str,
    graspable: bool,
    x: i64,
    y: i64,
) -> Object {
    Object {
        name: name.into(),
        colour: colour.into(),
        shape: shape.into(),
        feel: feel.into(),
        graspable,
        x,
        y,
        present: true,
        arrived: 0,
    }
}

fn sym(s: &str) -> Value {
    Value::Sym(s.to_string().into())
}

impl Grid {
    pub fn new(w: i64, h: i64, hand: (i64, i64), objects: Vec<Object>, actions: &[&str]) -> Grid {
        let mut acts = Vec::new();
        for a in actions {
            let params = if *a == "reach" {
                vec![
                    ParamSpec {
                        name: "x".into(),
                        kind: ParamKind::Int { min: 0, max: w - 1 },
                    },
                    ParamSpec {
                        name: "y".into(),
                        kind: ParamKind::Int { min: 0, max: h - 1 },
                    },
                ]
            } else {
                Vec::new()
            };
            acts.push(ActionSpec {
                name: a.to_string(),
                params,
            });
        }
        let ranges = vec![
            PropRange {
                sensor: "visual".into(),
                prop: "x".into(),
                min: 0.0,
                max: (w - 1) as f64,
            },
            PropRange {
                sensor: "visual".into(),
                prop: "y".into(),
                min: 0.0,
                max: (h - 1) as f64,
            },
            PropRange {
                sensor: "proprioception".into(),
                prop: "grip".into(),
                min: 0.0,
                max: 1.0,
            },
        ];
        let mut g = Grid {
            w,
            h,
            hand,
            grip: 0.0,
            held: None,
            objects,
            emitted: Vec::new(),
            clock: 0,
            spec: BodySpec {
                actions: acts,
                ranges,
            },
            fail_on_act: None,
            acts: 0,
            log: Vec::new(),
        };
        for i in 0..g.objects.len() {
            g.clock += 1;
            g.objects[i].arrived = g.clock;
        }
        g
    }

    /// Put the hand back at `at`, open and empty (the stage resets of Exp. 1A).
    pub fn reset_hand(&mut self, at: (i64, i64)) {
        self.hand = at;
        self.grip = 0.0;
        self.held = None;
        self.emitted.clear();
    }

    pub fn add(&mut self, mut o: Object) {
        self.clock += 1;
        o.arrived = self.clock;
        self.objects.push(o);
    }

    pub fn present(&self, name: &str) -> bool {
        self.objects.iter().any(|o| o.name == name && o.present)
    }

    fn top_at(&self, x: i64, y: i64) -> Option<usize> {
        self.objects
            .iter()
            .enumerate()
            .filter(|(_, o)| o.present && o.x == x && o.y == y && o.graspable)
            .max_by_key(|(_, o)| o.arrived)
            .map(|(i, _)| i)
    }
}

impl Body for Grid {
    fn spec(&self) -> &BodySpec {
        &self.spec
    }

    fn perceive(&mut self) -> Result<Vec<Observation>, BodyError> {
        let mut out = Vec::new();
        for o in self.objects.iter().filter(|o| o.present) {
            let mut props = dps::body::Props::new();
            props.insert("colour".into(), sym(&o.colour));
            props.insert("shape".into(), sym(&o.shape));
            props.insert("x".into(), Value::Int(o.x));
            props.insert("y".into(), Value::Int(o.y));
            out.push(Observation {
                sensor: "visual".into(),
                body: false,
                props,
            });
        }
        for (i, o) in self.objects.iter().enumerate() {
            if o.present && o.graspable && (o.x, o.y) == self.hand {
                let mut props = dps::body::Props::new();
                props.insert("feel".into(), sym(&o.feel));
                props.insert("holding".into(), Value::Bool(self.held == Some(i)));
                out.push(Observation {
                    sensor: "touch".into(),
                    body: false,
                    props,
                });
            }
        }
        let mut props = dps::body::Props::new();
        props.insert("x".into(), Value::Int(self.hand.0));
        props.insert("y".into(), Value::Int(self.hand.1));
        props.insert("grip".into(), Value::Float(self.grip));
        out.push(Observation {
            sensor: "proprioception".into(),
            body: true,
            props,
        });
        out.extend(std::mem::take(&mut self.emitted));
        Ok(out)
    }

    fn act(&mut self, call: &ActionCall) -> Result<Performed, BodyError> {
        self.acts += 1;
        if self.fail_on_act == Some(self.acts) {
            return Err(BodyError::new("connection to the mock body lost"));
        }
        self.log.push(call.to_string());
        self.emitted.clear();
        match call.name.as_str() {
            "reach" => {
                let (Some(Value::Int(x)), Some(Value::Int(y))) =
                    (call.args.first(), call.args.get(1))
                else {
                    return Ok(Performed::Refused("reach needs x y".into()));
                };
                self.hand = (*x, *y);
                if let Some(h) = self.held {
                    self.clock += 1;
                    self.objects[h].x = *x;
                    self.objects[h].y = *y;
                    self.objects[h].arrived = self.clock;
                }
            }
            "grasp" => {
                self.grip = 1.0;
                if self.held.is_none() {
                    self.held = self.top_at(self.hand.0, self.hand.1);
                }
            }
            "release" => {
                self.grip = 0.0;
                if let Some(h) = self.held.take() {
                    let (x, y) = self.hand;
                    let shape = self.objects[h].shape.clone();
                    let hole = self.objects.iter().any(|o| {
                        o.present && !o.graspable && o.x == x && o.y == y && o.shape == shape
                    });
                    if hole {
                        self.objects[h].present = false;
                    }
                }
            }
            "press" | "squish" => {
                if let Some(i) = self
                    .objects
                    .iter()
                    .position(|o| o.present && (o.x, o.y) == self.hand)
                {
                    let mut props = dps::body::Props::new();
                    props.insert("colour".into(), sym(&self.objects[i].colour));
                    props.insert("shape".into(), sym(&self.objects[i].shape));
                    self.emitted.push(Observation {
                        sensor: "press".into(),
                        body: false,
                        props,
                    });
                }
            }
            other => return Ok(Performed::Refused(format!("unknown action `{other}`"))),
        }
        Ok(Performed::Done)
    }
}

/// The bootstrap reach to one cell of [`reach_bootstrap`] (a world with that one reach).
pub fn reach_to(x: i64, y: i64) -> BootstrapSchema {
    let mut props = dps::body::Props::new();
    props.insert("x".into(), Value::Int(x));
    props.insert("y".into(), Value::Int(y));
    BootstrapSchema {
        action: ActionCall::new("reach", vec![Value::Int(x), Value::Int(y)]),
        post: vec![Observation {
            sensor: "proprioception".into(),
            body: true,
            props,
        }],
    }
}

/// Bootstrap reach for every cell (x outer, y inner), post = the hand position only.
pub fn reach_bootstrap(w: i64, h: i64) -> Vec<BootstrapSchema> {
    (0..w)
        .flat_map(|x| (0..h).map(move |y| reach_to(x, y)))
        .collect()
}

pub fn plain(name: &str) -> BootstrapSchema {
    BootstrapSchema {
        action: ActionCall::new(name, vec![]),
        post: vec![],
    }
}

/// Experiment 2 (sim): cube red hard at (1, 3), hole green cube-shaped at (3, 1), hand (0, 0).
pub fn exp2() -> (Grid, AgentConfig) {
    let g = Grid::new(
        5,
        5,
        (0, 0),
        vec![
            obj("cube", "red", "cube", "hard", true, 1, 3),
            obj("hole", "green", "cube", "none", false, 3, 1),
        ],
        &["reach", "grasp", "release"],
    );
    let mut boot = reach_bootstrap(5, 5);
    boot.push(plain("grasp"));
    boot.push(plain("release"));
    let cfg = AgentConfig {
        weights: Weights {
            similarity: 0.5,
            novelty: 0.5,
            object: 0.6,
            schema: 0.4,
        },
        bootstrap: boot,
        ..paper()
    };
    (g, cfg)
}

/// Experiment 1A's world before the test stage: red cube at (1, 3), hand (0, 0), reach only.
pub fn exp1a(similarity: f64) -> (Grid, AgentConfig) {
    let g = Grid::new(
        5,
        5,
        (0, 0),
        vec![obj("familiar", "red", "cube", "hard", true, 1, 3)],
        &["reach"],
    );
    let cfg = AgentConfig {
        weights: Weights {
            similarity,
            novelty: 1.0 - similarity,
            object: 0.6,
            schema: 0.4,
        },
        bootstrap: reach_bootstrap(5, 5),
        ..paper()
    };
    (g, cfg)
}

/// Experiment 1B: one red cube at (2, 2), hand at (2, 2), press and squish only.
pub fn exp1b(schema_weight: f64) -> (Grid, AgentConfig) {
    let g = Grid::new(
        5,
        5,
        (2, 2),
        vec![obj("cube", "red", "cube", "hard", true, 2, 2)],
        &["press", "squish"],
    );
    let cfg = AgentConfig {
        weights: Weights {
            similarity: 0.5,
            novelty: 0.5,
            object: 1.0 - schema_weight,
            schema: schema_weight,
        },
        bootstrap: vec![plain("press"), plain("squish")],
        ..paper()
    };
    (g, cfg)
}

/// The mock-body tests hold the `paper` preset's readings (docs/model.md); the default preset
/// is measured on the world suite instead.
pub fn paper() -> AgentConfig {
    let mut c = AgentConfig::default();
    c.set_excitation(ExcitationModel::Paper);
    c
}
