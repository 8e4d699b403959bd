//! Pixel footprints, and the (plate, light) regions of veach-mis, derived from the geometry.
//!
//! A pixel's footprint is what `FOOTPRINT_RAYS`² stratified camera rays through it hit
//! ([`DirectScene::intersect`] on the traced scene): an emitter, one material, or a mix;
//! [`with_emitter_margin`] widens the emitter pixels by one pixel.
//! Plates are the Ward materials; each light's share of a plate pixel comes from a per-light
//! reference rendered from a copy of the scene file in which every other `[[lights]]` table
//! has `power = 0` (see the benchmark's module documentation for the assignment rule).

use crate::{Cache, Loaded, REFERENCE_SEED, Result, SceneFiles, load_toml_variant, rel_mse_masked};
use glam::Vec3;
use veach::image_io::RgbImage;
use veach::integrator::DirectScene;
use veach::scene::MaterialModel;

/// Footprint rays per pixel side (4 × 4 per pixel).
pub const FOOTPRINT_RAYS: u32 = 4;

/// A light's share of a plate pixel's reference radiance above which the pixel belongs to that
/// light's region.
pub const DOMINANCE: f64 = 0.5;

/// What a pixel's footprint rays hit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Footprint {
    /// At least one ray hits an emitter.
    Emitter,
    /// Every ray hits a surface of this material (index into `Scene::materials`).
    Material(u32),
    /// The rays hit different materials, or some (or all) hit nothing.
    Mixed,
}

/// The footprint of every pixel of a `size` image of `scene`, row-major.
pub fn classify(scene: &Loaded, size: (u32, u32)) -> Vec<Footprint> {
    let traced = &scene.traced;
    let n_tri = traced.scene.triangles.len() as u32;
    let origin = scene.camera.origin();
    let k = FOOTPRINT_RAYS;
    let mut out = Vec::with_capacity((size.0 * size.1) as usize);
    for y in 0..size.1 {
        for x in 0..size.0 {
            let mut emitter = false;
            let mut mixed = false;
            let mut first: Option<Option<u32>> = None;
            for j in 0..k {
                for i in 0..k {
                    let dir = scene.camera.direction(
                        x as f32 + (i as f32 + 0.5) / k as f32,
                        y as f32 + (j as f32 + 0.5) / k as f32,
                        size.0,
                        size.1,
                    );
                    let material = match traced.intersect(origin, dir) {
                        None => None,
                        Some(hit) if hit.light.is_some() => {
                            emitter = true;
                            None
                        }
                        Some(hit) if hit.primitive < n_tri => {
                            Some(traced.scene.triangle_info[hit.primitive as usize].material)
                        }
                        Some(hit) => traced
                            .scene
                            .spheres
                            .get((hit.primitive - n_tri) as usize)
                            .map(|s| s.material),
                    };
                    match first {
                        None => first = Some(material),
                        Some(f) if f != material => mixed = true,
                        Some(_) => {}
                    }
                }
            }
            out.push(if emitter {
                Footprint::Emitter
            } else if mixed {
                Footprint::Mixed
            } else {
                match first.flatten() {
                    Some(m) => Footprint::Material(m),
                    None => Footprint::Mixed,
                }
            });
        }
    }
    out
}

/// `footprint` with every pixel within one pixel (8-neighbourhood) of an [`Footprint::Emitter`]
/// pixel marked as an emitter too: a light's silhouette may cover a sliver of a pixel that
/// none of its footprint rays hits, but the neighbouring pixel's rays do.
pub fn with_emitter_margin(footprint: &[Footprint], size: (u32, u32)) -> Vec<Footprint> {
    let (w, h) = (size.0 as i64, size.1 as i64);
    let mut out = footprint.to_vec();
    for y in 0..h {
        for x in 0..w {
            let near = (-1..=1).any(|dy| {
                (-1..=1).any(|dx| {
                    let (nx, ny) = (x + dx, y + dy);
                    (0..w).contains(&nx)
                        && (0..h).contains(&ny)
                        && footprint[(ny * w + nx) as usize] == Footprint::Emitter
                })
            });
            if near {
                out[(y * w + x) as usize] = Footprint::Emitter;
            }
        }
    }
    out
}

