//! A plain, serialisable view of what the agent learned: schemas as nodes, pre/post links as
//! edges, and the chains found so far (for DOT, JSON and snapshots).

use serde::Serialize;

use super::memory::Memory;

/// One schema as a graph node.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GraphNode {
    pub id: String,
    pub action: String,
    pub pre: Vec<String>,
    pub post: Vec<String>,
    pub activations: u32,
    pub successes: u32,
    pub generalised: bool,
    pub bootstrap: bool,
}

/// A link: `from`'s postconditions entail `to`'s preconditions.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
pub struct GraphEdge {
    pub from: String,
    pub to: String,
}

/// One chain.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GraphChain {
    pub id: String,
    pub members: Vec<String>,
    pub successes: u32,
    pub activations: u32,
    pub motor_program: bool,
}

/// The whole graph, in id order.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SchemaGraph {
    pub nodes: Vec<GraphNode>,
    pub edges: Vec<GraphEdge>,
    pub chains: Vec<GraphChain>,
}

impl SchemaGraph {
    pub(crate) fn of(m: &Memory) -> SchemaGraph {
        let nodes = m
            .schemas()
            .iter()
            .map(|s| GraphNode {
                id: s.id.to_string(),
                action: s.action.to_string(),
                pre: s.pre.iter().map(|p| p.to_string()).collect(),
                post: s.post.iter().map(|p| p.to_string()).collect(),
                activations: s.activations,
                successes: s.successes,
                generalised: s.generalised,
                bootstrap: s.bootstrap,
            })
            .collect();
        let mut edges = Vec::new();
        for s in m.schemas() {
            for t in m.successors(s.id) {
                edges.push(GraphEdge {
                    from: s.id.to_string(),
                    to: t.to_string(),
                });
            }
        }
        let chains = m
            .chains()
            .iter()
            .map(|c| GraphChain {
                id: c.id.to_string(),
                members: c.members.iter().map(|s| s.to_string()).collect(),
                successes: c.successes,
                activations: c.activations,
                motor_program: c.motor,
            })
            .collect();
        SchemaGraph {
            nodes,
            edges,
            chains,
        }
    }
}
