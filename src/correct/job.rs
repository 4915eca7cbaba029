//! The job's one path: the walk rewrites the program and writes the corrected program
//! and its `.diff` into their sinks as it goes (the stamp depends only on the input
//! hashes, so it is known before), keeps what the read-back expects of each hole in a
//! compact spilling list and the figures in a [`Tally`]; then the refusals (program
//! errors, refused holes, limits), then the read-back of the written output. The CLI's
//! sinks are staging files (nothing is committed unless this returns `Ok`); the
//! library's in-memory [`Job::in_memory`] and [`super::correct`] use `Vec<u8>`s.

use super::expect::Expectations;
use super::hole::Evaluator;
use super::{find_stamp, readback, sha256, stamp, stamp_line, Corrected, FrontEnd, Models};
use super::{Refusal, Stamp, Tally, WordAddress};
use crate::dialect::Dialect;
use crate::io::spill::Scratch;
use crate::report::diff::{self, Color};
use crate::rewrite::{self, order_key, Emit, OverlapError, Patch};
use crate::sidecar::Sidecar;
use crate::syntax::Severity;
use std::borrow::Cow;
use std::io::Write;
use std::ops::Range;

/// A test hook: edits the complete patch list (the stamp included, in the order the
/// program has them) before the corrected program is written from it.
pub type Tamper<'a> = &'a dyn Fn(&mut Vec<Patch>);

/// One correction job: what it corrects with and what it keeps.
#[derive(Clone, Copy)]
pub struct Job<'a> {
    /// The dialect (comment syntax, resolution, cycle names).
    pub dialect: &'a Dialect,
    /// Units, limits and the work offset.
    pub sidecar: &'a Sidecar,
    /// The fitted models.
    pub models: &'a Models,
    /// The front end; `None`: the dialect's own (word address, or Klartext from the
    /// bytes, without point tables).
    pub front: Option<&'a dyn FrontEnd>,
    /// Correct a stamped program again (its stamp is replaced).
    pub force: bool,
    /// Keep every hole's correction ([`Corrected::holes`]) and the patch list
    /// ([`Corrected::patches`]): for reports that list holes or show the diff. Without
    /// them memory does not grow with the program.
    pub records: bool,
    /// See [`Tamper`]; `None` in every real job.
    #[doc(hidden)]
    pub tamper: Option<Tamper<'a>>,
}

/// The corrected program's sink: written during the walk, read back before the job
/// succeeds.
pub trait Output {
    /// Where the bytes go.
    fn writer(&mut self) -> &mut dyn Write;
    /// Everything written, for the read-back (a staging file reads itself back).
    fn written(&mut self) -> std::io::Result<Cow<'_, [u8]>>;
}

impl Output for Vec<u8> {
    fn writer(&mut self) -> &mut dyn Write {
        self
    }

    fn written(&mut self) -> std::io::Result<Cow<'_, [u8]>> {
        Ok(Cow::Borrowed(&self[..]))
    }
}

/// A `.diff` of the job, written during the walk.
pub struct DiffSink<'w> {
    /// Where it goes.
    pub to: &'w mut dyn Write,
    /// `a/PROGRAM`.
    pub old_name: String,
    /// `b/OUTPUT`.
    pub new_name: String,
    /// Plain, or coloured for a terminal.
    pub color: Color,
}

/// Where a job writes.
pub struct Sinks<'w> {
    /// The corrected program.
    pub output: &'w mut dyn Output,
    /// Its diffs (a `.diff` report, `--print-diff`).
    pub diffs: Vec<DiffSink<'w>>,
    /// Makes a scratch store for what would otherwise grow with the program (a large
    /// hunk, the read-back's expectations); `None`: memory.
    pub scratch: Option<&'w mut dyn FnMut() -> std::io::Result<Box<dyn Scratch>>>,
}

