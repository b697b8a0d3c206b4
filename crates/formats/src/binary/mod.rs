//! The compact binary frame format `.gfb` (grainfield binary frames): little-endian,
//! versioned, structure-of-arrays columns, an index of frame offsets at the end so frame k is
//! one seek away. The byte layout is documented in `docs/formats.md` ("Binary frames").
//!
//! - [`BinaryFrameWriter`] appends frames to a temporary file beside the target and, on
//!   [`BinaryFrameWriter::finish`], writes the index and the footer and renames the file into
//!   place (an interrupted run leaves only the temporary file, which is still readable).
//!   The temporary file is `.<name>.<random>.tmp` beside `<name>`
//!   ([`grainfield_core::atomic`]) and is kept when the writer is dropped unfinished (an
//!   error or a panic mid-run): `simulate --restart` carries the frames of the newest
//!   `.<name>.*.tmp` into the new file when the interrupted run left no `<name>`.
//! - [`BinaryFrames`] opens a file: with a valid footer it reads the index (O(1) per frame);
//!   without one (an interrupted run) it scans the frame headers from the start. A trailing
//!   frame that is cut short is reported as an error after the complete frames.
//!
//! Four frame encodings, chosen per file by the version in the file header (the reader takes
//! all four): version 1 (`v1.rs`) stores every array raw; version 2 (`v2.rs`) stores each
//! array as byte planes (`planes.rs`), packed or deflated where that pays, after subtracting a
//! prediction from the arrays already decoded (`predict.rs`: contact points from the two
//! centres and radii, torques from the lever arm and the force, powers from force, velocity,
//! torque and spin, wall normals from centre and contact point, deltas of ids and indices);
//! version 3 is version 2 with three more plane codecs: constant planes,
//! sparse planes and order-0 rANS (`rans.rs`), smaller than deflate on the sign/exponent
//! planes and about twice as fast to decode; version 4 (written by default) replaces rANS by
//! zstd, which decodes those planes faster still, and ends every frame with a CRC-32 of its
//! bytes (`crc32fast`), so a flipped bit is refused instead of read as a wrong number.
//!
//! Lossless by default: every number comes back with its exact bits. [`Precision::Single`]
//! stores floats as f32 (lossy, opt-in). Corrupt or truncated data gives [`IoError::Binary`]
//! naming the file, the frame and the byte offset; counts are checked against the bytes that
//! remain before anything is allocated.

mod planes;
mod predict;
mod rans;
mod v1;
mod v2;

use std::fs::File;
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use grainfield_core::{Frame, SimBox, Vec3};

use crate::error::IoError;
use crate::registry::RangeShare;
use planes::Codecs;

/// File magic, bytes 0..4.
pub const MAGIC: [u8; 4] = *b"GFBF";
/// Footer magic, the last 8 bytes of a finished file.
pub const FOOTER_MAGIC: [u8; 8] = *b"GFBFEND\0";
/// Format version written by default (versions 1 to 3 are still read, and written on
/// request).
pub const VERSION: u32 = 4;
/// The versions this reader reads.
pub const VERSIONS_READ: [u32; 4] = [1, 2, 3, 4];
/// Bytes of the CRC-32 that ends every frame of version 4 (the frame length counts them).
pub const FRAME_CHECKSUM_LEN: u64 = 4;
/// Bytes of the file header (magic, version, flags, reserved).
pub const FILE_HEADER_LEN: u64 = 16;
/// Bytes of a frame header.
pub const FRAME_HEADER_LEN: u64 = 104;
/// Bytes of the footer (index offset, frame count, magic).
pub const FOOTER_LEN: u64 = 24;

