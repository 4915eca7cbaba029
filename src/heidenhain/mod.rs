//! The Heidenhain TNC Klartext front end: `.h` programs and `.pnt` point tables.
//!
//! Klartext is not word-address G-code, so it has its own lossless lexer ([`lex`]), its
//! own interpreter and writer ([`program`]) and its point-table reader ([`table`]); they
//! yield the same [`DrillPoint`]s and [`Patch`]es as the word-address side, so the job
//! ([`crate::correct`]), the models and the reports are shared. What data can carry
//! (cycles, refusals, resolution) is in `grammars/heidenhain.toml`, compiled by the
//! `grammar` module.
//!
//! Semantics (see the README): a hole's X/Y is the position where the cycle is called;
//! its Z is the bottom, surface + depth (`Q203 + Q201`), its R the set-up clearance height
//! (`Q203 + Q200`), as the word-address side reports Z and R. In a `PATTERN DEF` point or
//! a point-table row, Z is that point's surface, added to `Q203`.

pub(crate) mod grammar;
pub mod lex;
pub mod program;
pub mod table;

use crate::correct::FrontEnd;
use crate::dialect::Dialect;
use crate::interp::{CycleId, DrillPoint};
use crate::rewrite::{Patch, Rewrite, Target};
use crate::syntax::Diagnostic;
use crate::units::Units;
pub use program::{tables_used, Tables};

/// Writes a Klartext number: explicit sign, at least `min` decimals (more if the number
/// it replaces had more), never `-0`.
pub(crate) fn write_number(v: f64, frac: usize, min: usize) -> String {
    let d = frac.max(min);
    let body = format!("{:.*}", d, v.abs());
    let zero = body.bytes().all(|b| b == b'0' || b == b'.');
    if v < 0.0 && !zero {
        format!("-{body}")
    } else {
        format!("+{body}")
    }
}

/// The value a written number reads back as.
pub(crate) fn read_number(text: &str) -> f64 {
    text.trim().parse().unwrap_or(f64::NAN)
}

/// Whether `d` is the Klartext front end.
pub fn is_klartext(d: &Dialect) -> bool {
    d.name == Grammar::get().name && d.extensions == Grammar::get().extensions
}

use grammar::Grammar;

/// The Klartext dialect as the shared code sees it: name, extensions, `;` comments,
/// resolution, and the drilling cycles as named calls (`CYCL DEF 200`).
pub fn dialect() -> Dialect {
    let g = Grammar::get();
    let mut d = Dialect::builtin("fanuc").expect("shipped");
    d.name = g.name.clone();
    d.description = g.description.clone();
    d.extensions = g.extensions.clone();
    d.comment = crate::dialect::CommentStyle::Semicolon;
    d.resolution = g.resolution;
    d.initial_units = crate::units::Units::Mm;
    d.calls = g
        .cycles
        .iter()
        .map(|c| crate::dialect::CycleCall {
            name: format!("CYCL DEF {}", c.number),
            params: Vec::new(),
        })
        .chain(std::iter::once(crate::dialect::CycleCall {
            name: TABLE_ROW.to_string(),
            params: Vec::new(),
        }))
        .collect();
    d
}

/// The "cycle" of a point-table row listed or corrected on its own (the table knows no
/// cycle: its holes are at the rows' surface points).
pub(crate) const TABLE_ROW: &str = "PNT";

/// Whether `path` is a point table (by extension).
pub fn is_table_path(path: &std::path::Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("pnt"))
}

/// Every hole of a program (those of its point tables included) and its diagnostics.
pub fn holes(src: &[u8], tables: &Tables) -> (Vec<DrillPoint>, Vec<Diagnostic>) {
    let r = program::run(src, tables, None);
    (r.holes, r.diagnostics)
}

/// The points of a point table as holes (no cycle: Z and R are the row's surface).
pub fn table_holes(src: &[u8]) -> (Vec<DrillPoint>, Vec<Diagnostic>) {
    table_holes_stated(src, None)
}