/// A glossy plate: a Ward material of the scene.
#[derive(Clone, Copy, Debug)]
pub struct Plate {
    /// Index into `Scene::materials`.
    pub material: u32,
    /// Ward roughness α (along the tangent).
    pub alpha: f32,
}

/// A light of the scene, as its single-light variant shows it.
#[derive(Clone, Copy, Debug)]
pub struct LightInfo {
    /// Radius of its sphere (NaN if the light is not a sphere).
    pub radius: f32,
    /// Centre of its sphere.
    pub center: Vec3,
}

/// One (plate, light) region.
#[derive(Clone, Debug)]
pub struct Region {
    /// Index into [`Regions::plates`].
    pub plate: usize,
    /// Index into [`Regions::lights`].
    pub light: usize,
    /// Its pixels (row-major indices).
    pub pixels: Vec<usize>,
    /// Mean over its pixels of the full reference (mean of the channels).
    pub mean_reference: f64,
}

/// The regions of a scene with plates and several lights.
pub struct Regions {
    /// The plates, roughest first.
    pub plates: Vec<Plate>,
    /// The lights, in file order.
    pub lights: Vec<LightInfo>,
    /// Every (plate, light) pair, plate-major: region `p * lights.len() + l`.
    pub regions: Vec<Region>,
    /// Per pixel: the plate it shows (all footprint rays on it), if any.
    pub plate_of_pixel: Vec<Option<usize>>,
    /// Per pixel: its region, if any.
    pub region_of_pixel: Vec<Option<usize>>,
    /// Σ over plate pixels of Σᵢ Lᵢ, divided by the same sum of R: 1 up to noise.
    pub energy_ratio: f64,
}

/// The scene text with every `power = …` of a `[[lights]]` table but the `keep`-th set to 0;
/// `None` if `keep` is out of range. Errors if some `[[lights]]` table has no `power` line.
pub fn light_variant(src: &str, keep: usize) -> Result<Option<String>> {
    let mut tables = 0usize;
    let mut powers = 0usize;
    let mut in_lights = false;
    let mut out = String::with_capacity(src.len());
    for line in src.lines() {
        let t = line.trim_start();
        let mut line = line.to_owned();
        if t.starts_with('[') {
            in_lights = t.starts_with("[[lights]]");
            if in_lights {
                tables += 1;
            }
        } else if in_lights
            && t.strip_prefix("power")
                .is_some_and(|r| r.trim_start().starts_with('='))
        {
            powers += 1;
            if tables - 1 != keep {
                line = "power = 0".to_owned();
            }
        }
        out += &line;
        out.push('\n');
    }
    if powers != tables {
        return Err(format!(
            "{tables} [[lights]] tables but {powers} `power` lines: cannot make light variants"
        )
        .into());
    }
    Ok((keep < tables).then_some(out))
}

/// Mean of the channels.
fn grey(v: Vec3) -> f64 {
    (v.x as f64 + v.y as f64 + v.z as f64) / 3.0
}