/// Bits of the optional-array set in the frame header, in storage order.
pub mod bits {
    /// `Particles::intrinsic_energy`.
    pub const INTRINSIC_ENERGY: u32 = 1 << 0;
    /// `Particles::heat_source`.
    pub const HEAT_SOURCE: u32 = 1 << 1;
    /// `PairContacts::point`.
    pub const PAIR_POINT: u32 = 1 << 2;
    /// `PairContacts::torque_i`.
    pub const PAIR_TORQUE_I: u32 = 1 << 3;
    /// `PairContacts::torque_j`.
    pub const PAIR_TORQUE_J: u32 = 1 << 4;
    /// `PairContacts::power_i`.
    pub const PAIR_POWER_I: u32 = 1 << 5;
    /// `PairContacts::power_j`.
    pub const PAIR_POWER_J: u32 = 1 << 6;
    /// `PairContacts::heat_i`.
    pub const PAIR_HEAT_I: u32 = 1 << 7;
    /// `PairContacts::heat_j`.
    pub const PAIR_HEAT_J: u32 = 1 << 8;
    /// `WallContacts::torque`.
    pub const WALL_TORQUE: u32 = 1 << 9;
    /// `WallContacts::power`.
    pub const WALL_POWER: u32 = 1 << 10;
    /// `WallContacts::heat`.
    pub const WALL_HEAT: u32 = 1 << 11;
    /// `Particles::species` (stored after `heat_source`; files written before it existed
    /// never set it, so they read as before).
    pub const SPECIES: u32 = 1 << 12;
    /// Every defined bit.
    pub const ALL: u32 = (1 << 13) - 1;
}

fn err(file: &Path, frame: Option<usize>, offset: u64, field: &str, message: impl Into<String>) -> IoError {
    IoError::Binary {
        file: file.to_path_buf(),
        frame,
        offset,
        field: field.to_string(),
        message: message.into(),
    }
}

fn bit<T>(o: &Option<T>, b: u32) -> u32 {
    if o.is_some() {
        b
    } else {
        0
    }
}

fn optional_bits(f: &Frame) -> u32 {
    let (p, c, w) = (&f.particles, &f.pairs, &f.walls);
    bit(&p.intrinsic_energy, bits::INTRINSIC_ENERGY)
        | bit(&p.heat_source, bits::HEAT_SOURCE)
        | bit(&c.point, bits::PAIR_POINT)
        | bit(&c.torque_i, bits::PAIR_TORQUE_I)
        | bit(&c.torque_j, bits::PAIR_TORQUE_J)
        | bit(&c.power_i, bits::PAIR_POWER_I)
        | bit(&c.power_j, bits::PAIR_POWER_J)
        | bit(&c.heat_i, bits::PAIR_HEAT_I)
        | bit(&c.heat_j, bits::PAIR_HEAT_J)
        | bit(&w.torque, bits::WALL_TORQUE)
        | bit(&w.power, bits::WALL_POWER)
        | bit(&w.heat, bits::WALL_HEAT)
        | bit(&p.species, bits::SPECIES)
}

/// Stored species indices as `u16`, or (row, message) of the first above
/// [`Particles::SPECIES_MAX`](grainfield_core::Particles::SPECIES_MAX).
fn narrow_species<T: Copy + Into<u64>>(wide: &[T]) -> Result<Vec<u16>, (usize, String)> {
    wide.iter()
        .enumerate()
        .map(|(k, &s)| {
            let s: u64 = s.into();
            u16::try_from(s).map_err(|_| {
                (
                    k,
                    format!(
                        "row {k}: species {s} above the largest, {}",
                        grainfield_core::Particles::SPECIES_MAX
                    ),
                )
            })
        })
        .collect()
}

