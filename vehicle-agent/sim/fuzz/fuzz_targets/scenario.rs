//! Fuzz `sim::Scenario::from_toml_str` (scenario files are operator input) with arbitrary text.
//! Invariants: nothing panics; a scenario it accepts passes `validate`, and written back as TOML
//! it parses to the same scenario.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(scenario) = sim::Scenario::from_toml_str(text) else {
        return;
    };
    assert!(scenario.validate().is_ok(), "accepted but invalid");
    let written = toml::to_string(&scenario).expect("an accepted scenario serialises");
    let again = sim::Scenario::from_toml_str(&written).expect("a written scenario parses");
    assert_eq!(again, scenario, "the round trip changed the scenario");
});
