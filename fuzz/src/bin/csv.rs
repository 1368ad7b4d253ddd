//! AFL++ harness for the `csv` target (`soilbin_fuzz::TARGETS`).
fn main() {
    afl::fuzz!(|data: &[u8]| {
        soilbin_fuzz::run("csv", data);
    });
}