/// (field, byte offset within the frame, message) of a frame that does not decode.
type DecodeError = (&'static str, usize, String);

/// Checks that every array of `f` has its table's length; the error names the field.
fn check_lengths(f: &Frame) -> Result<(), String> {
    let (p, c, w) = (&f.particles, &f.pairs, &f.walls);
    let (np, nc, nw) = (p.len(), c.len(), w.len());
    let check = |name: &str, len: usize, n: usize| {
        if len == n {
            Ok(())
        } else {
            Err(format!("{name}: {len} values, expected {n}"))
        }
    };
    check("particles.id", p.id.len(), np)?;
    check("particles.velocity", p.velocity.len(), np)?;
    check("particles.spin", p.spin.len(), np)?;
    check("particles.radius", p.radius.len(), np)?;
    check("particles.mass", p.mass.len(), np)?;
    check("particles.inertia", p.inertia.len(), np)?;
    let optc = |name: &str, v: &Option<Vec<f64>>, n: usize| v.as_ref().map_or(Ok(()), |v| check(name, v.len(), n));
    let optv = |name: &str, v: &Option<Vec<Vec3>>, n: usize| v.as_ref().map_or(Ok(()), |v| check(name, v.len(), n));
    optc("particles.intrinsic_energy", &p.intrinsic_energy, np)?;
    optc("particles.heat_source", &p.heat_source, np)?;
    if let Some(s) = &p.species {
        check("particles.species", s.len(), np)?;
    }
    check("pairs.j", c.j.len(), nc)?;
    check("pairs.force", c.force.len(), nc)?;
    optv("pairs.point", &c.point, nc)?;
    optv("pairs.torque_i", &c.torque_i, nc)?;
    optv("pairs.torque_j", &c.torque_j, nc)?;
    optc("pairs.power_i", &c.power_i, nc)?;
    optc("pairs.power_j", &c.power_j, nc)?;
    optc("pairs.heat_i", &c.heat_i, nc)?;
    optc("pairs.heat_j", &c.heat_j, nc)?;
    check("walls.wall", w.wall.len(), nw)?;
    check("walls.force", w.force.len(), nw)?;
    check("walls.point", w.point.len(), nw)?;
    check("walls.normal", w.normal.len(), nw)?;
    optv("walls.torque", &w.torque, nw)?;
    optc("walls.power", &w.power, nw)?;
    optc("walls.heat", &w.heat, nw)?;
    // The predictors index the particles by the contact indices.
    let idx = |name: &str, v: &[u32]| match v.iter().position(|&i| i as usize >= np) {
        Some(k) => Err(format!(
            "{name}: row {k}: particle index {} out of range ({np} particles)",
            v[k]
        )),
        None => Ok(()),
    };
    idx("pairs.i", &c.i)?;
    idx("pairs.j", &c.j)?;
    idx("walls.particle", &w.particle)?;
    Ok(())
}

/// Appends the 104-byte frame header (every version; the length field is 0, to be set by
/// the caller).
fn write_header(f: &Frame, opt: u32, out: &mut Vec<u8>) {
    out.extend_from_slice(&0u64.to_le_bytes());
    out.extend_from_slice(&f.step.to_le_bytes());
    out.extend_from_slice(&f.time.to_le_bytes());
    for n in [f.particles.len(), f.pairs.len(), f.walls.len()] {
        out.extend_from_slice(&(n as u64).to_le_bytes());
    }
    out.extend_from_slice(&opt.to_le_bytes());
    let (box_flags, lo, hi) = match &f.sim_box {
        Some(b) => {
            let mut fl = 1u32;
            for (a, &per) in b.periodic.iter().enumerate() {
                if per {
                    fl |= 2 << a;
                }
            }
            (fl, b.lo, b.hi)
        }
        None => (0, Vec3::ZERO, Vec3::ZERO),
    };
    out.extend_from_slice(&box_flags.to_le_bytes());
    for v in [lo, hi] {
        for x in [v.x, v.y, v.z] {
            out.extend_from_slice(&x.to_le_bytes());
        }
    }
}

/// Appends the CRC-32 of a version 4 frame: the length field counts the checksum, and the
/// checksum covers every byte before it, the length field included.
fn seal(frame: &mut Vec<u8>) {
    let total = frame.len() as u64 + FRAME_CHECKSUM_LEN;
    frame[0..8].copy_from_slice(&total.to_le_bytes());
    let crc = crc32fast::hash(frame);
    frame.extend_from_slice(&crc.to_le_bytes());
}

/// The bytes of a version 4 frame `b` before its checksum, when the checksum matches; else
/// (stored, computed).
fn unseal(b: &[u8]) -> Result<&[u8], (u32, u32)> {
    let (body, tail) = b.split_at(b.len() - FRAME_CHECKSUM_LEN as usize);
    let stored = u32::from_le_bytes(tail.try_into().expect("4 bytes"));
    let computed = crc32fast::hash(body);
    if stored == computed {
        Ok(body)
    } else {
        Err((stored, computed))
    }
}

/// The box of a frame header that has passed [`check_header`].
fn read_box(b: &[u8]) -> Option<SimBox> {
    let box_flags = u32_at(b, 52);
    (box_flags & 1 != 0).then(|| SimBox {
        lo: Vec3::new(f64_at(b, 56), f64_at(b, 64), f64_at(b, 72)),
        hi: Vec3::new(f64_at(b, 80), f64_at(b, 88), f64_at(b, 96)),
        periodic: [box_flags & 2 != 0, box_flags & 4 != 0, box_flags & 8 != 0],
    })
}

/// How floats are stored (versions 2 and 3).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Precision {
    /// f64 with their exact bits: lossless (the default).
    #[default]
    Double,
    /// Rounded to the nearest f32: **lossy** (relative error up to 2⁻²⁴ ≈ 6e-8, values beyond
    /// f32's range become ±infinity, below it zero); ids, indices, the step, the time and the
    /// box stay exact. About half the size.
    Single,
}

