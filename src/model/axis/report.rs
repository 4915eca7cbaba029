//! The axis fit's report: the figures of every component, the ISO 230-2 figures and the
//! residual field, and their text.

use super::*;

impl AxisFit {
    /// The serialisable fit report, lengths labelled mm (the unit of a sidecar in mm).
    pub fn report(&self) -> AxisReport {
        self.report_in("mm")
    }

    /// The serialisable fit report, lengths labelled `unit`: the sidecar's units, in
    /// which the tracker data and so every figure of the fit are.
    pub fn report_in(&self, unit: &'static str) -> AxisReport {
        let ranges = self
            .varying
            .iter()
            .map(|&k| AxisRange {
                axis: AXIS_NAMES[k],
                min: self.box_min[k],
                max: self.box_max[k],
            })
            .collect();
        let components = self
            .fits
            .iter()
            .map(|f| ComponentReport {
                component: f.component,
                compensated: f.compensated,
                requested: f.requested,
                significance: f.significance.clone(),
                order: f.surface.order,
                order_choice: f.order.clone(),
                stats: f.surface.stats.clone(),
                coefficients: f
                    .surface
                    .physical
                    .iter()
                    .map(|t| CoefficientReport {
                        term: t.monomial(),
                        powers: t.powers,
                        coefficient: t.coefficient,
                        unit: t.unit(unit),
                    })
                    .collect(),
                scaling: f.surface.scales.clone(),
            })
            .collect();
        AxisReport {
            unit,
            points: self.points,
            targets: self.targets,
            repeated_targets: self.repeated_targets,
            grouping: "repeated targets averaged per commanded position before fitting",
            outside: self.outside,
            measured_box: ranges,
            dropped_axes: self.dropped.clone(),
            components,
            iso230: self.iso.clone(),
            notes: self.notes.clone(),
            grid_study: None,
            residual: self.field_report.clone(),
        }
    }
}

/// The measured range of one varying axis.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AxisRange {
    /// Axis name.
    pub axis: &'static str,
    /// Smallest commanded coordinate.
    pub min: f64,
    /// Largest commanded coordinate.
    pub max: f64,
}

/// One physical coefficient in the report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CoefficientReport {
    /// Monomial, e.g. `x·y`.
    pub term: String,
    /// Powers of x, y, z.
    pub powers: [u8; 3],
    /// Coefficient.
    pub coefficient: f64,
    /// Its unit, e.g. `1/mm`.
    pub unit: String,
}

/// The report of one error component.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ComponentReport {
    /// `x`, `y` or `z`.
    pub component: &'static str,
    /// Whether it is compensated (asked for and significant).
    pub compensated: bool,
    /// Whether `[axis] components` asks for it.
    pub requested: bool,
    /// The surface against the zero model.
    pub significance: Significance,
    /// Polynomial order used.
    pub order: u8,
    /// How the order was chosen.
    pub order_choice: OrderChoice,
    /// Fit quality.
    pub stats: FitStats,
    /// Coefficients in physical units (powers of the machine coordinates).
    pub coefficients: Vec<CoefficientReport>,
    /// The centring and scaling used for the fit itself.
    pub scaling: Vec<AxisScale>,
}

/// The axis compensation's fit report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AxisReport {
    /// Length unit of every figure.
    pub unit: &'static str,
    /// Tracker rows.
    pub points: usize,
    /// Distinct commanded positions.
    pub targets: usize,
    /// Positions measured more than once.
    pub repeated_targets: usize,
    /// How repeated targets enter the fit.
    pub grouping: &'static str,
    /// Handling of targets outside the box.
    pub outside: Outside,
    /// Measured range per varying axis.
    pub measured_box: Vec<AxisRange>,
    /// Axes dropped from the fit.
    pub dropped_axes: Vec<DroppedAxis>,
    /// Per component (x, y, z).
    pub components: Vec<ComponentReport>,
    /// ISO 230-2 figures per varying axis, when the data repeats targets.
    pub iso230: Vec<IsoAxis>,
    /// Remarks.
    pub notes: Vec<String>,
    /// The grid-length study, when run.
    pub grid_study: Option<GridStudy>,
    /// The residual field after the surface.
    pub residual: Option<AxisFieldReport>,
}

