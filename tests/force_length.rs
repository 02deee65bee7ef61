//! The force-length curves of chapter 3 (src/force_length.rs) against independent values: slopes
//! against central differences away from the knots, the one-sided slope at a knot against a
//! right-sided difference, each normalised curve's optimum at (1, 1), and the thesis's numbers
//! (§A.2, Table 3.1) where it prints them.

use swaygym::muscle::{ForceLength, NAMES};

const H: f64 = 1e-6;

fn curves() -> Vec<ForceLength> {
    NAMES
        .iter()
        .map(|n| ForceLength::by_name(n).unwrap())
        .collect()
}

#[test]
fn slopes_match_central_differences_away_from_knots() {
    for c in curves() {
        let kinks = c.kinks();
        let mut checked = 0;
        for i in 0..=600 {
            let l = 0.3 + 1.6 * i as f64 / 600.0;
            if kinks.iter().any(|k| (l - k).abs() < 1e-4) {
                continue;
            }
            let (f, df) = c.eval(l);
            let fd = (c.eval(l + H).0 - c.eval(l - H).0) / (2.0 * H);
            assert!(
                (df - fd).abs() <= 1e-6 * (1.0 + df.abs()),
                "{}: l = {l}, slope {df}, difference {fd}",
                c.name()
            );
            if f > 0.0 {
                checked += 1;
            }
        }
        assert!(
            checked > 200,
            "{}: only {checked} points with f > 0",
            c.name()
        );
    }
}

#[test]
fn slope_at_a_knot_is_the_right_sided_one() {
    for name in ["ghj", "cubic_spline", "bezier"] {
        let c = ForceLength::by_name(name).unwrap();
        let kinks = c.kinks();
        assert!(!kinks.is_empty(), "{name}");
        for k in kinks {
            let (f, df) = c.eval(k);
            let right = (c.eval(k + H).0 - f) / H;
            let left = (f - c.eval(k - H).0) / H;
            assert!(
                (df - right).abs() < 1e-4,
                "{name}: knot {k}, slope {df}, right {right}, left {left}"
            );
        }
    }
    // The clipped polynomial: slope 0 at the root where it meets zero (the zero side) and at the
    // local minimum where it is held (the quartic's slope is zero there from both sides).
    let poly = ForceLength::by_name("polynomial").unwrap();
    for k in poly.kinks() {
        assert_eq!(poly.eval(k).1, 0.0);
        assert!(((poly.eval(k + H).0 - poly.eval(k).0) / H).abs() < 1e-4 || k < 1.0);
    }
    // The GHJ's knots are true corners: the two one-sided slopes differ there.
    let ghj = ForceLength::by_name("ghj").unwrap();
    let ForceLength::Ghj { knots } = ghj else {
        panic!()
    };
    let (k, _) = knots[1];
    let left = (ghj.eval(k).0 - ghj.eval(k - H).0) / H;
    assert!((ghj.eval(k).1 - left).abs() > 0.1);
    // At the first knot the slope is the rising segment's, at the last one 0.
    assert!(ghj.eval(knots[0].0).1 > 0.0);
    assert_eq!(ghj.eval(knots[4].0), (0.0, 0.0));
}

#[test]
fn each_normalised_curve_peaks_at_one() {
    for c in curves() {
        let (lm, fm) = c.optimum();
        if c.name() == "asymmetric_gaussian" {
            // The thesis's rounded f_m = 2.300, l_m = 2.052 (§A.2.0.4) are kept.
            assert!((lm - 2.041 / 2.052).abs() < 1e-6 && (fm - 2.293 / 2.3).abs() < 1e-6);
            continue;
        }
        if c.name() == "ghj" {
            // A plateau: f = 1 on [l_3, l_4], centred on 1.
            assert!((fm - 1.0).abs() < 1e-12 && (c.eval(1.0).0 - 1.0).abs() < 1e-12);
            continue;
        }
        assert!((lm - 1.0).abs() < 1e-6, "{}: l_m = {lm}", c.name());
        assert!((fm - 1.0).abs() < 1e-9, "{}: f_m = {fm}", c.name());
        if c.name() != "thelen" {
            assert!(c.eval(0.2).0 < 0.1, "{}", c.name());
        }
    }
}

#[test]
fn thesis_fits_have_the_optima_of_table_3_1() {
    // Table 3.1: f_m (10⁻⁷ N) and l_m (µm) of the curves fitted to the GHJ data. The cubic spline
    // is left out: the natural spline through §A.2.0.2's knots peaks at (2.020 µm, 2.204), not at
    // Table 3.1's (2.07, 2.22); tests/test_force_length.py checks it against scipy instead.
    for (name, fm, lm) in [
        ("otten", 2.24, 2.01),
        ("kaufman", 2.36, 1.98),
        // Table 3.1 prints l_m = 2.18 µm, but §A.2.0.5's quartic peaks at 2.1112 µm (the middle
        // root of its derivative, 1.38 b4 l³ − 7.851 l² + 10.616 l − 0.405: numpy.roots).
        ("polynomial", 2.20, 2.1112),
        ("bezier", 2.27, 2.15),
    ] {
        let p = ForceLength::thesis_params(name).unwrap();
        let c = ForceLength::from_params(name, p).unwrap();
        let (l, f) = c.optimum();
        assert!((f - fm).abs() < 0.011, "{name}: f_m = {f}, Table 3.1 {fm}");
        assert!((l - lm).abs() < 0.011, "{name}: l_m = {l}, Table 3.1 {lm}");
    }
}

#[test]
fn natural_spline_interpolates_its_knots_with_zero_end_curvature() {
    let p = ForceLength::thesis_params("cubic_spline").unwrap();
    let c = ForceLength::from_params("cubic_spline", p).unwrap();
    let ForceLength::CubicSpline { knots, m } = c else {
        panic!()
    };
    for (l, f) in &knots[1..4] {
        assert!((c.eval(*l).0 - f).abs() < 1e-12);
    }
    assert_eq!((m[0], m[4]), (0.0, 0.0));
    // C² at an inner knot: second differences either side agree.
    let h = 1e-4;
    let (l, _) = knots[2];
    let d2 = |x: f64| (c.eval(x + h).0 - 2.0 * c.eval(x).0 + c.eval(x - h).0) / (h * h);
    assert!((d2(l - 2.0 * h) - d2(l + 2.0 * h)).abs() < 1e-2 * (1.0 + m[2].abs()));
}

#[test]
fn bad_names_and_parameters_are_named() {
    let e = ForceLength::parse("nope").unwrap_err();
    assert!(e.contains("\"nope\"") && e.contains("\"otten\"") && e.contains("\"bezier\""));
    let e = ForceLength::from_params("ghj", &[1.0; 3]).unwrap_err();
    assert!(e.contains("7 parameters"));
    let e = ForceLength::from_params("ghj", &[1.0, -1.0, 1.0, 1.0, 1.0, 1.0, 1.0]).unwrap_err();
    assert!(e.contains("-1"));
}