/// [`table_holes`] with the units stated on the command line (checked against the
/// table's `BEGIN` line).
pub fn table_holes_stated(src: &[u8], stated: Option<Units>) -> (Vec<DrillPoint>, Vec<Diagnostic>) {
    let (t, diags) = table::parse_stated(src, stated);
    let units = t.units.unwrap_or(crate::units::Units::Mm);
    let holes = t
        .rows
        .iter()
        .enumerate()
        .map(|(i, r)| DrillPoint {
            index: i,
            line: r.line,
            block: r.start as u32,
            cycle: CycleId::Call(Grammar::get().cycles.len()),
            x: r.coord(0),
            y: r.coord(1),
            z: r.coord(2),
            r: r.coord(2),
            units,
            inherited: if r.xyz[2].is_none() {
                crate::interp::inherit::Z
            } else {
                0
            },
            repeat: 0,
        })
        .collect();
    (holes, diags)
}

/// The front end for Klartext bytes without a file name: a point table when its first
/// line is a `BEGIN name .PNT` line, else a program without point tables.
pub(crate) fn front_for_bytes(src: &[u8]) -> Box<dyn FrontEnd> {
    let first = src
        .split(|b| *b == b'\n' || *b == b'\r')
        .find(|l| l.iter().any(|b| !b.is_ascii_whitespace()))
        .unwrap_or(b"");
    let text = String::from_utf8_lossy(first).to_ascii_uppercase();
    if text.trim_start().starts_with("BEGIN") && text.contains(".PNT") {
        Box::new(PointTable::default())
    } else {
        Box::new(Program::default())
    }
}

/// A `.h` program with the point tables it selects.
#[derive(Default)]
pub struct Program {
    /// The tables, by the name written in `SEL PATTERN`.
    pub tables: Tables,
    /// The units stated on the command line (`--units`): a program whose `BEGIN PGM`
    /// line says otherwise is refused.
    pub units: Option<Units>,
}

impl FrontEnd for Program {
    fn rewrite(&self, src: &[u8], target: &mut dyn FnMut(&DrillPoint) -> Target) -> Rewrite {
        let r = program::run_stated(src, &self.tables, self.units, Some(target));
        Rewrite {
            holes: r.holes.len(),
            patches: r.patches,
            diagnostics: r.diagnostics,
            milling: 0,
            units_source: crate::interp::UnitsSource::Program,
        }
    }

    fn holes(&self, src: &[u8]) -> (Vec<DrillPoint>, Vec<Diagnostic>) {
        let r = program::run_stated(src, &self.tables, self.units, None);
        (r.own_holes(), r.diagnostics)
    }

    fn stamp_offset(&self, src: &[u8]) -> Option<usize> {
        Some(program::stamp_offset(src))
    }

    /// Before a numbered `END PGM` block the stamp is a comment block with END's number
    /// (as the rewrite left it), and END takes the next one.
    fn stamp(&self, src: &[u8], at: usize, line: String, patches: &mut Vec<Patch>) {
        let Some((_, Some(r))) = program::end_block(src).filter(|(e, _)| *e == at) else {
            patches.push(Patch {
                range: at..at,
                text: line,
            });
            return;
        };
        let written = |p: &Patch| p.text.trim().parse::<u64>().ok();
        let n = patches
            .iter()
            .find(|p| p.range == r)
            .and_then(written)
            .or_else(|| std::str::from_utf8(&src[r.clone()]).ok()?.parse().ok())
            .unwrap_or(0);
        patches.retain(|p| p.range != r);
        patches.push(Patch {
            range: at..at,
            text: format!("{n} {line}"),
        });
        patches.push(Patch {
            range: r,
            text: (n + 1).to_string(),
        });
    }
}

/// A `.pnt` point table corrected on its own, row by row. It has no comment syntax, so
/// it gets no stamp: the reports carry the hashes, and `verify` recomputes it.
#[derive(Default)]
pub struct PointTable {
    /// The units stated on the command line (`--units`, the program's units): a table
    /// whose BEGIN line says otherwise is refused, one that says none is read in them.
    pub units: Option<Units>,
}

