//! The fault matrix (`vehicle-agent faults`) over five seeds: every case does what it must and
//! reports it. Each case runs as its own test so a failure names it.

use vehicle_agent::harness::faults::{cases, run_case, table};

const SEEDS: [u64; 5] = [1, 2, 3, 4, 5];

fn check(name: &str) {
    let all = cases();
    let case = all
        .iter()
        .find(|c| c.name == name)
        .unwrap_or_else(|| panic!("no case {name}"));
    let result = run_case(case, &SEEDS);
    let text = table(std::slice::from_ref(&result));
    assert!(result.passed(), "{text}");
    println!("{text}");
}

macro_rules! matrix_tests {
    ($($name:ident),* $(,)?) => {
        $(#[test] fn $name() { check(stringify!($name)); })*

        #[test]
        fn the_matrix_has_a_test_for_every_case() {
            let tested = [$(stringify!($name)),*];
            for case in cases() {
                assert!(tested.contains(&case.name), "case {} has no test", case.name);
            }
        }
    };
}

matrix_tests!(
    leak,
    dvl_dropout,
    compass_failure,
    sonar_dropout,
    compass_stuck,
    dvl_stuck,
    depth_stuck,
    gps_absent,
    depth_limit,
    battery_reserve,
    entangled,
    link_lost,
    farm_displaced,
    buoy_missing,
    rope_broken,
    cross_current,
    gps_lost_at_surface,
);
