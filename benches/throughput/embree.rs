//! Embree on the same rays: the export of the triangles, rays and veach's answers to
//! `target/veach-bench/`, and the run of `benches/embree/embree_rays.py` on them.

use crate::measure::{Report, out_dir};
use glam::Vec3;
use std::fs;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::process::Command;
use veach::accel::{Hit, Ray};

pub(crate) fn write_rays(path: &Path, rays: &[Ray]) -> std::io::Result<()> {
    let mut w = BufWriter::new(fs::File::create(path)?);
    for r in rays {
        for x in [
            r.origin.x, r.origin.y, r.origin.z, r.dir.x, r.dir.y, r.dir.z, r.t_max,
        ] {
            w.write_all(&x.to_le_bytes())?;
        }
    }
    w.flush()
}

pub(crate) fn write_hits(path: &Path, hits: &[Option<Hit>]) -> std::io::Result<()> {
    let mut w = BufWriter::new(fs::File::create(path)?);
    for h in hits {
        let (t, prim) = h.map_or((f32::INFINITY, -1), |h| (h.t, h.prim as i32));
        w.write_all(&t.to_le_bytes())?;
        w.write_all(&prim.to_le_bytes())?;
    }
    w.flush()
}

pub(crate) fn write_triangles(path: &Path, tris: &[[Vec3; 3]]) -> std::io::Result<()> {
    let mut w = BufWriter::new(fs::File::create(path)?);
    for t in tris {
        for v in t {
            for x in [v.x, v.y, v.z] {
                w.write_all(&x.to_le_bytes())?;
            }
        }
    }
    w.flush()
}

/// Runs `benches/embree/embree_rays.py` on the exported files, if Python and embreex are there.
pub(crate) fn run_embree(rep: &mut Report) {
    if std::env::var_os("VEACH_BENCH_NO_EMBREE").is_some() {
        rep.line("embree: skipped (VEACH_BENCH_NO_EMBREE is set)".into());
        return;
    }
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/embree/embree_rays.py");
    let dir = out_dir();
    match Command::new("python3").arg(&script).arg(&dir).output() {
        Err(e) => rep.line(format!("embree: skipped (cannot run python3: {e})")),
        Ok(out) => {
            let stdout = String::from_utf8_lossy(&out.stdout);
            let stderr = String::from_utf8_lossy(&out.stderr);
            match out.status.code() {
                Some(0) => rep.line(format!(
                    "embree (python3 {}):\n{}",
                    script.display(),
                    stdout.trim_end()
                )),
                Some(3) => rep.line(format!("embree: skipped: {}", stdout.trim_end())),
                code => rep.line(format!(
                    "embree: the script failed (exit {code:?}):\n{}\n{}",
                    stdout.trim_end(),
                    stderr.trim_end()
                )),
            }
        }
    }
}