/// Options of [`BinaryFrameWriter::create_with`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BinaryOptions {
    /// Format version to write: [`VERSION`] (4, default), 3 (rANS planes, no checksums, for
    /// readers that know only versions 1 to 3), 2 (no constant, sparse or entropy-coded planes)
    /// or 1 (raw arrays, for readers that know only version 1).
    pub version: u32,
    /// Float precision (versions 2 and 3; version 1 is always double).
    pub precision: Precision,
    /// Deflate level of the byte planes, 0 (store every plane; no packed, constant or rANS
    /// planes either) to 10; default 6.
    pub level: u8,
    /// Store residuals against the predictors (default true; false stores the values).
    pub predict: bool,
}

impl Default for BinaryOptions {
    fn default() -> Self {
        BinaryOptions {
            version: VERSION,
            precision: Precision::Double,
            level: 6,
            predict: true,
        }
    }
}

/// Writes `.gfb` files: [`create`](Self::create), [`write_frame`](Self::write_frame) per
/// frame, then [`finish`](Self::finish) (index, footer, rename into place).
#[derive(Debug)]
pub struct BinaryFrameWriter {
    path: PathBuf,
    out: grainfield_core::atomic::AtomicFile,
    offsets: Vec<u64>,
    pos: u64,
    buf: Vec<u8>,
    version: u32,
    encoder: v2::Encoder,
}

impl BinaryFrameWriter {
    /// Starts a file that will be named `path` on [`finish`](Self::finish); until then the
    /// frames go to `.<name>.<random>.tmp` beside it (folders are created as needed), which an
    /// unfinished writer leaves behind. Writes version 4, lossless ([`BinaryOptions::default`]).
    pub fn create(path: &Path) -> Result<Self, IoError> {
        Self::create_with(path, BinaryOptions::default())
    }

    /// [`create`](Self::create) with a choice of version, precision, deflate level and
    /// predictors.
    pub fn create_with(path: &Path, options: BinaryOptions) -> Result<Self, IoError> {
        let bad = |m: String| Err(err(path, None, 0, "options", m));
        if !VERSIONS_READ.contains(&options.version) {
            return bad(format!("version {} cannot be written (1, 2, 3 or 4)", options.version));
        }
        if options.version == 1 && options.precision != Precision::Double {
            return bad("version 1 stores every float in double precision".into());
        }
        if options.level > 10 {
            return bad(format!("deflate level {} is above 10", options.level));
        }
        let mut out = crate::atomic::create(path, 1 << 20)?;
        out.keep_on_drop();
        let tmp = out.temp_path().to_path_buf();
        let mut head = Vec::with_capacity(16);
        head.extend_from_slice(&MAGIC);
        head.extend_from_slice(&options.version.to_le_bytes());
        head.extend_from_slice(&0u32.to_le_bytes()); // flags
        head.extend_from_slice(&0u32.to_le_bytes()); // reserved
        out.write_all(&head).map_err(|e| IoError::io(&tmp, None, e))?;
        Ok(BinaryFrameWriter {
            path: path.to_path_buf(),
            out,
            offsets: Vec::new(),
            pos: FILE_HEADER_LEN,
            buf: Vec::new(),
            version: options.version,
            encoder: v2::Encoder {
                level: options.level,
                single: options.precision == Precision::Single,
                predict: options.predict,
                codecs: Codecs::of_version(options.version),
                ..Default::default()
            },
        })
    }

    /// The temporary file the frames are written to until [`finish`](Self::finish).
    pub fn temp_path(&self) -> &Path {
        self.out.temp_path()
    }

    /// Appends one frame. Arrays of inconsistent lengths are an error naming the field.
    pub fn write_frame(&mut self, frame: &Frame) -> Result<(), IoError> {
        let k = self.offsets.len();
        let fail = |m: String| {
            let (field, msg) = m.split_once(": ").unwrap_or(("frame", m.as_str()));
            err(&self.path, Some(k), self.pos, field, msg)
        };
        check_lengths(frame).map_err(fail)?;
        if self.version == 1 {
            v1::encode(frame, &mut self.buf).map_err(fail)?;
        } else {
            self.encoder.encode(frame, &mut self.buf);
        }
        if self.version >= 4 {
            seal(&mut self.buf);
        }
        self.out
            .write_all(&self.buf)
            .map_err(|e| IoError::io(self.out.temp_path(), None, e))?;
        self.offsets.push(self.pos);
        self.pos += self.buf.len() as u64;
        Ok(())
    }

