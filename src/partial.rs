//! Partial renders and their exact merge.
//!
//! `veach render … --part K/N` renders, for every pixel, the sample indices
//! `K·spp/N .. (K+1)·spp/N` of the whole render (each with its own random stream, so the same
//! samples as the single-machine render), and writes a *partial EXR*: the film's exact
//! fixed-point sums ([`veach_integrator::fixed`]) and counts, losslessly, with the render's
//! settings in the header. `veach merge` reads the N parts, checks that they belong together,
//! adds their integer sums and writes the image — bitwise the single-machine render's.
//!
//! ## The partial EXR (format [`FORMAT`])
//! Channels, all `width × height`, row-major:
//! * `R`, `G`, `B` (f32) and `A` (f32): the part's own mean and coverage, for viewing only;
//! * `count.samples`, `count.nonfinite`, `count.outOfRange`, `count.hits` (u32): the
//!   [`PixelCounts`];
//! * `sum.<layer>.<C>.<w>` (u32), for each accumulated [`Layer`] (`image`, `light`, …), channel
//!   `C` ∈ {R, G, B} and word `w` ∈ 0..4: the `i128` sum of `round(v · 2^48)` in two's
//!   complement, split into 32-bit words, `w = 0` the lowest;
//! * `sumsq.image.<C>.<w>` (u32), `w` ∈ 0..8, with the variance: the 256-bit sum of squares.
//!
//! String attributes: the [`RenderInfo`] schema (`veach.scene`, `veach.spp` — the whole
//! render's —, `veach.seed`, …) and `veach.part` (`K/N`), `veach.samples` (`A..B`),
//! `veach.layers`, `veach.format` ([`FORMAT`]) and `veach.checksum`: the CRC-32 of the
//! attributes and all channel data, so that a damaged file is an error rather than a wrong
//! image.

use crate::image_io::{
    ChannelData, ImageError, RenderInfo, latin1, read_exr_channels, rgb_channels,
    write_exr_channels,
};
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};
use veach_integrator::fixed::{U256, i128_from_words, i128_to_words};
use veach_integrator::{Film, FilmError, FilmLayers, Layer, Part, PixelCounts};

/// The partial-render format this build writes and reads.
pub const FORMAT: &str =
    "veach-partial-1: i128 sums of round(v*2^48) as 4 u32 words, 256-bit sums of squares as 8";

const COUNT_CHANNELS: [&str; 4] = [
    "count.samples",
    "count.nonfinite",
    "count.outOfRange",
    "count.hits",
];

/// Why a part cannot be written, read or merged. Every variant names the file(s).
#[derive(Debug, thiserror::Error)]
pub enum PartialError {
    /// Reading or writing the EXR failed (missing, truncated or malformed file).
    #[error(transparent)]
    Image(#[from] ImageError),
    /// The EXR is not a partial render.
    #[error(
        "{0}: not a partial render (no veach.part attribute); parts are written by `veach render … --part K/N`"
    )]
    NotPartial(PathBuf),
    /// The file is damaged or was not written by a compatible veach.
    #[error("{path}: corrupted partial render: {reason}")]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// Two parts differ in a setting that changes the image.
    #[error(
        "{path}: {field}: {value}, but {first_value} in {first}: the parts are not from the same render"
    )]
    Mismatch {
        /// The part that differs.
        path: PathBuf,
        /// The setting.
        field: &'static str,
        /// Its value there.
        value: String,
        /// The first part.
        first: PathBuf,
        /// Its value in the first part.
        first_value: String,
    },
    /// The same part was given twice.
    #[error("part {part} is given twice: {a} and {b}")]
    Repeated {
        /// `K/N`.
        part: String,
        /// One file.
        a: PathBuf,
        /// The other.
        b: PathBuf,
    },
    /// Parts are missing.
    #[error(
        "{} of {count} parts missing: {} (render them with `--part K/{count}`)",
        missing.len(),
        missing.iter().map(|k| format!("{k}/{count}")).collect::<Vec<_>>().join(", ")
    )]
    Missing {
        /// The missing part indices.
        missing: Vec<u32>,
        /// N.
        count: u32,
    },
    /// A part does not hold the samples its index calls for.
    #[error("{path}: part {part} holds samples {found:?}, but should hold {expected:?}")]
    WrongRange {
        /// The file.
        path: PathBuf,
        /// `K/N`.
        part: String,
        /// Its sample range.
        found: Range<u32>,
        /// The range `K/N` of the render's spp.
        expected: Range<u32>,
    },
    /// No part was given.
    #[error("no parts to merge")]
    NoParts,
}

