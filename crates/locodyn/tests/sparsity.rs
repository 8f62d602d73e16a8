//! The Jacobian's pattern by dependency tracing against an independent computation: a NaN in
//! the derivative part of one state at a time (forward-mode duals), the rows it reaches being
//! that column's entries, at the same probe states (what diffsol's probe does).

mod common;

use common::shipped_scenarios;
use locodyn::scenario;
use locodyn::sim::dependencies::jacobian_entries;
use locodyn::sim::System;
use num_dual::Dual64;

/// The entries of ∂f/∂y that a NaN direction in each column shows, over the probe states.
fn nan_probe_entries(system: &System, probes: &[Vec<f64>]) -> Vec<(usize, usize)> {
    let n = system.len();
    let inputs = system.default_inputs();
    let mut dy = vec![Dual64::from(0.0); n];
    let mut entries = Vec::new();
    for j in 0..n {
        for p in probes {
            let mut y: Vec<Dual64> = p.iter().map(|&re| Dual64::from(re)).collect();
            y[j].eps = f64::NAN;
            system.rhs(0.0, &y, &inputs, &mut dy);
            entries.extend((0..n).filter(|&i| dy[i].eps.is_nan()).map(|i| (i, j)));
        }
    }
    entries.sort_unstable();
    entries.dedup();
    entries
}

/// On every shipped scenario the traced pattern is the NaN probe's, entry for entry, over all
/// states (the ledger's quadratures included).
#[test]
fn the_traced_pattern_is_the_nan_probes_on_every_shipped_scenario() {
    for (path, text) in shipped_scenarios() {
        let sc = scenario::load(&path, &text, vec![]).unwrap().0;
        let system = System::new(&sc);
        let y0 = system.initial_state(sc.train.initial_position_m, sc.train.initial_speed_mps);
        let probes = system.sparsity_probe_states(&y0);
        let n = system.len();
        let traced = jacobian_entries(&system, 0.0, &system.default_inputs(), &probes, n, n);
        let probed = nan_probe_entries(&system, &probes);
        let only_traced: Vec<_> = traced
            .iter()
            .filter(|e| probed.binary_search(e).is_err())
            .collect();
        let only_probed: Vec<_> = probed
            .iter()
            .filter(|e| traced.binary_search(e).is_err())
            .collect();
        assert!(
            only_traced.is_empty() && only_probed.is_empty(),
            "{path}: {} entries traced, {} probed; only traced {only_traced:?}, only probed {only_probed:?}",
            traced.len(),
            probed.len()
        );
    }
}

/// A rows and columns bound keeps only the entries inside it.
#[test]
fn the_bounds_cut_rows_and_columns() {
    let (path, text) = &shipped_scenarios()[0];
    let sc = scenario::load(path, text, vec![]).unwrap().0;
    let system = System::new(&sc);
    let y0 = system.initial_state(0.0, sc.train.initial_speed_mps);
    let probes = system.sparsity_probe_states(&y0);
    let n = system.len();
    let m = system.first_ledger_state();
    let all = jacobian_entries(&system, 0.0, &system.default_inputs(), &probes, n, n);
    let dynamic = jacobian_entries(&system, 0.0, &system.default_inputs(), &probes, m, m);
    let expected: Vec<_> = all
        .iter()
        .copied()
        .filter(|&(i, j)| i < m && j < m)
        .collect();
    assert_eq!(dynamic, expected);
    assert!(
        dynamic.len() < all.len(),
        "{path}: the ledger's rows have entries"
    );
}
