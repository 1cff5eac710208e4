//! How often each link pair of the embedded Panda's capsule model touches over random in-limit
//! configurations: the evidence behind `assets/robots/panda/panda.srdf`.
//! Run: cargo run --release --example self_collision_stats [N]

use mpao::collide::ParryModel;
use mpao::io::robot::{RobotSource, load_robot};
use mpao::robot::ik::random_configuration;
use rand::SeedableRng;

fn main() {
    let n: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(20000);
    let (r, _) = load_robot(&RobotSource::default()).expect("embedded robot");
    let mut all = r.collision.clone();
    // Check every pair with geometry except adjacent ones, to see what the SRDF removes.
    all.self_pairs.extend(all.excluded.iter().filter(|e| e.reason != "adjacent").map(|e| (e.a, e.b)));
    all.self_pairs.sort();
    let pm = ParryModel::new(&all);
    let names: Vec<_> = r.kin.frame_names().collect();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut counts = vec![0usize; all.self_pairs.len()];
    let at_home = pm.self_collisions(&all, &r.kin.fk_all(&r.home));
    for _ in 0..n {
        let q = random_configuration(&r.kin, &mut rng);
        let hits = pm.self_collisions(&all, &r.kin.fk_all(&q));
        for h in hits {
            counts[all.self_pairs.iter().position(|p| *p == h).unwrap()] += 1;
        }
    }
    println!("{:<20} {:<20} {:>9} {:>8}", "link a", "link b", "touching", "at ready");
    for (k, &(a, b)) in all.self_pairs.iter().enumerate() {
        if counts[k] > 0 || at_home.contains(&(a, b)) {
            println!(
                "{:<20} {:<20} {:>8.2}% {:>8}",
                names[a],
                names[b],
                100.0 * counts[k] as f64 / n as f64,
                at_home.contains(&(a, b))
            );
        }
    }
}
