//! Shared helpers of the integration tests.

/// The insta settings every snapshot test uses: snapshots live in the top-level
/// `snapshots/` folder, named without the module prefix.
pub fn snapshot_settings() -> insta::Settings {
    let mut s = insta::Settings::clone_current();
    s.set_snapshot_path("../../snapshots");
    s.set_prepend_module_to_snapshot(false);
    s.set_omit_expression(true);
    s
}
