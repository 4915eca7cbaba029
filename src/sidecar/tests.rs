//! Every validation error names its field or CSV line and column.

use std::collections::HashMap;
use std::path::PathBuf;

use super::*;
use crate::model::solvers::SolverKind;
use crate::model::Role;

const REFS: &str = "\
// exported by the vision system
# units: mm
id;role;x;y;z;mx;my;mz
C1;corner;0;0;0;0.1;0;0
C2;corner;1000;0;0;1000.1;0;0
C3;corner;1000;500;0;1000.1;500;0
C4;corner;0;500;0;0.1;500;0
I1;interior;500;250;0;500.1;249.5;0
K1;check;300;250;0;300.1;249.7;0
";

const SIDECAR: &str = r#"units = "mm"

[reference_holes]
csv = "panel.refs.csv"

[bilinear]
outside = "clamp"

[gravity]
span_axis = "x"
supports = [0.0, 1000.0]
direction = [0.0, -2.0, 0.0]
solver = "genetic"
seed = 9

[limits]
max_correction = 2.0
"#;

/// A folder in memory: the sidecars and CSV files of a test by their paths.
#[derive(Default)]
struct Dir(HashMap<PathBuf, String>);

impl Dir {
    fn write(&mut self, name: &str, text: &str) -> PathBuf {
        self.0.insert(PathBuf::from(name), text.to_string());
        PathBuf::from(name)
    }

    /// Loads a sidecar written here, its CSV files read from here.
    fn load(&self, path: &Path) -> Result<Sidecar, SidecarError> {
        Sidecar::from_texts(path, self.0[path].as_bytes(), |p: &Path| {
            self.0
                .get(p)
                .map(|t| t.as_bytes().to_vec())
                .ok_or_else(|| std::io::Error::from(std::io::ErrorKind::NotFound))
        })
    }
}

/// Loads `sidecar` beside `refs` and returns the error message.
fn err(sidecar: &str, refs: &str) -> String {
    let mut dir = Dir::default();
    dir.write("panel.refs.csv", refs);
    let p = dir.write("panel.holecomp.toml", sidecar);
    let e = dir.load(&p).expect_err("expected an error").to_string();
    // A complete user message: lower case start, no trailing period.
    assert!(!e.ends_with('.'), "{e}");
    assert!(!e.starts_with(char::is_uppercase), "{e}");
    e
}

fn ok(sidecar: &str, refs: &str) -> Sidecar {
    let mut dir = Dir::default();
    dir.write("panel.refs.csv", refs);
    let p = dir.write("panel.holecomp.toml", sidecar);
    dir.load(&p).unwrap()
}

#[test]
fn loads_the_full_sidecar() {
    let s = ok(SIDECAR, REFS);
    assert_eq!(s.units, Units::Mm);
    assert_eq!(s.reference_holes.len(), 6);
    assert_eq!(s.reference_holes[0].row, 4);
    assert_eq!(s.reference_holes[4].role, Role::Interior);
    assert_eq!(s.reference_holes[4].measured, Vec3::new(500.1, 249.5, 0.0));
    assert_eq!(
        s.bilinear,
        Some(BilinearConfig {
            outside: Outside::Clamp
        })
    );
    let g = s.gravity.unwrap();
    assert_eq!(g.span_axis, 0);
    assert_eq!(g.direction, Vec3::new(0.0, -1.0, 0.0));
    assert_eq!(g.solver, SolverKind::Genetic);
    assert_eq!(g.seed, 9);
    assert_eq!(s.limits.max_correction, Some(2.0));
    assert_eq!(s.bytes, SIDECAR.as_bytes());
}

#[test]
fn unknown_field_lists_the_known_ones() {
    let e = err(&SIDECAR.replace("seed = 9", "sed = 9"), REFS);
    assert!(e.contains("panel.holecomp.toml:14"), "{e}");
    assert!(e.contains("`gravity.sed`"), "{e}");
    assert!(e.contains("`seed`") && e.contains("`span_axis`"), "{e}");
    let e = err(&format!("unit = \"mm\"\n{SIDECAR}"), REFS);
    assert!(
        e.contains(":1:") && e.contains("`unit`") && e.contains("`units`"),
        "{e}"
    );
}

