//! AFL++ harness for the `stl` target (`soilbin_fuzz::TARGETS`).
fn main() {
    afl::fuzz!(|data: &[u8]| {
        soilbin_fuzz::run("stl", data);
    });
}
