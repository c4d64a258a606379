use sph_validate::cases::taylor_green::*;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args[1].parse().unwrap();
    let ratio: f64 = args[2].parse().unwrap();
    let cfl: f64 = args[3].parse().unwrap();
    let rk4 = args.get(4).map(|s| s == "rk4").unwrap_or(false);
    let case = TaylorGreen::new(n);
    let mut p = case.parameters();
    p.smoothing_ratio = ratio;
    p.cfl = Some(cfl);
    if rk4 {
        p.integrator = sph_core::params::IntegratorChoice::RungeKutta4;
    }
    let t = std::time::Instant::now();
    let e = energy_decay_error(&case, p, 1.0);
    println!(
        "n={n} h/dx={ratio} cfl={cfl} rk4={rk4} err={:.4}% wall={:.1}s",
        e * 100.0,
        t.elapsed().as_secs_f64()
    );
}
