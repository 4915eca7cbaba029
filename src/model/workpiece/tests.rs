use super::*;
use crate::model::gravity::f;

const L: f64 = 7000.0;
const A: f64 = 2.5e-15;

/// A 7 m × 1 m vertical face, corners at x = 50 / 6950 (so they sag a little).
fn holes(truth: impl Fn(Vec3) -> Vec3) -> Vec<ReferenceHole> {
    let mut v = Vec::new();
    let mut add = |id: &str, role, x: f64, y: f64| {
        let p = Vec3::new(x, y, 0.0);
        v.push(ReferenceHole {
            id: id.to_string(),
            role,
            nominal: p,
            measured: p + truth(p),
            row: v.len() + 2,
        });
    };
    for (i, (x, y)) in [(50.0, 50.0), (6950.0, 50.0), (6950.0, 950.0), (50.0, 950.0)]
        .into_iter()
        .enumerate()
    {
        add(&format!("C{i}"), Role::Corner, x, y);
    }
    for (i, x) in [700.0, 1750.0, 2800.0, 3500.0, 4200.0, 5250.0, 6300.0]
        .into_iter()
        .enumerate()
    {
        add(
            &format!("I{i}"),
            Role::Interior,
            x,
            if i % 2 == 0 { 300.0 } else { 700.0 },
        );
    }
    for (i, x) in [1200.0, 3100.0, 5800.0].into_iter().enumerate() {
        add(&format!("K{i}"), Role::Check, x, 500.0);
    }
    v
}

/// Reference holes and the options of a workpiece fit.
struct Input {
    holes: Vec<ReferenceHole>,
    opts: WorkpieceOptions,
}

fn sidecar(holes: Vec<ReferenceHole>, solver: SolverKind, coefficient: Option<f64>) -> Input {
    Input {
        holes,
        opts: WorkpieceOptions {
            units: Units::Mm,
            bilinear: Some(Outside::Refuse),
            gravity: Some(GravityOptions {
                span_axis: 0,
                supports: [0.0, L],
                direction: Vec3::new(0.0, -1.0, 0.0),
                solver,
                coefficient,
                seed: 1,
                population: 64,
                generations: 120,
                outside: Outside::Refuse,
            }),
            residual: Default::default(),
        },
    }
}

fn fit_input(s: &Input) -> Result<WorkpieceFit, FitError> {
    WorkpieceFit::fit(&s.holes, &s.opts)
}

/// Rigid error + linear twist + sag: exactly representable by the model.
fn truth(p: Vec3) -> Vec3 {
    let rigid = Vec3::new(0.3, -0.2, 0.5) + Vec3::new(-2e-4 * p.y, 2e-4 * p.x, 0.0);
    let phi = 3e-4 * p.x / L;
    let twist = Vec3::new(0.0, 500.0 * phi, (p.y - 500.0) * phi);
    rigid + twist + Vec3::new(0.0, -A * f(p.x, L), 0.0)
}

#[test]
fn zero_measured_error_gives_exactly_zero_correction() {
    for solver in [
        SolverKind::Average,
        SolverKind::LeastSquares,
        SolverKind::Genetic,
        SolverKind::Exact,
    ] {
        let fit = fit_input(&sidecar(holes(|_| Vec3::zeros()), solver, Some(A))).unwrap();
        for x in (100..=6900).step_by(100) {
            for y in [150.0, 350.0, 550.0, 750.0, 900.0] {
                let c = fit.correction(Vec3::new(x as f64, y, 0.0)).unwrap();
                assert_eq!(c.total(), Vec3::zeros(), "{solver} at {x}, {y}");
                assert!(c.flags.is_empty());
            }
        }
    }
}

#[test]
fn representable_truth_is_recovered() {
    let fit = fit_input(&sidecar(holes(truth), SolverKind::Exact, None)).unwrap();
    let a = fit.coefficient(SolverKind::Exact).unwrap();
    assert!(((a - A) / A).abs() < 1e-9, "{a}");
    let g = fit.coefficient(SolverKind::Genetic).unwrap();
    assert!(((g - a) / a).abs() < 1e-3, "genetic {g} vs exact {a}");
    // Everywhere inside the corners the prediction is the truth, up to the sag
    // direction's tilt: it lies in the plane of the *measured* holes (tilted ~1e-4 rad
    // by the twist and rigid error) while this truth sags along -y exactly.
    for x in (100..=6900).step_by(300) {
        for y in [60.0, 350.0, 940.0] {
            let p = Vec3::new(x as f64, y, 0.0);
            let c = fit.correction(p).unwrap();
            assert!(
                (c.total() - truth(p)).norm() < 1e-3,
                "{p:?}: {:?}",
                c.total() - truth(p)
            );
        }
    }
    let r = fit.report();
    let gr = r.gravity.as_ref().unwrap();
    let ex = gr
        .solvers
        .iter()
        .find(|s| s.solver == SolverKind::Exact)
        .unwrap();
    assert!(ex.check.max < 1e-3 && ex.interior.max < 1e-3);
    assert!(gr.corner_sag_fraction > 0.0 && gr.corner_sag_fraction < 0.05);
    assert!((gr.sag.unit - Vec3::new(0.0, -1.0, 0.0)).norm() < 1e-3);
    // No theory solver without a coefficient; all four others side by side.
    assert_eq!(gr.solvers.len(), 4);
}

