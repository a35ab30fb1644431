//! Writing, reading back and validating modelDescription.xml.

use model_description::*;
use quick_xml::events::Event;
use quick_xml::Reader;

fn unit(name: &str, kg: i32, m: i32, s: i32, rad: i32) -> Unit {
    Unit {
        name: name.to_string(),
        base_unit: Some(BaseUnit {
            kg,
            m,
            s,
            rad,
            ..Default::default()
        }),
        display_units: vec![],
    }
}

fn display(name: &str, factor: f64, offset: f64) -> DisplayUnit {
    DisplayUnit {
        name: name.to_string(),
        factor,
        offset,
    }
}

fn real(
    name: &str,
    vr: u32,
    causality: Causality,
    variability: Variability,
    unit: &str,
    start: Option<f64>,
) -> ScalarVariable {
    ScalarVariable {
        name: name.to_string(),
        value_reference: vr,
        description: Some(format!("{name} of the mooring system")),
        causality,
        variability,
        initial: None,
        kind: VariableKind::Real {
            unit: Some(unit.to_string()),
            display_unit: None,
            start,
        },
    }
}

/// A description shaped like the msqs FMU's: 3 parameters, 6 fairlead
/// motion inputs, 12 outputs (6 resultant loads, 3 fairlead and 3 anchor
/// tensions), a calculated parameter, a local, an Integer, a Boolean and a
/// String.
fn msqs() -> ModelDescription {
    use Causality::*;
    use Variability::*;
    let mut vars = vec![
        real("water_depth", 0, Parameter, Fixed, "m", Some(320.0)),
        real("line_mass", 1, Parameter, Fixed, "kg/m", Some(77.7066)),
        real("line_EA", 2, Parameter, Tunable, "N", Some(384.243e6)),
    ];
    for (i, (name, u)) in [
        ("surge", "m"),
        ("sway", "m"),
        ("heave", "m"),
        ("roll", "rad"),
        ("pitch", "rad"),
        ("yaw", "rad"),
    ]
    .iter()
    .enumerate()
    {
        let mut v = real(
            &format!("vessel.{name}"),
            10 + i as u32,
            Input,
            Continuous,
            u,
            Some(0.0),
        );
        if *u == "rad" {
            v.kind = VariableKind::Real {
                unit: Some("rad".into()),
                display_unit: Some("deg".into()),
                start: Some(0.0),
            };
        }
        vars.push(v);
    }
    for (i, (name, u)) in [
        ("Fx", "N"),
        ("Fy", "N"),
        ("Fz", "N"),
        ("Mx", "N.m"),
        ("My", "N.m"),
        ("Mz", "N.m"),
        ("line[1].T_fair", "N"),
        ("line[2].T_fair", "N"),
        ("line[3].T_fair", "N"),
        ("line[1].T_anch", "N"),
        ("line[2].T_anch", "N"),
        ("line[3].T_anch", "N"),
    ]
    .iter()
    .enumerate()
    {
        vars.push(real(
            &format!("force.{name}"),
            100 + i as u32,
            Output,
            Continuous,
            u,
            None,
        ));
    }
    // 22: calculated parameter, 23: local with a start, 24..26: other types.
    vars.push(real(
        "stiffness.K11",
        200,
        CalculatedParameter,
        Fixed,
        "N/m",
        None,
    ));
    vars.push(ScalarVariable {
        initial: Some(Initial::Approx),
        ..real("surge_velocity", 201, Local, Continuous, "m/s", Some(-0.25))
    });
    vars.push(ScalarVariable {
        name: "max_iterations".into(),
        value_reference: 0,
        description: None,
        causality: Parameter,
        variability: Fixed,
        initial: None,
        kind: VariableKind::Integer {
            start: Some(100),
            min: Some(1),
            max: Some(10_000),
        },
    });
    vars.push(ScalarVariable {
        name: "omit_contact".into(),
        value_reference: 0,
        description: Some("ignore seabed contact".into()),
        causality: Parameter,
        variability: Fixed,
        initial: Some(Initial::Exact),
        kind: VariableKind::Boolean { start: Some(false) },
    });
    vars.push(ScalarVariable {
        name: "deck_file".into(),
        value_reference: 0,
        description: None,
        causality: Parameter,
        variability: Fixed,
        initial: None,
        kind: VariableKind::String {
            start: Some("resources/oc3_hywind.dat".into()),
        },
    });

    let inputs: Vec<u32> = (4..=9).collect();
    let outputs = (10..=21)
        .map(|i| Unknown {
            index: i,
            dependencies: Some(if i <= 15 {
                inputs.clone()
            } else {
                vec![4, 5, 9]
            }),
        })
        .collect::<Vec<_>>();
    let mut initial_unknowns = outputs.clone();
    initial_unknowns[0].dependencies = None;
    initial_unknowns[1].dependencies = Some(vec![1, 2, 3, 4, 24]);
    initial_unknowns.push(Unknown {
        index: 22,
        dependencies: Some(vec![1, 2, 3]),
    });

    ModelDescription {
        fmi_version: "2.0".into(),
        model_name: "msqs".into(),
        guid: "{0b7e9f3c-5d1a-4c2e-9a57-3f8d2e61c4a0}".into(),
        description: Some("Multisegmented quasi-static mooring model".into()),
        author: Some("msqs developers".into()),
        version: Some("0.1.0".into()),
        generation_tool: Some("fmu-build 0.1.0".into()),
        generation_date_and_time: Some("2026-12-13T02:00:00Z".into()),
        variable_naming_convention: Some("structured".into()),
        number_of_event_indicators: Some(0),
        co_simulation: CoSimulation {
            model_identifier: "msqs".into(),
            can_handle_variable_communication_step_size: true,
            can_get_and_set_fmu_state: true,
            can_not_use_memory_management_functions: true,
            ..Default::default()
        },
        unit_definitions: vec![
            Unit {
                display_units: vec![display("kN", 1e-3, 0.0), display("MN", 1e-6, 0.0)],
                ..unit("N", 1, 1, -2, 0)
            },
            unit("m", 0, 1, 0, 0),
            unit("kg", 1, 0, 0, 0),
            unit("kg/m", 1, -1, 0, 0),
            unit("m/s", 0, 1, -1, 0),
            unit("N/m", 1, 0, -2, 0),
            Unit {
                display_units: vec![display("deg", 180.0 / std::f64::consts::PI, 0.0)],
                ..unit("rad", 0, 0, 0, 1)
            },
            unit("N.m", 1, 2, -2, 0),
            Unit {
                name: "deg".into(),
                base_unit: Some(BaseUnit {
                    rad: 1,
                    factor: std::f64::consts::PI / 180.0,
                    ..Default::default()
                }),
                display_units: vec![],
            },
            Unit {
                name: "degC".into(),
                base_unit: Some(BaseUnit {
                    k: 1,
                    offset: 273.15,
                    ..Default::default()
                }),
                display_units: vec![display("degF", 1.8, 32.0)],
            },
            Unit {
                name: "1".into(),
                base_unit: None,
                display_units: vec![],
            },
            // Display units without a base unit: still a parent element.
            Unit {
                name: "ratio".into(),
                base_unit: None,
                display_units: vec![display("%", 100.0, 0.0)],
            },
        ],
        log_categories: vec![
            LogCategory {
                name: "logStatusError".into(),
                description: Some("errors".into()),
            },
            LogCategory {
                name: "msqs.solver".into(),
                description: None,
            },
        ],
        default_experiment: Some(DefaultExperiment {
            start_time: Some(0.0),
            stop_time: Some(600.0),
            tolerance: None,
            step_size: Some(0.05),
        }),
        model_variables: vars,
        model_structure: ModelStructure {
            outputs,
            initial_unknowns,
        },
    }
}

