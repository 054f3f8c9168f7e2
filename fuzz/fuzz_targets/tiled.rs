//! Fuzzes texkit's tiled loader: an error is fine, a panic or abort is a bug.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = texkit::fuzz::tiled(data);
});
