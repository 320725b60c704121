//! Graphviz DOT output of a world graph, labelled with item descriptions.

use std::fmt::Write;

use mead_abstraction::{AbstractState, Attribute, Behaviour, Change, Identity, Item};

use crate::WorldGraph;

/// How items are named: `describe` for identities, a list for attributes.
struct Names<'a, D> {
    describe: D,
    attributes: &'a [&'a str],
}

impl<D: Fn(Identity) -> String> Names<'_, D> {
    fn attribute(&self, a: Attribute) -> String {
        self.attributes
            .get(usize::from(a.0))
            .map_or_else(|| format!("attr{}", a.0), |name| (*name).to_owned())
    }

    /// "description: attribute".
    fn item(&self, item: Item) -> String {
        format!(
            "{}: {}",
            (self.describe)(item.identity),
            self.attribute(item.attribute)
        )
    }

    /// "description: attribute → new attribute", or "description: keeps attribute".
    fn change(&self, c: Change) -> String {
        let name = (self.describe)(c.item.identity);
        if c.is_keep() {
            format!("{name}: keeps {}", self.attribute(c.to))
        } else {
            let (from, to) = (self.attribute(c.item.attribute), self.attribute(c.to));
            format!("{name}: {from} → {to}")
        }
    }

    /// Every change of `b`, one per line.
    fn behaviour(&self, b: &Behaviour) -> String {
        b.changes()
            .map(|c| self.change(c))
            .collect::<Vec<_>>()
            .join("\n")
    }
}

/// The items of `state` missing from `start` ("+ …") and those of `start` missing from
/// `state` ("− …"), counted as multisets and grouped by identity, the additions first.
fn differences(start: &AbstractState, state: &AbstractState) -> Vec<(bool, Item)> {
    let (a, b) = (start.items(), state.items());
    let (mut i, mut j) = (0, 0);
    let mut out = Vec::new();
    while i < a.len() || j < b.len() {
        match (a.get(i), b.get(j)) {
            (Some(x), Some(y)) if x == y => {
                i += 1;
                j += 1;
            }
            (Some(x), Some(y)) if y < x => {
                out.push((true, *y));
                j += 1;
            }
            (Some(x), _) => {
                out.push((false, *x));
                i += 1;
            }
            (None, Some(y)) => {
                out.push((true, *y));
                j += 1;
            }
            (None, None) => unreachable!("the loop condition"),
        }
    }
    // Stable: within one identity and sign, the canonical item order is kept.
    out.sort_by_key(|&(added, item)| (item.identity, !added));
    out
}

