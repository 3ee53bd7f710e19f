//! Film files: an OpenEXR image whose R, G, B channels are the pixel means (any
//! EXR viewer shows the render), plus the exact film — per pixel the sample count
//! (`stochray.count`, u32) and the fixed-point sums (`stochray.sum.{R,G,B}.{0..3}`,
//! the four little-endian 32-bit words of each `i128`) — and, as layer
//! attributes, what the samples belong to (`stochray.*`: the scene's fingerprint,
//! the frame size, N, the crop and the sample range). A film rendered with a
//! pixel filter other than the box also has the fixed-point weight sums
//! (`stochray.weight.{0..3}`) and names the filter (`stochray.filter=NAME WIDTH`);
//! a box film has neither, so its file is what it always was. The image holds
//! the film's area only — a crop's pixels, not the frame's — and says where it
//! lies (`stochray.area=X0 X1 Y0 Y1`); a file without that field covers the
//! whole frame (every film file before films covered their crop only).
//! A converging render's film also holds what resuming it needs: per pixel
//! the sums of its batch means and of their squares (`stochray.batch.sum.{0,1}`,
//! `stochray.batch.squares.{0,1}`: the two words of each `f64`), the plan of a
//! budgeted round in progress (`stochray.round.want`, `stochray.round.rank`),
//! and as fields its target, the samples its budget has left and the time spent.
//! A film that keeps AOVs has them as layers any EXR viewer shows
//! (`albedo.{R,G,B}`, `normal.{X,Y,Z}`, `depth.Z`) and their exact sums
//! (`stochray.aov.{0..7}.{0..3}`, the words of each `i128`, in the order of
//! [`crate::render::AovSum`]).
//! `stochray merge` adds such files into exactly the film one render would
//! have made.

use std::collections::HashMap;
use std::io::{BufReader, BufWriter, Cursor, Read, Seek, SeekFrom, Write};
use std::path::Path;

use exr::prelude::*;

use super::write::write_atomically;
use crate::error::{Error, Result};
use crate::math::Color;
use crate::render::{Aov, Convergence, Film, PixelFilter, Region, AOV_CHANNELS};

/// What a film file's samples are: which scene, and which part of its samples.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PartInfo {
    /// Fingerprint of everything that decides the samples' values.
    pub scene_hash: u64,
    pub width: u32,
    pub height: u32,
    /// N of `samples N`.
    pub samples_per_axis: u32,
    pub region: Region,
    /// Sample indices `from..to` of each pixel's N×N.
    pub sample_range: (u32, u32),
    /// For a checkpoint: the `stochray render` arguments that resume it.
    pub command: Vec<String>,
    /// The `--seed` the samples were drawn with, when recorded (films of
    /// older versions do not say); for messages, the fingerprint decides.
    pub seed: Option<u32>,
    /// The fingerprint's ingredients, each named with its digest (see
    /// [`crate::scene::Fingerprint`]): what lets a refused resume say what
    /// changed. Empty in films of older versions.
    pub inputs: Vec<(String, u64)>,
    /// The sampling options the fingerprint holds only as a digest, each by
    /// name with its value (`sampler` `stratified`, `shadows` `on`,
    /// `light-samples` `automatic`): what lets a refused resume name the one
    /// that changed. Empty in films of older versions.
    pub sampling: Vec<(String, String)>,
}

/// Separates the arguments of [`PartInfo::command`] in the attribute (a
/// control character no argument of ours contains).
const ARGUMENT_SEPARATOR: char = '\u{1f}';
/// Separates the fields of the one `stochray.part` attribute.
const FIELD_SEPARATOR: char = '\u{1e}';

const COUNT: &str = "stochray.count";
const FILTER_FIELD: &str = "stochray.filter";
const AREA_FIELD: &str = "stochray.area";
const CONVERGE_TARGET_FIELD: &str = "stochray.converge.target";
const CONVERGE_LEFT_FIELD: &str = "stochray.converge.left";
const CONVERGE_SPENT_FIELD: &str = "stochray.converge.spent";
const ROUND_WANT: &str = "stochray.round.want";
const ROUND_RANK: &str = "stochray.round.rank";
const SEED_FIELD: &str = "stochray.seed";
const INPUTS_FIELD: &str = "stochray.inputs";
const SAMPLING_FIELD: &str = "stochray.sampling";
const PART_ATTRIBUTE: &str = "stochray.part";
const CHANNELS: [&str; 3] = ["R", "G", "B"];