/// Grid lengths as text: one number when every axis has the same length.
pub(super) fn lengths_text(l: &[f64]) -> String {
    if l.windows(2)
        .all(|w| (w[0] - w[1]).abs() <= 1e-9 * w[0].abs().max(1.0))
    {
        l.first().map_or(String::new(), |v| format!("{v:.1}"))
    } else {
        l.iter()
            .map(|v| format!("{v:.1}"))
            .collect::<Vec<_>>()
            .join(" x ")
    }
}

fn opt(v: Option<f64>) -> String {
    v.map_or("-".to_string(), |v| format!("{v:.4}"))
}

impl AxisReport {
    /// Plain-text report, every length in [`AxisReport::unit`] (the sidecar's units).
    pub fn render_text(&self) -> String {
        let mut s = String::new();
        let u = self.unit;
        let _ = writeln!(
            s,
            "axis response surface: {} tracker points at {} targets ({} repeated; {})",
            self.points, self.targets, self.repeated_targets, self.grouping
        );
        let boxes: Vec<String> = self
            .measured_box
            .iter()
            .map(|r| format!("{} {:.3}..{:.3} {u}", r.axis, r.min, r.max))
            .collect();
        let _ = writeln!(s, "measured box: {}", boxes.join(", "));
        for d in &self.dropped_axes {
            let _ = writeln!(
                s,
                "dropped axis: {} (constant at {:.3} {u}, not fitted)",
                d.axis, d.value
            );
        }
        for c in &self.components {
            let _ = writeln!(
                s,
                "\ncomponent {} ({}): order {}, {}",
                c.component,
                match (c.compensated, c.requested) {
                    (true, _) => "compensated",
                    (false, true) => "asked for, not compensated: not significant",
                    (false, false) => "not compensated",
                },
                c.order,
                c.order_choice.reason
            );
            let _ = writeln!(s, "  significance: {}", c.significance.reason);
            for cand in &c.order_choice.candidates {
                let _ = writeln!(
                    s,
                    "  order {}: {} terms, RMSD {} {u}, LOO RMSE {} {u}{}",
                    cand.order,
                    cand.terms,
                    opt(cand.rmsd),
                    opt(cand.loo_rmse),
                    cand.skipped
                        .as_ref()
                        .map_or(String::new(), |w| format!(" (skipped: {w})"))
                );
            }
            let st = &c.stats;
            let _ = writeln!(
                s,
                "  R² {}, RMSD {:.4} {u}, max |residual| {:.4} {u} at ({:.3}, {:.3}, {:.3}), \
                 LOO RMSE {} {u}",
                st.r_squared
                    .map_or("-".to_string(), |r| format!("{:.2} %", r * 100.0)),
                st.rmsd,
                st.max_residual,
                st.max_residual_at.x,
                st.max_residual_at.y,
                st.max_residual_at.z,
                opt(st.loo_rmse)
            );
            let _ = writeln!(s, "  coefficients (physical units):");
            for t in &c.coefficients {
                let _ = writeln!(s, "    {:<10} {:>13.5e} {}", t.term, t.coefficient, t.unit);
            }
        }
        for iso in &self.iso230 {
            let _ = writeln!(
                s,
                "\nISO 230-2, axis {} ({} targets, {}):",
                iso.axis,
                iso.before.targets.len(),
                if iso.before.bidirectional {
                    "bidirectional"
                } else {
                    "unidirectional"
                }
            );
            let _ = writeln!(s, "  figure      before      after  ({u})");
            for ((name, b), (_, a)) in iso.before.table().into_iter().zip(iso.after.table()) {
                let _ = writeln!(s, "  {name:<6} {:>10} {:>10}", opt(b), opt(a));
            }
            if !iso.compensated {
                let _ = writeln!(s, "  (component not compensated: after = before)");
            }
        }
        if let Some(f) = &self.residual {
            let _ = writeln!(
                s,
                "\nresidual field after the surface ([axis.residual], hyper-parameters by {}): {} targets over {}",
                f.settings.select.name(),
                f.points,
                f.inputs.join("")
            );
            s.push_str(&crate::model::workpiece::render_components(
                &f.components,
                u,
            ));
        }
        for n in &self.notes {
            let _ = writeln!(s, "note: {n}");
        }
        if let Some(g) = &self.grid_study {
            s.push('\n');
            s.push_str(&g.render_text());
        }
        s
    }
}
