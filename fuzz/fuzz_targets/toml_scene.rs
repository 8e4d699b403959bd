//! `veach_scene::load_toml_str` on arbitrary bytes (as UTF-8; others are skipped). No base
//! directory: mesh files are refused, so no input reaches the file system.
#![no_main]

mod check;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(src) = std::str::from_utf8(data) {
        let r = veach_scene::load_toml_str(src, None, "fuzz.toml", &check::options());
        check::check(r, "fuzz.toml");
    }
});
