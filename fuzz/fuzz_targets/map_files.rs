#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| surge_cli::fuzzing::map_files(data));