impl FrontEnd for PointTable {
    fn rewrite(&self, src: &[u8], target: &mut dyn FnMut(&DrillPoint) -> Target) -> Rewrite {
        let (t, mut diagnostics) = table::parse_stated(src, self.units);
        let (holes, _) = table_holes_stated(src, self.units);
        let g = Grammar::get();
        let mut patches = Vec::new();
        if !diagnostics
            .iter()
            .any(|d| d.severity == crate::syntax::Severity::Error)
        {
            for (h, row) in holes.iter().zip(&t.rows) {
                let tg = target(h);
                let want = [tg.x, tg.y, tg.z];
                for a in 0..3 {
                    let orig = row.coord(a);
                    if crate::rewrite::resolution::same_as_written(
                        want[a],
                        orig,
                        g.min_decimals(h.units),
                    ) {
                        continue;
                    }
                    match &row.xyz[a] {
                        Some(f) => {
                            let text = write_number(want[a], f.frac, g.min_decimals(h.units));
                            if text.len() > f.room {
                                diagnostics.push(
                                    Diagnostic::error(
                                        f.range.clone(),
                                        format!("the corrected {} `{text}` does not fit its column", ["X", "Y", "Z"][a]),
                                    )
                                    .with_help("widen the column in the table (the control's table editor does), then correct again"),
                                );
                                continue;
                            }
                            // Keep the columns: the new number takes the blanks after it.
                            let end = f.range.start + text.len().max(f.range.len());
                            let pad = end - f.range.start - text.len();
                            patches.push(Patch {
                                range: f.range.start..end,
                                text: format!("{text}{}", " ".repeat(pad)),
                            });
                        }
                        None => diagnostics.push(
                            Diagnostic::error(
                                row.start..row.start,
                                format!(
                                    "row at line {}: the point moves in {} but its field is blank",
                                    row.line,
                                    ["X", "Y", "Z"][a]
                                ),
                            )
                            .with_help(
                                "write the coordinate (e.g. +0) in the table, then correct again",
                            ),
                        ),
                    }
                }
            }
        }
        let refused = diagnostics
            .iter()
            .any(|d| d.severity == crate::syntax::Severity::Error);
        Rewrite {
            holes: holes.len(),
            patches: if refused { Vec::new() } else { patches },
            diagnostics,
            milling: 0,
            units_source: crate::interp::UnitsSource::Program,
        }
    }

    fn holes(&self, src: &[u8]) -> (Vec<DrillPoint>, Vec<Diagnostic>) {
        table_holes_stated(src, self.units)
    }

    fn stamp_offset(&self, _src: &[u8]) -> Option<usize> {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn numbers_are_written_klartext_style() {
        assert_eq!(write_number(100.4126, 0, 3), "+100.413");
        assert_eq!(write_number(-0.0001, 0, 3), "+0.000");
        assert_eq!(write_number(-2.5, 0, 4), "-2.5000");
        assert_eq!(write_number(1.23456, 5, 3), "+1.23456");
    }

    proptest! {
        /// A Klartext number reads back (as the lexer reads it) within half a unit of its
        /// last digit, with an explicit sign and at least the resolution's decimals, never
        /// `-0`.
        #[test]
        fn klartext_numbers_read_back_within_half_a_unit(
            v in -99_999.0f64..99_999.0,
            frac in 0usize..6,
            inch in any::<bool>(),
        ) {
            let min = if inch { 4 } else { 3 };
            let text = write_number(v, frac, min);
            let n = lex::number(text.as_bytes());
            prop_assert!(n.is_some(), "`{}`", text);
            let n = n.unwrap();
            prop_assert!(text.starts_with(['+', '-']), "`{}`", text);
            prop_assert_eq!(n.frac, frac.max(min), "`{}`", text);
            prop_assert_eq!(read_number(&text), n.value, "`{}`", text);
            let decimals = frac.max(min);
            prop_assert!(
                crate::rewrite::resolution::within_half_unit(n.value, v, decimals),
                "{} -> `{}` ({})", v, text, if inch { "inch" } else { "mm" }
            );
            if n.value == 0.0 {
                prop_assert!(text.starts_with('+'), "negative zero `{}`", text);
            }
        }
    }
}