fn sum_channel(c: usize, word: usize) -> String {
    format!("stochray.sum.{}.{word}", CHANNELS[c])
}

fn aov_channel(k: usize, word: usize) -> String {
    format!("stochray.aov.{k}.{word}")
}

fn weight_channel(word: usize) -> String {
    format!("stochray.weight.{word}")
}

/// The channel of word `word` of batch sum `which` (0: of the means, 1: of their squares).
fn batch_channel(which: usize, word: usize) -> String {
    let name = ["sum", "squares"][which];
    format!("stochray.batch.{name}.{word}")
}

/// The 32-bit word `word` (0: least significant) of each of `values`.
fn words_of(values: impl Iterator<Item = i128>, word: usize) -> Vec<u32> {
    values.map(|v| (v as u128 >> (32 * word)) as u32).collect()
}

/// Writes `film` and `info` to `path` (atomically, like every image).
pub fn write_film(path: &Path, film: &Film, info: &PartInfo) -> Result<()> {
    write_atomically(path, |file| {
        let mut writer = BufWriter::new(file);
        write_film_to(&mut writer, film, info)?;
        let file = writer.into_inner().map_err(|e| e.error().to_string())?;
        file.sync_all().map_err(|e| e.to_string())
    })
}

/// The bytes of the film file [`write_film`] writes: a film in memory, for
/// sending it elsewhere (the Python package pickles films so).
pub fn film_bytes(film: &Film, info: &PartInfo) -> Result<Vec<u8>> {
    let mut bytes = Cursor::new(Vec::new());
    write_film_to(&mut bytes, film, info).map_err(|e| Error::file("film", e))?;
    Ok(bytes.into_inner())
}

