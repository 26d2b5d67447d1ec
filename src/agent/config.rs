//! The agent block of a scenario, as the agent uses it (checked by `crate::model`).

use serde::{Deserialize, Serialize};

use crate::body::{ActionCall, Observation};

/// The four weights of the excitation (eqs. 6 and 8): ω1..ω4.
///
/// Changing them simulates different infants (section 2.1.4); the checker guarantees
/// `similarity + novelty == 1` and `object + schema == 1`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Weights {
    /// ω1: preference for what resembles past experience.
    pub similarity: f64,
    /// ω2: preference for novel, less habituated objects.
    pub novelty: f64,
    /// ω3: weight of the object part of the excitation.
    pub object: f64,
    /// ω4: weight of the schema's own reliability λ (eq. 7).
    pub schema: f64,
}

impl Default for Weights {
    fn default() -> Self {
        Weights {
            similarity: 0.5,
            novelty: 0.5,
            object: 0.6,
            schema: 0.4,
        }
    }
}

/// A named set of [`Readings`]: `--excitation NAME` and `excitation NAME` in the agent block.
///
/// `paper` and `authors` reproduce `docs/experiments.md`; `play` is the default, the reading
/// that plays best on the world suite while keeping the paper's results (`docs/model.md`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ExcitationModel {
    /// Equations 1–8 of the paper, each schema scored by the object(s) its action aims at.
    Paper,
    /// The formulas of the authors' own implementation.
    Authors,
    /// The paper's equations with the readings that let the agent play in worlds the paper
    /// never described (object–action statistics, enabling links, focused conditions, ...).
    #[default]
    Play,
}

impl ExcitationModel {
    pub const NAMES: [&'static str; 3] = ["paper", "authors", "play"];

    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "paper" => Some(ExcitationModel::Paper),
            "authors" => Some(ExcitationModel::Authors),
            "play" => Some(ExcitationModel::Play),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            ExcitationModel::Paper => "paper",
            ExcitationModel::Authors => "authors",
            ExcitationModel::Play => "play",
        }
    }

    /// The readings this preset stands for.
    pub fn readings(self) -> Readings {
        match self {
            ExcitationModel::Paper => Readings::PAPER,
            ExcitationModel::Authors => Readings::AUTHORS,
            ExcitationModel::Play => Readings::PLAY,
        }
    }
}

