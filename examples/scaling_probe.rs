use regenopt::bench::{cases, grid_study, sweep_rate};
use std::time::Instant;
fn main() {
    for case in cases() {
    let study = grid_study(&case, 1_000_000);
    println!("{}", case.name);
    for threads in [1, 2, 1, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let t = Instant::now();
        let cpu0 = cpu();
        let r = pool.install(|| sweep_rate(&study, false));
        println!("{threads} threads: {r:.0} points/s, wall {:.3} s, cpu {:.3} s", t.elapsed().as_secs_f64(), cpu() - cpu0);
    }
    }
}
fn cpu() -> f64 {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap();
    let f: Vec<&str> = s.rsplit(')').next().unwrap().split_whitespace().collect();
    (f[11].parse::<f64>().unwrap() + f[12].parse::<f64>().unwrap()) / 100.0
}