/// Encodes the film file into `writer`.
fn write_film_to(
    writer: &mut (impl Write + Seek),
    film: &Film,
    info: &PartInfo,
) -> std::result::Result<(), String> {
    let size = (film.area.width() as usize, film.area.height() as usize);
    let mut channels: Vec<AnyChannel<FlatSamples>> = Vec::new();
    let means = film.crop_image(&film.area).pixels;
    for (c, name) in CHANNELS.iter().enumerate() {
        let values = means.iter().map(|m| [m.x, m.y, m.z][c]).collect();
        channels.push(AnyChannel::new(*name, FlatSamples::F32(values)));
        for word in 0..4 {
            let values = words_of(film.pixels.iter().map(|p| p.sum[c]), word);
            channels.push(AnyChannel::new(
                sum_channel(c, word).as_str(),
                FlatSamples::U32(values),
            ));
        }
    }
    if !film.filter.is_pixel_box() {
        for word in 0..4 {
            let values = words_of(film.weights.iter().copied(), word);
            channels.push(AnyChannel::new(
                weight_channel(word).as_str(),
                FlatSamples::U32(values),
            ));
        }
    }
    let counts = film.pixels.iter().map(|p| p.count).collect();
    channels.push(AnyChannel::new(COUNT, FlatSamples::U32(counts)));
    if film.has_aovs() {
        let values: Vec<[Color; 3]> = (0..film.pixels.len()).map(|i| film.aov_value(i)).collect();
        for aov in Aov::ALL {
            for (c, name) in aov.channel_names().iter().enumerate() {
                let k = aov.channel();
                let layer = values.iter().map(|v| [v[k].x, v[k].y, v[k].z][c]).collect();
                channels.push(AnyChannel::new(*name, FlatSamples::F32(layer)));
            }
        }
        for k in 0..AOV_CHANNELS {
            for word in 0..4 {
                let values = words_of(film.aovs.iter().map(|a| a[k]), word);
                channels.push(AnyChannel::new(
                    aov_channel(k, word).as_str(),
                    FlatSamples::U32(values),
                ));
            }
        }
    }
    if let Some(c) = &film.convergence {
        for which in 0..2 {
            for word in 0..2 {
                let values = c
                    .batch_sums
                    .iter()
                    .map(|s| (s[which].to_bits() >> (32 * word)) as u32)
                    .collect();
                channels.push(AnyChannel::new(
                    batch_channel(which, word).as_str(),
                    FlatSamples::U32(values),
                ));
            }
        }
        if !c.round.is_empty() {
            for (k, name) in [ROUND_WANT, ROUND_RANK].into_iter().enumerate() {
                let values = c.round.iter().map(|r| r[k]).collect();
                channels.push(AnyChannel::new(name, FlatSamples::U32(values)));
            }
        }
    }

    let mut attributes = LayerAttributes::named("stochray film");
    let r = &info.region;
    // One attribute holds every field: the EXR writer emits custom attributes in
    // hash-map order, and a single one keeps the file's bytes deterministic.
    let mut fields = vec![
        format!("stochray.scene={:016x}", info.scene_hash),
        format!("stochray.size={} {}", info.width, info.height),
        format!("stochray.samples={}", info.samples_per_axis),
        format!("stochray.crop={} {} {} {}", r.x0, r.x1, r.y0, r.y1),
        format!(
            "stochray.range={} {}",
            info.sample_range.0, info.sample_range.1
        ),
        format!(
            "stochray.command={}",
            info.command.join(&ARGUMENT_SEPARATOR.to_string())
        ),
    ];
    if !film.filter.is_pixel_box() {
        fields.push(format!("{FILTER_FIELD}={}", film.filter));
    }
    let a = &film.area;
    if *a != Region::full(film.width, film.height) {
        fields.push(format!("{AREA_FIELD}={} {} {} {}", a.x0, a.x1, a.y0, a.y1));
    }
    if let Some(seed) = info.seed {
        fields.push(format!("{SEED_FIELD}={seed}"));
    }
    if !info.inputs.is_empty() {
        let inputs: Vec<String> = info
            .inputs
            .iter()
            .map(|(name, digest)| format!("{digest:016x} {name}"))
            .collect();
        fields.push(format!(
            "{INPUTS_FIELD}={}",
            inputs.join(&ARGUMENT_SEPARATOR.to_string())
        ));
    }
    if !info.sampling.is_empty() {
        let options: Vec<String> = info
            .sampling
            .iter()
            .map(|(name, value)| format!("{name} {value}"))
            .collect();
        fields.push(format!(
            "{SAMPLING_FIELD}={}",
            options.join(&ARGUMENT_SEPARATOR.to_string())
        ));
    }
    if let Some(c) = &film.convergence {
        fields.push(format!("{CONVERGE_TARGET_FIELD}={}", c.target));
        if let Some(left) = c.samples_left {
            fields.push(format!("{CONVERGE_LEFT_FIELD}={left}"));
        }
        if let Some(spent) = c.seconds_spent {
            fields.push(format!("{CONVERGE_SPENT_FIELD}={spent}"));
        }
    }
    attributes.other.insert(
        Text::from(PART_ATTRIBUTE),
        AttributeValue::Text(Text::from(
            fields.join(&FIELD_SEPARATOR.to_string()).as_str(),
        )),
    );
    let layer = Layer::new(
        size,
        attributes,
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(channels.into()),
    );
    Image::from_layer(layer)
        .write()
        .to_buffered(writer)
        .map_err(|e| e.to_string())
}

/// The first bytes of every OpenEXR file.
const EXR_MAGIC: [u8; 4] = [0x76, 0x2f, 0x31, 0x01];

/// Reads a film file written by [`write_film`]. Any other EXR, or a damaged
/// one, is a clear error naming the file.
pub fn read_film(path: &Path) -> Result<(Film, PartInfo)> {
    let name = path.display().to_string();
    let file = crate::files::open_input(path).map_err(|e| Error::Input {
        path: name.clone(),
        message: format!("cannot read film: {}", crate::files::io_message(&e)),
    })?;
    read_film_from(BufReader::new(file), &name)
}

/// True if `path` is a checkpoint: a film that records the render command to
/// resume (an interrupted render's work, which no other command may write
/// over). Reads only the file's header; any file that is not a readable film
/// header (missing, a folder, a plain image) is no checkpoint.
pub fn is_checkpoint(path: &Path) -> bool {
    let Ok(file) = crate::files::open_input(path) else {
        return false;
    };
    let mut input = BufReader::new(file);
    let mut magic = [0u8; 4];
    if input.read_exact(&mut magic).is_err() || magic != EXR_MAGIC {
        return false;
    }
    if input.seek(SeekFrom::Start(0)).is_err() {
        return false;
    }
    let Ok(meta) = exr::meta::MetaData::read_from_buffered(input, false) else {
        return false;
    };
    meta.headers.iter().any(|header| {
        match header.own_attributes.other.get(&Text::from(PART_ATTRIBUTE)) {
            Some(AttributeValue::Text(t)) => t.to_string().split(FIELD_SEPARATOR).any(|field| {
                field
                    .strip_prefix("stochray.command=")
                    .is_some_and(|command| !command.is_empty())
            }),
            _ => false,
        }
    })
}