#[test]
fn missing_fields() {
    let e = err(&SIDECAR.replace("units = \"mm\"", ""), REFS);
    assert!(e.contains("field `units` is missing"), "{e}");
    let e = err(&SIDECAR.replace("supports = [0.0, 1000.0]", ""), REFS);
    assert!(e.contains("`gravity.supports`"), "{e}");
    let e = err(&SIDECAR.replace("csv = \"panel.refs.csv\"", ""), REFS);
    assert!(e.contains("`reference_holes.csv`"), "{e}");
    let e = err(
        &SIDECAR.replace("solver = \"genetic\"", "solver = \"theory\""),
        REFS,
    );
    assert!(
        e.contains("`gravity.coefficient`") && e.contains("theory"),
        "{e}"
    );
}

#[test]
fn missing_reference_table() {
    let e = err(
        &SIDECAR.replace("[reference_holes]\ncsv = \"panel.refs.csv\"\n", ""),
        REFS,
    );
    assert!(
        e.contains("[reference_holes]") && e.contains("[gravity]"),
        "{e}"
    );
}

#[test]
fn bad_units_and_values() {
    let e = err(&SIDECAR.replace("\"mm\"", "\"cm\""), REFS);
    assert!(
        e.contains(":1:") && e.contains("`units`") && e.contains("\"cm\""),
        "{e}"
    );
    assert!(e.contains("`mm`") && e.contains("`inch`"), "{e}");
    let e = err(&SIDECAR.replace("\"clamp\"", "\"wrap\""), REFS);
    assert!(
        e.contains("`bilinear.outside`") && e.contains("`refuse`"),
        "{e}"
    );
    let e = err(&SIDECAR.replace("\"genetic\"", "\"newton\""), REFS);
    assert!(
        e.contains("`gravity.solver`") && e.contains("`exact`"),
        "{e}"
    );
    let e = err(
        &SIDECAR.replace("span_axis = \"x\"", "span_axis = \"w\""),
        REFS,
    );
    assert!(
        e.contains(":10:") && e.contains("`gravity.span_axis`"),
        "{e}"
    );
    let e = err(
        &SIDECAR.replace("[0.0, -2.0, 0.0]", "[0.0, 0.0, 0.0]"),
        REFS,
    );
    assert!(
        e.contains(":12:") && e.contains("`gravity.direction`"),
        "{e}"
    );
    let e = err(&SIDECAR.replace("[0.0, 1000.0]", "[0.0]"), REFS);
    assert!(
        e.contains("`gravity.supports`") && e.contains("two numbers"),
        "{e}"
    );
    let e = err(&SIDECAR.replace("2.0\n", "-1.0\n"), REFS);
    assert!(e.contains("`limits.max_correction`"), "{e}");
}

#[test]
fn wrong_type() {
    let e = err(&SIDECAR.replace("seed = 9", "seed = \"nine\""), REFS);
    assert!(e.contains(":14:") && e.contains("`gravity.seed`"), "{e}");
    assert!(e.contains("wrong type"), "{e}");
    let e = err(
        &SIDECAR.replace("supports = [0.0, 1000.0]", "supports = \"all\""),
        REFS,
    );
    assert!(
        e.contains("`gravity.supports`") && e.contains("wrong type"),
        "{e}"
    );
}

#[test]
fn syntax_error_has_a_line() {
    let e = err(&SIDECAR.replace("seed = 9", "seed = = 9"), REFS);
    assert!(
        e.contains("panel.holecomp.toml:14") && e.contains("invalid TOML"),
        "{e}"
    );
}

#[test]
fn csv_that_does_not_exist() {
    let e = err(&SIDECAR.replace("panel.refs.csv", "data/missing.csv"), REFS);
    assert!(
        e.contains("reference_holes.csv = \"data/missing.csv\""),
        "{e}"
    );
    assert!(e.contains("data/missing.csv`: no such file"), "{e}");
    assert!(e.contains("relative to the sidecar"), "{e}");
}

#[test]
fn nan_and_garbage_in_the_csv() {
    let e = err(SIDECAR, &REFS.replace("249.7", "inf"));
    assert!(e.contains("panel.refs.csv:9:26: column `my`"), "{e}");
    let e = err(SIDECAR, &REFS.replace("249.7", "2x"));
    assert!(
        e.contains(":9:26: column `my`: `2x` is not a number"),
        "{e}"
    );
    let e = err(
        SIDECAR,
        &REFS.replace("K1;check;300;250;0;300.1;249.7;0", "K1;check;300;250"),
    );
    assert!(e.contains(":9:17: column `z` has no value"), "{e}");
}

#[test]
fn duplicate_ids_name_both_rows() {
    let e = err(SIDECAR, &REFS.replace("K1;", "I1;"));
    assert!(
        e.contains("panel.refs.csv:9") && e.contains("first on line 8"),
        "{e}"
    );
    assert!(e.contains("`I1`") && e.contains("column `id`"), "{e}");
}

