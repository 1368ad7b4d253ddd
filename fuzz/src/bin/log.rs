//! AFL++ harness for the `log` target (`soilbin_fuzz::TARGETS`).
fn main() {
    afl::fuzz!(|data: &[u8]| {
        soilbin_fuzz::run("log", data);
    });
}