impl<'a> Job<'a> {
    /// A job that keeps everything (records on, no force).
    pub fn new(dialect: &'a Dialect, sidecar: &'a Sidecar, models: &'a Models) -> Job<'a> {
        Job {
            dialect,
            sidecar,
            models,
            front: None,
            force: false,
            records: true,
            tamper: None,
        }
    }

    /// The job in memory: the corrected program in [`Corrected::output`].
    pub fn in_memory(&self, src: &[u8]) -> Result<Corrected, Refusal> {
        let mut out = Vec::new();
        let mut c = self.run(
            src,
            Sinks {
                output: &mut out,
                diffs: Vec::new(),
                scratch: None,
            },
        )?;
        c.output = out;
        Ok(c)
    }

    /// Corrects `src` into `sinks`. Refuses on any program error, model refusal, limit
    /// or failed read-back; then what the sinks hold must be dropped. The returned
    /// [`Corrected::output`] is empty (the program is in the sink).
    pub fn run(&self, src: &[u8], sinks: Sinks<'_>) -> Result<Corrected, Refusal> {
        let (d, sidecar, models) = (self.dialect, self.sidecar, self.models);
        if !models.any() {
            return Err(Refusal::NoModel(sidecar.path.display().to_string()));
        }
        if !self.force {
            if let Some(line) = find_stamp(src) {
                return Err(Refusal::Stamped(line));
            }
        }
        let word_address = WordAddress(d);
        let klartext;
        let front: &dyn FrontEnd = match self.front {
            Some(f) => f,
            // Without the caller's files: a program's point tables are not available (its
            // `SEL PATTERN` is refused); name the front end for them.
            None if crate::heidenhain::is_klartext(d) => {
                klartext = crate::heidenhain::front_for_bytes(src);
                klartext.as_ref()
            }
            None => &word_address,
        };
        let program_sha256 = sha256(src);
        let sidecar_sha256 = sha256(&sidecar.bytes);
        let stamp = Stamp::new(&program_sha256, &sidecar.inputs);
        let Sinks {
            output,
            diffs,
            mut scratch,
        } = sinks;
        let mut make = || -> Result<Option<Box<dyn Scratch>>, Refusal> {
            match scratch.as_deref_mut() {
                Some(f) => f().map(Some).map_err(Refusal::from_io),
                None => Ok(None),
            }
        };
        let expect = Expectations::new(make()?);
        let mut streams = Vec::new();
        for s in diffs {
            let st = diff::Stream::new(s.to, src, &s.old_name, &s.new_name, 3, s.color, make()?);
            streams.push(st);
        }
        let mut eval = Evaluator::new(d, sidecar, models, self.records, expect);
        let mut emit = Emitter {
            src,
            at: 0,
            out: output.writer(),
            buf: Vec::with_capacity(Emitter::BUF),
            diffs: streams,
            keep: self.records.then(Vec::new),
            stamp: None,
            last: 0..0,
            error: None,
        };
        let place = stamp_place(src, d, front, self.force, &stamp);
        let streamed = match self.tamper {
            None => {
                emit.stamp = place.as_ref().map(|p| p.patch(d, &stamp));
                front.rewrite_into(src, &mut |h| eval.target(h), &mut emit)
            }
            Some(_) => None,
        };
        let rw = match streamed {
            Some(rw) => rw,
            None => {
                emit.stamp = None;
                let mut rw = front.rewrite(src, &mut |h| eval.target(h));
                let mut patches = std::mem::take(&mut rw.patches);
                // A program without holes has nothing to correct: it comes out
                // byte-identical, without a stamp (correcting it again changes nothing).
                if rw.holes > 0 {
                    match &place {
                        Some(p @ Place::Replace(_)) => patches.push(p.patch(d, &stamp)),
                        Some(Place::Insert(at, line)) => {
                            front.stamp(src, *at, line.clone(), &mut patches)
                        }
                        None => {}
                    }
                } else {
                    patches.clear();
                }
                patches.sort_by_key(|p| order_key(&p.range, 0));
                if let Some(tamper) = self.tamper {
                    tamper(&mut patches);
                }
                let mut order: Vec<usize> = (0..patches.len()).collect();
                rewrite::sort_mostly_sorted(&mut order, |&i| order_key(&patches[i].range, i));
                for i in order {
                    emit.patch(patches[i].range.clone(), &patches[i].text);
                }
                rw
            }
        };
        if rw.has_errors() {
            return Err(Refusal::Program(rw.diagnostics));
        }
        if !eval.refused.is_empty() {
            let hint = sidecar
                .positions_hint()
                .map_or(String::new(), |h| format!("\n{h}"));
            return Err(Refusal::Holes(std::mem::take(&mut eval.refused), hint));
        }
        limits(&eval.tally, sidecar)?;
        let patches = emit.finish(rw.holes > 0)?;
        let written = output.written().map_err(Refusal::from_io)?;
        let mut holes = eval.holes.take().unwrap_or_default();
        let moved = readback::read_back(&written, d, front, &mut eval.expect, Some(&mut holes))?;
        let mut tally = eval.tally;
        tally.moved = moved;
        let warnings = rw
            .diagnostics
            .into_iter()
            .filter(|d| d.severity == Severity::Warning)
            .collect();
        Ok(Corrected {
            output: Vec::new(),
            patches,
            holes,
            tally,
            warnings,
            program_sha256,
            sidecar_sha256,
            measurements_sha256: stamp.measurements_sha256,
            inputs: sidecar.inputs.clone(),
            milling: rw.milling,
            units_source: rw.units_source,
        })
    }
}

/// `[limits] max_correction`: refuses corrections over it, naming the worst.
fn limits(t: &Tally, sidecar: &Sidecar) -> Result<(), Refusal> {
    let su = sidecar.units;
    match sidecar.limits.max_correction {
        Some(limit) if t.over_limit > 0 => Err(Refusal::Limit {
            count: t.over_limit,
            limit,
            units: su,
            setting: sidecar.limits.describe(su),
            worst: t.worst_lines(su),
            hint: sidecar
                .positions_hint()
                .map_or(String::new(), |h| format!("\n{h}")),
        }),
        _ => Ok(()),
    }
}

/// Where the stamp goes.
enum Place {
    /// A forced run replaces the old stamp line (from the comment that holds it: a
    /// block number before it stays).
    Replace(Range<usize>),
    /// Inserted at an offset, with its line end.
    Insert(usize, String),
}

impl Place {
    /// The stamp as a patch (a front end may shape an inserted one: [`FrontEnd::stamp`]).
    fn patch(&self, d: &Dialect, stamp: &Stamp) -> Patch {
        match self {
            Place::Replace(r) => Patch {
                range: r.clone(),
                text: stamp_line(d, stamp, ""),
            },
            Place::Insert(at, line) => Patch {
                range: *at..*at,
                text: line.clone(),
            },
        }
    }
}

/// Where the stamp of `src` goes (`None`: the format has no comments).
fn stamp_place(
    src: &[u8],
    d: &Dialect,
    front: &dyn FrontEnd,
    force: bool,
    stamp: &Stamp,
) -> Option<Place> {
    // Without --force a stamped program was refused: only a forced run looks.
    if let Some(mut r) = force.then(|| stamp::stamp_range(src)).flatten() {
        let text = &src[r.clone()];
        if let Some(h) = memchr::memmem::find(text, b"holecomp ") {
            if let Some(o) = text[..h].iter().rposition(|b| *b == b'(' || *b == b';') {
                r.start += o;
            }
        }
        return Some(Place::Replace(r));
    }
    let at = front.stamp_offset(src)?;
    let nl = rewrite::first_newline(src);
    let mut line = stamp_line(d, stamp, &nl);
    if at == src.len() && !src.is_empty() && !src.ends_with(b"\n") && !src.ends_with(b"\r") {
        line = format!("{nl}{}", line.trim_end());
    }
    Some(Place::Insert(at, line))
}

/// Writes the corrected program (and its diffs) from the patches as they come, in order:
/// the original bytes up to each patch, then its text. The stamp, known before the walk,
/// goes in where it belongs. Overlapping patches are refused, as [`rewrite::apply`]
/// refuses them.
struct Emitter<'s, 'w> {
    src: &'s [u8],
    /// The original bytes before this are written.
    at: usize,
    out: &'w mut dyn Write,
    /// The bytes for `out` gathered into large writes (a patch and the bytes before it
    /// are a few bytes each).
    buf: Vec<u8>,
    diffs: Vec<diff::Stream<'s, 'w>>,
    keep: Option<Vec<Patch>>,
    /// The stamp, until it is written.
    stamp: Option<Patch>,
    last: Range<usize>,
    error: Option<Refusal>,
}

impl Emitter<'_, '_> {
    /// How much [`Emitter::buf`] gathers before it is written.
    const BUF: usize = 1 << 16;