#[test]
fn unknown_role_lists_the_roles() {
    let e = err(SIDECAR, &REFS.replace(";check;", ";spare;"));
    assert!(
        e.contains("panel.refs.csv:9") && e.contains("column `role`"),
        "{e}"
    );
    assert!(
        e.contains("`spare`") && e.contains("`corner`, `interior`, `check`"),
        "{e}"
    );
}

#[test]
fn missing_column() {
    let e = err(
        SIDECAR,
        &REFS.replace("id;role;x;y;z;mx;my;mz", "id;role;x;y;z;mx;my"),
    );
    assert!(e.contains("column `mz` is missing"), "{e}");
}

#[test]
fn unit_suffix_contradicting_the_sidecar() {
    let e = err(SIDECAR, &REFS.replace("id;role;x;", "id;role;x_in;"));
    assert!(
        e.contains("column `x_in` is in inch") && e.contains("units = \"mm\""),
        "{e}"
    );
    // A matching suffix and extra columns are fine; so are commas and tabs.
    let s = ok(
        SIDECAR,
        &REFS
            .replace("id;role;x;", "ID;Role;X_mm;")
            .replace("mz\n", "mz;note\n")
            .replace(';', "\t"),
    );
    assert_eq!(s.reference_holes.len(), 6);
}

#[test]
fn fewer_than_four_corners() {
    let e = err(SIDECAR, &REFS.replace("C4;corner", "C4;check"));
    assert!(
        e.contains("3 corner holes found") && e.contains("`C1` on line 4"),
        "{e}"
    );
}

#[test]
fn degenerate_corners() {
    let collinear = REFS
        .replace(
            "C3;corner;1000;500;0;1000.1;500",
            "C3;corner;2000;0;0;2000.1;0",
        )
        .replace("C4;corner;0;500;0;0.1;500", "C4;corner;3000;0;0;3000.1;0");
    let e = err(
        &SIDECAR.replace("[0.0, 1000.0]", "[0.0, 3000.0]"),
        &collinear,
    );
    assert!(
        e.contains("degenerate") && e.contains("`C1` (line 4)"),
        "{e}"
    );
    let dart = REFS.replace(
        "C3;corner;1000;500;0;1000.1;500",
        "C3;corner;200;100;0;200.1;100",
    );
    let e = err(SIDECAR, &dart);
    assert!(
        e.contains("convex") && e.contains("`C3` (line 6) points inward"),
        "{e}"
    );
}

#[test]
fn interior_holes_outside_the_supports() {
    let e = err(&SIDECAR.replace("[0.0, 1000.0]", "[0.0, 400.0]"), REFS);
    assert!(
        e.contains("panel.refs.csv:8") && e.contains("column `x`"),
        "{e}"
    );
    assert!(
        e.contains("interior hole `I1`") && e.contains("outside the supports"),
        "{e}"
    );
}

#[test]
fn no_interior_holes() {
    let e = err(SIDECAR, &REFS.replace(";interior;", ";check;"));
    assert!(
        e.contains("no interior holes") && e.contains("column `role`"),
        "{e}"
    );
}

#[test]
fn axis_table_and_tracker_csv() {
    let mut dir = Dir::default();
    let tracker = "x y z mx my mz run direction\n0 0 0 0.01 0 0 1 +\n10 0 0 10.02 0 0 1 -\n";
    dir.write("tracker.csv", tracker);
    let side =
        "units = \"mm\"\n[axis]\ncsv = \"tracker.csv\"\norder = \"auto\"\ncomponents = [\"x\"]\n";
    let p = dir.write("a.holecomp.toml", side);
    let s = dir.load(&p).unwrap();
    let a = s.axis.unwrap();
    assert_eq!(a.order, AxisOrder::Auto);
    assert_eq!(a.components, [true, false, false]);
    assert_eq!(a.tracker.len(), 2);
    assert_eq!(
        a.tracker[1].direction,
        Some(crate::model::Approach::Negative)
    );
    assert_eq!(a.tracker[0].run.as_deref(), Some("1"));
    assert!((a.grid_threshold - 0.02).abs() < 1e-15);
    assert!(s.reference_holes.is_empty());

    let p = dir.write("b.holecomp.toml", &side.replace("\"auto\"", "5"));
    let e = dir.load(&p).unwrap_err().to_string();
    assert!(
        e.contains(":4:") && e.contains("`axis.order`") && e.contains("1 to 4"),
        "{e}"
    );

    dir.write("tracker.csv", &tracker.replace("1 -", "1 down"));
    let p = dir.write("c.holecomp.toml", side);
    let e = dir.load(&p).unwrap_err().to_string();
    assert!(
        e.contains("tracker.csv:3") && e.contains("column `direction`"),
        "{e}"
    );

    dir.write("tracker.csv", &tracker.replace("10.02", "NaN"));
    let e = dir.load(&p).unwrap_err().to_string();
    assert!(e.contains("tracker.csv:3:8: column `mx`"), "{e}");
}

