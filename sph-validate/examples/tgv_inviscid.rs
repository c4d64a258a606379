use sph_validate::cases::taylor_green::*;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let mut case = TaylorGreen::new(a[1].parse().unwrap());
    case.reynolds = a[2].parse().unwrap();
    let mut p = case.parameters();
    p.cfl = Some(0.4);
    p.shifting.enabled = a[3] == "shift";
    p.density_diffusion = a[4].parse().unwrap();
    p.smoothing_ratio = a[5].parse().unwrap();
    let mut sim = case.simulation(p);
    let e0 = kinetic_energy(sim.particles());
    let mut next = 0.1;
    while sim.time() < 1.0 {
        sim.step().unwrap();
        if sim.time() >= next {
            next += 0.1;
            let pmax = sim.particles().pressure.iter().cloned().fold(0. / 0., f64::max);
            print!(
                "t={:.1} E/Eex={:.4} pmax={pmax:.0} | ",
                sim.time(),
                kinetic_energy(sim.particles()) / e0 / case.energy_ratio(sim.time())
            );
        }
    }
    println!();
}
