//! Graphviz DOT output of a world graph, labelled with item descriptions.

use std::fmt::Write;

use mead_abstraction::{Attribute, Identity};

use crate::WorldGraph;

impl WorldGraph {
    /// The graph in Graphviz DOT, ready for `dot -Tsvg`.
    ///
    /// Each node is labelled with one "description: attribute" line per item (e.g.
    /// "ebony wand: in_inventory"), the start node drawn with a double border; each edge with
    /// the changed item, its new attribute and the probability (e.g. "ebony wand → used
    /// (0.93)"). `describe` names identities; `attribute_names[a]` names attribute `a` (an
    /// attribute past the end of the list is written `attr<a>`). Labels are escaped, so any
    /// text is safe.
    pub fn to_dot(
        &self,
        describe: impl Fn(Identity) -> String,
        attribute_names: &[&str],
    ) -> String {
        let attribute = |a: Attribute| {
            attribute_names
                .get(usize::from(a.0))
                .map_or_else(|| format!("attr{}", a.0), |name| (*name).to_owned())
        };
        let mut out = String::from("digraph world {\n  node [shape=box];\n");
        for (i, state) in self.nodes.iter().enumerate() {
            let lines: Vec<String> = state
                .items()
                .iter()
                .map(|item| format!("{}: {}", describe(item.identity), attribute(item.attribute)))
                .collect();
            let label = if lines.is_empty() {
                "(no items)".to_owned()
            } else {
                lines
                    .iter()
                    .map(|l| escape(l))
                    .collect::<Vec<_>>()
                    .join("\\n")
            };
            let start = if i == 0 { ", peripheries=2" } else { "" };
            writeln!(out, "  n{i} [label=\"{label}\"{start}];").expect("writing to a String");
        }
        for edge in &self.edges {
            let changes: Vec<String> = edge
                .behaviour
                .changes()
                .map(|c| format!("{} → {}", describe(c.item.identity), attribute(c.to)))
                .collect();
            let label = format!("{} ({:.2})", changes.join(" & "), edge.prob);
            writeln!(
                out,
                "  n{} -> n{} [label=\"{}\"];",
                edge.from,
                edge.to,
                escape(&label)
            )
            .expect("writing to a String");
        }
        out.push_str("}\n");
        out
    }
}

/// `text` as the inside of a DOT double-quoted string: `\` and `"` escaped, line breaks as
/// `\n`.
fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '\\' => out.push_str("\\\\"),
            '"' => out.push_str("\\\""),
            '\n' => out.push_str("\\n"),
            '\r' => {}
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::toy::{behaviour, item, state};
    use crate::{Edge, WorldGraph};
    use mead_abstraction::AbstractState;

    fn names(id: Identity) -> String {
        match id.0 {
            0 => "ebony wand".to_owned(),
            1 => "a \"lucky\" C:\\ newt".to_owned(),
            n => format!("thing {n}"),
        }
    }

    #[test]
    fn dot_output_names_items_attributes_and_probabilities() {
        let graph = WorldGraph {
            nodes: vec![state(&[2, 0]), AbstractState::new([item(0, 4), item(1, 0)])],
            edges: vec![Edge {
                from: 0,
                to: 1,
                behaviour: behaviour(0, 2, 4),
                prob: 0.9312,
            }],
            starts: 1,
            origin: vec![0, 0],
            ..WorldGraph::default()
        };
        let attrs = ["in_world", "on_hero", "in_inventory", "levitating"];
        let dot = graph.to_dot(names, &attrs);
        assert!(dot.starts_with("digraph world {\n"));
        assert!(dot.ends_with("}\n"));
        assert!(dot.contains(
            r#"n0 [label="ebony wand: in_inventory\na \"lucky\" C:\\ newt: in_world", peripheries=2];"#
        ));
        // Attribute 4 has no name in the list.
        assert!(dot.contains(r#"n1 [label="ebony wand: attr4\n"#));
        assert!(dot.contains(r#"n0 -> n1 [label="ebony wand → attr4 (0.93)"];"#));
    }

    #[test]
    fn escaping_keeps_every_label_inside_its_quotes() {
        assert_eq!(escape("a\"b\\c\nd\r"), "a\\\"b\\\\c\\nd");
        let empty = WorldGraph {
            nodes: vec![AbstractState::default()],
            starts: 1,
            origin: vec![0],
            ..WorldGraph::default()
        };
        assert!(
            empty
                .to_dot(names, &[])
                .contains("n0 [label=\"(no items)\", peripheries=2];")
        );
    }
}