/// Declares a switch: an enum whose variants have the names users write (`habituation: pair`).
macro_rules! switch {
    ($(#[$doc:meta])* $name:ident { $($(#[$vdoc:meta])* $variant:ident = $text:literal),+ $(,)? }) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
        #[serde(rename_all = "snake_case")]
        pub enum $name { $($(#[$vdoc])* $variant),+ }
        impl $name {
            /// The names users write, in declaration order.
            pub const NAMES: &'static [&'static str] = &[$($text),+];
            pub fn from_name(s: &str) -> Option<Self> {
                match s { $($text => Some($name::$variant),)+ _ => None }
            }
            pub fn name(self) -> &'static str {
                match self { $($name::$variant => $text),+ }
            }
        }
    };
}

/// The same declaration for the words of `adapt` rules (`agent/adapt.rs`).
pub(crate) use switch;

switch! {
    /// Eq. 1: how a perceived object is compared with a schema's objects.
    Similarity {
        /// Eq. 1 and footnote 2: same sensor, property by property, averaged.
        Eq1 = "eq1",
        /// The authors' code: location properties weigh 25 %, whatever the sensor.
        Authors = "authors",
    }
}

switch! {
    /// Which objects a schema is scored by (Alg. 1's loop over objects).
    Aim {
        /// The objects its action is aimed at (object–action pairs; section 2); a schema aimed
        /// at nothing competes only when no schema is aimed at anything.
        Pair = "pair",
        /// As `pair`, but a schema aimed at nothing (a reach into an empty cell, a push beside
        /// a crate) always competes, on its λ alone (its object part is 0).
        Open = "open",
        /// As `pair`, but an action without location arguments (a push, a press) where the
        /// body is at no object competes, on its λ alone: the hand beside the crate can push
        /// it. A reach into an empty cell still does not.
        Here = "here",
        /// Every perceived object, as the authors' code does.
        Scene = "scene",
    }
}

switch! {
    /// Eq. 8: how the per-object excitations φ are combined.
    ObjectTerm {
        /// The mean (eq. 8 as written).
        Mean = "mean",
        /// Mean plus sample variance (the authors' code).
        MeanVariance = "mean_variance",
    }
}

switch! {
    /// Eq. 2: novelty as a function of τ1.
    Novelty {
        /// `(1 + cos(4.75 τ1)) / 2`.
        Eq2 = "eq2",
        /// `1 − 4 (τ1 (1.55 − 1.2 τ1))²` (the authors' code).
        Authors = "authors",
    }
}

switch! {
    /// What novelty and habituation (eqs. 2–5) are counted per.
    Keys {
        /// One count per property value (`visual colour red`, `visual x 3`).
        Feature = "feature",
        /// Per object without its location (the authors' code: an identical cube elsewhere is
        /// the same).
        Kind = "kind",
        /// Per whole object perception.
        Object = "object",
        /// Per object–action pair (the whole object): grasping a familiar cube is still new.
        Pair = "pair",
        /// Per object–action pair, the object without its location (as `kind`): carrying a
        /// cube elsewhere does not make it new.
        PairKind = "pair_kind",
        /// Per object–action pair in a body state: the pair (the whole object) and what the
        /// body feels before the action (its properties other than location, e.g. its grip),
        /// so reaching a cube with an empty hand is new after reaching it holding a ball.
        PairBody = "pair_body",
    }
}

switch! {
    /// The action of an object–action pair (`keys: pair`, `pair_kind`, `pair_body`): which of
    /// a call's arguments make it another action for novelty and habituation (eqs. 2–5). The
    /// paper's actions take only a place (reach x y); a world's own action may take a choice
    /// (push left, push right).
    PairAction {
        /// The action's name alone: having pushed the crate right habituates pushing it left.
        Name = "name",
        /// The name with its symbolic and yes/no arguments (`push left`): a new direction is a
        /// new action on a familiar object. Numeric arguments, the place an action is aimed at,
        /// stay out: the object's own location already keys it.
        Choices = "choices",
    }
}

switch! {
    /// Eqs. 4–5: which executions habituate.
    Habituation {
        /// Eq. 4: schemas containing the perception that ran at least twice, mean `T_s / T_c`.
        Eq4 = "eq4",
        /// The authors' code: the last three executions, once there are three.
        Recent3 = "recent3",
    }
}

switch! {
    /// Eq. 7: a schema's reliability λ.
    Lambda {
        /// `S_r · e^(−1.1 T_s / T_c)`.
        Eq7 = "eq7",
        /// `e^(−1.1 T_s / T_c) · (1 + successes) / (1 + activations)` (the authors' code).
        Authors = "authors",
    }
}

switch! {
    /// Alg. 1 lines 28–41: how a chain is scored against schemas.
    ChainScore {
        /// `min(Diff / 2 len, 1) · recency · C_r`, on its own scale.
        Diff = "diff",
        /// The authors' code (final postconditions not present now, members' recency).
        Authors = "authors",
        /// Eq. 8 for a chain: `ω3 · (its members' object part) + ω4 · min(Diff / 2 len, 1) ·
        /// recency · C_r`, on the schemas' scale, so habituation fades a chain too.
        Eq8 = "eq8",
        /// As `eq8`, but the object part is its most exciting member's: a new chain is at
        /// least as exciting as its best step, and fades only when all its steps have.
        Eq8Max = "eq8_max",
        /// As `eq8`, but a member after the first is as similar (eq. 1) as can be to the
        /// objects it is scored by: they are its focus, its own experience, also those its
        /// action removed or moved, which its postconditions no longer hold as they were (so
        /// a chain ending in the release that drops the cube is not less similar than the
        /// same chain without it).
        Eq8Own = "eq8_own",
    }
}

switch! {
    /// How a chain's recency decays.
    Recency {
        /// Eq. 7's `e^(−1.1 T_last / T_c)` (never below e^−1.1 ≈ 0.33).
        Eq7 = "eq7",
        /// `1 − e^(−(T_c − T_last) / 3)`: just run, near 0; recovers over a few steps.
        Elapsed = "elapsed",
        /// Eq. 7's, with `T_last` and `C_r` those of the chain's action sequence: the last run
        /// of any chain with its actions, and their successes over their runs. A chain found
        /// again through other schemas with the same actions is the same behaviour, not a new
        /// one (as `failure: actions` reads a failure).
        Actions = "actions",
        /// Eq. 7's, and a chain that has never run is as fresh and as reliable as its stalest
        /// member: its `recency · C_r · min_i S_r` is the least λ (eq. 7) of its members. A
        /// never-run chain has no statistics of its own; its members' are what the agent knows
        /// of it, so a new order of habituated schemas is not new behaviour.
        Members = "members",
        /// Eq. 7's, and a chain that has never run is as fresh as its freshest member: its
        /// `T_last` is the earliest of its members' last runs (a member never run, 0: a chain
        /// with a new schema in it is new, section 2.9), so a new order of schemas that all ran
        /// lately is not new behaviour.
        Freshest = "freshest",
        /// As `actions`, for a chain that has never run only: it inherits `T_last` and `C_r`
        /// from the chains run with its action sequence; a chain that ran keeps its own.
        Inherit = "inherit",
        /// Eq. 7's, and a chain that has never run last ran when its action sequence last ran
        /// inside a chain that did (as consecutive members of it): a new chain that only
        /// re-groups what a chain just did, or adds a step to it, is not new behaviour. What
        /// was done as single schemas does not count, so a chain of steps that play did one
        /// by one is still new when it is first put together (section 2.9).
        Part = "part",
    }
}

switch! {
    /// Alg. 1 line 8 and Alg. 2 line 29: which of the paths found to one target state are
    /// candidates. Alg. 1 adds one chain per schema in memory, `findPath(WS, S.post)`, and
    /// Alg. 2 returns "the chain with highest prob" of those it found.
    PathChoice {
        /// Every path is a candidate (Alg. 1 lines 28–41 score every chain).
        All = "all",
        /// Of the paths ending in the same schema, only the one with the highest mean λ of its
        /// members (eq. 7 as `prob(S)`, which the paper leaves to Sheldon 2013; the most
        /// excited of equals): a new order of the same habituated schemas is not another
        /// candidate.
        Best = "best",
        /// As `best`, with the members' mean success rate `S_r` as `prob(S)`.
        BestRate = "best_rate",
    }
}

switch! {
    /// Section 2.2.1: what a failed chain rules out in the next step(s).
    Failure {
        /// The chain that failed.
        Chain = "chain",
        /// Every chain with the same action sequence.
        Actions = "actions",
    }
}

switch! {
    /// Alg. 1 line 20/42: how equal excitations are decided.
    Ties {
        /// The older schema or chain (lower id) wins, as the authors' code does.
        Age = "age",
        /// A seeded random choice among the equals (`--seed`): different infants.
        Random = "random",
        /// Among equal bootstrap schemas the action declared first wins (Alg. 1's strict `>`
        /// over the schemas in the order written) and a seeded random choice picks where it is
        /// aimed; learned schemas and chains: the older. An infant with a favourite action
        /// whose targets differ from seed to seed.
        Action = "action",
    }
}

switch! {
    /// What a learned schema's conditions keep.
    Conditions {
        /// The whole world state before (pre) and after (post).
        World = "world",
        /// The objects the action was aimed at, and the body.
        Focus = "focus",
        /// As `focus`, and the objects the action changed as they were before it (the cube a
        /// carrying reach moved): "carry the cube to the hole" then requires the cube in the
        /// hand, so a grasp of another toy does not link to it.
        Changed = "changed",
        /// As `focus`, and the percepts without a place (no location property) that the action
        /// left as they were: what the body feels and carries with it (the touch of a held
        /// toy during a carrying reach), as the body's grip is kept. A reach learned holding
        /// the block then needs the block felt in the hand, not only a closed hand.
        Carried = "carried",
    }
}

switch! {
    /// Section 2.1: when an executed schema counts as a success (`S_r`, eq. 7).
    Success {
        /// The world after matches its postconditions (the whole state after, for a learned
        /// schema).
        Post = "post",
        /// What its action brought about when it was learned came about again: its effects
        /// hold, and the objects of its preconditions that it changed or removed are gone
        /// (a schema without effects, a bootstrap one, is checked on its postconditions).
        /// A bystander that is different now does not make it fail.
        Effects = "effects",
        /// `post` for the schema's own record (`S_r`, and what is learned), `effects` for
        /// whether a chain reflex goes on after it (section 2.2.1): a chain is not stopped by a
        /// bystander its member's whole-world postconditions remember elsewhere.
        Chains = "chains",
        /// `effects` for whether it succeeded (`S_r`, and whether a chain reflex goes on), and
        /// learned from, as under `post`, whenever the world after does not match its
        /// postconditions (section 2: "the postconditions of a schema do not match the
        /// resulting phenomena"): a bystander that differs is no failure, but it is news.
        EffectsPost = "effects_post",
    }
}

switch! {
    /// Alg. 1 line 32: what `Diff(s_i, s_{i+1})` counts.
    Diff {
        /// The observations that differ between `pre(s_i)` and `post(s_{i+1})`, either way.
        Both = "both",
        /// Twice the observations of `pre(s_i)` that `post(s_{i+1})` no longer holds: what the
        /// step changed of what it is about. With focused preconditions, `both` counts every
        /// bystander of the whole-world postconditions as a change.
        Changed = "changed",
    }
}

switch! {
    /// Section 2.2: when schema `s` links to schema `t` in the pre/post graph.
    Links {
        /// `post(s)` ≅ `pre(t)` and `t` would still change something.
        Entail = "entail",
        /// And `s` brings about a property value `pre(t)` requires (`s` enables `t`).
        Enable = "enable",
        /// As `entail`, and `s → t` was experienced: `t` (or what was learned when it ran) ran
        /// right after `s` (or what was learned when `s` ran). Chains are then pieces of what
        /// the agent did, as in section 2.9 ("once the agent released the object, it
        /// discovered the Reach, Grasp, and Release chain").
        Experienced = "experienced",
        /// As `enable`, and what `t` was learned feeling through its action is felt after
        /// `s`: the percepts without a place in `post(t)` of sensors `t` did not change (the
        /// touch of the block a carrying reach moved) hold in the state `s` leads to, so a
        /// grasp of the ball does not link to the reach learned carrying the block.
        Felt = "felt",
        /// As `felt`, and what `t`'s action took along to where the body ended (the cube a
        /// carrying reach brought to the hole) is where the body is after `s`, so the reach
        /// learned carrying the cube does not follow a grasp of another toy that feels alike.
        Along = "along",
    }
}

switch! {
    /// What a chain may take after a bootstrap schema (section 2.2's links, for the schemas
    /// the agent starts with): a bootstrap schema predicts only what its action sets
    /// (`reach 1 3`: the hand at 1, 3), so by its postconditions it links to almost nothing.
    BootstrapLinks {
        /// Only the pre/post graph's links.
        Graph = "graph",
        /// Also the schemas its prediction written over the present state would let run (as
        /// `dps plan` predicts it): reaching the cube links to the learned grasp of the cube,
        /// so a chain can start from the world as it is after a reset.
        Predicted = "predicted",
    }
}

switch! {
    /// Which schemas chains are made of (the paper's future work, section 4: "chains with
    /// generalized schemas, so that the chains can be utilized with novel objects and in
    /// different situations").
    ChainMembers {
        /// Concrete schemas only: a chain runs where it was learned.
        Concrete = "concrete",
        /// Also the generalised form of every chain that succeeded: each member a generalised
        /// schema covers is replaced by it, and the chain is bound member by member, so a
        /// chain learned with the cube at one place runs with the cube at another.
        Generalised = "generalised",
    }
}

switch! {
    /// What a generalised schema's executions count in the statistics of eqs. 2–5.
    GeneralisedStats {
        /// Only its own λ (eq. 7): the perceptions it acts on are never habituated by it.
        Skip = "skip",
        /// Also the perceptions it was bound to in each execution (what it was aimed at, what
        /// appeared and vanished), as the concrete schema it stands for would.
        Bound = "bound",
    }
}

switch! {
    /// What a bootstrap schema's executions count in the statistics of eqs. 2–5. Its focus is
    /// empty (it was given, not learned from an experience), so eq. 3's "schemas containing the
    /// perception" never counts it: reaching an object that nothing happens to (a mark on the
    /// floor, a hole) stays novel and unhabituated for ever.
    BootstrapStats {
        /// Only its own λ (eq. 7), as eq. 3 reads.
        Skip = "skip",
        /// Also the perceptions it acted on in each execution (what it was aimed at, what
        /// appeared and vanished), as `generalised_stats: bound` counts a generalised schema's.
        Bound = "bound",
    }
}

switch! {
    /// What an execution changed: the observations that appeared and vanished, which make it
    /// an experience to learn from (section 2.1) and a learned schema's focus and effects.
    Change {
        /// Every observation not perceived exactly as before.
        Exact = "exact",
        /// With a numeric tolerance (noisy sensors, section 2.10), only observations with no
        /// counterpart alike within it (≅, property by property): a re-perception within the
        /// noise is no change. Without a tolerance the same as `exact`.
        Tolerant = "tolerant",
    }
}

switch! {
    /// How deep chains nest (the paper's future work, section 4: "chains of chains").
    ChainDepth {
        /// Chains of schemas (Alg. 2).
        One = "1",
        /// Also chains whose steps may be motor programs, longer than a chain of schemas may
        /// be (docs/model.md, "Chains of chains").
        Two = "2",
    }
}

/// Every reading of the paper the agent makes where the paper is silent, ambiguous or
/// inconsistent, as one switch each (`docs/model.md`). The excitation and learning code consult
/// this struct only; the presets are named sets of it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Readings {
    pub similarity: Similarity,
    pub aim: Aim,
    pub object_term: ObjectTerm,
    pub novelty: Novelty,
    pub keys: Keys,
    pub habituation: Habituation,
    pub lambda: Lambda,
    pub chain: ChainScore,
    pub recency: Recency,
    pub failure: Failure,
    /// How many steps a failure rules out (section 2.2.1: the next one).
    pub sit_out: u32,
    /// The most chains found and scored in one step (Alg. 2 enumerates every path, which grows
    /// with the graph's branching): paths are taken depth-first from the applicable schemas in
    /// id order until the budget is spent; the rest are not candidates in that step.
    #[serde(default = "default_chain_budget")]
    pub chain_budget: u32,
    /// The most chains kept that were found but never run (Alg. 2 stores every path it finds;
    /// a never-run chain has no statistics, so forgetting it loses nothing but its id). The
    /// ones found longest ago are forgotten first; found again, a chain gets a new id. Chains
    /// that have run are always kept.
    #[serde(default = "default_chain_store")]
    pub chain_store: u32,
    pub ties: Ties,
    pub conditions: Conditions,
    pub links: Links,
    #[serde(default = "default_chain_members")]
    pub chain_members: ChainMembers,
    #[serde(default = "default_generalised_stats")]
    pub generalised_stats: GeneralisedStats,
    #[serde(default = "default_chain_depth")]
    pub chain_depth: ChainDepth,
    #[serde(default = "default_success")]
    pub success: Success,
    #[serde(default = "default_diff")]
    pub diff: Diff,
    #[serde(default = "default_bootstrap_links")]
    pub bootstrap_links: BootstrapLinks,
    #[serde(default = "default_paths")]
    pub paths: PathChoice,
    #[serde(default = "default_pair_action")]
    pub pair_action: PairAction,
    #[serde(default = "default_bootstrap_stats")]
    pub bootstrap_stats: BootstrapStats,
    #[serde(default = "default_change")]
    pub change: Change,
}

/// A `--set`/`model { }` problem, in words.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct ReadingError {
    pub message: String,
    /// The names or values that would have been accepted (for did-you-mean).
    pub expected: Vec<&'static str>,
}