/// Reads a film from the bytes of a film file ([`film_bytes`]); `name` is
/// what error messages call it.
pub fn film_from_bytes(bytes: &[u8], name: &str) -> Result<(Film, PartInfo)> {
    read_film_from(Cursor::new(bytes), name)
}

fn read_film_from(mut input: impl Read + Seek, name: &str) -> Result<(Film, PartInfo)> {
    let bad = |m: String| Error::Input {
        path: name.to_string(),
        message: m,
    };
    let mut magic = [0u8; 4];
    let is_exr = input.read_exact(&mut magic).is_ok() && magic == EXR_MAGIC;
    if !is_exr {
        return Err(bad("not a stochray film (not even an OpenEXR file)".into()));
    }
    input.seek(SeekFrom::Start(0)).map_err(|e| {
        bad(format!(
            "cannot read film: {}",
            crate::files::io_message(&e)
        ))
    })?;
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_buffered(input)
        .map_err(|e| bad(format!("cannot read film (a damaged OpenEXR file?): {e}")))?;
    let layer = &image.layer_data;
    let part = match layer.attributes.other.get(&Text::from(PART_ATTRIBUTE)) {
        Some(AttributeValue::Text(t)) => t.to_string(),
        _ => {
            return Err(bad(format!(
                "not a stochray film (no '{PART_ATTRIBUTE}' attribute)"
            )))
        }
    };
    let text: HashMap<String, String> = part
        .split(FIELD_SEPARATOR)
        .filter_map(|f| f.split_once('='))
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    let field = |key: &str| -> Result<Vec<u64>> {
        let value = text
            .get(key)
            .ok_or_else(|| bad(format!("not a stochray film (no '{key}' attribute)")))?;
        let parse = |w: &str| {
            if key == "stochray.scene" {
                u64::from_str_radix(w, 16)
            } else {
                w.parse()
            }
        };
        value
            .split_whitespace()
            .map(|w| parse(w).map_err(|_| bad(format!("bad '{key}' attribute '{value}'"))))
            .collect()
    };
    let (scene, size, samples, crop, range) = (
        field("stochray.scene")?,
        field("stochray.size")?,
        field("stochray.samples")?,
        field("stochray.crop")?,
        field("stochray.range")?,
    );
    let shape_ok = scene.len() == 1
        && size.len() == 2
        && samples.len() == 1
        && crop.len() == 4
        && range.len() == 2;
    let small = |v: &[u64]| v.iter().all(|&x| x <= u64::from(u32::MAX));
    if !shape_ok || !small(&size) || !small(&samples) || !small(&crop) || !small(&range) {
        return Err(bad("malformed stochray attributes".into()));
    }
    let info = PartInfo {
        scene_hash: scene[0],
        width: size[0] as u32,
        height: size[1] as u32,
        samples_per_axis: samples[0] as u32,
        region: Region {
            x0: crop[0] as u32,
            x1: crop[1] as u32,
            y0: crop[2] as u32,
            y1: crop[3] as u32,
        },
        sample_range: (range[0] as u32, range[1] as u32),
        command: text
            .get("stochray.command")
            .filter(|c| !c.is_empty())
            .map(|c| c.split(ARGUMENT_SEPARATOR).map(str::to_string).collect())
            .unwrap_or_default(),
        seed: text.get(SEED_FIELD).and_then(|s| s.parse().ok()),
        inputs: text
            .get(INPUTS_FIELD)
            .map(|list| {
                list.split(ARGUMENT_SEPARATOR)
                    .filter_map(|entry| entry.split_once(' '))
                    .filter_map(|(digest, name)| {
                        Some((name.to_string(), u64::from_str_radix(digest, 16).ok()?))
                    })
                    .collect()
            })
            .unwrap_or_default(),
        sampling: text
            .get(SAMPLING_FIELD)
            .map(|list| {
                list.split(ARGUMENT_SEPARATOR)
                    .filter_map(|entry| entry.split_once(' '))
                    .map(|(name, value)| (name.to_string(), value.to_string()))
                    .collect()
            })
            .unwrap_or_default(),
    };
    let area = match text.get(AREA_FIELD) {
        None => Region::full(info.width, info.height),
        Some(_) => {
            let a = field(AREA_FIELD)?;
            if a.len() != 4 || !small(&a) {
                return Err(bad("malformed stochray attributes".into()));
            }
            Region {
                x0: a[0] as u32,
                x1: a[1] as u32,
                y0: a[2] as u32,
                y1: a[3] as u32,
            }
        }
    };
    if area.is_empty() || area.x1 > info.width || area.y1 > info.height {
        return Err(bad(format!(
            "the film's area {}..{} x {}..{} is outside its {}x{} frame",
            area.x0, area.x1, area.y0, area.y1, info.width, info.height
        )));
    }
    // The crop picks the image out of the film's pixels: one outside them
    // (a damaged or forged file) indexed past their end.
    let crop = info.region;
    if crop.is_empty()
        || crop.x0 < area.x0
        || crop.x1 > area.x1
        || crop.y0 < area.y0
        || crop.y1 > area.y1
    {
        return Err(bad(format!(
            "the film's crop {}..{} x {}..{} is outside its pixels {}..{} x {}..{}",
            crop.x0, crop.x1, crop.y0, crop.y1, area.x0, area.x1, area.y0, area.y1
        )));
    }
    let layer_size = layer.size;
    if (layer_size.width(), layer_size.height()) != (area.width() as usize, area.height() as usize)
    {
        return Err(bad("the film's size does not match its attributes".into()));
    }
    let channel = |name: &str| -> Result<&[u32]> {
        layer
            .channel_data
            .list
            .iter()
            .find(|c| c.name.to_string() == name)
            .and_then(|c| match &c.sample_data {
                FlatSamples::U32(v) => Some(v.as_slice()),
                _ => None,
            })
            .ok_or_else(|| bad(format!("not a stochray film (no u32 channel '{name}')")))
    };
    let filter = match text.get(FILTER_FIELD) {
        None => PixelFilter::BOX,
        Some(f) => PixelFilter::parse(f).map_err(|e| bad(format!("bad '{FILTER_FIELD}': {e}")))?,
    };
    let mut film = Film::covering(info.width, info.height, area, filter);
    let counts = channel(COUNT)?;
    for (p, &count) in film.pixels.iter_mut().zip(counts) {
        p.count = count;
    }
    for c in 0..3 {
        for word in 0..4 {
            let values = channel(&sum_channel(c, word))?;
            for (p, &v) in film.pixels.iter_mut().zip(values) {
                p.sum[c] = (p.sum[c] as u128 | (u128::from(v) << (32 * word))) as i128;
            }
        }
    }
    if !filter.is_pixel_box() {
        for word in 0..4 {
            let values = channel(&weight_channel(word))?;
            for (w, &v) in film.weights.iter_mut().zip(values) {
                *w = (*w as u128 | (u128::from(v) << (32 * word))) as i128;
            }
        }
    }
    let has_aovs = layer
        .channel_data
        .list
        .iter()
        .any(|c| c.name.to_string() == aov_channel(0, 0));
    if has_aovs {
        film = film.keeping_aovs(true);
        for k in 0..AOV_CHANNELS {
            for word in 0..4 {
                let values = channel(&aov_channel(k, word))?;
                for (a, &v) in film.aovs.iter_mut().zip(values) {
                    a[k] = (a[k] as u128 | (u128::from(v) << (32 * word))) as i128;
                }
            }
        }
    }
    if let Some(target) = text.get(CONVERGE_TARGET_FIELD) {
        let mut bits = vec![[0u64; 2]; film.pixels.len()];
        for which in 0..2 {
            for word in 0..2 {
                for (b, &v) in bits.iter_mut().zip(channel(&batch_channel(which, word))?) {
                    b[which] |= u64::from(v) << (32 * word);
                }
            }
        }
        let has_round = layer
            .channel_data
            .list
            .iter()
            .any(|c| c.name.to_string() == ROUND_WANT);
        let round = if has_round {
            channel(ROUND_WANT)?
                .iter()
                .zip(channel(ROUND_RANK)?)
                .map(|(&want, &rank)| [want, rank])
                .collect()
        } else {
            Vec::new()
        };
        fn parsed<T: std::str::FromStr>(
            text: &HashMap<String, String>,
            key: &str,
            bad: impl Fn(String) -> Error,
        ) -> Result<Option<T>> {
            text.get(key)
                .map(|v| {
                    v.parse()
                        .map_err(|_| bad(format!("bad '{key}' attribute '{v}'")))
                })
                .transpose()
        }
        film.convergence = Some(Convergence {
            target: target.clone(),
            batch_sums: bits.iter().map(|b| b.map(f64::from_bits)).collect(),
            round,
            samples_left: parsed(&text, CONVERGE_LEFT_FIELD, bad)?,
            seconds_spent: parsed(&text, CONVERGE_SPENT_FIELD, bad)?,
        });
    }
    Ok((film, info))
}

