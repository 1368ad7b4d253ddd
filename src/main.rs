//! The `soilbin` command line. Until the scene/CLI work lands it runs the small-bed settle demo.

fn main() {
    eprintln!(
        "soilbin {}: scene files and the `run` command arrive with the CLI work.",
        env!("CARGO_PKG_VERSION")
    );
    eprintln!("For now run the engine demo: cargo run --release --example settle_small_bed");
    std::process::exit(2);
}