    /// Frames written so far.
    pub fn frames(&self) -> usize {
        self.offsets.len()
    }

    /// Writes the index and the footer, syncs and renames the file to its final name.
    pub fn finish(mut self) -> Result<PathBuf, IoError> {
        let tmp = self.out.temp_path().to_path_buf();
        let io = |e| IoError::io(&tmp, None, e);
        let mut tail = Vec::with_capacity(8 * self.offsets.len() + FOOTER_LEN as usize);
        for o in &self.offsets {
            tail.extend_from_slice(&o.to_le_bytes());
        }
        tail.extend_from_slice(&self.pos.to_le_bytes());
        tail.extend_from_slice(&(self.offsets.len() as u64).to_le_bytes());
        tail.extend_from_slice(&FOOTER_MAGIC);
        self.out.write_all(&tail).map_err(io)?;
        self.out.commit().map_err(|e| IoError::io(&self.path, None, e))?;
        Ok(self.path)
    }
}

/// Writes `frames` to `path` in one go (atomically), version 4, lossless.
pub fn write_frames<'a>(path: &Path, frames: impl IntoIterator<Item = &'a Frame>) -> Result<usize, IoError> {
    write_frames_with(path, frames, BinaryOptions::default())
}

/// [`write_frames`] with [`BinaryOptions`].
pub fn write_frames_with<'a>(
    path: &Path,
    frames: impl IntoIterator<Item = &'a Frame>,
    options: BinaryOptions,
) -> Result<usize, IoError> {
    let mut w = BinaryFrameWriter::create_with(path, options)?;
    for f in frames {
        w.write_frame(f)?;
    }
    let n = w.frames();
    w.finish()?;
    Ok(n)
}

/// An open `.gfb` file: frame count, random access and iteration.
#[derive(Debug)]
pub struct BinaryFrames {
    path: PathBuf,
    file: File,
    offsets: Vec<u64>,
    /// Set when the footer was missing and the frames were found by scanning.
    scanned: bool,
    /// A trailing frame that is cut short or corrupt (found while scanning).
    tail_error: Option<(usize, u64, String, String)>,
    /// End of the frame region (start of the index, or the file length when scanned).
    frame_end: u64,
    /// Format version of the file (1 to 4).
    version: u32,
    buf: Vec<u8>,
    decoder: v2::Decoder,
}

fn u64_at(b: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(b[at..at + 8].try_into().expect("8 bytes"))
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(b[at..at + 4].try_into().expect("4 bytes"))
}

fn f64_at(b: &[u8], at: usize) -> f64 {
    f64::from_bits(u64_at(b, at))
}

/// Checks a frame header `h` (at least [`FRAME_HEADER_LEN`] bytes) of a frame of format
/// `version` with `remaining` bytes from its start to the end of the frame region. Returns the
/// frame length, or (field, message).
fn check_header(version: u32, h: &[u8], remaining: u64) -> Result<u64, (&'static str, String)> {
    let len = u64_at(h, 0);
    let (np, nc, nw) = (u64_at(h, 24), u64_at(h, 32), u64_at(h, 40));
    let opt = u32_at(h, 48);
    let box_flags = u32_at(h, 52);
    if opt & !bits::ALL != 0 {
        return Err((
            "optional",
            format!("unknown optional-array bits {:#x}", opt & !bits::ALL),
        ));
    }
    if box_flags & !0xf != 0 {
        return Err(("box_flags", format!("unknown box flag bits {:#x}", box_flags & !0xf)));
    }
    if box_flags & 1 == 0 && box_flags != 0 {
        return Err(("box_flags", "periodic flags set without a box".into()));
    }
    let least = FRAME_HEADER_LEN + if version >= 4 { FRAME_CHECKSUM_LEN } else { 0 };
    if len < least {
        return Err((
            "length",
            format!("frame length {len} is shorter than the {least}-byte frame header and checksum"),
        ));
    }
    if version == 1 {
        v1::check_counts(h)?;
    } else {
        v2::check_counts(h)?;
    }
    if len > remaining {
        return Err((
            "length",
            format!("frame of {len} bytes ({np} particles, {nc} pairs, {nw} walls), but only {remaining} bytes remain"),
        ));
    }
    Ok(len)
}