/// Adds parts of one render into its whole film, refusing parts of another
/// scene (or size, or sample count), parts that overlap, and gaps.
pub fn merge_films(parts: &[(Film, PartInfo, String)]) -> Result<(Film, PartInfo)> {
    let Some((first_film, first, first_name)) = parts.first() else {
        return Err(Error::Usage("merge needs at least one part".into()));
    };
    // Films of other sizes first: their areas would not fit the merged film's
    // frame (a panic, where the Python package merged a 32x24 and a 16x12 film).
    for (part, info, name) in parts {
        if (part.width, part.height) != (first_film.width, first_film.height) {
            return Err(Error::Usage(format!(
                "{name} is a part of another render than {first_name}: its image is {}x{}, \
                 that of {first_name} {}x{}",
                info.width, info.height, first.width, first.height
            )));
        }
    }
    // The merged film covers every part's area (the frame, once they tile it).
    let area = parts
        .iter()
        .map(|(part, _, _)| part.area)
        .reduce(|a, b| Region {
            x0: a.x0.min(b.x0),
            x1: a.x1.max(b.x1),
            y0: a.y0.min(b.y0),
            y1: a.y1.max(b.y1),
        })
        .expect("at least one part");
    let mut film = Film::covering(first_film.width, first_film.height, area, first_film.filter)
        .keeping_aovs(first_film.has_aovs());
    for (i, (part, info, name)) in parts.iter().enumerate() {
        if part.has_aovs() != first_film.has_aovs() {
            return Err(Error::Usage(format!(
                "{name} and {first_name} differ in keeping AOVs (--aov): they cannot be merged"
            )));
        }
        if part.filter != first_film.filter {
            return Err(Error::Usage(format!(
                "{name} was rendered with the {} filter, {first_name} with {}: they cannot be merged",
                part.filter, first_film.filter
            )));
        }
        let difference = if (info.width, info.height) != (first.width, first.height) {
            Some(format!(
                "its image is {}x{}, that of {first_name} {}x{}",
                info.width, info.height, first.width, first.height
            ))
        } else if info.samples_per_axis != first.samples_per_axis {
            Some(format!(
                "it has {}x{} samples per pixel, {first_name} {}x{}",
                info.samples_per_axis,
                info.samples_per_axis,
                first.samples_per_axis,
                first.samples_per_axis
            ))
        } else if let Some((seed, first_seed)) = info.seed.zip(first.seed).filter(|(a, b)| a != b) {
            Some(format!(
                "it was rendered with --seed {seed}, {first_name} with --seed {first_seed}"
            ))
        } else if info.scene_hash != first.scene_hash {
            // The fingerprint covers the scene and every option that changes
            // a sample; which one differs is not recorded.
            Some(format!(
                "the scene or an option that changes the samples (--seed, --sampler, -n, \
                 --light-samples) differs: fingerprint {:016x}, {first_name} {:016x}",
                info.scene_hash, first.scene_hash
            ))
        } else {
            None
        };
        if let Some(difference) = difference {
            return Err(Error::Usage(format!(
                "{name} is a part of another render than {first_name}: {difference}"
            )));
        }
        for (_, other_info, other_name) in &parts[..i] {
            let ranges_overlap = info.sample_range.0 < other_info.sample_range.1
                && other_info.sample_range.0 < info.sample_range.1;
            if ranges_overlap && info.region.overlaps(&other_info.region) {
                return Err(Error::Usage(format!(
                    "{name} overlaps {other_name}: they share samples"
                )));
            }
        }
        film.merge(part);
    }
    let spp = first.samples_per_axis * first.samples_per_axis;
    let gap = (0..film.height)
        .flat_map(|y| (0..film.width).map(move |x| (x, y)))
        .find(|&(x, y)| film.pixel(x, y).count != spp);
    if let Some((x, y)) = gap {
        return Err(Error::Usage(format!(
            "the parts leave a gap: pixel ({x}, {y}) has {} of its {spp} samples",
            film.pixel(x, y).count
        )));
    }
    let info = PartInfo {
        region: Region::full(first.width, first.height),
        sample_range: (0, spp),
        command: Vec::new(),
        ..first.clone()
    };
    Ok((film, info))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Color;

    fn sample_part() -> (Film, PartInfo) {
        let mut film = Film::new(3, 2);
        film.pixels[1].add(Color::new(0.25, 1.5, -2.0));
        film.pixels[4].add(Color::new(1e6, 0.0, 3.0));
        let info = PartInfo {
            scene_hash: 0x0123_4567_89ab_cdef,
            width: 3,
            height: 2,
            samples_per_axis: 1,
            region: Region::full(3, 2),
            sample_range: (0, 1),
            command: Vec::new(),
            seed: Some(7),
            inputs: vec![("the image texture a b.png".into(), 0xfedc_ba98_7654_3210)],
            sampling: vec![
                ("sampler".into(), "sobol".into()),
                ("light-samples".into(), "4".into()),
            ],
        };
        (film, info)
    }

    #[test]
    fn a_film_whose_crop_lies_outside_its_pixels_is_refused() {
        // Forged headers: Python's Film.image() indexed past the pixels
        // (0..4 of a 3-wide film) or subtracted below zero (an inverted crop).
        for region in [
            Region {
                x0: 0,
                x1: 4,
                y0: 0,
                y1: 2,
            },
            Region {
                x0: 3,
                x1: 0,
                y0: 2,
                y1: 0,
            },
            Region {
                x0: 1,
                x1: 1,
                y0: 0,
                y1: 2,
            },
        ] {
            let (film, mut info) = sample_part();
            info.region = region;
            let bytes = film_bytes(&film, &info).unwrap();
            let error = film_from_bytes(&bytes, "forged").unwrap_err();
            assert!(error.to_string().contains("crop"), "{region:?}: {error}");
        }
    }

    #[test]
    fn film_bytes_are_the_film_file_and_read_back_exactly() {
        let (film, info) = sample_part();
        let bytes = film_bytes(&film, &info).unwrap();
        let folder = std::env::temp_dir().join(format!("stochray-part-{}", std::process::id()));
        std::fs::create_dir_all(&folder).unwrap();
        let path = folder.join("part.exr");
        write_film(&path, &film, &info).unwrap();
        let on_disk = std::fs::read(&path).unwrap();
        std::fs::remove_dir_all(&folder).unwrap();
        assert_eq!(bytes, on_disk);
        let (read_back, read_info) = film_from_bytes(&bytes, "pickled").unwrap();
        assert_eq!(read_back, film);
        assert_eq!(read_info, info);
    }

    #[test]
    fn a_crop_film_file_holds_the_crop_and_says_where_it_lies() {
        let area = Region {
            x0: 5,
            x1: 7,
            y0: 1,
            y1: 4,
        };
        let mut film = Film::covering(9, 6, area, PixelFilter::BOX);
        film.pixels[0].add(Color::new(0.5, 0.25, 2.0));
        film.pixels[5].add(Color::splat(1.0));
        let info = PartInfo {
            region: area,
            width: 9,
            height: 6,
            ..sample_part().1
        };
        let bytes = film_bytes(&film, &info).unwrap();
        let (read_back, read_info) = film_from_bytes(&bytes, "crop").unwrap();
        assert_eq!(read_back, film);
        assert_eq!(read_info, info);
        // The first and the last pixel of the crop are where they were.
        assert_eq!(read_back.pixel(5, 1).count, 1);
        assert_eq!(read_back.pixel(6, 3).count, 1);
        assert_eq!(read_back.pixel(0, 0).count, 0);
        // A film file of the old kind (the whole frame, no area field) still
        // reads, as the whole frame, and moves onto the crop.
        let whole = {
            let mut whole = Film::new(9, 6);
            whole.merge(&film);
            whole
        };
        let old_bytes = film_bytes(&whole, &info).unwrap();
        let (old, _) = film_from_bytes(&old_bytes, "old").unwrap();
        assert_eq!(old.area, Region::full(9, 6));
        assert_eq!(old.moved_to(area), Some(film));
    }

    #[test]
    fn bytes_that_are_no_film_are_an_error_naming_them() {
        let message = film_from_bytes(b"not a film", "pickled")
            .unwrap_err()
            .to_string();
        assert!(
            message.starts_with("pickled: not a stochray film"),
            "{message}"
        );
    }
}
