//! `veach_scene::load_gltf_slice` on arbitrary bytes (glTF JSON or GLB). No base directory:
//! external buffers and images are refused, so no input reaches the file system.
#![no_main]

mod check;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let r = veach_scene::load_gltf_slice(data, None, "fuzz.gltf", &check::options());
    check::check(r, "fuzz.gltf");
});