#[test]
fn gravity_only_applies_the_full_sag() {
    let mut s = sidecar(holes(truth), SolverKind::Exact, None);
    s.opts.bilinear = None;
    let fit = fit_input(&s).unwrap();
    let p = Vec3::new(3500.0, 500.0, 0.0);
    let c = fit.correction(p).unwrap();
    assert_eq!(c.ds, Vec3::zeros());
    assert!((c.dg.y + A * f(3500.0, L)).abs() < 1e-6, "{:?}", c.dg);
    assert!(c.dg.x.abs() < 1e-3 && c.dg.z.abs() < 1e-3, "{:?}", c.dg);
}

#[test]
fn outside_points_follow_the_policies() {
    let mut s = sidecar(holes(truth), SolverKind::Exact, None);
    let fit = fit_input(&s).unwrap();
    let p = Vec3::new(20.0, 500.0, 0.0);
    let e = fit.correction(p).unwrap_err().to_string();
    assert!(
        e.contains("outside the corner lattice") && e.contains("extrapolate"),
        "{e}"
    );
    s.opts.bilinear = Some(Outside::Clamp);
    let fit = fit_input(&s).unwrap();
    let c = fit.correction(p).unwrap();
    assert!(
        matches!(c.flags[..], [PointFlag::LatticeClamped { distance }] if (distance - 30.0).abs() < 1e-9)
    );
    let e = fit
        .correction(Vec3::new(-10.0, 500.0, 0.0))
        .unwrap_err()
        .to_string();
    assert!(e.contains("beyond the supports"), "{e}");
}

#[test]
fn theory_and_report_text() {
    let fit = fit_input(&sidecar(holes(truth), SolverKind::Theory, Some(2.0 * A))).unwrap();
    assert_eq!(fit.coefficient(SolverKind::Theory), Some(2.0 * A));
    let r = fit.report();
    let g = r.gravity.as_ref().unwrap();
    assert_eq!(g.solvers.len(), 5);
    assert_eq!(g.genetic.bracket, [0.0, 4.0 * A]);
    let text = fit.render_text();
    for needle in [
        "lengths in mm",
        "2 × 2 corner lattice in the xy plane",
        "theory *",
        "least squares with intercept",
        "1/mm³",
        "keeps 100.00% of gravity",
    ] {
        assert!(text.contains(needle), "{needle} not in\n{text}");
    }
    // The report serialises.
    let json = serde_json::to_string(r).unwrap();
    assert!(json.contains("\"chosen\":\"theory\""), "{json}");
}

/// Corners, a 3 × 10 grid of interior holes and 8 check holes on the 7 m × 1 m face, each
/// measured with `noise(i)` added (per hole index).
fn dense_holes(
    truth: &dyn Fn(Vec3) -> Vec3,
    noise: &dyn Fn(usize, Role) -> Vec3,
) -> Vec<ReferenceHole> {
    let mut v = Vec::new();
    let mut add = |id: String, role, x: f64, y: f64| {
        let p = Vec3::new(x, y, 0.0);
        let n = noise(v.len(), role);
        v.push(ReferenceHole {
            id,
            role,
            nominal: p,
            measured: p + truth(p) + n,
            row: v.len() + 2,
        });
    };
    for (i, (x, y)) in [(50.0, 50.0), (6950.0, 50.0), (6950.0, 950.0), (50.0, 950.0)]
        .into_iter()
        .enumerate()
    {
        add(format!("C{i}"), Role::Corner, x, y);
    }
    for k in 0..10 {
        for (j, y) in [180.0, 500.0, 820.0].into_iter().enumerate() {
            let x = 350.0 + 700.0 * k as f64 + if j == 1 { 250.0 } else { 0.0 };
            add(format!("I{k}.{j}"), Role::Interior, x, y);
        }
    }
    for k in 0..8 {
        let y = if k % 2 == 0 { 330.0 } else { 670.0 };
        add(format!("K{k}"), Role::Check, 700.0 + 800.0 * k as f64, y);
    }
    v
}

fn bow(p: Vec3) -> Vec3 {
    let (u, w) = (p.x / L, (p.y - 500.0) / 500.0);
    truth(p)
        + Vec3::new(
            0.0,
            0.0,
            0.12 * (std::f64::consts::PI * u).sin() * (1.0 - w * w),
        )
}

fn small_noise(i: usize, _: Role) -> Vec3 {
    let mut r = crate::model::solvers::SplitMix64::new(1000 + i as u64);
    Vec3::new(r.normal(), r.normal(), r.normal()) * 0.005
}