impl Readings {
    /// The paper's equations as `docs/model.md` reads them.
    pub const PAPER: Readings = Readings {
        similarity: Similarity::Eq1,
        aim: Aim::Pair,
        object_term: ObjectTerm::Mean,
        novelty: Novelty::Eq2,
        keys: Keys::Feature,
        habituation: Habituation::Eq4,
        lambda: Lambda::Eq7,
        chain: ChainScore::Diff,
        recency: Recency::Eq7,
        failure: Failure::Chain,
        sit_out: 1,
        chain_budget: 100_000,
        chain_store: 100_000,
        ties: Ties::Age,
        conditions: Conditions::World,
        links: Links::Entail,
        chain_members: ChainMembers::Concrete,
        generalised_stats: GeneralisedStats::Skip,
        chain_depth: ChainDepth::One,
        success: Success::Post,
        diff: Diff::Both,
        bootstrap_links: BootstrapLinks::Graph,
        paths: PathChoice::All,
        pair_action: PairAction::Name,
        bootstrap_stats: BootstrapStats::Skip,
        change: Change::Exact,
    };

    /// The authors' implementation.
    pub const AUTHORS: Readings = Readings {
        similarity: Similarity::Authors,
        aim: Aim::Scene,
        object_term: ObjectTerm::MeanVariance,
        novelty: Novelty::Authors,
        keys: Keys::Kind,
        habituation: Habituation::Recent3,
        lambda: Lambda::Authors,
        chain: ChainScore::Authors,
        recency: Recency::Eq7,
        failure: Failure::Chain,
        sit_out: 1,
        chain_budget: 100_000,
        chain_store: 100_000,
        ties: Ties::Age,
        conditions: Conditions::World,
        links: Links::Entail,
        chain_members: ChainMembers::Concrete,
        generalised_stats: GeneralisedStats::Skip,
        chain_depth: ChainDepth::One,
        success: Success::Post,
        diff: Diff::Both,
        bootstrap_links: BootstrapLinks::Graph,
        paths: PathChoice::All,
        pair_action: PairAction::Name,
        bootstrap_stats: BootstrapStats::Skip,
        change: Change::Exact,
    };

