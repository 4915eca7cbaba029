//! Canned cycles (G81-G89, their K/L repeats) and rigid tapping.

use super::*;

impl<F: FnMut(&DrillPoint) -> Target> Rewriter<'_, '_, F> {
    /// A rigid tap (`G33.1 Z..`) at the current XY: the positioning block moves to the
    /// hole's X/Y and the Z word to its bottom; the tool returns to where it started.
    pub(super) fn tap_block(&mut self, v: &BlockView<'_>, ctx: &Ctx) {
        let Some(h) = v.holes.first() else { return };
        let t = (self.target)(h);
        if !self.reposition([t.x, t.y], v.start..ctx.block_end) {
            return;
        }
        let (Some(b), Some(slot)) = (self.cpos[2], ctx.slots[2].clone()) else {
            return;
        };
        let mut ins = self.writer(ctx.spaced, ctx.lower, Self::sibling(&ctx.slots));
        let origin = if v.incremental { b } else { 0.0 };
        let w = self.put_from(b'Z', Some(&slot), t.z, origin, None, &mut ins);
        self.flush(ctx.insert_at, ins);
        if w >= b {
            self.diags.push(
                Diagnostic::error(v.start..ctx.block_end, format!("the corrected rigid tap would not go down: it starts at Z{b} and its corrected bottom is Z{w}"))
                    .with_help("retract with G0 to a height above the hole before the tap"),
            );
        }
    }

    /// Writes one canned-cycle hole into a block (`slots` from its text; empty for an
    /// inserted continuation block) and advances the corrected modal state.
    pub(super) fn cycle_hole(
        &mut self,
        v: &BlockView<'_>,
        slots: &[Option<Slot>; 4],
        t: Target,
        force_xy: bool,
        retract_r: bool,
        ins: &mut Writer,
    ) -> Option<()> {
        let inc = v.incremental;
        let base = match self.d.incremental_r {
            IncrementalR::BlockStart => self.cpos[2],
            IncrementalR::InitialLevel => self.c_initial,
        };
        let old_z = self.cpos[2];
        // R first: in G91 Z is measured from it. Inserted words still read X Y Z R.
        let (mut ins_r, mut ins_z) = (self.another(ins), self.another(ins));
        let r_origin = if inc { base? } else { 0.0 };
        let r_c = self.put_from(
            b'R',
            slots[3].as_ref(),
            t.r,
            r_origin,
            self.c_cycle_r,
            &mut ins_r,
        );
        self.c_cycle_r = Some(r_c - r_origin);
        let z_origin = if inc { r_c } else { 0.0 };
        let z_c = self.put_from(
            b'Z',
            slots[2].as_ref(),
            t.z,
            z_origin,
            self.c_cycle_z,
            &mut ins_z,
        );
        self.c_cycle_z = Some(z_c - z_origin);
        for a in 0..2 {
            let desired = [t.x, t.y][a];
            // In G90 the hole's X/Y are written whether or not the corrected program's
            // position before it is known (a first cycle block with no move before it);
            // only an increment needs it.
            let origin = if inc { self.cpos[a]? } else { 0.0 };
            let implied = self.cpos[a].map(|c| c - origin);
            let w = self.put_from(
                LETTERS[a],
                slots[a].as_ref(),
                desired,
                origin,
                if force_xy { None } else { implied },
                ins,
            );
            self.cpos[a] = Some(w);
        }
        ins.text.extend_from_slice(&ins_z.text);
        ins.text.extend_from_slice(&ins_r.text);
        self.recycle(ins_z);
        self.recycle(ins_r);
        let old = old_z.map(|z| z.max(r_c));
        self.cpos[2] = if retract_r {
            Some(r_c)
        } else {
            match self.d.incremental_r {
                IncrementalR::BlockStart => old,
                IncrementalR::InitialLevel => self.c_initial.map(|z| z.max(r_c)).or(old),
            }
        };
        Some(())
    }