    fn write(&mut self, range: Range<usize>, text: &str) -> Result<(), Refusal> {
        let src = self.src;
        if range.start < self.at || range.end > src.len() || range.start > range.end {
            return Err(OverlapError(self.last.clone(), range).into());
        }
        self.buf.extend_from_slice(&src[self.at..range.start]);
        self.buf.extend_from_slice(text.as_bytes());
        if self.buf.len() >= Self::BUF {
            self.out.write_all(&self.buf).map_err(Refusal::from_io)?;
            self.buf.clear();
        }
        for d in &mut self.diffs {
            d.patch(range.clone(), text);
        }
        if let Some(k) = &mut self.keep {
            k.push(Patch {
                range: range.clone(),
                text: text.to_string(),
            });
        }
        self.at = range.end;
        self.last = range;
        Ok(())
    }

    fn write_stamp(&mut self) -> Result<(), Refusal> {
        match self.stamp.take() {
            Some(s) => self.write(s.range, &s.text),
            None => Ok(()),
        }
    }

    /// Writes the rest: the stamp when the program has holes, the original bytes after
    /// the last patch. Returns the patches when they are kept.
    fn finish(mut self, stamp: bool) -> Result<Vec<Patch>, Refusal> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        if stamp {
            self.write_stamp()?;
        }
        let rest = &self.src[self.at..];
        self.out
            .write_all(&self.buf)
            .and_then(|_| self.out.write_all(rest))
            .map_err(Refusal::from_io)?;
        self.out.flush().map_err(Refusal::from_io)?;
        for d in self.diffs {
            d.finish().map_err(Refusal::from_io)?;
        }
        Ok(self.keep.unwrap_or_default())
    }
}

impl Emit for Emitter<'_, '_> {
    fn patch(&mut self, range: Range<usize>, text: &str) {
        if self.error.is_some() {
            return;
        }
        // The stamp comes after the patches made before it at its offset (it is made
        // last), before those after it.
        let due = self
            .stamp
            .as_ref()
            .is_some_and(|s| order_key(&s.range, 0) < order_key(&range, 0));
        let r = if due { self.write_stamp() } else { Ok(()) }.and_then(|_| self.write(range, text));
        if let Err(e) = r {
            self.error = Some(e);
        }
    }
}