impl BinaryFrames {
    /// Opens `path`: checks the file header, then reads the index through the footer, or,
    /// when there is no valid footer, scans the frame headers from the start.
    pub fn open(path: &Path) -> Result<Self, IoError> {
        let io = |e| IoError::io(path, None, e);
        let mut file = File::open(path).map_err(io)?;
        let file_len = file.metadata().map_err(io)?.len();
        let mut head = [0u8; FILE_HEADER_LEN as usize];
        if file_len < FILE_HEADER_LEN {
            return Err(err(
                path,
                None,
                0,
                "header",
                format!("file of {file_len} bytes is shorter than the {FILE_HEADER_LEN}-byte header"),
            ));
        }
        file.read_exact(&mut head).map_err(io)?;
        if head[0..4] != MAGIC {
            return Err(err(
                path,
                None,
                0,
                "magic",
                format!("expected \"GFBF\", found {:?}", String::from_utf8_lossy(&head[0..4])),
            ));
        }
        let version = u32_at(&head, 4);
        if !VERSIONS_READ.contains(&version) {
            return Err(err(
                path,
                None,
                4,
                "version",
                format!("version {version} is not supported (this reader reads versions 1 to 4)"),
            ));
        }
        let mut me = BinaryFrames {
            path: path.to_path_buf(),
            file,
            offsets: Vec::new(),
            scanned: false,
            tail_error: None,
            frame_end: file_len,
            version,
            buf: Vec::new(),
            decoder: v2::Decoder::default(),
        };
        if !me.read_index(file_len)? {
            me.scan(file_len)?;
        }
        Ok(me)
    }

    /// Reads the index through the footer; false when there is no valid footer.
    fn read_index(&mut self, file_len: u64) -> Result<bool, IoError> {
        let io = |e| IoError::io(&self.path, None, e);
        if file_len < FILE_HEADER_LEN + FOOTER_LEN {
            return Ok(false);
        }
        let mut foot = [0u8; FOOTER_LEN as usize];
        self.file.seek(SeekFrom::Start(file_len - FOOTER_LEN)).map_err(io)?;
        self.file.read_exact(&mut foot).map_err(io)?;
        if foot[16..24] != FOOTER_MAGIC {
            return Ok(false);
        }
        let index_at = u64_at(&foot, 0);
        let n = u64_at(&foot, 8);
        let index_len = n.checked_mul(8);
        let ok = index_at >= FILE_HEADER_LEN
            && index_len.and_then(|l| l.checked_add(index_at)) == Some(file_len - FOOTER_LEN);
        if !ok {
            return Err(err(
                &self.path,
                None,
                file_len - FOOTER_LEN,
                "footer",
                format!("index at byte {index_at} with {n} frames does not fit a file of {file_len} bytes"),
            ));
        }
        let mut raw = vec![0u8; (8 * n) as usize];
        self.file.seek(SeekFrom::Start(index_at)).map_err(io)?;
        self.file.read_exact(&mut raw).map_err(io)?;
        let offsets: Vec<u64> = raw
            .chunks_exact(8)
            .map(|c| u64::from_le_bytes(c.try_into().expect("8 bytes")))
            .collect();
        let mut prev = FILE_HEADER_LEN;
        for (k, &o) in offsets.iter().enumerate() {
            if o < prev || o.saturating_add(FRAME_HEADER_LEN) > index_at {
                return Err(err(
                    &self.path,
                    Some(k),
                    index_at + 8 * k as u64,
                    "index",
                    format!("frame offset {o} is outside the frame region {prev}..{index_at}"),
                ));
            }
            prev = o + FRAME_HEADER_LEN;
        }
        self.offsets = offsets;
        self.frame_end = index_at;
        Ok(true)
    }

    /// Finds the frames by reading their headers one after the other.
    fn scan(&mut self, file_len: u64) -> Result<(), IoError> {
        self.scanned = true;
        self.frame_end = file_len;
        let mut at = FILE_HEADER_LEN;
        let mut h = [0u8; FRAME_HEADER_LEN as usize];
        while at < file_len {
            let k = self.offsets.len();
            let remaining = file_len - at;
            if remaining < FRAME_HEADER_LEN {
                self.tail_error = Some((
                    k,
                    at,
                    "header".into(),
                    format!("file ends {remaining} bytes into the {FRAME_HEADER_LEN}-byte frame header"),
                ));
                break;
            }
            self.file
                .seek(SeekFrom::Start(at))
                .map_err(|e| IoError::io(&self.path, None, e))?;
            self.file
                .read_exact(&mut h)
                .map_err(|e| IoError::io(&self.path, None, e))?;
            match check_header(self.version, &h, remaining) {
                Ok(len) => {
                    self.offsets.push(at);
                    at += len;
                }
                Err((field, message)) => {
                    self.tail_error = Some((k, at, field.into(), message));
                    break;
                }
            }
        }
        Ok(())
    }