    pub(super) fn cycle_block(&mut self, v: &BlockView<'_>, ctx: &Ctx) {
        let Some(exec) = &v.cycle else { return };
        self.plane = None;
        if exec.series_start {
            self.c_initial = self.cpos[2];
        }
        // The return mode as programmed: inferring it from where the original tool ends
        // up is ambiguous when G98's initial level equals the R plane, and a corrected R
        // plane then sends the corrected program elsewhere.
        let retract_r = exec.retract_r;
        if v.holes.is_empty() {
            // K0: the block stores cycle data only.
            if let Some(s) = &ctx.slots[2] {
                self.c_cycle_z = Some(s.value);
            }
            if let Some(s) = &ctx.slots[3] {
                self.c_cycle_r = Some(s.value);
            }
            return;
        }
        let first_target = (self.target)(&v.holes[0]);
        let mut ins = self.writer(ctx.spaced, ctx.lower, Self::sibling(&ctx.slots));
        let start_pos = self.cpos;
        if self
            .cycle_hole(v, &ctx.slots, first_target, false, retract_r, &mut ins)
            .is_none()
        {
            self.cpos = v.after;
            return;
        }
        if v.holes.len() > 1 {
            // Repeats: the closure sees each hole once, in order.
            let targets: Vec<Target> = std::iter::once(first_target)
                .chain(v.holes[1..].iter().map(|h| (self.target)(h)))
                .collect();
            // Would the unchanged repeat count still land every hole?
            let first = [self.cpos[0].unwrap_or(0.0), self.cpos[1].unwrap_or(0.0)];
            let step = if v.incremental {
                [
                    first[0] - start_pos[0].unwrap_or(0.0),
                    first[1] - start_pos[1].unwrap_or(0.0),
                ]
            } else {
                [0.0, 0.0]
            };
            let r0 = targets[0].r;
            let z0 = targets[0].z;
            let fits = targets.iter().enumerate().all(|(k, t)| {
                self.same(t.x, first[0] + k as f64 * step[0])
                    && self.same(t.y, first[1] + k as f64 * step[1])
                    && self.same(t.z, z0)
                    && self.same(t.r, r0)
            });
            if fits {
                // Later repeats retract like the first.
                self.flush(ctx.insert_at, ins);
                self.advance_repeats(v, exec.repeat, step, retract_r);
                return;
            }
            let Some(rep) = ctx.repeat.clone() else {
                self.flush(ctx.insert_at, ins);
                return;
            };
            self.patches.push(rep.range.clone(), "1");
            self.flush(ctx.insert_at, ins);
            let nl = match &ctx.newline {
                Some(r) => String::from_utf8_lossy(&v.src[r.clone()]).into_owned(),
                None => self.newline.clone(),
            };
            let mut lines = String::new();
            if ctx.newline.is_none() {
                lines.push_str(&nl);
            }
            let empty: [Option<Slot>; 4] = [None, None, None, None];
            for t in &targets[1..] {
                let mut line = self.writer(true, ctx.lower, Style::default());
                if self
                    .cycle_hole(v, &empty, *t, true, retract_r, &mut line)
                    .is_none()
                {
                    break;
                }
                format::push_ascii(&mut lines, line.text.trim_ascii_start());
                lines.push_str(&nl);
                self.recycle(line);
            }
            let at = ctx.block_end;
            if ctx.newline.is_none() {
                lines.truncate(lines.len() - nl.len());
            }
            self.patches.push(at..at, &lines);
            return;
        }
        self.flush(ctx.insert_at, ins);
    }

    pub(super) fn advance_repeats(
        &mut self,
        v: &BlockView<'_>,
        repeat: u32,
        step: [f64; 2],
        retract_r: bool,
    ) {
        let _ = v;
        if repeat <= 1 {
            return;
        }
        for a in 0..2 {
            if let Some(c) = self.cpos[a] {
                self.cpos[a] = Some(c + step[a] * (repeat - 1) as f64);
            }
        }
        if retract_r {
            self.cpos[2] = self
                .c_cycle_r
                .map(|r| {
                    if v.incremental {
                        r + self.c_initial.unwrap_or(0.0)
                    } else {
                        r
                    }
                })
                .or(self.cpos[2]);
        }
    }
}