/// A partial render read back: the render's settings, which part, and its film.
#[derive(Clone, Debug, PartialEq)]
pub struct PartialRender {
    /// The render's settings (with `spp` of the whole render).
    pub info: RenderInfo,
    /// Which part.
    pub part: Part,
    /// The part's film (its sample range is `part.samples(info.spp)`).
    pub film: Film,
}

fn layers_text(layers: FilmLayers) -> String {
    let mut names: Vec<&str> = layers.layers().iter().map(|l| l.name()).collect();
    if layers.variance {
        names.push("variance");
    }
    names.join(",")
}

fn parse_layers(text: &str) -> Option<FilmLayers> {
    let mut layers = FilmLayers::IMAGE;
    for name in text.split(',') {
        match (name, Layer::from_name(name)) {
            ("variance", _) => layers.variance = true,
            (_, Some(Layer::Image)) => {}
            (_, Some(Layer::Light | Layer::Bsdf)) => layers.techniques = true,
            (_, Some(Layer::LightUnweighted | Layer::BsdfUnweighted)) => layers.techniques = true,
            (_, Some(Layer::Emission)) => layers.emission = true,
            (_, Some(Layer::Albedo)) => layers.albedo = true,
            (_, Some(Layer::Normal)) => layers.normal = true,
            (_, None) => return None,
        }
    }
    Some(layers)
}

/// The CRC-32 of the attributes (except the checksum itself) and of every channel's name and
/// data, in name order.
fn checksum(channels: &BTreeMap<String, ChannelData>, attributes: &[(String, String)]) -> String {
    let mut h = crc32fast::Hasher::new();
    let mut attrs: Vec<&(String, String)> = attributes
        .iter()
        .filter(|(n, _)| n != "veach.checksum")
        .collect();
    attrs.sort();
    for (n, v) in attrs {
        h.update(n.as_bytes());
        h.update(&[0]);
        h.update(v.as_bytes());
        h.update(&[0]);
    }
    for (name, data) in channels {
        h.update(name.as_bytes());
        h.update(&[0]);
        let mut bytes = Vec::new();
        match data {
            ChannelData::F32(v) => v.iter().for_each(|x| bytes.extend(x.to_le_bytes())),
            ChannelData::U32(v) => v.iter().for_each(|x| bytes.extend(x.to_le_bytes())),
        }
        h.update(&bytes);
    }
    format!("{:08x}", h.finalize())
}

/// Writes `film`, part `part` of the render `info` describes, as a partial EXR (see the
/// module documentation), atomically.
pub fn write_partial(
    path: &Path,
    film: &Film,
    info: &RenderInfo,
    part: Part,
) -> Result<(), PartialError> {
    let n = film.width as usize * film.height as usize;
    let mut channels = rgb_channels(&film.mean(), Some(&film.alpha()), &[]);
    let counts = film.counts();
    let fields: [fn(&PixelCounts) -> u32; 4] =
        [|c| c.count, |c| c.nonfinite, |c| c.out_of_range, |c| c.hits];
    for (name, field) in COUNT_CHANNELS.iter().zip(fields) {
        channels.insert(
            name.to_string(),
            ChannelData::U32(counts.iter().map(field).collect()),
        );
    }
    let layers = film.layers().layers();
    let stride = 3 * layers.len();
    let sums = film.sums();
    for (k, layer) in layers.iter().enumerate() {
        for (c, cname) in ["R", "G", "B"].iter().enumerate() {
            for w in 0..4 {
                let data = (0..n)
                    .map(|i| i128_to_words(sums[i * stride + 3 * k + c])[w])
                    .collect();
                channels.insert(
                    format!("sum.{}.{cname}.{w}", layer.name()),
                    ChannelData::U32(data),
                );
            }
        }
    }
    if film.layers().variance {
        let squares = film.squares();
        for (c, cname) in ["R", "G", "B"].iter().enumerate() {
            for w in 0..8 {
                let data = (0..n).map(|i| squares[3 * i + c].to_words()[w]).collect();
                channels.insert(format!("sumsq.image.{cname}.{w}"), ChannelData::U32(data));
            }
        }
    }
    let samples = film.samples();
    let mut attributes = info.attributes();
    attributes.push((
        "veach.part".into(),
        format!("{}/{}", part.index, part.count),
    ));
    attributes.push((
        "veach.samples".into(),
        format!("{}..{}", samples.start, samples.end),
    ));
    attributes.push(("veach.layers".into(), layers_text(film.layers())));
    attributes.push(("veach.format".into(), FORMAT.into()));
    let mut attributes: Vec<(String, String)> = attributes
        .into_iter()
        .map(|(n, v)| (n, latin1(&v)))
        .collect();
    let sum = checksum(&channels, &attributes);
    attributes.push(("veach.checksum".into(), sum));
    let comments = format!(
        "part {}/{} (samples {}..{}) of a {}",
        part.index,
        part.count,
        samples.start,
        samples.end,
        info.summary()
    );
    write_exr_channels(
        path,
        film.width as usize,
        film.height as usize,
        &channels,
        &attributes,
        &comments,
    )?;
    Ok(())
}