    /// The default: the paper's equations with the readings chosen on the world suite.
    pub const PLAY: Readings = Readings {
        keys: Keys::Pair,
        chain: ChainScore::Eq8Own,
        failure: Failure::Actions,
        ties: Ties::Action,
        conditions: Conditions::Focus,
        links: Links::Along,
        chain_budget: 2_000,
        chain_members: ChainMembers::Generalised,
        generalised_stats: GeneralisedStats::Bound,
        diff: Diff::Changed,
        bootstrap_links: BootstrapLinks::Predicted,
        change: Change::Tolerant,
        success: Success::EffectsPost,
        recency: Recency::Part,
        ..Readings::PAPER
    };

    /// The switch names, as users write them.
    pub const NAMES: [&'static str; 26] = [
        "similarity",
        "aim",
        "object_term",
        "novelty",
        "keys",
        "habituation",
        "lambda",
        "chain",
        "recency",
        "failure",
        "sit_out",
        "chain_budget",
        "chain_store",
        "ties",
        "conditions",
        "links",
        "chain_members",
        "generalised_stats",
        "chain_depth",
        "success",
        "diff",
        "bootstrap_links",
        "paths",
        "pair_action",
        "bootstrap_stats",
        "change",
    ];

    /// The values a switch takes (`sit_out` takes a whole number of steps).
    pub fn values(name: &str) -> Option<&'static [&'static str]> {
        Some(match name {
            "similarity" => Similarity::NAMES,
            "aim" => Aim::NAMES,
            "object_term" => ObjectTerm::NAMES,
            "novelty" => Novelty::NAMES,
            "keys" => Keys::NAMES,
            "habituation" => Habituation::NAMES,
            "lambda" => Lambda::NAMES,
            "chain" => ChainScore::NAMES,
            "recency" => Recency::NAMES,
            "failure" => Failure::NAMES,
            "sit_out" => &["1", "2", "3", "5", "10"],
            "chain_budget" => &["100", "1000", "2000", "10000", "100000"],
            "chain_store" => &["1000", "10000", "100000", "1000000"],
            "ties" => Ties::NAMES,
            "conditions" => Conditions::NAMES,
            "links" => Links::NAMES,
            "chain_members" => ChainMembers::NAMES,
            "generalised_stats" => GeneralisedStats::NAMES,
            "chain_depth" => ChainDepth::NAMES,
            "success" => Success::NAMES,
            "diff" => Diff::NAMES,
            "bootstrap_links" => BootstrapLinks::NAMES,
            "paths" => PathChoice::NAMES,
            "pair_action" => PairAction::NAMES,
            "bootstrap_stats" => BootstrapStats::NAMES,
            "change" => Change::NAMES,
            _ => return None,
        })
    }

    /// The current value of a switch, as users write it.
    pub fn get(&self, name: &str) -> Option<String> {
        Some(match name {
            "similarity" => self.similarity.name().into(),
            "aim" => self.aim.name().into(),
            "object_term" => self.object_term.name().into(),
            "novelty" => self.novelty.name().into(),
            "keys" => self.keys.name().into(),
            "habituation" => self.habituation.name().into(),
            "lambda" => self.lambda.name().into(),
            "chain" => self.chain.name().into(),
            "recency" => self.recency.name().into(),
            "failure" => self.failure.name().into(),
            "sit_out" => self.sit_out.to_string(),
            "chain_budget" => self.chain_budget.to_string(),
            "chain_store" => self.chain_store.to_string(),
            "ties" => self.ties.name().into(),
            "conditions" => self.conditions.name().into(),
            "links" => self.links.name().into(),
            "chain_members" => self.chain_members.name().into(),
            "generalised_stats" => self.generalised_stats.name().into(),
            "chain_depth" => self.chain_depth.name().into(),
            "success" => self.success.name().into(),
            "diff" => self.diff.name().into(),
            "bootstrap_links" => self.bootstrap_links.name().into(),
            "paths" => self.paths.name().into(),
            "pair_action" => self.pair_action.name().into(),
            "bootstrap_stats" => self.bootstrap_stats.name().into(),
            "change" => self.change.name().into(),
            _ => return None,
        })
    }

    /// Set one switch by name (`keys`, `pair`).
    pub fn set(&mut self, name: &str, value: &str) -> Result<(), ReadingError> {
        let Some(values) = Readings::values(name) else {
            return Err(ReadingError {
                message: format!("unknown reading `{name}`"),
                expected: Readings::NAMES.to_vec(),
            });
        };
        let numeric = name == "sit_out" || name == "chain_budget" || name == "chain_store";
        let bad = || ReadingError {
            message: format!(
                "`{value}` is not a value of `{name}`; it takes {}",
                if name == "sit_out" {
                    "a whole number of steps from 1 to 1000".to_string()
                } else if name == "chain_budget" || name == "chain_store" {
                    "a whole number of chains from 1 to 1000000".to_string()
                } else {
                    values
                        .iter()
                        .map(|v| format!("`{v}`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                }
            ),
            expected: if numeric { Vec::new() } else { values.to_vec() },
        };
        fn pick<T>(
            v: Option<T>,
            slot: &mut T,
            bad: impl Fn() -> ReadingError,
        ) -> Result<(), ReadingError> {
            *slot = v.ok_or_else(bad)?;
            Ok(())
        }
        match name {
            "similarity" => pick(Similarity::from_name(value), &mut self.similarity, bad),
            "aim" => pick(Aim::from_name(value), &mut self.aim, bad),
            "object_term" => pick(ObjectTerm::from_name(value), &mut self.object_term, bad),
            "novelty" => pick(Novelty::from_name(value), &mut self.novelty, bad),
            "keys" => pick(Keys::from_name(value), &mut self.keys, bad),
            "habituation" => pick(Habituation::from_name(value), &mut self.habituation, bad),
            "lambda" => pick(Lambda::from_name(value), &mut self.lambda, bad),
            "chain" => pick(ChainScore::from_name(value), &mut self.chain, bad),
            "recency" => pick(Recency::from_name(value), &mut self.recency, bad),
            "failure" => pick(Failure::from_name(value), &mut self.failure, bad),
            "sit_out" => pick(
                value.parse::<u32>().ok().filter(|n| (1..=1000).contains(n)),
                &mut self.sit_out,
                bad,
            ),
            "chain_budget" => pick(
                value
                    .parse::<u32>()
                    .ok()
                    .filter(|n| (1..=1_000_000).contains(n)),
                &mut self.chain_budget,
                bad,
            ),
            "chain_store" => pick(
                value
                    .parse::<u32>()
                    .ok()
                    .filter(|n| (1..=1_000_000).contains(n)),
                &mut self.chain_store,
                bad,
            ),
            "ties" => pick(Ties::from_name(value), &mut self.ties, bad),
            "conditions" => pick(Conditions::from_name(value), &mut self.conditions, bad),
            "chain_members" => pick(ChainMembers::from_name(value), &mut self.chain_members, bad),
            "generalised_stats" => pick(
                GeneralisedStats::from_name(value),
                &mut self.generalised_stats,
                bad,
            ),
            "chain_depth" => pick(ChainDepth::from_name(value), &mut self.chain_depth, bad),
            "success" => pick(Success::from_name(value), &mut self.success, bad),
            "diff" => pick(Diff::from_name(value), &mut self.diff, bad),
            "bootstrap_links" => pick(
                BootstrapLinks::from_name(value),
                &mut self.bootstrap_links,
                bad,
            ),
            "paths" => pick(PathChoice::from_name(value), &mut self.paths, bad),
            "pair_action" => pick(PairAction::from_name(value), &mut self.pair_action, bad),
            "bootstrap_stats" => pick(
                BootstrapStats::from_name(value),
                &mut self.bootstrap_stats,
                bad,
            ),
            "change" => pick(Change::from_name(value), &mut self.change, bad),
            _ => pick(Links::from_name(value), &mut self.links, bad),
        }
    }

    /// `name=value` pairs of every switch, in [`Readings::NAMES`] order (for traces and labels).
    pub fn pairs(&self) -> Vec<(&'static str, String)> {
        Readings::NAMES
            .iter()
            .map(|n| (*n, self.get(n).unwrap_or_default()))
            .collect()
    }
}

fn default_chain_store() -> u32 {
    Readings::PAPER.chain_store
}

/// Memories and traces written before the switch existed counted success on the
/// postconditions.
fn default_success() -> Success {
    Success::Post
}

/// Before the switch existed, Diff counted both ways.
fn default_diff() -> Diff {
    Diff::Both
}

/// Before the switch existed, chains followed the graph's links only.
fn default_bootstrap_links() -> BootstrapLinks {
    BootstrapLinks::Graph
}

/// Before the switch existed, every path was a candidate.
fn default_paths() -> PathChoice {
    PathChoice::All
}

/// Before the switch existed, a pair's action was its name.
fn default_pair_action() -> PairAction {
    PairAction::Name
}

/// Before the switch existed, bootstrap schemas counted only in their own λ.
fn default_bootstrap_stats() -> BootstrapStats {
    BootstrapStats::Skip
}

/// Before the switch existed, every observation not perceived exactly as before had changed.
fn default_change() -> Change {
    Change::Exact
}

fn default_chain_depth() -> ChainDepth {
    ChainDepth::One
}

fn default_generalised_stats() -> GeneralisedStats {
    GeneralisedStats::Skip
}

fn default_chain_members() -> ChainMembers {
    ChainMembers::Concrete
}

fn default_chain_budget() -> u32 {
    Readings::PAPER.chain_budget
}

impl Default for Readings {
    fn default() -> Self {
        ExcitationModel::default().readings()
    }
}

/// A schema the agent starts with: an action with no preconditions, and optionally what it is
/// expected to produce (the bootstrap reach predicts only the hand's new position).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BootstrapSchema {
    pub action: ActionCall,
    #[serde(default)]
    pub post: Vec<Observation>,
}

/// When a chain turns from a chain reflex into a motor program (section 2.2.2).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MotorProgramThreshold {
    /// At least this many successful runs (the paper: four).
    pub min_successes: u32,
    /// And a success rate above this (the paper: 80 %).
    pub min_rate: f64,
}