    /// Format version of the file (1 to 4).
    pub fn version(&self) -> u32 {
        self.version
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Number of complete frames.
    pub fn len(&self) -> usize {
        self.offsets.len()
    }

    /// True when the file has no complete frame.
    pub fn is_empty(&self) -> bool {
        self.offsets.is_empty()
    }

    /// True when the file had no footer (an interrupted run) and the frames were found by
    /// scanning their headers.
    pub fn was_scanned(&self) -> bool {
        self.scanned
    }

    /// The error of a cut-short or corrupt frame after the complete ones, when scanning found one.
    pub fn tail_error(&self) -> Option<IoError> {
        self.tail_error
            .as_ref()
            .map(|(k, at, field, m)| err(&self.path, Some(*k), *at, field, m.clone()))
    }

    /// Byte offset of frame `k`.
    pub fn offset(&self, k: usize) -> Option<u64> {
        self.offsets.get(k).copied()
    }

    /// The time of frame `k` from its header alone (one seek and one frame header read,
    /// nothing decoded), so that a reader of one time window finds its frames without
    /// reading the others.
    pub fn time(&mut self, k: usize) -> Result<f64, IoError> {
        let (h, _, _) = self.read_header(k)?;
        Ok(f64_at(&h, 16))
    }

    /// Frame `k`'s header, checked, with its offset and its length from the header.
    fn read_header(&mut self, k: usize) -> Result<([u8; FRAME_HEADER_LEN as usize], u64, u64), IoError> {
        let Some(&at) = self.offsets.get(k) else {
            return Err(err(
                &self.path,
                Some(k),
                self.frame_end,
                "frame",
                format!("no frame {k}: the file has {} frames", self.offsets.len()),
            ));
        };
        let io = |e| IoError::io(&self.path, None, e);
        let end = self.offsets.get(k + 1).copied().unwrap_or(self.frame_end);
        let mut h = [0u8; FRAME_HEADER_LEN as usize];
        self.file.seek(SeekFrom::Start(at)).map_err(io)?;
        self.file.read_exact(&mut h).map_err(io)?;
        let len = check_header(self.version, &h, end - at).map_err(|(f, m)| err(&self.path, Some(k), at, f, m))?;
        Ok((h, at, len))
    }

    /// Reads frame `k` (one seek), checked like every reader's frames
    /// (`grainfield_core::Frame::validate`).
    pub fn frame(&mut self, k: usize) -> Result<Frame, IoError> {
        let frame = self.decode(k)?;
        crate::frame_check::checked(frame, &self.path, Some(k))
    }

    /// Decodes frame `k` without the value check (the codec's own round trips and old
    /// fixtures; readers use [`Self::frame`]).
    pub fn decode(&mut self, k: usize) -> Result<Frame, IoError> {
        let (h, at, len) = self.read_header(k)?;
        self.buf.resize(len as usize, 0);
        self.buf[..FRAME_HEADER_LEN as usize].copy_from_slice(&h);
        self.file
            .read_exact(&mut self.buf[FRAME_HEADER_LEN as usize..])
            .map_err(|e| IoError::io(&self.path, None, e))?;
        let bytes = if self.version >= 4 {
            unseal(&self.buf).map_err(|(stored, computed)| {
                err(
                    &self.path,
                    Some(k),
                    at + len - FRAME_CHECKSUM_LEN,
                    "checksum",
                    format!("stored CRC-32 {stored:#010x} does not match the frame's bytes ({computed:#010x}): the file is corrupt"),
                )
            })?
        } else {
            &self.buf[..]
        };
        let frame = if self.version == 1 {
            v1::decode(bytes)
        } else {
            v2::decode(bytes, &mut self.decoder, Codecs::of_version(self.version))
        };
        frame.map_err(|(f, o, m)| err(&self.path, Some(k), at + o as u64, f, m))
    }

    /// The frames in order, then the tail error if scanning found one.
    pub fn iter(&mut self) -> Iter<'_> {
        Iter { frames: self, next: 0 }
    }