/// Element start tags as (depth, name), depth 0 being the root.
fn start_tags(xml: &str) -> Vec<(usize, String)> {
    let mut reader = Reader::from_str(xml);
    let mut depth = 0;
    let mut tags = Vec::new();
    loop {
        match reader.read_event().unwrap() {
            Event::Start(e) => {
                tags.push((depth, e.name().as_ref().to_string()));
                depth += 1;
            }
            Event::Empty(e) => tags.push((depth, e.name().as_ref().to_string())),
            Event::End(_) => depth -= 1,
            Event::Eof => break,
            _ => {}
        }
    }
    tags
}

#[test]
fn realistic_description_is_valid_and_round_trips() {
    let md = msqs();
    assert_eq!(md.validate(), Ok(()));
    let xml = md.to_xml();
    let back = ModelDescription::from_xml(&xml).unwrap();
    assert_eq!(back, md);
    // And writing again gives the same text.
    assert_eq!(back.to_xml(), xml);
}

#[test]
fn document_shape() {
    let xml = msqs().to_xml();
    assert!(xml.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription "));
    assert!(xml.ends_with("</fmiModelDescription>\n"));
    assert!(xml.contains("\n  <CoSimulation modelIdentifier=\"msqs\" needsExecutionTool=\"false\" canHandleVariableCommunicationStepSize=\"true\""));
    assert!(xml.contains("canRunAsynchronuously=\"false\""));
    assert!(xml.contains("canGetAndSetFMUstate=\"true\""));
    assert!(xml.contains(
        "\n    <Unit name=\"N\">\n      <BaseUnit kg=\"1\" m=\"1\" s=\"-2\"/>\n      <DisplayUnit name=\"kN\" factor=\"0.001\"/>\n      <DisplayUnit name=\"MN\" factor=\"1e-6\"/>\n    </Unit>"
    ));
    assert!(xml.contains("<Unit name=\"rad\">\n      <BaseUnit rad=\"1\"/>\n      <DisplayUnit name=\"deg\" factor=\"57.29577951308232\"/>\n    </Unit>"));
    assert!(xml.contains("<BaseUnit K=\"1\" offset=\"273.15\"/>\n      <DisplayUnit name=\"degF\" factor=\"1.8\" offset=\"32\"/>"));
    assert!(xml.contains("<Unit name=\"1\"/>"));
    assert!(xml.contains(
        "\n    <Unit name=\"ratio\">\n      <DisplayUnit name=\"%\" factor=\"100\"/>\n    </Unit>"
    ));
    assert!(xml.contains("<Real unit=\"rad\" displayUnit=\"deg\" start=\"0\"/>"));
    assert!(xml.contains("<Real unit=\"m\" start=\"0\"/>"));
    assert!(xml.contains(
        "<ScalarVariable name=\"force.Fx\" valueReference=\"100\" description=\"force.Fx of the mooring system\" causality=\"output\" variability=\"continuous\">\n      <Real unit=\"N\"/>"
    ));
    assert!(xml.contains("<Unknown index=\"10\" dependencies=\"4 5 6 7 8 9\"/>"));
    // None omits the attribute.
    assert!(xml.contains("<InitialUnknowns>\n      <Unknown index=\"10\"/>"));
    assert!(xml.contains("<Boolean start=\"false\"/>"));
    assert!(xml.contains("<Integer min=\"1\" max=\"10000\" start=\"100\"/>"));
    assert!(xml.contains("<DefaultExperiment startTime=\"0\" stopTime=\"600\" stepSize=\"0.05\"/>"));
}

#[test]
fn elements_are_in_xsd_order() {
    const ROOT: [&str; 9] = [
        "ModelExchange",
        "CoSimulation",
        "UnitDefinitions",
        "TypeDefinitions",
        "LogCategories",
        "DefaultExperiment",
        "VendorAnnotations",
        "ModelVariables",
        "ModelStructure",
    ];
    const STRUCTURE: [&str; 3] = ["Outputs", "Derivatives", "InitialUnknowns"];
    let tags = start_tags(&msqs().to_xml());
    assert_eq!(tags[0], (0, "fmiModelDescription".to_string()));

    let rank = |order: &[&str], name: &str| {
        order
            .iter()
            .position(|n| *n == name)
            .unwrap_or_else(|| panic!("unexpected element {name}"))
    };
    let root_children: Vec<&str> = tags
        .iter()
        .filter(|(d, _)| *d == 1)
        .map(|(_, n)| n.as_str())
        .collect();
    assert_eq!(
        root_children,
        [
            "CoSimulation",
            "UnitDefinitions",
            "LogCategories",
            "DefaultExperiment",
            "ModelVariables",
            "ModelStructure"
        ]
    );
    let ranks: Vec<usize> = root_children.iter().map(|n| rank(&ROOT, n)).collect();
    assert!(ranks.windows(2).all(|w| w[0] < w[1]), "{root_children:?}");

    // Inside ModelStructure: Outputs before InitialUnknowns.
    let ms = tags
        .iter()
        .position(|(d, n)| *d == 1 && n == "ModelStructure")
        .unwrap();
    let structure: Vec<&str> = tags[ms + 1..]
        .iter()
        .filter(|(d, _)| *d == 2)
        .map(|(_, n)| n.as_str())
        .collect();
    assert_eq!(structure, ["Outputs", "InitialUnknowns"]);
    let ranks: Vec<usize> = structure.iter().map(|n| rank(&STRUCTURE, n)).collect();
    assert!(ranks.windows(2).all(|w| w[0] < w[1]));

    // Every ScalarVariable has exactly one child, a type element.
    let mut i = 0;
    let mut count = 0;
    while i < tags.len() {
        if tags[i].1 == "ScalarVariable" {
            count += 1;
            let d = tags[i].0;
            let children: Vec<&str> = tags[i + 1..]
                .iter()
                .take_while(|(dd, _)| *dd > d)
                .map(|(_, n)| n.as_str())
                .collect();
            assert_eq!(children.len(), 1, "{children:?}");
            assert!(["Real", "Integer", "Boolean", "String"].contains(&children[0]));
        }
        i += 1;
    }
    assert_eq!(count, msqs().model_variables.len());
}

#[test]
fn empty_lists_are_omitted() {
    let mut md = msqs();
    md.model_structure.outputs.clear();
    let xml = md.to_xml();
    assert!(!xml.contains("<Outputs"));
    assert!(xml.contains("<InitialUnknowns>"));
    assert_eq!(ModelDescription::from_xml(&xml).unwrap(), md);

    md.model_structure.initial_unknowns.clear();
    md.unit_definitions.clear();
    md.log_categories.clear();
    md.default_experiment = None;
    let xml = md.to_xml();
    for absent in [
        "<Outputs",
        "<InitialUnknowns",
        "<UnitDefinitions",
        "<LogCategories",
        "<DefaultExperiment",
    ] {
        assert!(!xml.contains(absent), "{absent} in\n{xml}");
    }
    assert!(xml.contains("\n  <ModelStructure/>\n"));
    assert_eq!(ModelDescription::from_xml(&xml).unwrap(), md);

    md.model_variables.clear();
    let xml = md.to_xml();
    assert!(xml.contains("\n  <ModelVariables/>\n"));
    assert_eq!(ModelDescription::from_xml(&xml).unwrap(), md);
}

#[test]
fn special_characters_round_trip() {
    let nasty = "a <&\"> b 'c'\ttab\nnewline\r\n ü €";
    let mut md = msqs();
    md.description = Some(nasty.into());
    md.model_variables[0].description = Some(nasty.into());
    md.model_variables[0].name = "p<&\">".into();
    md.model_variables[25].kind = VariableKind::String {
        start: Some(nasty.into()),
    };
    let xml = md.to_xml();
    assert!(xml.contains("name=\"p&lt;&amp;&quot;&gt;\""));
    assert!(!xml.contains(nasty));
    let back = ModelDescription::from_xml(&xml).unwrap();
    assert_eq!(back, md);
    assert!(back.variable("p<&\">").is_some());
}

#[test]
fn floats_round_trip_bit_exactly() {
    let values = [
        0.1,
        1e-300,
        -2.5e21,
        123456.789,
        0.0,
        -0.0,
        1e-5,
        1e16 - 2.0,
        9_007_199_254_740_992.0,
        1e16,
        f64::MIN_POSITIVE,
        5e-324,
        f64::MAX,
        -f64::MAX,
        1.0 / 3.0,
        384.243e6,
    ];
    let mut md = msqs();
    for (v, x) in md.model_variables.iter_mut().zip(values) {
        if let VariableKind::Real { start, .. } = &mut v.kind {
            *start = Some(x);
        }
    }
    md.default_experiment = Some(DefaultExperiment {
        start_time: Some(-0.0),
        stop_time: Some(1e21),
        tolerance: Some(1e-300),
        step_size: Some(0.1),
    });
    let xml = md.to_xml();
    assert!(xml.contains("start=\"0.1\""));
    assert!(xml.contains("start=\"1e-300\""));
    assert!(xml.contains("start=\"-2.5e21\""));
    assert!(xml.contains("start=\"123456.789\""));
    assert!(xml.contains("stopTime=\"1e21\""));
    assert!(!xml.contains("00000000000"), "long digit runs in\n{xml}");

    let back = ModelDescription::from_xml(&xml).unwrap();
    for (a, b) in md.model_variables.iter().zip(&back.model_variables) {
        match (&a.kind, &b.kind) {
            (VariableKind::Real { start: x, .. }, VariableKind::Real { start: y, .. }) => {
                assert_eq!(x.map(f64::to_bits), y.map(f64::to_bits), "{}", a.name)
            }
            _ => assert_eq!(a, b),
        }
    }
    let (de, de2) = (
        md.default_experiment.unwrap(),
        back.default_experiment.unwrap(),
    );
    assert_eq!(de2.start_time.unwrap().to_bits(), (-0.0f64).to_bits());
    assert_eq!(de, de2);

    for x in values {
        assert_eq!(parse_f64(&format_f64(x)).unwrap().to_bits(), x.to_bits());
    }
}

#[test]
fn non_finite_values_are_written_as_xsd_doubles_and_rejected_by_validate() {
    let mut md = msqs();
    let starts = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
    for (i, x) in starts.into_iter().enumerate() {
        md.model_variables[i].kind = VariableKind::Real {
            unit: None,
            display_unit: None,
            start: Some(x),
        };
    }
    let xml = md.to_xml();
    assert!(xml.contains("<Real start=\"NaN\"/>"));
    assert!(xml.contains("<Real start=\"INF\"/>"));
    assert!(xml.contains("<Real start=\"-INF\"/>"));
    let back = ModelDescription::from_xml(&xml).unwrap();
    let start = |i: usize| match back.model_variables[i].kind {
        VariableKind::Real { start, .. } => start.unwrap(),
        _ => unreachable!(),
    };
    assert!(start(0).is_nan());
    assert_eq!(start(1), f64::INFINITY);
    assert_eq!(start(2), f64::NEG_INFINITY);

    let problems = md.validate().unwrap_err();
    for name in ["water_depth", "line_mass", "line_EA"] {
        assert!(problems.contains(&ValidationError::NonFiniteStart {
            variable: name.into()
        }));
    }
}

#[test]
fn malformed_xml_gives_a_position() {
    let xml = msqs().to_xml();

    // Mismatched end tag.
    let bad = xml.replacen("</ModelVariables>", "</ModelVariable>", 1);
    let e = ModelDescription::from_xml(&bad).unwrap_err();
    let at = bad.find("</ModelVariable>").unwrap();
    assert!(
        e.position >= at && e.position <= at + "</ModelVariable>".len(),
        "{e} vs {at}"
    );
    assert!(e.to_string().contains(&format!("at byte {}", e.position)));

    // Truncated document.
    let cut = &xml[..xml.len() / 2];
    let e = ModelDescription::from_xml(cut).unwrap_err();
    assert!(e.position > 0 && e.position <= cut.len(), "{e}");

    // Unquoted attribute value.
    let bad = xml.replacen("valueReference=\"1\"", "valueReference=1", 1);
    let e = ModelDescription::from_xml(&bad).unwrap_err();
    let at = bad.find("valueReference=1").unwrap();
    assert!(
        e.position <= at + 20 && e.position + 200 > at,
        "{e} vs {at}"
    );

    // A value that does not parse: the position is the element's '<'.
    let bad = xml.replacen("valueReference=\"1\"", "valueReference=\"one\"", 1);
    let e = ModelDescription::from_xml(&bad).unwrap_err();
    assert!(
        bad[e.position..].starts_with("<ScalarVariable name=\"line_mass\""),
        "{e}"
    );
    assert!(e.message.contains("valueReference"), "{e}");

    let bad = xml.replacen("start=\"320\"", "start=\"3.2.0\"", 1);
    let e = ModelDescription::from_xml(&bad).unwrap_err();
    assert!(
        bad[e.position..].starts_with("<Real unit=\"m\" start=\"3.2.0\""),
        "{e}"
    );

    // A missing required attribute.
    let bad = xml.replacen(" guid=", " guide=", 1);
    let e = ModelDescription::from_xml(&bad).unwrap_err();
    assert!(bad[e.position..].starts_with("<fmiModelDescription"), "{e}");
    assert!(e.message.contains("guid"));

    // Not XML at all, wrong root, two roots, empty input.
    assert!(ModelDescription::from_xml("<<<").is_err());
    let e =
        ModelDescription::from_xml("<?xml version=\"1.0\"?>\n<fmiModelDescriptio/>").unwrap_err();
    assert_eq!(e.position, 22);
    let e = ModelDescription::from_xml(&format!("{xml}<x/>")).unwrap_err();
    assert_eq!(e.position, xml.len());
    assert!(ModelDescription::from_xml("").is_err());
    let e = ModelDescription::from_xml(&xml.replacen("Boolean", "Enumeration", 2)).unwrap_err();
    assert!(e.message.contains("Enumeration"), "{e}");
    let _: &dyn std::error::Error = &e;
}

#[test]
fn reads_foreign_descriptions_ignoring_what_it_does_not_model() {
    let xml = r#"<?xml version="1.0" encoding="UTF-8"?>
<!-- written by some other tool -->
<fmiModelDescription fmiVersion="2.0" modelName="m" guid="{g}" copyright="c" license="l">
  <ModelExchange modelIdentifier="m_me"/>
  <CoSimulation modelIdentifier="m" canHandleVariableCommunicationStepSize="1">
    <SourceFiles><File name="a.c"/></SourceFiles>
  </CoSimulation>
  <UnitDefinitions>
    <Unit name="bar"><BaseUnit kg="1" m="-1" s="-2" factor="1e5"/><DisplayUnit name="kPa" factor="100"/><DisplayUnit name="psi" factor="14.5038" offset="-0"/><DisplayUnit name="bar"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions><SimpleType name="T"><Real unit="bar"/></SimpleType></TypeDefinitions>
  <VendorAnnotations><Tool name="x"><anything deep="1"/></Tool></VendorAnnotations>
  <ModelVariables>
    <ScalarVariable name="p" valueReference="7">
      <Real declaredType="T" unit="bar" displayUnit="psi" min="0" max="10" nominal="1" start="2.5"/>
      <Annotations/>
    </ScalarVariable>
    <ScalarVariable name="n" valueReference="7" causality="parameter" variability="fixed">
      <Integer quantity="count" max=" 9 " min="-3" start="2"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="1" dependencies="" dependenciesKind=""/></Outputs>
    <Derivatives><Unknown index="1"/></Derivatives>
  </ModelStructure>
</fmiModelDescription>
"#;
    let md = ModelDescription::from_xml(xml).unwrap();
    assert_eq!(md.co_simulation.model_identifier, "m");
    assert!(md.co_simulation.can_handle_variable_communication_step_size);
    assert!(!md.co_simulation.can_get_and_set_fmu_state);
    assert_eq!(
        md.unit_definitions[0].base_unit,
        Some(BaseUnit {
            kg: 1,
            m: -1,
            s: -2,
            factor: 1e5,
            ..Default::default()
        })
    );
    // DisplayUnit children are read, absent factor and offset being 1 and 0.
    let du = &md.unit_definitions[0].display_units;
    assert_eq!(
        du[..],
        [
            display("kPa", 100.0, 0.0),
            display("psi", 14.5038, -0.0),
            display("bar", 1.0, 0.0)
        ]
    );
    assert_eq!(du[1].offset.to_bits(), (-0.0f64).to_bits());
    assert_eq!(
        md.variable("n").unwrap().kind,
        VariableKind::Integer {
            start: Some(2),
            min: Some(-3),
            max: Some(9)
        }
    );
    let p = md.variable("p").unwrap();
    // Defaults of the XSD.
    assert_eq!(p.causality, Causality::Local);
    assert_eq!(p.variability, Variability::Continuous);
    assert_eq!(
        p.kind,
        VariableKind::Real {
            unit: Some("bar".into()),
            display_unit: Some("psi".into()),
            start: Some(2.5)
        }
    );
    assert_eq!(
        md.model_structure.outputs,
        [Unknown {
            index: 1,
            dependencies: Some(vec![])
        }]
    );
    assert!(md.model_structure.initial_unknowns.is_empty());
    assert!(md.variable("q").is_none());
    assert_eq!(md.index_of("p"), Some(1));
}

fn expect(md: &ModelDescription, problem: ValidationError) {
    let problems = md.validate().unwrap_err();
    assert!(
        problems.contains(&problem),
        "{problem:?} not in {problems:?}"
    );
    assert!(!problem.to_string().is_empty());
}

#[test]
fn validate_catches_each_problem() {
    use ValidationError as E;
    let base = msqs();

    let mut md = base.clone();
    md.fmi_version = "3.0".into();
    expect(&md, E::FmiVersion("3.0".into()));

    let mut md = base.clone();
    md.default_experiment.as_mut().unwrap().stop_time = Some(f64::INFINITY);
    md.unit_definitions[0].base_unit.as_mut().unwrap().factor = f64::NAN;
    expect(
        &md,
        E::NonFiniteValue {
            context: "DefaultExperiment stopTime".into(),
        },
    );
    expect(
        &md,
        E::NonFiniteValue {
            context: "BaseUnit factor of unit \"N\"".into(),
        },
    );

    let mut md = base.clone();
    md.model_variables[1].name = "water_depth".into();
    expect(
        &md,
        E::DuplicateName {
            what: "variable",
            name: "water_depth".into(),
        },
    );

    let mut md = base.clone();
    md.unit_definitions[1].name = "N".into();
    expect(
        &md,
        E::DuplicateName {
            what: "unit",
            name: "N".into(),
        },
    );

    // Same value reference: an error within a type, fine across types.
    let mut md = base.clone();
    md.model_variables[1].value_reference = 0;
    expect(
        &md,
        E::DuplicateValueReference {
            type_name: "Real",
            value_reference: 0,
            first: "water_depth".into(),
            second: "line_mass".into(),
        },
    );
    assert_eq!(md.validate().unwrap_err().len(), 1);
    // (Integer, Boolean and String variables all use 0 in `base`.)
    assert_eq!(base.validate(), Ok(()));

    let mut md = base.clone();
    md.model_variables[0].variability = Variability::Continuous;
    expect(
        &md,
        E::IllegalCombination {
            variable: "water_depth".into(),
        },
    );
    let mut md = base.clone();
    md.model_variables[3].initial = Some(Initial::Exact);
    expect(
        &md,
        E::IllegalCombination {
            variable: "vessel.surge".into(),
        },
    );

    let mut md = base.clone();
    md.model_variables[23].variability = Variability::Continuous;
    expect(
        &md,
        E::ContinuousNonReal {
            variable: "max_iterations".into(),
        },
    );

    let mut md = base.clone();
    md.model_variables[3].kind = VariableKind::Real {
        unit: None,
        display_unit: None,
        start: None,
    };
    expect(
        &md,
        E::MissingStart {
            variable: "vessel.surge".into(),
        },
    );

    let mut md = base.clone();
    md.model_variables[9].kind = VariableKind::Real {
        unit: Some("N".into()),
        display_unit: None,
        start: Some(1.0),
    };
    expect(
        &md,
        E::UnexpectedStart {
            variable: "force.Fx".into(),
        },
    );

    let mut md = base.clone();
    md.model_variables[0].kind = VariableKind::Real {
        unit: Some("ft".into()),
        display_unit: None,
        start: Some(1.0),
    };
    expect(
        &md,
        E::UndefinedUnit {
            variable: "water_depth".into(),
            unit: "ft".into(),
        },
    );

    // ModelStructure indices out of range.
    let n = base.model_variables.len() as u32;
    let mut md = base.clone();
    md.model_structure.outputs.push(Unknown {
        index: n + 1,
        dependencies: None,
    });
    md.model_structure.initial_unknowns[0].index = 0;
    expect(
        &md,
        E::IndexOutOfRange {
            list: "Outputs",
            index: n + 1,
        },
    );
    expect(
        &md,
        E::IndexOutOfRange {
            list: "InitialUnknowns",
            index: 0,
        },
    );
    let mut md = base.clone();
    md.model_structure.outputs[0].dependencies = Some(vec![4, 0, 99]);
    expect(
        &md,
        E::DependencyOutOfRange {
            list: "Outputs",
            index: 10,
            dependency: 0,
        },
    );
    expect(
        &md,
        E::DependencyOutOfRange {
            list: "Outputs",
            index: 10,
            dependency: 99,
        },
    );

    // Output indices that are not outputs; outputs not listed; duplicates.
    let mut md = base.clone();
    md.model_structure.outputs[0].index = 4;
    expect(
        &md,
        E::NotAnOutput {
            index: 4,
            variable: "vessel.surge".into(),
        },
    );
    expect(
        &md,
        E::OutputNotListed {
            variable: "force.Fx".into(),
        },
    );
    let mut md = base.clone();
    md.model_structure.outputs[1].index = 10;
    expect(
        &md,
        E::DuplicateUnknown {
            list: "Outputs",
            index: 10,
        },
    );

    // InitialUnknowns: missing, unexpected.
    let mut md = base.clone();
    md.model_structure.initial_unknowns.pop();
    expect(
        &md,
        E::InitialUnknownMissing {
            variable: "stiffness.K11".into(),
        },
    );
    let mut md = base.clone();
    md.model_structure.initial_unknowns.push(Unknown {
        index: 1,
        dependencies: None,
    });
    expect(
        &md,
        E::NotAnInitialUnknown {
            index: 1,
            variable: "water_depth".into(),
        },
    );
    // An output with initial exact is known at initialization, not an unknown.
    let mut md = base.clone();
    md.model_variables[9].initial = Some(Initial::Exact);
    md.model_variables[9].kind = VariableKind::Real {
        unit: Some("N".into()),
        display_unit: None,
        start: Some(0.0),
    };
    expect(
        &md,
        E::NotAnInitialUnknown {
            index: 10,
            variable: "force.Fx".into(),
        },
    );

    // Dependencies on variables that are not knowns of the list.
    let mut md = base.clone();
    md.model_structure.outputs[0].dependencies = Some(vec![1, 11]);
    expect(
        &md,
        E::IllegalDependency {
            list: "Outputs",
            variable: "force.Fx".into(),
            dependency: "water_depth".into(),
        },
    );
    expect(
        &md,
        E::IllegalDependency {
            list: "Outputs",
            variable: "force.Fx".into(),
            dependency: "force.Fy".into(),
        },
    );
    let mut md = base.clone();
    md.model_structure.initial_unknowns[0].dependencies = Some(vec![22]);
    expect(
        &md,
        E::IllegalDependency {
            list: "InitialUnknowns",
            variable: "force.Fx".into(),
            dependency: "stiffness.K11".into(),
        },
    );
}

#[test]
fn effective_initial_follows_the_fmi_table() {
    let md = msqs();
    let init = |name: &str| md.variable(name).unwrap().effective_initial();
    assert_eq!(init("water_depth"), Some(Initial::Exact));
    assert_eq!(init("vessel.surge"), None);
    assert_eq!(init("force.Fx"), Some(Initial::Calculated));
    assert_eq!(init("stiffness.K11"), Some(Initial::Calculated));
    assert_eq!(init("surge_velocity"), Some(Initial::Approx));
}

#[test]
fn display_units_and_integer_bounds_round_trip() {
    let mut md = msqs();
    md.unit_definitions.push(Unit {
        name: "K".into(),
        base_unit: Some(BaseUnit {
            k: 1,
            ..Default::default()
        }),
        display_units: vec![
            // factor 1 and offset 0 are not written; -0.0 is.
            display("kelvin", 1.0, 0.0),
            display("degC", 1.0, -273.15),
            display("degF", 1.8, -459.67),
            display("negzero", 1e-300, -0.0),
        ],
    });
    md.unit_definitions.push(Unit {
        name: "percent".into(),
        base_unit: None,
        display_units: vec![display("%", 100.0, 0.0), display("ppm", 1e6, 0.0)],
    });
    md.model_variables.push(ScalarVariable {
        kind: VariableKind::Real {
            unit: Some("K".into()),
            display_unit: Some("degF".into()),
            start: Some(288.15),
        },
        ..real(
            "water_temperature",
            300,
            Causality::Parameter,
            Variability::Fixed,
            "K",
            None,
        )
    });
    md.model_variables.push(ScalarVariable {
        kind: VariableKind::Real {
            unit: Some("percent".into()),
            display_unit: Some("ppm".into()),
            start: Some(0.5),
        },
        ..real(
            "damping",
            301,
            Causality::Parameter,
            Variability::Tunable,
            "1",
            None,
        )
    });
    for (i, (min, max)) in [
        (Some(-5), None),
        (None, Some(7)),
        (Some(i32::MIN), Some(i32::MAX)),
        (None, None),
        (Some(3), Some(3)),
    ]
    .into_iter()
    .enumerate()
    {
        md.model_variables.push(ScalarVariable {
            name: format!("count{i}"),
            value_reference: 10 + i as u32,
            description: None,
            causality: Causality::Parameter,
            variability: Variability::Tunable,
            initial: None,
            kind: VariableKind::Integer {
                start: Some(3),
                min,
                max,
            },
        });
    }
    assert_eq!(md.validate(), Ok(()));

    let xml = md.to_xml();
    assert!(xml.contains(
        "<Unit name=\"K\">\n      <BaseUnit K=\"1\"/>\n      <DisplayUnit name=\"kelvin\"/>\n      <DisplayUnit name=\"degC\" offset=\"-273.15\"/>\n      <DisplayUnit name=\"degF\" factor=\"1.8\" offset=\"-459.67\"/>\n      <DisplayUnit name=\"negzero\" factor=\"1e-300\" offset=\"-0\"/>\n    </Unit>"
    ));
    assert!(xml.contains("<Unit name=\"percent\">\n      <DisplayUnit name=\"%\" factor=\"100\"/>"));
    assert!(xml.contains("<Real unit=\"K\" displayUnit=\"degF\" start=\"288.15\"/>"));
    assert!(xml.contains("<Integer min=\"-5\" start=\"3\"/>"));
    assert!(xml.contains("<Integer max=\"7\" start=\"3\"/>"));
    assert!(xml.contains("<Integer min=\"-2147483648\" max=\"2147483647\" start=\"3\"/>"));
    assert!(xml.contains("<Integer start=\"3\"/>"));
    assert!(xml.contains("<Integer min=\"3\" max=\"3\" start=\"3\"/>"));

    let back = ModelDescription::from_xml(&xml).unwrap();
    assert_eq!(back, md);
    let k = back
        .unit_definitions
        .iter()
        .find(|u| u.name == "K")
        .unwrap();
    assert_eq!(k.display_units[3].offset.to_bits(), (-0.0f64).to_bits());
    assert_eq!(back.to_xml(), xml);
}

#[test]
fn validate_display_units() {
    use ValidationError as E;
    let base = msqs();
    // The same display unit name in two units is fine.
    let mut md = base.clone();
    md.unit_definitions[1].display_units = vec![display("kN", 1.0, 0.0)];
    md.unit_definitions[11]
        .display_units
        .push(display("kN", 2.0, 1.0));
    assert_eq!(md.validate(), Ok(()));

    // displayUnit without unit.
    let mut md = base.clone();
    md.model_variables[6].kind = VariableKind::Real {
        unit: None,
        display_unit: Some("deg".into()),
        start: Some(0.0),
    };
    expect(
        &md,
        E::DisplayUnitWithoutUnit {
            variable: "vessel.roll".into(),
            display_unit: "deg".into(),
        },
    );
    assert_eq!(md.validate().unwrap_err().len(), 1);

    // displayUnit that its unit does not define (kN is a display unit of N,
    // not of rad).
    let mut md = base.clone();
    md.model_variables[6].kind = VariableKind::Real {
        unit: Some("rad".into()),
        display_unit: Some("kN".into()),
        start: Some(0.0),
    };
    expect(
        &md,
        E::UndefinedDisplayUnit {
            variable: "vessel.roll".into(),
            unit: "rad".into(),
            display_unit: "kN".into(),
        },
    );
    assert_eq!(md.validate().unwrap_err().len(), 1);
    // A unit without display units.
    md.model_variables[6].kind = VariableKind::Real {
        unit: Some("m".into()),
        display_unit: Some("ft".into()),
        start: Some(0.0),
    };
    expect(
        &md,
        E::UndefinedDisplayUnit {
            variable: "vessel.roll".into(),
            unit: "m".into(),
            display_unit: "ft".into(),
        },
    );
    // An undefined unit is reported as such, not again as its display unit.
    md.model_variables[6].kind = VariableKind::Real {
        unit: Some("grad".into()),
        display_unit: Some("deg".into()),
        start: Some(0.0),
    };
    assert_eq!(
        md.validate(),
        Err(vec![E::UndefinedUnit {
            variable: "vessel.roll".into(),
            unit: "grad".into(),
        }])
    );

    // Display unit names unique within a unit.
    let mut md = base.clone();
    md.unit_definitions[0]
        .display_units
        .push(display("kN", 1e-3, 0.0));
    assert_eq!(
        md.validate(),
        Err(vec![E::DuplicateDisplayUnit {
            unit: "N".into(),
            display_unit: "kN".into(),
        }])
    );

    // factor finite and nonzero, offset finite.
    let mut md = base.clone();
    md.unit_definitions[0].display_units[0].factor = 0.0;
    md.unit_definitions[0].display_units[1].factor = -0.0;
    md.unit_definitions[6].display_units[0].factor = f64::NAN;
    md.unit_definitions[9].display_units[0].offset = f64::NEG_INFINITY;
    md.unit_definitions[11].display_units[0].factor = f64::INFINITY;
    let problems = md.validate().unwrap_err();
    for p in [
        E::ZeroDisplayUnitFactor {
            unit: "N".into(),
            display_unit: "kN".into(),
        },
        E::ZeroDisplayUnitFactor {
            unit: "N".into(),
            display_unit: "MN".into(),
        },
        E::NonFiniteValue {
            context: "DisplayUnit factor of \"deg\" in unit \"rad\"".into(),
        },
        E::NonFiniteValue {
            context: "DisplayUnit offset of \"degF\" in unit \"degC\"".into(),
        },
        E::NonFiniteValue {
            context: "DisplayUnit factor of \"%\" in unit \"ratio\"".into(),
        },
    ] {
        expect(&md, p);
    }
    assert_eq!(problems.len(), 5, "{problems:?}");
    // Negative factors and offsets are fine.
    let mut md = base.clone();
    md.unit_definitions[0].display_units[0].factor = -1e-3;
    md.unit_definitions[0].display_units[0].offset = -5.0;
    assert_eq!(md.validate(), Ok(()));
}

#[test]
fn validate_integer_bounds() {
    use ValidationError as E;
    let base = msqs();
    let with = |start, min, max| {
        let mut md = base.clone();
        md.model_variables[23].kind = VariableKind::Integer { start, min, max };
        md
    };
    // Valid: start on either bound, one bound only, min == max.
    for (start, min, max) in [
        (Some(1), Some(1), Some(10)),
        (Some(10), Some(1), Some(10)),
        (Some(-7), Some(-7), None),
        (Some(-7), None, Some(-7)),
        (Some(5), Some(5), Some(5)),
        (Some(i32::MIN), None, Some(i32::MIN)),
    ] {
        assert_eq!(
            with(start, min, max).validate(),
            Ok(()),
            "{start:?} {min:?} {max:?}"
        );
    }

    let md = with(Some(5), Some(6), Some(4));
    expect(
        &md,
        E::MinAboveMax {
            variable: "max_iterations".into(),
            min: 6,
            max: 4,
        },
    );
    expect(
        &md,
        E::StartOutOfRange {
            variable: "max_iterations".into(),
            start: 5,
            min: Some(6),
            max: Some(4),
        },
    );
    // min > max for a variable without start (a calculated parameter would
    // have none; here the missing start is its own problem).
    let md = with(None, Some(1), Some(0));
    expect(
        &md,
        E::MinAboveMax {
            variable: "max_iterations".into(),
            min: 1,
            max: 0,
        },
    );
    assert!(!md
        .validate()
        .unwrap_err()
        .iter()
        .any(|p| matches!(p, E::StartOutOfRange { .. })));

    for (start, min, max) in [
        (0, Some(1), Some(10)),
        (11, Some(1), Some(10)),
        (i32::MIN, Some(i32::MIN + 1), None),
        (i32::MAX, None, Some(i32::MAX - 1)),
    ] {
        let md = with(Some(start), min, max);
        assert_eq!(
            md.validate(),
            Err(vec![E::StartOutOfRange {
                variable: "max_iterations".into(),
                start,
                min,
                max,
            }])
        );
    }
    let e = E::StartOutOfRange {
        variable: "n".into(),
        start: 0,
        min: None,
        max: Some(-1),
    };
    assert_eq!(
        e.to_string(),
        "variable \"n\" has the start value 0 outside [min, max] = [-, -1]"
    );
}
