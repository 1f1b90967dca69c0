//! JSON Schemas of the stable documents, generated from their serde types (schemars), so the
//! schemas in `docs/schemas/` cannot drift from what the tool writes: a test compares them with
//! these and validates real outputs against them.

use schemars::{schema_for, Schema};

/// `(file name under docs/schemas/, schema)` of every stable document.
pub fn schemas() -> Vec<(&'static str, Schema)> {
    vec![
        (
            "holdout.schema.json",
            schema_for!(crate::output::holdout::HoldoutDoc),
        ),
        (
            "metrics.schema.json",
            schema_for!(crate::output::metrics::MetricsDoc),
        ),
        (
            "compare.schema.json",
            schema_for!(Vec<crate::output::metrics::MetricsDoc>),
        ),
        (
            "validation.schema.json",
            schema_for!(crate::output::validation::ValidationDoc),
        ),
        (
            "validation_fields.schema.json",
            schema_for!(crate::output::validation::FieldsValidationDoc),
        ),
        (
            "calibration.schema.json",
            schema_for!(crate::output::calibration::CalibrationDoc),
        ),
        (
            "sweep.schema.json",
            schema_for!(crate::output::sweep::SweepDoc),
        ),
        (
            "search.schema.json",
            schema_for!(crate::output::search::SearchDoc),
        ),
        (
            "robustness.schema.json",
            schema_for!(crate::output::robustness::RobustnessDoc),
        ),
    ]
}

/// The text of a schema file: pretty JSON with a final newline.
pub fn schema_text(s: &Schema) -> String {
    serde_json::to_string_pretty(s).expect("json") + "\n"
}
