//! What every fuzz target asserts: loading never panics (libfuzzer-sys aborts on any panic,
//! also on one that a loader catches itself), and a scene that loads is valid.

use glam::Vec3;
use veach_scene::{Light, LoadOptions, Scene, SceneError};

/// Options for the targets: a sky, so that scenes without lights load (and are checked) too.
pub fn options() -> LoadOptions {
    LoadOptions {
        sky: Some(Vec3::splat(0.5)),
        ..Default::default()
    }
}

/// Asserts that a loaded scene is valid: finite triangles, consistent indices; or that an
/// error names the file.
pub fn check(result: Result<Scene, SceneError>, name: &str) {
    let s = match result {
        Ok(s) => s,
        Err(e) => {
            let msg = e.to_string();
            assert!(msg.starts_with(name), "error does not name the file: {msg}");
            return;
        }
    };
    assert_eq!(s.triangles.len(), s.triangle_info.len());
    for (t, info) in s.triangles.iter().zip(&s.triangle_info) {
        assert!(t.iter().all(|v| v.is_finite()), "non-finite triangle {t:?}");
        assert!(
            info.normals.iter().all(|n| n.is_finite()),
            "non-finite normal"
        );
        assert!(
            (info.material as usize) < s.materials.len(),
            "material index"
        );
        if let Some(l) = info.light {
            assert!(matches!(s.lights.get(l as usize), Some(Light::Triangle(_))));
        }
    }
    for sp in &s.spheres {
        assert!(sp.center.is_finite() && sp.radius.is_finite() && sp.radius > 0.0);
        assert!((sp.material as usize) < s.materials.len(), "material index");
        if let Some(l) = sp.light {
            assert!(matches!(s.lights.get(l as usize), Some(Light::Sphere(_))));
        }
    }
    for l in &s.lights {
        let w = l.power();
        assert!(w.is_finite() && w >= 0.0, "light power {w}");
    }
    assert!(!s.cameras.is_empty());
    for c in &s.cameras {
        assert!(c.position.is_finite() && c.forward.is_finite() && c.up.is_finite());
    }
    assert!(s.bounds.0.is_finite() && s.bounds.1.is_finite());
}