/// Reads a partial EXR written by [`write_partial`]. A file that is not a partial render, was
/// written in another format, fails its checksum, lacks a channel or has inconsistent counts
/// is a clear error naming the file.
pub fn read_partial(path: &Path) -> Result<PartialRender, PartialError> {
    let corrupt = |reason: String| PartialError::Corrupt {
        path: path.to_path_buf(),
        reason,
    };
    let file = match read_exr_channels(path) {
        Ok(f) => f,
        Err(ImageError::Read { reason, .. }) if path.is_file() => {
            return Err(corrupt(format!(
                "not a readable EXR file (truncated or damaged?): {reason}"
            )));
        }
        Err(e) => return Err(e.into()),
    };
    let attrs = &file.attributes;
    let Some(part_text) = attrs.get("veach.part") else {
        return Err(PartialError::NotPartial(path.to_path_buf()));
    };
    match attrs.get("veach.format") {
        Some(f) if f == FORMAT => {}
        Some(f) => {
            return Err(corrupt(format!(
                "format '{f}' is not this veach's '{FORMAT}'"
            )));
        }
        None => return Err(corrupt("attribute veach.format is missing".into())),
    }
    let listed: Vec<(String, String)> = attrs
        .iter()
        .filter(|(n, _)| n.starts_with("veach."))
        .map(|(n, v)| (n.clone(), v.clone()))
        .collect();
    let expected = checksum(&file.channels, &listed);
    match attrs.get("veach.checksum") {
        Some(c) if *c == expected => {}
        Some(c) => {
            return Err(corrupt(format!(
                "checksum {c} in the header, {expected} of the contents: the file is damaged"
            )));
        }
        None => return Err(corrupt("attribute veach.checksum is missing".into())),
    }
    let info = RenderInfo::from_attributes(attrs).map_err(corrupt)?;
    let part = part_text
        .split_once('/')
        .and_then(|(k, n)| Part::new(k.parse().ok()?, n.parse().ok()?))
        .ok_or_else(|| corrupt(format!("veach.part = '{part_text}' is not K/N with K < N")))?;
    let samples_text = attrs
        .get("veach.samples")
        .ok_or_else(|| corrupt("attribute veach.samples is missing".into()))?;
    let samples = samples_text
        .split_once("..")
        .and_then(|(a, b)| Some(a.parse::<u32>().ok()?..b.parse::<u32>().ok()?))
        .filter(|r| r.start <= r.end)
        .ok_or_else(|| corrupt(format!("veach.samples = '{samples_text}' is not A..B")))?;
    let layers_attr = attrs
        .get("veach.layers")
        .ok_or_else(|| corrupt("attribute veach.layers is missing".into()))?;
    let layers = parse_layers(layers_attr).ok_or_else(|| {
        corrupt(format!(
            "veach.layers = '{layers_attr}' names an unknown layer"
        ))
    })?;

    let (width, height) = (file.width, file.height);
    let n = width * height;
    let u32s = |name: &str| -> Result<&Vec<u32>, PartialError> {
        match file.channels.get(name) {
            Some(ChannelData::U32(v)) if v.len() == n => Ok(v),
            Some(_) => Err(corrupt(format!("channel {name} is not {n} u32 samples"))),
            None => Err(corrupt(format!("channel {name} is missing"))),
        }
    };
    let [count, nonfinite, out_of_range, hits] = COUNT_CHANNELS.map(u32s);
    let (count, nonfinite, out_of_range, hits) = (count?, nonfinite?, out_of_range?, hits?);
    let counts: Vec<PixelCounts> = (0..n)
        .map(|i| PixelCounts {
            count: count[i],
            nonfinite: nonfinite[i],
            out_of_range: out_of_range[i],
            hits: hits[i],
        })
        .collect();
    let list = layers.layers();
    let stride = 3 * list.len();
    let mut sums = vec![0i128; n * stride];
    for (k, layer) in list.iter().enumerate() {
        for (c, cname) in ["R", "G", "B"].iter().enumerate() {
            let words: Vec<&Vec<u32>> = (0..4)
                .map(|w| u32s(&format!("sum.{}.{cname}.{w}", layer.name())))
                .collect::<Result<_, _>>()?;
            for i in 0..n {
                sums[i * stride + 3 * k + c] =
                    i128_from_words([words[0][i], words[1][i], words[2][i], words[3][i]]);
            }
        }
    }
    let mut squares = Vec::new();
    if layers.variance {
        squares = vec![U256::ZERO; 3 * n];
        for (c, cname) in ["R", "G", "B"].iter().enumerate() {
            let words: Vec<&Vec<u32>> = (0..8)
                .map(|w| u32s(&format!("sumsq.image.{cname}.{w}")))
                .collect::<Result<_, _>>()?;
            for i in 0..n {
                squares[3 * i + c] = U256::from_words(std::array::from_fn(|w| words[w][i]));
            }
        }
    }
    let to_u32 = |x: usize| u32::try_from(x).map_err(|_| corrupt("image too large".into()));
    let film = Film::from_raw(
        to_u32(width)?,
        to_u32(height)?,
        samples,
        layers,
        counts,
        sums,
        squares,
    )
    .map_err(|e: FilmError| corrupt(e.to_string()))?;
    Ok(PartialRender { info, part, film })
}