    /// The frames whose header time lies in `lo..=hi`, in file order, each decoded and
    /// checked only when reached (the others' headers are read, their bodies never); then,
    /// when the range reaches the last complete frame, the error of a cut-short tail, as
    /// [`Self::iter`] ends. For a reader of one time window (docs/mpi.md). With readers
    /// sharing the range (`share`), another reader's frames come as `Ok(None)`, undecoded,
    /// and the tail error goes to the reader of the frame after the last.
    pub fn between(
        mut self,
        lo: f64,
        hi: f64,
        share: RangeShare,
    ) -> Result<impl Iterator<Item = Result<Option<Frame>, IoError>> + Send, IoError> {
        let mut wanted = Vec::new();
        for k in 0..self.len() {
            let t = self.time(k)?;
            if (lo..=hi).contains(&t) {
                wanted.push(k);
            }
        }
        let to_end = wanted.last().is_none_or(|&k| k + 1 == self.len());
        let tail = if to_end && share.takes(wanted.len()) {
            self.tail_error()
        } else {
            None
        };
        let frames = wanted.into_iter().enumerate().map(move |(j, k)| {
            if share.takes(j) {
                self.frame(k).map(Some)
            } else {
                Ok(None)
            }
        });
        Ok(frames.chain(tail.map(Err)))
    }
}

/// Iterator over the frames of a [`BinaryFrames`] borrowed mutably.
#[derive(Debug)]
pub struct Iter<'a> {
    frames: &'a mut BinaryFrames,
    next: usize,
}

impl Iterator for Iter<'_> {
    type Item = Result<Frame, IoError>;

    fn next(&mut self) -> Option<Self::Item> {
        next_frame(self.frames, &mut self.next)
    }
}

/// Owning iterator over the frames of a [`BinaryFrames`].
#[derive(Debug)]
pub struct IntoIter {
    frames: BinaryFrames,
    next: usize,
}

impl Iterator for IntoIter {
    type Item = Result<Frame, IoError>;

    fn next(&mut self) -> Option<Self::Item> {
        next_frame(&mut self.frames, &mut self.next)
    }
}

fn next_frame(f: &mut BinaryFrames, next: &mut usize) -> Option<Result<Frame, IoError>> {
    let k = *next;
    if k == usize::MAX {
        return None;
    }
    if k < f.len() {
        let r = f.frame(k);
        *next = if r.is_ok() { k + 1 } else { usize::MAX };
        return Some(r);
    }
    *next = usize::MAX;
    f.tail_error().map(Err)
}

impl IntoIterator for BinaryFrames {
    type Item = Result<Frame, IoError>;
    type IntoIter = IntoIter;

    fn into_iter(self) -> IntoIter {
        IntoIter { frames: self, next: 0 }
    }
}

#[cfg(test)]
mod seek_tests {
    use super::*;

    // Proves: a frame's time comes from its header alone: it is read for a frame whose body
    // is corrupt (which decoding refuses by its CRC-32), and a frame past the end is an error.
    #[test]
    fn time_from_the_header_alone() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f.gfb");
        let frames: Vec<Frame> = [0.5, 1.5, 2.5]
            .iter()
            .enumerate()
            .map(|(k, &t)| {
                let mut f = Frame {
                    step: k as i64,
                    time: t,
                    ..Frame::default()
                };
                f.particles.push_sphere(1, Vec3::ZERO, Vec3::ZERO, Vec3::ZERO, 0.5, 1.0);
                f
            })
            .collect();
        write_frames(&path, &frames).unwrap();
        let at = BinaryFrames::open(&path).unwrap().offset(1).unwrap();
        let mut bytes = std::fs::read(&path).unwrap();
        bytes[(at + FRAME_HEADER_LEN) as usize] ^= 0xff;
        std::fs::write(&path, bytes).unwrap();
        let mut f = BinaryFrames::open(&path).unwrap();
        assert_eq!(
            [f.time(0).unwrap(), f.time(1).unwrap(), f.time(2).unwrap()],
            [0.5, 1.5, 2.5]
        );
        assert!(f.frame(1).unwrap_err().to_string().contains("CRC-32"));
        assert!(f.time(3).unwrap_err().to_string().contains("no frame 3"));
    }
}
