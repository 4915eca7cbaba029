//! `grammars/heidenhain.toml`: what data can carry of the Klartext front end (cycles and
//! their parameters, refusals and their reasons, resolution), compiled once.

use serde::Deserialize;
use std::collections::BTreeMap;
use std::sync::OnceLock;

const TEXT: &str = include_str!("../../grammars/heidenhain.toml");

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    name: String,
    description: String,
    extensions: Vec<String>,
    #[allow(dead_code)]
    comment: String,
    numbers: Numbers,
    parameters: Parameters,
    cycles: BTreeMap<String, CycleFile>,
    harmless_cycles: BTreeMap<String, String>,
    refuse: Refuse,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Numbers {
    resolution_mm: usize,
    resolution_inch: usize,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Parameters {
    set_up_clearance: String,
    depth: String,
    surface: String,
    second_set_up_clearance: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CycleFile {
    // The cycle's name documents the TOML; holecomp names a cycle by its number.
    #[allow(dead_code)]
    name: String,
    #[serde(default)]
    refuse_nonzero: BTreeMap<String, String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Refuse {
    cycles: BTreeMap<String, String>,
    keywords: BTreeMap<String, String>,
    #[serde(rename = "fn")]
    fns: BTreeMap<String, String>,
}

/// A drilling cycle holecomp interprets.
#[derive(Clone, Debug)]
pub(crate) struct Cycle {
    /// Its number (200).
    pub number: u32,
    /// Parameters (Q numbers) that must be 0, and why.
    pub refuse_nonzero: Vec<(u32, String)>,
}

/// The compiled grammar.
#[derive(Clone, Debug)]
pub(crate) struct Grammar {
    /// `heidenhain`.
    pub name: String,
    /// One line for people.
    pub description: String,
    /// File extensions (lower case).
    pub extensions: Vec<String>,
    /// Decimals in mm and inch.
    pub resolution: (usize, usize),
    /// Q number of the set-up clearance (200).
    pub q_clearance: u32,
    /// Q number of the depth (201).
    pub q_depth: u32,
    /// Q number of the surface coordinate (203).
    pub q_surface: u32,
    /// Q number of the 2nd set-up clearance (204).
    pub q_second: u32,
    /// The drilling cycles, in number order.
    pub cycles: Vec<Cycle>,
    /// Cycles without effect on positions.
    pub harmless: BTreeMap<u32, String>,
    /// Refused cycles and why.
    pub refuse_cycles: BTreeMap<u32, String>,
    /// Refused first words and why.
    pub refuse_keywords: BTreeMap<String, String>,
    /// Refused FN numbers and why.
    pub refuse_fn: BTreeMap<u32, String>,
}

fn n(s: &str) -> u32 {
    s.parse()
        .expect("grammars/heidenhain.toml: cycle and FN keys are numbers")
}

fn numbered(m: BTreeMap<String, String>) -> BTreeMap<u32, String> {
    m.into_iter().map(|(k, v)| (n(&k), v)).collect()
}

fn q_number(s: &str) -> u32 {
    s.trim_start_matches(['Q', 'q'])
        .parse()
        .expect("grammars/heidenhain.toml: parameters are Q numbers")
}

impl Grammar {
    /// The shipped grammar.
    pub(crate) fn get() -> &'static Grammar {
        static G: OnceLock<Grammar> = OnceLock::new();
        G.get_or_init(|| {
            let f: File = toml::from_str(TEXT).expect("grammars/heidenhain.toml is valid");
            let mut g = Grammar {
                name: f.name,
                description: f.description,
                extensions: f.extensions,
                resolution: (f.numbers.resolution_mm, f.numbers.resolution_inch),
                q_clearance: q_number(&f.parameters.set_up_clearance),
                q_depth: q_number(&f.parameters.depth),
                q_surface: q_number(&f.parameters.surface),
                q_second: q_number(&f.parameters.second_set_up_clearance),
                cycles: f
                    .cycles
                    .into_iter()
                    .map(|(number, c)| Cycle {
                        number: n(&number),
                        refuse_nonzero: c
                            .refuse_nonzero
                            .into_iter()
                            .map(|(q, why)| (q_number(&q), why))
                            .collect(),
                    })
                    .collect(),
                harmless: numbered(f.harmless_cycles),
                refuse_cycles: numbered(f.refuse.cycles),
                refuse_keywords: f
                    .refuse
                    .keywords
                    .into_iter()
                    .map(|(k, v)| (k.to_ascii_uppercase(), v))
                    .collect(),
                refuse_fn: numbered(f.refuse.fns),
            };
            g.cycles.sort_by_key(|c| c.number);
            g
        })
    }

    /// The index of cycle `number` in [`Grammar::cycles`].
    pub(crate) fn cycle_index(&self, number: u32) -> Option<usize> {
        self.cycles.iter().position(|c| c.number == number)
    }

    /// Decimals of the resolution in `u`.
    pub(crate) fn min_decimals(&self, u: crate::units::Units) -> usize {
        match u {
            crate::units::Units::Mm => self.resolution.0,
            crate::units::Units::Inch => self.resolution.1,
        }
    }
}
