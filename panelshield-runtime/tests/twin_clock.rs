//! The twins' clock ends on every wait it can be given: a wait is counted
//! in slices (never by subtracting from a float that stops changing at
//! large magnitudes), and a plan's wait is at most `MAX_WAIT_S`, which the
//! model refuses beyond. The class: every magnitude up to the bound, and the
//! huge and non-finite values a hostile plan could carry.

use panelshield_ir::{MAX_WAIT_S, Panel, Step};
use panelshield_runtime::Device;
use panelshield_runtime::perception::PerceptionParams;
use panelshield_runtime::twin::TwinDevice;
use proptest::prelude::*;

fn twin(name: &str) -> TwinDevice {
    let panel = Panel::builtin(name).unwrap();
    let (_, snap) = panel.default_snapshot().unwrap();
    TwinDevice::new(&panel, snap, PerceptionParams::default(), &[], 1).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]

    #[test]
    fn a_wait_advances_the_clock_by_its_length(
        panel in prop::sample::select(vec!["vfd", "pms", "hcu"]),
        seconds in 0.0..3600.0f64,
    ) {
        let mut d = twin(panel);
        let t0 = d.now();
        d.wait(seconds);
        prop_assert!((d.now() - t0 - seconds).abs() < 1e-6 * seconds.max(1.0));
    }
}

#[test]
fn the_longest_wait_ends_and_longer_ones_are_refused_by_the_model() {
    let mut d = twin("vfd");
    let t0 = d.now();
    d.wait(MAX_WAIT_S);
    assert!((d.now() - t0 - MAX_WAIT_S).abs() < 1e-3);
    let model = &Panel::builtin("vfd").unwrap().model;
    for s in [MAX_WAIT_S, 0.0] {
        assert!(model.resolve_step(&Step::wait(s)).is_ok(), "{s}");
    }
    for s in [
        MAX_WAIT_S * 1.0001,
        1e8,
        1e15,
        f64::MAX,
        f64::INFINITY,
        f64::NAN,
        -1.0,
    ] {
        let e = model.resolve_step(&Step::wait(s)).unwrap_err();
        assert!(
            matches!(e, panelshield_ir::StepError::Value(m) if m.contains("wait duration")),
            "{s}: {e}"
        );
    }
    // A device asked directly for more (or for nonsense) still ends.
    for s in [1e15, f64::MAX, f64::INFINITY, f64::NAN] {
        let mut d = twin("pms");
        d.wait(s);
        assert!(d.now().is_finite());
    }
}
