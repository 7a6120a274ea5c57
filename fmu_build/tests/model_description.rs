//! The committed modelDescription.xml is the one the variable table generates, and it reads back.

use fmi_schema::fmi2::{Causality, Fmi2ModelDescription, Fmi2VariableDependency};
use fmu_build::description::{self, Element, ModelDescription};
use fmu_build::{package, xml};
use fouling_heat_exchanger::variables::{self, VARIABLES};
use hard_xml::XmlRead;

fn indices(unknowns: &[Fmi2VariableDependency]) -> Vec<u32> {
    unknowns.iter().map(|u| u.index).collect()
}

fn generated() -> String {
    package::model_description_text().expect("the table generates a model description")
}

#[test]
fn committed_model_description_matches_the_variable_table() {
    // Fails with a line diff when src/variables.rs (or fmu_build) changed and the file was not
    // regenerated: run `cargo run --release -p fmu_build` and commit modelDescription/.
    if let Err(e) = package::check_committed(&package::workspace_root(), &generated()) {
        panic!("{e}");
    }
}

#[test]
fn fmi_schema_reads_it_back_with_every_variable_and_output() {
    let text = generated();
    let md: Fmi2ModelDescription = fmi_schema::deserialize(&text).expect("fmi-schema parses it");
    assert_eq!(md.fmi_version, "2.0");
    assert_eq!(md.guid, variables::guid());
    assert_eq!(md.num_variables(), VARIABLES.len());
    let cs = md.co_simulation.as_ref().expect("CoSimulation element");
    assert_eq!(
        cs.model_identifier,
        fouling_heat_exchanger::MODEL_IDENTIFIER
    );
    assert_eq!(cs.can_get_and_set_fmu_state, Some(true));
    assert_eq!(cs.can_serialize_fmu_state, Some(true));
    assert_eq!(cs.can_handle_variable_communication_step_size, Some(true));
    assert_eq!(cs.can_not_use_memory_management_functions, Some(true));
    assert_eq!(cs.can_be_instantiated_only_once_per_process, Some(false));
    assert_eq!(cs.needs_execution_tool, Some(false));

    for (sv, row) in md.get_model_variables().zip(VARIABLES) {
        assert_eq!(sv.name, row.name);
        assert_eq!(sv.value_reference, row.value_reference, "{}", row.name);
    }
    let listed = indices(&md.model_structure.outputs.unknowns);
    for (index, sv) in (1u32..).zip(md.get_model_variables()) {
        let is_output = sv.causality == Causality::Output;
        assert_eq!(
            listed.contains(&index),
            is_output,
            "{} (index {index}) in ModelStructure/Outputs",
            sv.name
        );
    }
    assert_eq!(
        indices(&md.model_structure.initial_unknowns.unknowns),
        description::initial_unknown_indices()
    );
    assert!(md.model_structure.derivatives.unknowns.is_empty());
}

#[test]
fn no_empty_container_is_written() {
    let text = generated();
    assert_eq!(xml::empty_containers(&text), Vec::<&str>::new());
    assert!(
        !text.contains("<Derivatives"),
        "a co-simulation FMU has no derivatives"
    );
}

#[test]
fn units_bounds_and_starts_survive_the_round_trip() {
    let text = generated();
    let md = ModelDescription::from_str(&text).expect("our own types read it back");
    assert_eq!(md.model_variables.variables.len(), VARIABLES.len());
    for (sv, row) in md.model_variables.variables.iter().zip(VARIABLES) {
        match &sv.element {
            Element::Real(r) => {
                assert_eq!(r.unit.as_deref(), row.unit, "{}", row.name);
                assert_eq!(
                    r.display_unit.as_deref(),
                    row.display_unit(),
                    "{}",
                    row.name
                );
                assert_eq!(r.min, row.min, "{}", row.name);
                assert_eq!(r.max, row.max, "{}", row.name);
                assert_eq!(r.start, row.start, "{}", row.name);
            }
            Element::Integer(i) => {
                assert_eq!(i.min.map(f64::from), row.min, "{}", row.name);
                assert_eq!(i.max.map(f64::from), row.max, "{}", row.name);
                assert_eq!(i.start.map(f64::from), row.start, "{}", row.name);
            }
            Element::Boolean(b) => assert_eq!(b.start, row.start.map(|s| s != 0.0)),
        }
    }
    let units = md.unit_definitions.expect("UnitDefinitions");
    assert_eq!(units.units.len(), variables::UNITS.len());
    let kelvin = units.units.iter().find(|u| u.name == "K").expect("unit K");
    assert_eq!(kelvin.display_unit[0].name, "degC");
    assert_eq!(kelvin.display_unit[0].offset, Some(-273.15));
}

#[test]
fn generation_is_deterministic_and_indented() {
    let a = generated();
    assert_eq!(a, generated());
    assert!(a.starts_with(xml::DECLARATION));
    assert!(a.ends_with("</fmiModelDescription>\n"));
    assert!(a.lines().count() > VARIABLES.len() * 3);
}

#[test]
fn readme_variable_table_matches_the_variable_table() {
    if let Err(e) = package::sync_readme_table(&package::workspace_root(), false) {
        panic!("{e}");
    }
}

#[test]
fn readme_table_is_replaced_between_its_markers_only() {
    let readme = format!(
        "# x\nbefore\n{}\nold table\n{}\nafter\n",
        package::TABLE_BEGIN,
        package::TABLE_END
    );
    let updated = package::readme_with_table(&readme, "| new |\n").unwrap();
    assert_eq!(
        updated,
        format!(
            "# x\nbefore\n{}\n| new |\n{}\nafter\n",
            package::TABLE_BEGIN,
            package::TABLE_END
        )
    );
    assert_eq!(
        package::readme_with_table(&updated, "| new |\n").unwrap(),
        updated
    );
    assert!(package::readme_with_table("no markers", "t").is_err());
}
