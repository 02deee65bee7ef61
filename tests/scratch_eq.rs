use swaygym::config::{ModelConfig, Variant};
#[test]
fn print_tables() {
    let c = ModelConfig::new(Variant::Sol);
    let t = c.tuned().unwrap();
    println!("phi = {} deg, sol lt0 = {}", t.body.foot_angle.to_degrees(), t.sol.lt0);
    let m = c.build_single().unwrap();
    for a in [0.2, 0.4, 0.6, 0.8, 1.0] {
        let e = m.equilibrium(a).unwrap();
        let u = &m.units[0];
        let ev = u.eval(e.state[0], e.state[2], 0.0, a);
        println!("SOL a={a} th={:.3} dl={:.3}mm dlt={:.3}mm T={:.3}", e.state[0].to_degrees(), (e.state[2]-u.p.lm0)*1e3, (ev.tendon_length-u.p.lt0)*1e3, e.torque);
    }
    let m = ModelConfig::new(Variant::Mg).build_single().unwrap();
    let e = m.equilibrium(1.0).unwrap();
    println!("MG a=1 th={:.3} l={:.4} T={:.3}", e.state[0].to_degrees(), e.state[2], e.torque);
    let m = ModelConfig::new(Variant::MgSol).build_pair().unwrap();
    for a in [0.07, 0.12, 0.24, 0.31, 0.39, 0.47, 0.64] {
        match m.equilibrium(a) {
            Ok(e) => println!("MG+SOL amg={a} asol={:.3} th={:.3} dlmg={:.3} dlsol={:.3} T={:.3}", e.state[5], e.state[0].to_degrees(), (e.state[2]-0.045)*1e3, (e.state[3]-0.03)*1e3, e.torque),
            Err(er) => println!("{er}"),
        }
    }
    for (a1,a2) in [(0.64,1.0),(1.0,1.0)] {
        let e = m.equilibrium_activations(a1,a2).unwrap();
        println!("pair {a1} {a2} th={:.3} T={:.3}", e.state[0].to_degrees(), e.torque);
    }
}
