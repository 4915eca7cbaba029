//! Sinumerik drilling calls (`CYCLE81(...)`, `MCALL`): the position block places X/Y, a
//! tool-axis shift goes into the call's absolute heights.

use super::*;

impl<F: FnMut(&DrillPoint) -> Target> Rewriter<'_, '_, F> {
    /// Sinumerik drilling calls: the position block places X/Y; a tool-axis shift goes
    /// into the cycle's RFP and DP.
    pub(super) fn call_block(&mut self, v: &BlockView<'_>, ctx: &Ctx) {
        let Some(call) = &v.call else { return };
        let Some(h) = v.holes.first() else { return };
        let t = (self.target)(h);
        let mut ins = self.writer(ctx.spaced, ctx.lower, Self::sibling(&ctx.slots));
        if ctx.slots[0].is_some() || ctx.slots[1].is_some() {
            let before = self.cpos;
            for a in 0..2 {
                let slot = ctx.slots[a].clone();
                let desired = [t.x, t.y][a];
                if v.incremental && before[a].is_none() {
                    continue;
                }
                let origin = if v.incremental {
                    before[a].unwrap_or(0.0)
                } else {
                    0.0
                };
                let implied = before[a].map(|b| b - origin);
                let w = self.put_from(
                    LETTERS[a],
                    slot.as_ref(),
                    desired,
                    origin,
                    implied,
                    &mut ins,
                );
                self.cpos[a] = Some(w);
            }
            if let Some(s) = &ctx.slots[2] {
                self.cpos[2] = if v.incremental {
                    before[2].map(|b| b + s.value)
                } else {
                    Some(s.value)
                };
            }
            self.flush(ctx.insert_at, ins);
        } else if !self.reposition([t.x, t.y], v.start..block_end(v)) {
            return;
        }
        let dz = t.z - h.z;
        if call.here {
            if !self.same(dz, 0.0) {
                self.shift_args(v.src, call, dz, None);
            }
        } else if !self.same(dz, self.call_dz) {
            let nl = match &ctx.newline {
                Some(r) => String::from_utf8_lossy(&v.src[r.clone()]).into_owned(),
                None => self.newline.clone(),
            };
            // What the new call carries, as written (rounded): later holes compare their
            // shift with it, so their error stays within half a unit.
            self.call_dz = self
                .shift_args(v.src, call, dz, Some((v.start, nl)))
                .unwrap_or(dz);
        }
    }

    /// Shifts the absolute heights of a call's argument list by `dz` (RFP, DP, and
    /// CYCLE83's first drilling depth FDEP, so the first peck keeps its depth below the
    /// surface; the relative DPR, FDPR and the retract plane RTP stay): in place, or as a
    /// new `MCALL` line inserted at `insert`.
    pub(super) fn shift_args(
        &mut self,
        src: &[u8],
        call: &interp::CallView,
        dz: f64,
        insert: Option<(usize, String)>,
    ) -> Option<f64> {
        let c = &self.d.calls[call.call];
        let inner = (call.args.start + 1)..(call.args.end - 1);
        let mut fields = Vec::new();
        let mut s = inner.start;
        for i in inner.start..=inner.end {
            if i == inner.end || src[i] == b',' {
                fields.push(s..i);
                s = i + 1;
            }
        }
        let mut edits: Vec<(Range<usize>, String)> = Vec::new();
        let mut written_dz = None;
        for name in ["RFP", "DP", "FDEP"] {
            let Some(k) = c.index_of(name) else { continue };
            let Some(f) = fields.get(k) else { continue };
            let text = &src[f.clone()];
            let a = f.start + text.iter().take_while(|b| **b == b' ').count();
            let b = f.end - text.iter().rev().take_while(|b| **b == b' ').count();
            if a >= b {
                continue;
            }
            let Some(n) = crate::syntax::number_at(src, a, b, false) else {
                continue;
            };
            let mut text = String::new();
            let written =
                format::push_number(&mut text, n.value + dz, Style::of(&n, src), self.dec());
            if name == "DP" {
                written_dz = Some(written - n.value);
            }
            edits.push((n.range(), text));
        }
        match insert {
            None => {
                for (r, t) in edits {
                    self.patches.push(r, &t);
                }
            }
            Some((at, nl)) => {
                let mut args = String::from_utf8_lossy(&src[call.args.clone()]).into_owned();
                for (r, t) in edits.iter().rev() {
                    let a = r.start - call.args.start;
                    let b = r.end - call.args.start;
                    args.replace_range(a..b, t);
                }
                let text = format!("MCALL {}{}{}", c.name, args, nl);
                self.patches.push(at..at, &text);
            }
        }
        written_dz
    }
}
