//! Documentation generated from the variable table: the FMU's `documentation/index.html` and the
//! README's variable table (`fmu_build --readme-table`).

use crate::description::{MODEL_DESCRIPTION, START_TIME, STEP_SIZE, STOP_TIME};
use fouling_heat_exchanger::variables::{guid, BaseType, Causality, Variable, VARIABLES};
use fouling_heat_exchanger::MODEL_IDENTIFIER;

/// A number as a person reads it: plain for ordinary magnitudes, scientific otherwise.
pub fn number(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || (1e-3..1e6).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// The value of a start or bound as written for its base type (Integer without a decimal point).
fn value(v: &Variable, x: f64) -> String {
    match v.base_type() {
        BaseType::Boolean => (x != 0.0).to_string(),
        _ => number(x),
    }
}

/// `[min, max]`, `≥ min` or `≤ max` (empty when the variable has no bounds).
pub fn range(v: &Variable) -> String {
    match (v.min, v.max) {
        (None, None) => String::new(),
        (Some(lo), None) => format!("≥ {}", value(v, lo)),
        (None, Some(hi)) => format!("≤ {}", value(v, hi)),
        (Some(lo), Some(hi)) => format!("[{}, {}]", value(v, lo), value(v, hi)),
    }
}

fn start(v: &Variable) -> String {
    v.start.map(|x| value(v, x)).unwrap_or_default()
}

fn type_name(v: &Variable) -> &'static str {
    match v.base_type() {
        BaseType::Real => "Real",
        BaseType::Integer => "Integer",
        BaseType::Boolean => "Boolean",
    }
}

fn causality_name(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::Input => "input",
        Causality::Output => "output",
    }
}

/// The groups of the table in the order they are documented.
const GROUPS: &[(Causality, &str)] = &[
    (Causality::Input, "Inputs"),
    (Causality::Output, "Outputs"),
    (Causality::Parameter, "Parameters"),
];

fn escape_html(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn escape_markdown(s: &str) -> String {
    s.replace('|', "\\|")
}

/// The markdown table of every variable, grouped inputs, outputs, parameters.
pub fn readme_table() -> String {
    let mut out = String::from(
        "| name | causality | type | unit | start | range | vr | description |\n\
         |---|---|---|---|---|---|---|---|\n",
    );
    for &(causality, _) in GROUPS {
        for v in VARIABLES.iter().filter(|v| v.causality == causality) {
            out.push_str(&format!(
                "| `{}` | {} | {} | {} | {} | {} | {} | {} |\n",
                v.name,
                causality_name(v.causality),
                type_name(v),
                v.unit.unwrap_or(""),
                start(v),
                range(v),
                v.value_reference,
                escape_markdown(v.description),
            ));
        }
    }
    out
}

/// `documentation/index.html`: what the model is, how to run it, every variable.
pub fn index_html() -> String {
    let mut html = String::new();
    html.push_str(&format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <title>{id}</title>\n<style>\n\
         body {{ font-family: sans-serif; margin: 2em; max-width: 75em; }}\n\
         table {{ border-collapse: collapse; }}\n\
         th, td {{ border: 1px solid #bbb; padding: 0.25em 0.5em; text-align: left; vertical-align: top; }}\n\
         th {{ background: #eee; }}\ncode {{ white-space: nowrap; }}\n\
         </style>\n</head>\n<body>\n<h1>{id}</h1>\n<p>{desc}.</p>\n",
        id = MODEL_IDENTIFIER,
        desc = escape_html(MODEL_DESCRIPTION),
    ));
    html.push_str(&format!(
        "<h2>Interface</h2>\n<ul>\n\
         <li>FMI 2.0 co-simulation, model identifier <code>{id}</code>, GUID <code>{guid}</code>.</li>\n\
         <li>Inputs are held constant over a communication step; the FMU integrates the deposit \
         exactly over the step, so any step size is stable. Variable step sizes are allowed.</li>\n\
         <li>Default experiment: {t0} s to {t1} s ({hours} h) with {h} s communication steps.</li>\n\
         <li>FMU state: get/set and serialize/deserialize are supported.</li>\n\
         <li>Values outside the declared range, NaN and infinities are refused with fmi2Error and \
         a log message; the variable keeps its previous value.</li>\n\
         <li>Temperatures are in K with display unit degC.</li>\n</ul>\n",
        id = MODEL_IDENTIFIER,
        guid = guid(),
        t0 = number(START_TIME),
        t1 = number(STOP_TIME),
        hours = number((STOP_TIME - START_TIME) / 3600.0),
        h = number(STEP_SIZE),
    ));
    for &(causality, title) in GROUPS {
        html.push_str(&format!(
            "<h2>{title}</h2>\n<table>\n<tr><th>name</th><th>type</th><th>unit</th>\
             <th>start</th><th>range</th><th>value reference</th><th>description</th></tr>\n"
        ));
        for v in VARIABLES.iter().filter(|v| v.causality == causality) {
            html.push_str(&format!(
                "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>\
                 <td>{}</td><td>{}</td></tr>\n",
                escape_html(v.name),
                type_name(v),
                escape_html(v.unit.unwrap_or("")),
                start(v),
                range(v),
                v.value_reference,
                escape_html(v.description),
            ));
        }
        html.push_str("</table>\n");
    }
    html.push_str("</body>\n</html>\n");
    html
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_variable_is_documented_once_in_both_documents() {
        let html = index_html();
        let table = readme_table();
        for v in VARIABLES {
            assert_eq!(
                html.matches(&format!("<code>{}</code>", v.name)).count(),
                1,
                "{}",
                v.name
            );
            assert_eq!(
                table.matches(&format!("| `{}` |", v.name)).count(),
                1,
                "{}",
                v.name
            );
        }
        assert_eq!(table.lines().count(), VARIABLES.len() + 2);
    }

    #[test]
    fn numbers_read_well() {
        assert_eq!(number(0.0), "0");
        assert_eq!(number(353.15), "353.15");
        assert_eq!(number(150.0e-6), "1.5e-4");
        assert_eq!(number(37.7e6), "3.77e7");
        assert_eq!(number(2.0), "2");
    }
}