impl Default for MotorProgramThreshold {
    fn default() -> Self {
        MotorProgramThreshold {
            min_successes: 4,
            min_rate: 0.8,
        }
    }
}

/// Everything the agent block configures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AgentConfig {
    pub weights: Weights,
    /// The preset the readings started from (a label: `readings` decide).
    pub excitation: ExcitationModel,
    /// Every reading of the paper, one switch each (`model { ... }`, `--set`).
    #[serde(default)]
    pub readings: Readings,
    /// Seeds the random tie-breaking (`ties: random`); runs set it from `--seed`.
    #[serde(default)]
    pub seed: u64,
    /// Concrete bootstrap schemas (the checker expands "reach over every cell").
    pub bootstrap: Vec<BootstrapSchema>,
    /// The longest chain, in schemas (the paper: 5).
    pub chain_limit: usize,
    pub motor_program: MotorProgramThreshold,
    /// Numeric values within this fraction of their range match exactly (the iCub run: 0.10).
    pub tolerance: f64,
    /// How many candidates each [`crate::agent::Step`] lists, most excited first (`None`: all).
    #[serde(default)]
    pub trace_candidates: Option<usize>,
    /// Weights that change with experience (`adapt { }`; empty: fixed, as in the paper).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub adapt: Vec<super::adapt::AdaptRule>,
}

impl AgentConfig {
    /// Switch to a preset: its name and all its readings.
    pub fn set_excitation(&mut self, model: ExcitationModel) {
        self.excitation = model;
        self.readings = model.readings();
    }
}

impl Default for AgentConfig {
    fn default() -> Self {
        AgentConfig {
            weights: Weights::default(),
            excitation: ExcitationModel::default(),
            readings: Readings::default(),
            seed: 0,
            bootstrap: Vec::new(),
            chain_limit: 5,
            motor_program: MotorProgramThreshold::default(),
            tolerance: 0.0,
            trace_candidates: None,
            adapt: Vec::new(),
        }
    }
}