#[test]
fn residual_field_takes_out_what_the_models_cannot_and_check_holes_stay_out() {
    let holes = dense_holes(&bow, &small_noise);
    let fit = fit_input(&sidecar(holes.clone(), SolverKind::Exact, None)).unwrap();
    let r = fit.report().residual.as_ref().unwrap();
    assert_eq!(r.points, 34, "corners and interior holes only");
    assert_eq!(r.check.len(), 8);
    assert!(r.components[2].applied, "{:?}", r.components[2]);
    assert!(fit.field_applied());
    assert!(
        r.check_after.mean < 0.35 * r.check_before.mean,
        "check holes {} → {}",
        r.check_before.mean,
        r.check_after.mean
    );
    // The field corrects drilling points the reference holes never saw.
    let pts: Vec<Vec3> = (1..=17)
        .flat_map(|k| [250.0, 750.0].map(|y| Vec3::new(400.0 * k as f64, y, 0.0)))
        .collect();
    let err = |with: bool| {
        pts.iter()
            .map(|&p| {
                let c = if with {
                    fit.correction(p).unwrap()
                } else {
                    fit.correction_with(p, Some(SolverKind::Exact)).unwrap()
                };
                (bow(p) - c.total()).norm()
            })
            .sum::<f64>()
            / pts.len() as f64
    };
    assert!(
        err(true) < 0.3 * err(false),
        "{} vs {}",
        err(true),
        err(false)
    );
    let c = fit.correction(Vec3::new(3500.0, 500.0, 0.0)).unwrap();
    assert!(c.field.z > 0.08 && c.sd.z > 0.0 && c.sd.z < 0.02, "{c:?}");
    // Check holes are reported, not fitted: the field's residual at each is the
    // models' residual minus the field there.
    for c in &r.check {
        let h = holes.iter().find(|h| h.id == c.id).unwrap();
        let m = fit.correction(h.nominal).unwrap();
        assert!(
            (c.after - (h.error() - m.total())).norm() < 1e-9,
            "{}",
            c.id
        );
    }
    let text = fit.render_text();
    assert!(
        text.contains("residual field") && text.contains("check holes: mean"),
        "{text}"
    );
}

#[test]
fn pure_noise_residuals_leave_the_field_off_and_the_correction_as_the_models_had_it() {
    for seed in 0..5u64 {
        let noise = |i: usize, role: Role| {
            if role == Role::Corner {
                Vec3::zeros()
            } else {
                small_noise(i + 100 * seed as usize, role) * 2.4
            }
        };
        let fit = fit_input(&sidecar(
            dense_holes(&truth, &noise),
            SolverKind::Exact,
            None,
        ))
        .unwrap();
        let r = fit.report().residual.as_ref().unwrap();
        assert!(!r.applied, "seed {seed}: {:?}", r.components);
        assert!(r.components.iter().all(|c| c.reason.starts_with("off")));
        assert_eq!(r.check_after, r.check_before);
        let p = Vec3::new(2345.0, 610.0, 0.0);
        let c = fit.correction(p).unwrap();
        assert_eq!(
            c.total(),
            fit.correction_with(p, Some(SolverKind::Exact))
                .unwrap()
                .total()
        );
        // With the field off the uncertainty is the spread the models leave.
        assert!(c.sd.norm() > 0.005 && c.sd.norm() < 0.05, "{:?}", c.sd);
    }
}

#[test]
fn method_none_fits_no_field() {
    let mut s = sidecar(dense_holes(&bow, &small_noise), SolverKind::Exact, None);
    s.opts.residual.method = crate::model::residual::Method::None;
    let fit = fit_input(&s).unwrap();
    assert!(!fit.field_applied());
    let r = fit.report().residual.as_ref().unwrap();
    assert!(r
        .components
        .iter()
        .all(|c| c.kernel.is_none() && !c.applied));
}

#[test]
fn the_field_lowers_the_check_residuals_of_the_chosen_solver() {
    let fit = fit_input(&sidecar(
        dense_holes(&bow, &small_noise),
        SolverKind::Exact,
        None,
    ))
    .unwrap();
    let r = fit.report().residual.as_ref().unwrap();
    let chosen = &fit.report().gravity.as_ref().unwrap().solvers;
    let exact = chosen
        .iter()
        .find(|s| s.solver == SolverKind::Exact)
        .unwrap();
    assert!((r.check_before.mean - exact.check.mean).abs() < 1e-12);
    assert!(r.check_after.mean < exact.check.mean);
}

#[test]
fn hypot_of_a_zero_is_the_library_hypot() {
    let values = [
        0.0,
        -0.0,
        1e-300,
        -3.5,
        0.0123,
        7e300,
        f64::MIN_POSITIVE,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
    ];
    for a in values {
        for b in values {
            let (got, want) = (super::hypot(a, b), a.hypot(b));
            assert!(
                got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
                "hypot({a:e}, {b:e}): {got:e} vs {want:e}"
            );
        }
    }
}
