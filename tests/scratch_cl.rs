use nalgebra::{DMatrix, SMatrix};
use swaygym::activation::Branch;
use swaygym::config::{ModelConfig, Variant};
use swaygym::control::Controller;
use swaygym::lqr::lqr;
use swaygym::simulate::SimConfig;
#[test]
fn sol_lqr() {
    let m = ModelConfig::new(Variant::Sol).build_single().unwrap();
    let e8 = m.equilibrium(0.8).unwrap();
    let e2 = m.equilibrium(0.2).unwrap();
    for br in [Branch::Activation, Branch::Deactivation] {
        let l = m.linearize(&e8.state, &e8.excitation, br).unwrap();
        println!("A = {}", l.a);
        println!("eig {:?}", l.a.complex_eigenvalues());
    }
    let l = m.linearize(&e8.state, &e8.excitation, Branch::Activation).unwrap();
    let a = DMatrix::from_iterator(4, 4, l.a.iter().copied());
    let b = DMatrix::from_iterator(4, 1, l.b.iter().copied());
    let k = lqr(&a, &b, &DMatrix::identity(4, 4), &DMatrix::identity(1, 1)).unwrap();
    println!("K = {k}");
    let ks = SMatrix::<f64, 1, 4>::from_iterator(k.iter().copied());
    let c = Controller::Linear { x_e: e8.state, u_e: e8.excitation, k: ks };
    let t0 = std::time::Instant::now();
    let tr = m.simulate(&c, e2.state, &SimConfig { duration: 5.0, ..Default::default() }).unwrap();
    println!("elapsed {:?} stats {:?}", t0.elapsed(), tr.stats);
    for i in (0..tr.t.len()).step_by(50) { println!("t={:.2} th={:.4} u={:.3} l={:.5}", tr.t[i], tr.state[i][0].to_degrees(), tr.excitation[i][0], tr.state[i][2]); }
    println!("fell {}", tr.fell);
}
