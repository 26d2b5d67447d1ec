//! The learned schema graph as Graphviz DOT (petgraph's DOT writer).
//!
//! Schemas are boxes labelled with their action and key pre/postconditions; a solid arrow
//! `a → b` means a's postconditions entail b's preconditions (the links chains are built from).
//! Chains are octagons joined to their member schemas by numbered dotted arrows; motor programs
//! are filled. Bootstrap schemas are dashed, generalised ones blue.

use std::fmt;

use petgraph::dot::{Config, Dot};
use petgraph::graph::DiGraph;

use crate::agent::graph::SchemaGraph;

/// How many pre/postconditions a node label lists before it says "… and N more".
const LABEL_LINES: usize = 3;

enum Node {
    Schema {
        label: String,
        bootstrap: bool,
        generalised: bool,
    },
    Chain {
        label: String,
        motor: bool,
    },
}

impl fmt::Display for Node {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Node::Schema { label, .. } | Node::Chain { label, .. } => f.write_str(label),
        }
    }
}

enum Edge {
    Link,
    Member(usize),
}

impl fmt::Display for Edge {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Edge::Link => Ok(()),
            Edge::Member(i) => write!(f, "{i}"),
        }
    }
}

fn listed(title: &str, items: &[String]) -> String {
    if items.is_empty() {
        return String::new();
    }
    let mut s = format!("{title}:\n");
    for item in items.iter().take(LABEL_LINES) {
        s.push_str("  ");
        s.push_str(item);
        s.push('\n');
    }
    if items.len() > LABEL_LINES {
        s.push_str(&format!("  … and {} more\n", items.len() - LABEL_LINES));
    }
    s
}

/// Leave out the bootstrap schemas that were never executed: in a 5 × 5 grid they are 25
/// unconnected reaches that bury what was learned. `dps graph --all` keeps them.
pub fn prune_unused_bootstrap(graph: &mut SchemaGraph) {
    let unused: std::collections::BTreeSet<String> = graph
        .nodes
        .iter()
        .filter(|n| n.bootstrap && n.activations == 0)
        .map(|n| n.id.clone())
        .collect();
    graph.nodes.retain(|n| !unused.contains(&n.id));
    graph
        .edges
        .retain(|e| !unused.contains(&e.from) && !unused.contains(&e.to));
}

/// Render the graph as a DOT document that `dot -Tsvg` lays out.
pub fn to_dot(graph: &SchemaGraph) -> String {
    let mut g: DiGraph<Node, Edge> = DiGraph::new();
    let mut index = std::collections::BTreeMap::new();
    for n in &graph.nodes {
        let mut label = format!("{}: {}\n", n.id, n.action);
        label.push_str(&listed("pre", &n.pre));
        label.push_str(&listed("post", &n.post));
        label.push_str(&format!("{}/{} successes\n", n.successes, n.activations));
        let i = g.add_node(Node::Schema {
            label,
            bootstrap: n.bootstrap,
            generalised: n.generalised,
        });
        index.insert(n.id.clone(), i);
    }
    for e in &graph.edges {
        if let (Some(&a), Some(&b)) = (index.get(&e.from), index.get(&e.to)) {
            g.add_edge(a, b, Edge::Link);
        }
    }
    for c in &graph.chains {
        let label = format!(
            "{}: {}\n{}/{} successes\n",
            c.id,
            if c.motor_program {
                "motor program"
            } else {
                "chain"
            },
            c.successes,
            c.activations
        );
        let ci = g.add_node(Node::Chain {
            label,
            motor: c.motor_program,
        });
        for (k, m) in c.members.iter().enumerate() {
            if let Some(&mi) = index.get(m) {
                g.add_edge(ci, mi, Edge::Member(k + 1));
            }
        }
    }
    let dot = Dot::with_attr_getters(
        &g,
        &[Config::RankDir(petgraph::dot::RankDir::LR)],
        &|_, e| match e.weight() {
            Edge::Link => String::new(),
            Edge::Member(_) => "style = dotted, color = \"gray40\", fontcolor = \"gray40\"".into(),
        },
        &|_, (_, n)| {
            match n {
            Node::Schema {
                bootstrap,
                generalised,
                ..
            } => {
                let style = if *bootstrap { "\"rounded,dashed\"" } else { "rounded" };
                let colour = if *generalised { ", color = \"blue\"" } else { "" };
                format!("shape = box, style = {style}, fontname = \"Helvetica\"{colour}")
            }
            Node::Chain { motor: true, .. } => "shape = doubleoctagon, style = filled, fillcolor = \"gold\", fontname = \"Helvetica\"".into(),
            Node::Chain { motor: false, .. } => "shape = octagon, fontname = \"Helvetica\"".into(),
        }
        },
    );
    format!("{dot}")
}

/// The graph as pretty JSON (the same data, for scripts).
pub fn to_json(graph: &SchemaGraph) -> String {
    serde_json::to_string_pretty(graph).unwrap_or_else(|_| "{}".into()) + "\n"
}