const TRACKER: &str =
    "x,y,z,mx,my,mz\n0,0,0,0.01,0,0\n10,0,0,10.01,0,0\n0,10,0,0.01,10,0\n10,10,0,10.02,10,0\n";

#[test]
fn residual_tables_load_with_defaults_and_values() {
    let s = ok(SIDECAR, REFS);
    assert_eq!(s.residual, ResidualSettings::default());
    assert_eq!(s.residual.method, crate::model::residual::Method::Auto);
    assert_eq!(s.limits.max_uncertainty, None);
    let text = format!(
        "{SIDECAR}max_uncertainty = 0.05\n\n[residual]\nmethod = \"gp\"\nkernel = \"matern32\"\nlength_scale = [300.0, 100.0]\nnoise = 0.01\nselect = \"leave-one-out\"\n"
    );
    let s = ok(&text, REFS);
    assert_eq!(s.limits.max_uncertainty, Some(0.05));
    let r = &s.residual;
    assert_eq!(r.method, crate::model::residual::Method::Gp);
    assert_eq!(r.kernel, Some(crate::model::residual::Kernel::Matern32));
    assert_eq!(r.length_scale, Some(vec![300.0, 100.0]));
    assert_eq!(r.noise, Some(0.01));
    assert_eq!(r.select, crate::model::residual::Select::LeaveOneOut);
    let s = ok(&format!("{SIDECAR}\n[residual]\nkernel = \"auto\"\n"), REFS);
    assert_eq!(s.residual.kernel, None);
}

#[test]
fn axis_residual_is_a_sub_table_of_axis() {
    let mut dir = Dir::default();
    dir.write("t.csv", TRACKER);
    let text = "units = \"mm\"\n\n[axis]\ncsv = \"t.csv\"\n\n[axis.residual]\nmethod = \"none\"\n";
    let p = dir.write("a.holecomp.toml", text);
    let s = dir.load(&p).unwrap();
    assert_eq!(
        s.axis.unwrap().residual.method,
        crate::model::residual::Method::None
    );
    let p = dir.write(
        "b.holecomp.toml",
        &text.replace("method = \"none\"", "kernal = \"matern32\""),
    );
    let e = dir.load(&p).unwrap_err().to_string();
    assert!(
        e.contains("b.holecomp.toml:7") && e.contains("`axis.residual.kernal`"),
        "{e}"
    );
    assert!(
        e.contains("`kernel`") && e.contains("`length_scale`"),
        "{e}"
    );
}

#[test]
fn residual_errors_name_the_field_and_say_what_to_do() {
    let with = |table: &str| format!("{SIDECAR}\n[residual]\n{table}\n");
    let e = err(&with("method = \"kriging\""), REFS);
    assert!(
        e.contains("`residual.method`") && e.contains("\"kriging\"") && e.contains("`gp`"),
        "{e}"
    );
    let e = err(&with("kernel = \"gauss\""), REFS);
    assert!(
        e.contains(":20") && e.contains("residual.kernel") && e.contains("matern52"),
        "{e}"
    );
    let e = err(&with("length_scale = [100.0, -1.0]"), REFS);
    assert!(
        e.contains("residual.length_scale") && e.contains("one positive length per input axis"),
        "{e}"
    );
    let e = err(&with("length_scale = []"), REFS);
    assert!(e.contains("residual.length_scale"), "{e}");
    let e = err(&with("noise = -0.01"), REFS);
    assert!(
        e.contains("residual.noise") && e.contains("standard deviation"),
        "{e}"
    );
    let e = err(&with("select = \"bic\""), REFS);
    assert!(
        e.contains("residual.select") && e.contains("likelihood"),
        "{e}"
    );
    let e = err(
        &SIDECAR.replace("max_correction = 2.0", "max_uncertainty = 0"),
        REFS,
    );
    assert!(
        e.contains("limits.max_uncertainty") && e.contains("remove the key"),
        "{e}"
    );
}