impl Regions {
    /// Finds the plates, renders (or reads) the per-light references and assigns the pixels.
    pub fn build(
        cache: &Cache,
        files: &SceneFiles,
        src: &str,
        scene: &Loaded,
        footprint: &[Footprint],
        reference: &RgbImage,
        light_ref_spp: u32,
    ) -> Result<Regions> {
        let mut plates: Vec<Plate> = scene
            .traced
            .scene
            .materials
            .iter()
            .enumerate()
            .filter_map(|(i, m)| match m.model {
                MaterialModel::Ward { alpha_x, .. } => Some(Plate {
                    material: i as u32,
                    alpha: alpha_x,
                }),
                _ => None,
            })
            .collect();
        plates.sort_by(|a, b| b.alpha.total_cmp(&a.alpha));
        if plates.is_empty() {
            return Err("regions: the scene has no Ward plate".into());
        }

        let mut lights = Vec::new();
        let mut light_refs = Vec::new();
        let mut i = 0;
        while let Some(text) = light_variant(src, i)? {
            let name = format!("{} (light {i} only)", files.path.display());
            let loaded = load_toml_variant(&files.path, &text, &name, files.size)?;
            if loaded.traced.scene.lights.len() != 1 {
                return Err(format!(
                    "{name}: {} lights, expected 1",
                    loaded.traced.scene.lights.len()
                )
                .into());
            }
            let info = loaded
                .traced
                .scene
                .spheres
                .iter()
                .find(|s| s.light.is_some())
                .map_or(
                    LightInfo {
                        radius: f32::NAN,
                        center: Vec3::ZERO,
                    },
                    |s| LightInfo {
                        radius: s.radius,
                        center: s.center,
                    },
                );
            let key = files.key.bytes(b"light variant").bytes(text.as_bytes());
            let img = cache.reference(
                key,
                &loaded,
                files.size,
                light_ref_spp,
                REFERENCE_SEED + 1 + i as u64,
                &format!("light {i} (r = {})", info.radius),
            )?;
            lights.push(info);
            light_refs.push(img);
            i += 1;
        }

        let n = footprint.len();
        let plate_of_pixel: Vec<Option<usize>> = footprint
            .iter()
            .map(|f| match f {
                Footprint::Material(m) => plates.iter().position(|p| p.material == *m),
                _ => None,
            })
            .collect();
        let mut regions: Vec<Region> = (0..plates.len())
            .flat_map(|plate| {
                (0..lights.len()).map(move |light| Region {
                    plate,
                    light,
                    pixels: Vec::new(),
                    mean_reference: 0.0,
                })
            })
            .collect();
        let mut region_of_pixel = vec![None; n];
        let (mut sum_lights, mut sum_ref) = (0.0f64, 0.0f64);
        for p in 0..n {
            let Some(plate) = plate_of_pixel[p] else {
                continue;
            };
            let r = grey(reference.pixels[p]);
            let shares: Vec<f64> = light_refs.iter().map(|l| grey(l.pixels[p])).collect();
            sum_lights += shares.iter().sum::<f64>();
            sum_ref += r;
            let Some((light, &share)) = shares.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1))
            else {
                continue;
            };
            if r > 0.0 && share >= DOMINANCE * r {
                let index = plate * lights.len() + light;
                regions[index].pixels.push(p);
                region_of_pixel[p] = Some(index);
            }
        }
        for region in &mut regions {
            let sum: f64 = region
                .pixels
                .iter()
                .map(|&p| grey(reference.pixels[p]))
                .sum();
            region.mean_reference = sum / region.pixels.len().max(1) as f64;
        }
        Ok(Regions {
            plates,
            lights,
            regions,
            plate_of_pixel,
            region_of_pixel,
            energy_ratio: sum_lights / sum_ref,
        })
    }

    /// The relMSE of image `x` against `reference` over each region (0 for an empty one).
    pub fn rel_mse(&self, x: &[Vec3], reference: &[Vec3]) -> Vec<f64> {
        self.regions
            .iter()
            .map(|r| rel_mse_masked(x, reference, r.pixels.iter().copied()))
            .collect()
    }

    /// A picture of the regions: each light's colour (red, green, blue, yellow, … in file
    /// order), brighter on every other plate; plate pixels in no region grey, the rest black.
    pub fn mask_image(&self) -> Vec<Vec3> {
        const COLORS: [Vec3; 6] = [
            Vec3::new(1.0, 0.1, 0.1),
            Vec3::new(0.1, 1.0, 0.1),
            Vec3::new(0.15, 0.3, 1.0),
            Vec3::new(1.0, 0.9, 0.1),
            Vec3::new(1.0, 0.2, 1.0),
            Vec3::new(0.1, 1.0, 1.0),
        ];
        self.region_of_pixel
            .iter()
            .zip(&self.plate_of_pixel)
            .map(|(region, plate)| match (region, plate) {
                (Some(r), _) => {
                    let r = &self.regions[*r];
                    let shade = if r.plate.is_multiple_of(2) { 1.0 } else { 0.45 };
                    COLORS[r.light % COLORS.len()] * shade
                }
                (None, Some(_)) => Vec3::splat(0.08),
                (None, None) => Vec3::ZERO,
            })
            .collect()
    }
}
