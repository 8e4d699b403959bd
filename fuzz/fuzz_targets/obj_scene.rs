//! `veach_scene::load_obj_str` on arbitrary bytes (decoded leniently as UTF-8, as
//! `veach_scene::load` does). No base directory: `mtllib` files are not read.
#![no_main]

mod check;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let src = String::from_utf8_lossy(data);
    let r = veach_scene::load_obj_str(&src, None, "fuzz.obj", &check::options());
    check::check(r, "fuzz.obj");
});