/// A sidecar and its CSV from memory: validated as from disk, every message naming the
/// files as resolved against the sidecar's given name.
#[test]
fn loads_from_memory_with_the_same_checks() {
    let csv = |path: &Path| -> std::io::Result<Vec<u8>> {
        match path.to_str() {
            Some("job/panel.refs.csv") => Ok(REFS.as_bytes().to_vec()),
            _ => Err(std::io::Error::from(std::io::ErrorKind::NotFound)),
        }
    };
    let path = Path::new("job/panel.holecomp.toml");
    let s = Sidecar::from_texts(path, SIDECAR.as_bytes(), csv).unwrap();
    assert_eq!(s.reference_holes.len(), 6);
    assert_eq!(s.reference_csv, Some(PathBuf::from("job/panel.refs.csv")));
    assert_eq!(s.inputs.len(), 2);
    assert_eq!(s.inputs[1].sha256, sha256_hex(REFS.as_bytes()));
    assert_eq!(s.bytes, SIDECAR.as_bytes());

    let e = Sidecar::from_texts(path, SIDECAR.replace("panel.refs", "other").as_bytes(), csv)
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "job/panel.holecomp.toml:4:1: reference_holes.csv = \"other.csv\": cannot read `job/other.csv`: no such file; the path is relative to the sidecar, correct it or create the file"
    );
    let bad = REFS.replace("I1;interior;500", "I1;interior;5x0");
    let e = Sidecar::from_texts(path, SIDECAR.as_bytes(), |_: &Path| {
        Ok(bad.as_bytes().to_vec())
    })
    .unwrap_err()
    .to_string();
    assert_eq!(
        e,
        "job/panel.refs.csv:8:13: column `x`: `5x0` is not a number; write a decimal number"
    );
    let e = Sidecar::from_texts(path, b"units = \"mm\"\xff", csv)
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("job/panel.holecomp.toml: "), "{e}");
}

/// The sample sidecar fits its workpiece model on the lattice built when loading it.
#[test]
fn launch_container_sample_fits_its_workpiece_model() {
    let mut dir = Dir::default();
    dir.write(
        "launch-container.refs.csv",
        include_str!("../../samples/launch-container/launch-container.refs.csv"),
    );
    let path = dir.write(
        "launch-container.holecomp.toml",
        include_str!("../../samples/launch-container/launch-container.holecomp.toml"),
    );
    let s = dir.load(&path).unwrap();
    let fit = s.workpiece_fit().unwrap();
    println!("{}", fit.render_text());
    let g = fit.report().gravity.as_ref().unwrap();
    let exact = g
        .solvers
        .iter()
        .find(|r| r.solver == SolverKind::Exact)
        .unwrap();
    // Generated with a = 2.5e-15 and 0.035 mm noise.
    assert!((exact.a / 2.5e-15 - 1.0).abs() < 0.05, "{}", exact.a);
    assert!(exact.check.mean < 0.1, "{:?}", exact.check);
    let worst = (1..=69)
        .flat_map(|i| [150.0, 350.0, 550.0, 750.0].map(|y| Vec3::new(100.0 * i as f64, y, 0.0)))
        .map(|p| fit.correction(p).unwrap().total().norm())
        .fold(0.0, f64::max);
    assert!(worst < s.limits.max_correction.unwrap(), "{worst}");
}

#[test]
fn a_workpiece_residual_without_a_workpiece_model_is_refused_at_its_table() {
    let mut dir = Dir::default();
    dir.write("t.csv", TRACKER);
    let text = "units = \"mm\"\n\n[axis]\ncsv = \"t.csv\"\n\n[residual]\nmethod = \"gp\"\n";
    let p = dir.write("a.holecomp.toml", text);
    let e = dir.load(&p).unwrap_err().to_string();
    assert!(
        e.starts_with("a.holecomp.toml:6:1: field `residual`"),
        "{e}"
    );
    assert!(e.contains("neither [bilinear] nor [gravity] is on"), "{e}");
    assert!(e.contains("[axis.residual]"), "{e}");
    // The axis surface's own field is no workpiece field: it loads.
    let p = dir.write(
        "b.holecomp.toml",
        "units = \"mm\"\n\n[axis]\ncsv = \"t.csv\"\n\n[axis.residual]\nmethod = \"gp\"\n",
    );
    assert!(dir.load(&p).is_ok());
}

#[test]
fn the_default_limit_is_ten_mm_in_the_sidecar_units() {
    assert_eq!(Limits::default_in(Units::Mm).max_correction, Some(10.0));
    let inch = Limits::default_in(Units::Inch).max_correction.unwrap();
    assert!((inch - 10.0 / 25.4).abs() < 1e-12, "{inch}");
    assert!(Limits::default_in(Units::Inch).max_correction_is_default);
}