/// Reads the parts `paths`, checks that they are the parts of one render — the same veach
/// version, scene hash, size, seed, spp, sampler, strategy, integrator, other settings, part
/// count and layers; every part `0..N` exactly once; each holding the samples its index calls
/// for — and merges them. Returns the merged film (bitwise the single-machine render's) and
/// the render's settings (render time summed over the parts).
pub fn merge_partials(paths: &[PathBuf]) -> Result<(Film, RenderInfo), PartialError> {
    let mut parts: Vec<(PathBuf, PartialRender)> = Vec::with_capacity(paths.len());
    for p in paths {
        parts.push((p.clone(), read_partial(p)?));
    }
    let Some((first_path, first)) = parts.first() else {
        return Err(PartialError::NoParts);
    };
    let key = |r: &PartialRender| -> [(&'static str, String); 11] {
        [
            ("the veach version", r.info.version.clone()),
            ("the scene hash", r.info.scene_hash.clone()),
            (
                "the image size",
                format!("{}x{}", r.film.width, r.film.height),
            ),
            ("the seed", r.info.seed.to_string()),
            ("spp", r.info.spp.to_string()),
            ("the sampler", r.info.sampler.clone()),
            ("the strategy", r.info.strategy.clone()),
            ("the integrator", r.info.integrator.clone()),
            ("the settings", r.info.settings.clone()),
            ("the number of parts", r.part.count.to_string()),
            ("the layers", layers_text(r.film.layers())),
        ]
    };
    let reference = key(first);
    for (path, r) in &parts[1..] {
        for ((field, value), (_, first_value)) in key(r).into_iter().zip(&reference) {
            if value != *first_value {
                return Err(PartialError::Mismatch {
                    path: path.clone(),
                    field,
                    value,
                    first: first_path.clone(),
                    first_value: first_value.clone(),
                });
            }
        }
    }
    let count = first.part.count;
    let mut by_index: Vec<Option<usize>> = vec![None; count as usize];
    for (i, (path, r)) in parts.iter().enumerate() {
        let slot = &mut by_index[r.part.index as usize];
        if let Some(j) = *slot {
            return Err(PartialError::Repeated {
                part: format!("{}/{count}", r.part.index),
                a: parts[j].0.clone(),
                b: path.clone(),
            });
        }
        *slot = Some(i);
        let expected = r.part.samples(r.info.spp);
        if r.film.samples() != expected {
            return Err(PartialError::WrongRange {
                path: path.clone(),
                part: format!("{}/{count}", r.part.index),
                found: r.film.samples(),
                expected,
            });
        }
    }
    let missing: Vec<u32> = (0..count)
        .filter(|&k| by_index[k as usize].is_none())
        .collect();
    if !missing.is_empty() {
        return Err(PartialError::Missing { missing, count });
    }
    let order: Vec<usize> = by_index.into_iter().flatten().collect();
    let mut film = parts[order[0]].1.film.clone();
    for &i in &order[1..] {
        film.merge(&parts[i].1.film)
            .map_err(|e| PartialError::Corrupt {
                path: parts[i].0.clone(),
                reason: e.to_string(),
            })?;
    }
    let mut info = first.info.clone();
    info.render_time = parts.iter().map(|(_, r)| r.info.render_time).sum();
    Ok((film, info))
}
