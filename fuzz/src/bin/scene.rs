//! AFL++ harness for the `scene` target (`soilbin_fuzz::TARGETS`).
fn main() {
    afl::fuzz!(|data: &[u8]| {
        soilbin_fuzz::run("scene", data);
    });
}
