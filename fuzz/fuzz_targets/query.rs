//! Fuzzes the playground server's query parser and scene building
//! (`texkit_cli::serve::check_query`): any status is fine, a panic is a bug.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let _ = texkit_cli::serve::check_query(&String::from_utf8_lossy(data));
});
