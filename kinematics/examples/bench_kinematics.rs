//! `cargo run --release -p teamtree-kinematics --example bench_kinematics -- [samples] [seed] [urdf]`:
//! the IK benchmark (TRAC-IK protocol) and the Ruckig timing benchmark, one line per arm.

use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let samples = args
        .get(1)
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(10_000);
    let seed = args.get(2).map(|s| s.parse()).transpose()?.unwrap_or(1);
    let urdf = args.get(3).map(PathBuf::from);
    let mut quiet = |_: &str, _: usize, _: usize| {};
    for line in teamtree_kinematics::bench_ik(urdf.as_deref(), samples, seed, &mut quiet)? {
        println!("{line}");
    }
    for line in
        teamtree_kinematics::bench_timing(urdf.as_deref(), samples.min(2000), seed, &mut quiet)?
    {
        println!("{line}");
    }
    Ok(())
}
