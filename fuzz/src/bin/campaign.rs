//! AFL++ harness for the `campaign` target (`soilbin_fuzz::TARGETS`).
fn main() {
    afl::fuzz!(|data: &[u8]| {
        soilbin_fuzz::run("campaign", data);
    });
}