impl WorldGraph {
    /// The graph in Graphviz DOT, ready for `dot -Tsvg`.
    ///
    /// A start node is labelled "start k" (k its index in [`nodes`](Self::nodes)) and its
    /// items, one "description: attribute" line each, and drawn with a double border; every
    /// other node only with what differs from the start it was reached from ("+ ebony wand:
    /// in_inventory", "− ebony wand: in_world"; with several starts, a first line "from start
    /// k"). An edge is labelled with each change of its behaviour and f (e.g. "ebony wand:
    /// in_inventory → used (0.93)"). The [`notes`](Self::notes), when there are any, are the
    /// graph's visible title (one clause a line) and `//` comments; with several starts, a
    /// start without an edge says which candidate came closest. `describe` names identities;
    /// `attribute_names[a]` names attribute `a` (an attribute past the end of the list is
    /// written `attr<a>`). Labels are escaped, so any text is safe, and the output depends
    /// only on the graph.
    pub fn to_dot(
        &self,
        describe: impl Fn(Identity) -> String,
        attribute_names: &[&str],
    ) -> String {
        let names = Names {
            describe,
            attributes: attribute_names,
        };
        let mut out = String::from("digraph world {\n");
        let plural =
            |n: usize, one: &str, many: &str| format!("{n} {}", if n == 1 { one } else { many });
        let line = format!(
            "World graph: edges X → Δ(X, b) with f(X, b) > {} from {}; {}, {}.",
            self.threshold,
            plural(self.starts, "start state", "start states"),
            plural(self.nodes.len(), "state", "states"),
            plural(self.edges.len(), "edge", "edges"),
        );
        let notes = self.notes_with(&names);
        for text in std::iter::once(&line).chain(&notes) {
            writeln!(out, "  // {}", comment(text)).expect("writing to a String");
        }
        if !notes.is_empty() {
            // One clause a line keeps the title narrow.
            let label = escape(&notes.join("\n").replace("; ", ";\n"));
            writeln!(out, "  graph [label=\"{label}\", labelloc=t];").expect("writing to a String");
        }
        out.push_str("  node [shape=box];\n");
        for i in 0..self.nodes.len() {
            let label = escape(&self.node_label(i, &names));
            let start = if self.is_start(i) {
                ", peripheries=2"
            } else {
                ""
            };
            writeln!(out, "  n{i} [label=\"{label}\"{start}];").expect("writing to a String");
        }
        for edge in &self.edges {
            let label = format!("{} ({:.2})", names.behaviour(&edge.behaviour), edge.prob);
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

    /// What a reader should know about the graph as a whole, one sentence each: why it has no
    /// edge (no start state, no candidate that changes a start, or no candidate above the
    /// threshold, with the largest f found among the starts' candidates and its behaviour),
    /// and that it was truncated at `max_nodes`. Empty for a graph with edges that was not
    /// truncated. [`to_dot`](Self::to_dot) writes these; a caller may also print them.
    pub fn notes(
        &self,
        describe: impl Fn(Identity) -> String,
        attribute_names: &[&str],
    ) -> Vec<String> {
        self.notes_with(&Names {
            describe,
            attributes: attribute_names,
        })
    }

    fn notes_with<D: Fn(Identity) -> String>(&self, names: &Names<'_, D>) -> Vec<String> {
        let mut notes = Vec::new();
        let threshold = self.threshold;
        if self.edges.is_empty() {
            notes.push(match self.strongest_overall() {
                _ if self.nodes.is_empty() => "No edge: no start state was given.".to_owned(),
                None => "No edge: no start state has a candidate behaviour that would change it."
                    .to_owned(),
                Some((k, best)) if best.prob > threshold => format!(
                    "No edge kept: the strongest candidate, {} from start {k} (f = {:.3}), leads \
                     to a state past max_nodes = {}.",
                    one_line(&names.behaviour(&best.behaviour)),
                    best.prob,
                    self.max_nodes,
                ),
                Some((k, best)) => format!(
                    "No edge: no candidate behaviour of the start state{} has f(X, b) > \
                     {threshold} under the model; the largest f among them is {:.3}, for {} \
                     from start {k}.",
                    if self.starts == 1 { "" } else { "s" },
                    best.prob,
                    one_line(&names.behaviour(&best.behaviour)),
                ),
            });
        }
        if self.truncated {
            notes.push(format!(
                "Truncated: the graph stopped at max_nodes = {} states; edges with f(X, b) > \
                 {threshold} to further states are left out.",
                self.max_nodes
            ));
        }
        notes
    }

    fn node_label<D: Fn(Identity) -> String>(&self, i: usize, names: &Names<'_, D>) -> String {
        let state = &self.nodes[i];
        let full = |lines: &mut Vec<String>| {
            if state.is_empty() {
                lines.push("(no items)".to_owned());
            }
            lines.extend(state.items().iter().map(|&item| names.item(item)));
        };
        let mut lines = Vec::new();
        if self.is_start(i) {
            lines.push(format!("start {i}"));
            full(&mut lines);
            let has_edge = self.edges.iter().any(|e| e.from == i);
            // With one start the graph's own note says why it has no edge.
            if self.starts > 1 && !has_edge {
                lines.push(match self.strongest.get(i).copied().flatten() {
                    Some(best) => format!(
                        "(no edge above {}; strongest: {} ({:.3}))",
                        self.threshold,
                        one_line(&names.behaviour(&best.behaviour)),
                        best.prob
                    ),
                    None => "(no candidate behaviour)".to_owned(),
                });
            }
            return lines.join("\n");
        }
        let Some(origin) = self.origin_of(i) else {
            full(&mut lines);
            return lines.join("\n");
        };
        if self.starts > 1 {
            lines.push(format!("from start {origin}"));
        }
        lines.extend(
            differences(&self.nodes[origin], state)
                .into_iter()
                .map(|(added, item)| {
                    format!("{} {}", if added { "+" } else { "−" }, names.item(item))
                }),
        );
        lines.join("\n")
    }
}

/// Several lines as one, joined by " & ".
fn one_line(text: &str) -> String {
    text.replace('\n', " & ")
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

/// `text` safe to end a `//` comment line: line breaks as spaces.
fn comment(text: &str) -> String {
    text.replace(['\n', '\r'], " ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::toy::{MapModel, behaviour, item, state};
    use crate::{Edge, SingleItemBehaviours, WorldGraph, extract_world_graph_from};
    use mead_abstraction::AbstractState;

    const ATTRS: [&str; 5] = [
        "in_world",
        "standing_on",
        "in_inventory",
        "levitating",
        "used",
    ];

    fn names(id: Identity) -> String {
        match id.0 {
            0 => "ebony wand".to_owned(),
            1 => "a \"lucky\" C:\\ newt".to_owned(),
            n => format!("thing {n}"),
        }
    }

    /// Lines of `dot` that hold `needle`.
    fn lines_with<'a>(dot: &'a str, needle: &str) -> Vec<&'a str> {
        dot.lines().filter(|l| l.contains(needle)).collect()
    }

    /// Wand (0) and newt (1), both in the world: pick up the wand, then zap it.
    fn wand_world() -> MapModel {
        MapModel::default()
            .with(&state(&[0, 0]), behaviour(0, 0, 2), 0.9)
            .with(&state(&[2, 0]), behaviour(0, 2, 4), 0.8)
            .with(&state(&[2, 0]), behaviour(1, 0, 1), 0.3)
    }

    const ALL: SingleItemBehaviours = SingleItemBehaviours { num_attributes: 5 };

    #[test]
    fn edges_name_the_item_its_old_and_its_new_attribute() {
        let graph = extract_world_graph_from(&wand_world(), &ALL, &[state(&[0, 0])], 0.5, 10);
        let dot = graph.to_dot(names, &ATTRS);
        assert!(dot.contains(r#"n0 -> n1 [label="ebony wand: in_world → in_inventory (0.90)"];"#));
        assert!(dot.contains(r#"n1 -> n2 [label="ebony wand: in_inventory → used (0.80)"];"#));
    }

    #[test]
    fn two_item_edges_show_both_changes_and_keeps_say_so() {
        let graph = WorldGraph {
            nodes: vec![state(&[0, 0]), state(&[2, 1])],
            starts: 1,
            origin: vec![0, 0],
            edges: vec![
                Edge {
                    from: 0,
                    to: 1,
                    behaviour: Behaviour::pair(
                        Change::new(item(0, 0), Attribute(2)),
                        Change::new(item(1, 0), Attribute(1)),
                    ),
                    prob: 0.75,
                },
                Edge {
                    from: 1,
                    to: 1,
                    behaviour: Behaviour::pair(
                        Change::new(item(0, 2), Attribute(2)),
                        Change::new(item(1, 1), Attribute(0)),
                    ),
                    prob: 0.6,
                },
            ],
            ..WorldGraph::default()
        };
        let dot = graph.to_dot(names, &ATTRS);
        assert!(dot.contains(
            r#"n0 -> n1 [label="ebony wand: in_world → in_inventory\na \"lucky\" C:\\ newt: in_world → standing_on (0.75)"];"#
        ));
        assert!(dot.contains(r#"[label="ebony wand: keeps in_inventory\n"#));
    }

    #[test]
    fn nodes_show_only_what_differs_from_their_start() {
        let graph = extract_world_graph_from(&wand_world(), &ALL, &[state(&[0, 0])], 0.5, 10);
        let dot = graph.to_dot(names, &ATTRS);
        // The start has its full contents...
        assert!(dot.contains(
            r#"n0 [label="start 0\nebony wand: in_world\na \"lucky\" C:\\ newt: in_world", peripheries=2];"#
        ));
        // ...the others only the wand's change, not the newt that stayed.
        assert!(
            dot.contains(r#"n1 [label="+ ebony wand: in_inventory\n− ebony wand: in_world"];"#)
        );
        assert!(dot.contains(r#"n2 [label="+ ebony wand: used\n− ebony wand: in_world"];"#));
        assert!(lines_with(&dot, "newt").iter().all(|l| l.contains("n0 [")));
        // A graph with edges and no truncation has no note.
        assert!(graph.notes(names, &ATTRS).is_empty());
        assert!(!dot.contains("graph [label"));
    }

    #[test]
    fn differences_count_copies_and_group_by_identity() {
        let start = AbstractState::new([item(0, 0), item(0, 0), item(1, 1), item(2, 0)]);
        let now = AbstractState::new([item(0, 0), item(0, 2), item(1, 1), item(2, 3)]);
        assert_eq!(
            differences(&start, &now),
            [
                (true, item(0, 2)),
                (false, item(0, 0)),
                (true, item(2, 3)),
                (false, item(2, 0))
            ]
        );
        assert!(differences(&now, &now).is_empty());
    }

    #[test]
    fn with_several_starts_nodes_say_which_start_they_come_from() {
        let model = wand_world().with(&state(&[4, 4]), behaviour(1, 4, 0), 0.2);
        let starts = [state(&[0, 0]), state(&[4, 4]), state(&[2, 0])];
        let graph = extract_world_graph_from(&model, &ALL, &starts, 0.5, 10);
        let dot = graph.to_dot(names, &ATTRS);
        assert!(dot.contains("n0 [label=\"start 0\\n"));
        assert!(dot.contains("n2 [label=\"start 2\\n"));
        // Start 1 has no edge and says what came closest.
        assert!(dot.contains(
            r#"newt: used\n(no edge above 0.5; strongest: a \"lucky\" C:\\ newt: used → in_world (0.200))", peripheries=2];"#
        ));
        // The used wand is one step from start 2, so it is labelled against start 2.
        assert!(dot.contains(
            r#"n3 [label="from start 2\n+ ebony wand: used\n− ebony wand: in_inventory"];"#
        ));
        assert_eq!(dot, graph.to_dot(names, &ATTRS));
    }

    #[test]
    fn an_empty_graph_says_why_and_names_the_largest_f() {
        let graph = extract_world_graph_from(&wand_world(), &ALL, &[state(&[0, 0])], 0.95, 10);
        let dot = graph.to_dot(names, &ATTRS);
        let note = "No edge: no candidate behaviour of the start state has f(X, b) > 0.95 under \
                    the model; the largest f among them is 0.900, for ebony wand: in_world → \
                    in_inventory from start 0.";
        assert_eq!(graph.notes(names, &ATTRS), [note]);
        assert!(dot.contains(&format!("  // {note}\n")));
        let title = note.replace("; ", ";\\n");
        assert!(dot.contains(&format!("  graph [label=\"{title}\", labelloc=t];\n")));
        assert!(dot.contains("// World graph: edges X → Δ(X, b) with f(X, b) > 0.95 from 1 start state; 1 state, 0 edges."));
    }

    #[test]
    fn an_empty_graph_without_candidates_or_starts_says_so() {
        let none = |_: &AbstractState| Vec::new();
        let graph = extract_world_graph_from(&wand_world(), &none, &[state(&[0, 0])], 0.5, 10);
        assert_eq!(
            graph.notes(names, &ATTRS),
            ["No edge: no start state has a candidate behaviour that would change it."]
        );
        let nothing = extract_world_graph_from(&wand_world(), &ALL, &[], 0.5, 10);
        assert_eq!(
            nothing.notes(names, &ATTRS),
            ["No edge: no start state was given."]
        );
        assert!(
            nothing
                .to_dot(names, &ATTRS)
                .ends_with("node [shape=box];\n}\n")
        );
    }

    #[test]
    fn truncation_is_noted_visibly() {
        let graph = extract_world_graph_from(&wand_world(), &ALL, &[state(&[0, 0])], 0.5, 2);
        let note = "Truncated: the graph stopped at max_nodes = 2 states; edges with f(X, b) > \
                    0.5 to further states are left out.";
        assert_eq!(graph.notes(names, &ATTRS), [note]);
        let title = note.replace("; ", ";\\n");
        let dot = graph.to_dot(names, &ATTRS);
        assert!(dot.contains(&format!("graph [label=\"{title}\"")));
        let starved = extract_world_graph_from(&wand_world(), &ALL, &[state(&[0, 0])], 0.5, 1);
        assert_eq!(
            starved.notes(names, &ATTRS)[0],
            "No edge kept: the strongest candidate, ebony wand: in_world → in_inventory from \
             start 0 (f = 0.900), leads to a state past max_nodes = 1."
        );
    }

    #[test]
    fn unnamed_attributes_and_hand_built_graphs_still_print() {
        let graph = WorldGraph {
            nodes: vec![state(&[2, 0]), AbstractState::new([item(0, 7), item(1, 0)])],
            edges: vec![Edge {
                from: 0,
                to: 1,
                behaviour: behaviour(0, 2, 7),
                prob: 0.9312,
            }],
            ..WorldGraph::default()
        };
        let dot = graph.to_dot(names, &ATTRS);
        assert!(dot.starts_with("digraph world {\n"));
        assert!(dot.ends_with("}\n"));
        // No start is known: every node shows its full contents.
        assert!(
            dot.contains(r#"n1 [label="ebony wand: attr7\na \"lucky\" C:\\ newt: in_world"];"#)
        );
        assert!(dot.contains(r#"n0 -> n1 [label="ebony wand: in_inventory → attr7 (0.93)"];"#));
    }

    #[test]
    fn escaping_keeps_every_label_inside_its_quotes() {
        assert_eq!(escape("a\"b\\c\nd\r"), "a\\\"b\\\\c\\nd");
        assert_eq!(comment("a\nb\r\nc"), "a b  c");
        let empty = WorldGraph {
            nodes: vec![AbstractState::default()],
            starts: 1,
            origin: vec![0],
            ..WorldGraph::default()
        };
        let dot = empty.to_dot(|_| "x\"\\\ny".to_owned(), &[]);
        assert!(dot.contains("n0 [label=\"start 0\\n(no items)\", peripheries=2];"));
        // Every line outside comments has an even number of unescaped quotes.
        let graph = extract_world_graph_from(&wand_world(), &ALL, &[state(&[0, 0])], 0.5, 2);
        let nasty = |_: Identity| "say \"hi\\\" \n\\".to_owned();
        for dot in [dot, graph.to_dot(nasty, &ATTRS)] {
            for line in dot.lines().filter(|l| !l.trim_start().starts_with("//")) {
                let unescaped = line
                    .replace("\\\\", "")
                    .replace("\\\"", "")
                    .matches('"')
                    .count();
                assert_eq!(unescaped % 2, 0, "{line}");
            }
            assert!(dot.lines().all(|l| !l.contains('\r')));
        }
    }
}
