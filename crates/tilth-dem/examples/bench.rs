//! `cargo run --release -p tilth-dem --example bench -- [case] [threads] [steps]`: the same
//! cases as `tilth bench`, without the command-line crate. With `TILTH_BENCH_STATE=1` it prints
//! the final state instead (contacts per particle, pack top, rebuilds) to check the case.

use tilth_dem::bench::{self, BenchCase};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let case = args.get(1).map(String::as_str).unwrap_or("settle-hertz");
    let threads: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1);
    let steps: u64 = args
        .get(3)
        .and_then(|s| s.parse().ok())
        .unwrap_or(BenchCase::STANDARD_STEPS);
    let cases: Vec<BenchCase> = if case == "all" {
        BenchCase::ALL.to_vec()
    } else {
        vec![BenchCase::from_name(case).expect("unknown case")]
    };
    if std::env::var_os("TILTH_BENCH_STATE").is_some() {
        // Final state of the case: contacts per particle and the pack height (sanity of the case).
        let (mut w, dt) = bench::settle_world(cases[0], threads).expect("case");
        w.run(dt, steps).expect("run");
        let c = w.contacts().len();
        let zmax = w.particles().pos.iter().map(|x| x.z).fold(0.0, f64::max);
        println!(
            "contacts per particle {:.2}, top {:.4} m, rebuilds {}",
            2.0 * c as f64 / w.particles().len() as f64,
            zmax,
            w.rebuilds()
        );
        return;
    }
    for c in cases {
        match bench::run(c, threads, steps) {
            Ok(r) => println!(
                "{} particles={} steps={} threads={} wall_s={:.3} particle_steps_per_s={:.0}",
                r.case, r.particles, r.steps, r.threads, r.wall_s, r.particle_steps_per_s
            ),
            Err(e) => {
                eprintln!("{}: {e}", c.name());
                std::process::exit(3);
            }
        }
    }
}
