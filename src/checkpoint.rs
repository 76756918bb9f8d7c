//! Checkpoints: everything a run needs to continue, in a versioned, platform-independent
//! binary file.
//!
//! Layout (all little-endian): the 8-byte magic `DRUMDEM\0`, the format version (`u32`), the
//! payload length (`u64`), the payload, and an FNV-1a 64-bit hash of the payload (`u64`).
//! A file with another magic or version, a length that does not match, or a hash that does
//! not match is refused before anything is loaded, so a truncated or corrupted checkpoint is
//! never half-loaded. [`crate::Simulation::save_checkpoint`] streams the file (through a
//! temporary file and a rename) and [`crate::Simulation::restore_checkpoint`] reads it back
//! as a stream, checking its hash before loading anything, so neither holds a copy of the
//! file in memory.
//!
//! The payload holds the clock, the particles (every per-particle array, in storage order),
//! the neighbour list (pair order and reference positions, so the force sums keep their
//! order), the contact histories, the integrator's history and the state of every attached
//! observer that implements [`crate::Observer::save`]. The initial-state RNG is consumed at
//! build time and holds no state afterwards. A checkpoint is restored into a simulation built
//! from the same scene (same geometry, laws, integrator type, time step and particle count);
//! a mismatch is refused with [`crate::Error::CheckpointMismatch`], naming the setting that
//! differs. [`crate::Simulation::restore_state_from`] continues a checkpoint's state under
//! changed settings.
//!
//! ```
//! use drumdem::prelude::*;
//!
//! let build = || {
//!     SimulationBuilder::new()
//!         .geometry(Drum::capped(0.02, 0.02, rpm(10.0)))
//!         .fill(Fill::lattice(150))
//!         .seed(3)
//!         .threads(1)
//!         .build()
//! };
//! let path = std::env::temp_dir().join(format!("drumdem-doc-{}.ckpt", std::process::id()));
//! let mut a = build()?;
//! a.run_steps(100)?;
//! a.save_checkpoint(&path)?; // through a temporary file and a rename
//! let mut b = build()?;
//! b.restore_checkpoint(&path)?;
//! a.run_steps(100)?;
//! b.run_steps(100)?;
//! assert_eq!(a.state_hash(), b.state_hash()); // the restart is bitwise the same run
//! # std::fs::remove_file(&path)?;
//! # Ok::<(), drumdem::Error>(())
//! ```

use crate::error::{Error, Result};
use crate::math::Vec3;

/// Format version written by this crate. Version 2 added the shell's rotation angle, version 3
/// the particles' species, version 4 the container's angular velocity (after the observers'
/// states: a speed set with `set_drum_speed` is state), version 5 each sphere's clump and the
/// clumps' own state (bodies, orientations, angular momenta, member offsets).
pub const VERSION: u32 = 5;
/// Oldest format version this crate still reads (version 1: the rotation angle is taken as
/// Ω t).
pub const OLDEST_READABLE: u32 = 1;
const MAGIC: &[u8; 8] = b"DRUMDEM\0";

/// FNV-1a, 64 bit.
fn fnv1a(bytes: &[u8]) -> u64 {
    fnv1a_continue(0xcbf2_9ce4_8422_2325, bytes)
}

/// FNV-1a from the state `h` (of the bytes before `bytes`).
fn fnv1a_continue(mut h: u64, bytes: &[u8]) -> u64 {
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Bytes of the frame before the payload: magic, version, payload length.
const HEAD: usize = 20;
/// A spilling writer passes its bytes on to the file in pieces of about this size.
const SPILL_AT: usize = 1 << 20;

/// Little-endian writer of the payload: into memory ([`Writer::default`], framed by
/// [`Writer::finish`]), or through a buffer of about a mebibyte into a file
/// ([`Writer::spilling`], framed by [`Writer::finish_file`]), so that saving a large
/// simulation holds no copy of the file. Both give the same bytes.
#[derive(Debug, Default)]
pub(crate) struct Writer {
    buf: Vec<u8>,
    spill: Option<Spill>,
}

/// Where a spilling [`Writer`] stands: its file, the payload written to it so far (length
/// and running hash) and the first I/O error, reported by [`Writer::finish_file`].
#[derive(Debug)]
struct Spill {
    file: std::fs::File,
    len: u64,
    hash: u64,
    error: Option<std::io::Error>,
}

impl Writer {
    /// A writer that streams the framed file into `file`, which must be empty and at
    /// offset 0 (the frame's head is written last, over the room left for it at the start).
    pub(crate) fn spilling(mut file: std::fs::File) -> std::io::Result<Writer> {
        use std::io::Write;
        file.write_all(&[0u8; HEAD])?;
        let spill = Spill { file, len: 0, hash: fnv1a(&[]), error: None };
        Ok(Writer { buf: Vec::with_capacity(SPILL_AT + 4096), spill: Some(spill) })
    }
    /// Passes the buffer on to the file once it holds a piece's worth (spilling only).
    #[inline]
    fn spill_if_full(&mut self) {
        if self.buf.len() >= SPILL_AT {
            self.spill_now();
        }
    }
    fn spill_now(&mut self) {
        use std::io::Write;
        if let Some(sp) = self.spill.as_mut() {
            sp.len += self.buf.len() as u64;
            sp.hash = fnv1a_continue(sp.hash, &self.buf);
            if sp.error.is_none()
                && let Err(e) = sp.file.write_all(&self.buf)
            {
                sp.error = Some(e);
            }
            self.buf.clear();
        }
    }
    /// Appends a `u64`.
    pub(crate) fn u64(&mut self, v: u64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
        self.spill_if_full();
    }
    /// Appends an `f64` (bit pattern preserved).
    pub(crate) fn f64(&mut self, v: f64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
        self.spill_if_full();
    }
    /// Appends each of `items` with `put`, passing the buffer on to the file every 1024
    /// items (when spilling); returns how many there were.
    fn put_all<T>(&mut self, items: impl IntoIterator<Item = T>, mut put: impl FnMut(&mut Vec<u8>, T)) -> usize {
        let mut count = 0;
        for x in items {
            put(&mut self.buf, x);
            count += 1;
            if count % 1024 == 0 {
                self.spill_if_full();
            }
        }
        self.spill_if_full();
        count
    }
    /// Appends a length-prefixed slice of `f64`.
    pub(crate) fn f64s(&mut self, v: &[f64]) {
        self.u64(v.len() as u64);
        self.put_all(v, |b, x| b.extend_from_slice(&x.to_le_bytes()));
    }
    /// Appends a length-prefixed slice of vectors.
    pub(crate) fn vecs(&mut self, v: &[Vec3]) {
        self.vecs_from(v.len(), v.iter().copied());
    }
    /// Appends `len` vectors from `items` with their length, as [`Self::vecs`] of them
    /// collected would (without collecting them). Panics if `items` yields another number.
    pub(crate) fn vecs_from(&mut self, len: usize, items: impl Iterator<Item = Vec3>) {
        self.u64(len as u64);
        let count =
            self.put_all(items, |b, x| [x.x, x.y, x.z].iter().for_each(|c| b.extend_from_slice(&c.to_le_bytes())));
        assert_eq!(count, len, "vecs_from: the length given and the items differ");
    }
    /// Appends the contact histories `items` as one length-prefixed slice of `f64`, as
    /// [`Self::f64s`] of their values stored one after another would (without storing
    /// them all first).
    pub(crate) fn histories<H: HistoryData>(&mut self, items: &[H]) {
        self.u64((items.len() * H::LEN) as u64);
        let mut one = Vec::with_capacity(H::LEN);
        self.put_all(items, |b, h| {
            one.clear();
            h.store(&mut one);
            debug_assert_eq!(one.len(), H::LEN, "HistoryData::store wrote other than LEN values");
            one.iter().for_each(|x| b.extend_from_slice(&x.to_le_bytes()));
        });
    }
    /// Appends a length-prefixed slice of `u32`.
    pub(crate) fn u32s(&mut self, v: &[u32]) {
        self.u32s_from(v.len(), v.iter().copied());
    }
    /// Appends `len` values from `items` with their length, as [`Self::u32s`] of them
    /// collected would. Panics if `items` yields another number.
    pub(crate) fn u32s_from(&mut self, len: usize, items: impl Iterator<Item = u32>) {
        self.u64(len as u64);
        let count = self.put_all(items, |b, x| b.extend_from_slice(&x.to_le_bytes()));
        assert_eq!(count, len, "u32s_from: the length given and the items differ");
    }
    /// Appends a length-prefixed slice of `i32`.
    pub(crate) fn i32s(&mut self, v: &[i32]) {
        self.u64(v.len() as u64);
        self.put_all(v, |b, x| b.extend_from_slice(&x.to_le_bytes()));
    }
    /// Appends a length-prefixed byte string.
    pub(crate) fn bytes(&mut self, v: &[u8]) {
        self.u64(v.len() as u64);
        for x in v.chunks(SPILL_AT) {
            self.buf.extend_from_slice(x);
            self.spill_if_full();
        }
    }
    /// The framed file contents: magic, version, length, payload, hash.
    ///
    /// Panics on a spilling writer (use [`Self::finish_file`]).
    pub(crate) fn finish(self) -> Vec<u8> {
        self.finish_as(VERSION)
    }
    /// Frames the payload under another format version (for compatibility tests).
    ///
    /// The frame is added around the payload in place (the payload is not copied into a
    /// second buffer), so writing a checkpoint of a large simulation holds the file's bytes
    /// once.
    pub(crate) fn finish_as(self, version: u32) -> Vec<u8> {
        assert!(self.spill.is_none(), "a spilling writer is finished with finish_file");
        let mut out = self.buf;
        let (len, hash) = (out.len() as u64, fnv1a(&out));
        out.reserve_exact(HEAD + 8);
        out.splice(0..0, head(version, len));
        out.extend_from_slice(&hash.to_le_bytes());
        out
    }
    /// Ends a spilling writer: the rest of the payload and its hash, then the frame's head
    /// over the room left at the start. Returns the first I/O error, if any.
    pub(crate) fn finish_file(mut self) -> std::io::Result<()> {
        use std::io::{Seek, SeekFrom, Write};
        self.spill_now();
        let Spill { mut file, len, hash, error } = self.spill.take().expect("finish_file of a spilling writer");
        if let Some(e) = error {
            return Err(e);
        }
        file.write_all(&hash.to_le_bytes())?;
        file.seek(SeekFrom::Start(0))?;
        file.write_all(&head(VERSION, len))
    }
}

/// The frame's head: magic, format version, payload length.
fn head(version: u32, len: u64) -> [u8; HEAD] {
    let mut head = [0u8; HEAD];
    head[..8].copy_from_slice(MAGIC);
    head[8..12].copy_from_slice(&version.to_le_bytes());
    head[12..].copy_from_slice(&len.to_le_bytes());
    head
}

fn bad(reason: impl Into<String>) -> Error {
    Error::Checkpoint { reason: reason.into() }
}

/// The payload of a framed file (no checks), for compatibility tests.
#[cfg(test)]
pub(crate) fn payload(file: &[u8]) -> &[u8] {
    &file[20..file.len() - 8]
}

/// Wraps raw payload bytes in a [`Writer`] (for compatibility tests).
#[cfg(test)]
pub(crate) fn writer_from(payload: &[u8]) -> Writer {
    Writer { buf: payload.to_vec(), spill: None }
}

/// Little-endian reader of a verified payload: in memory ([`Reader::open`]), or streamed
/// from a file ([`Reader::open_file`]) so that restoring a large simulation holds no copy of
/// the file. Both check the whole frame (magic, version, length, hash) before the first
/// value is read.
#[derive(Debug)]
pub(crate) struct Reader<'a> {
    src: Source<'a>,
    /// Payload bytes, and those read so far.
    len: usize,
    at: usize,
    version: u32,
}

#[derive(Debug)]
enum Source<'a> {
    Slice(&'a [u8]),
    /// A file read a second time (the first read verified its hash), the payload's hash
    /// and that of the bytes read so far (compared by [`Reader::done`]: the file must not
    /// change between the two reads).
    File {
        file: std::io::BufReader<std::fs::File>,
        path: std::path::PathBuf,
        hash: u64,
        running: u64,
    },
}

/// Bytes a streaming [`Reader`] reads at a time.
const READ_PIECE: usize = 1 << 16;

/// Checks the frame's head: magic, a readable version, a payload length matching the file
/// size. Returns (version, payload length).
fn check_head(head: &[u8], file_len: u64) -> Result<(u32, usize)> {
    if file_len < (HEAD + 8) as u64 || &head[..8] != MAGIC {
        return Err(bad("not a drumdem checkpoint (bad magic)"));
    }
    let version = u32::from_le_bytes(head[8..12].try_into().expect("4 bytes"));
    if !(OLDEST_READABLE..=VERSION).contains(&version) {
        return Err(bad(format!("format version {version}, this build reads versions {OLDEST_READABLE} to {VERSION}")));
    }
    let len = u64::from_le_bytes(head[12..20].try_into().expect("8 bytes"));
    if len.checked_add((HEAD + 8) as u64) != Some(file_len) {
        return Err(bad(format!("truncated or padded: payload of {len} bytes in a file of {file_len} bytes")));
    }
    let len = usize::try_from(len).map_err(|_| bad(format!("payload of {len} bytes")))?;
    Ok((version, len))
}

impl<'a> Reader<'a> {
    /// Checks the framing (magic, version, length, hash) and returns a reader of the payload.
    pub(crate) fn open(file: &'a [u8]) -> Result<Self> {
        let (version, len) = check_head(&file[..file.len().min(HEAD)], file.len() as u64)?;
        let payload = &file[HEAD..HEAD + len];
        let hash = u64::from_le_bytes(file[HEAD + len..].try_into().expect("8 bytes"));
        if fnv1a(payload) != hash {
            return Err(bad("corrupted: the payload hash does not match"));
        }
        Ok(Reader { src: Source::Slice(payload), len, at: 0, version })
    }
}

impl Reader<'static> {
    /// As [`Reader::open`] for the file at `path`, read twice through a small buffer: once
    /// to check its frame and hash, then value by value (the second read is hashed too,
    /// and [`Self::done`] fails if the file changed in between).
    pub(crate) fn open_file(path: &std::path::Path) -> Result<Self> {
        use std::io::{Read, Seek, SeekFrom};
        let io = |e| Error::io(path, e);
        let mut file = std::fs::File::open(path).map_err(io)?;
        let file_len = file.metadata().map_err(io)?.len();
        let mut head = [0u8; HEAD];
        let got = read_full(&mut file, &mut head).map_err(io)?;
        let (version, len) = check_head(&head[..got], file_len)?;
        let mut r = std::io::BufReader::with_capacity(READ_PIECE, file);
        let (mut h, mut left, mut piece) = (fnv1a(&[]), len, vec![0u8; READ_PIECE]);
        while left > 0 {
            let k = left.min(READ_PIECE);
            r.read_exact(&mut piece[..k]).map_err(io)?;
            h = fnv1a_continue(h, &piece[..k]);
            left -= k;
        }
        let mut tail = [0u8; 8];
        r.read_exact(&mut tail).map_err(io)?;
        if h != u64::from_le_bytes(tail) {
            return Err(bad("corrupted: the payload hash does not match"));
        }
        r.seek(SeekFrom::Start(HEAD as u64)).map_err(io)?;
        let src = Source::File { file: r, path: path.to_path_buf(), hash: h, running: fnv1a(&[]) };
        Ok(Reader { src, len, at: 0, version })
    }
}

/// Reads into `buf` until it is full or the file ends; returns the bytes read.
fn read_full(f: &mut impl std::io::Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut got = 0;
    while got < buf.len() {
        match f.read(&mut buf[got..]) {
            Ok(0) => break,
            Ok(k) => got += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(got)
}

impl Reader<'_> {
    /// The format version of the file being read.
    pub(crate) fn version(&self) -> u32 {
        self.version
    }
    /// Fills `out` with the next payload bytes.
    fn fill(&mut self, out: &mut [u8]) -> Result<()> {
        let n = out.len();
        if n > self.len - self.at {
            return Err(bad("payload ends early"));
        }
        match &mut self.src {
            Source::Slice(buf) => out.copy_from_slice(&buf[self.at..self.at + n]),
            Source::File { file, path, running, .. } => {
                std::io::Read::read_exact(file, out).map_err(|e| Error::io(path.as_path(), e))?;
                *running = fnv1a_continue(*running, out);
            }
        }
        self.at += n;
        Ok(())
    }
    /// `n` values of `W` bytes each, decoded by `f`, read a piece at a time.
    fn array<T, const W: usize>(&mut self, n: usize, f: impl Fn([u8; W]) -> T) -> Result<Vec<T>> {
        if n.checked_mul(W).is_none_or(|b| b > self.len - self.at) {
            return Err(bad("payload ends early"));
        }
        let mut out = Vec::with_capacity(n);
        let mut piece = vec![0u8; READ_PIECE.min(n * W).max(W)];
        let per = piece.len() / W;
        let mut left = n;
        while left > 0 {
            let k = left.min(per);
            self.fill(&mut piece[..k * W])?;
            out.extend(piece[..k * W].chunks_exact(W).map(|c| f(c.try_into().expect("W bytes"))));
            left -= k;
        }
        Ok(out)
    }
    /// Reads a `u64`.
    pub(crate) fn u64(&mut self) -> Result<u64> {
        let mut b = [0u8; 8];
        self.fill(&mut b)?;
        Ok(u64::from_le_bytes(b))
    }
    /// Reads an `f64`.
    pub(crate) fn f64(&mut self) -> Result<f64> {
        Ok(f64::from_bits(self.u64()?))
    }
    fn len(&mut self, expect: Option<usize>, what: &str) -> Result<usize> {
        let n = self.u64()? as usize;
        if let Some(e) = expect
            && e != n
        {
            return Err(bad(format!("{what}: {n} entries, the simulation has {e}")));
        }
        if n > self.len {
            return Err(bad(format!("{what}: impossible length {n}")));
        }
        Ok(n)
    }
    /// Reads a length-prefixed `f64` slice, checking its length when `expect` is given.
    pub(crate) fn f64s(&mut self, expect: Option<usize>, what: &str) -> Result<Vec<f64>> {
        let n = self.len(expect, what)?;
        self.array(n, f64::from_le_bytes)
    }
    /// Reads a length-prefixed vector slice.
    pub(crate) fn vecs(&mut self, expect: Option<usize>, what: &str) -> Result<Vec<Vec3>> {
        let n = self.len(expect, what)?;
        let c = |b: &[u8]| f64::from_le_bytes(b.try_into().expect("8 bytes"));
        self.array(n, |b: [u8; 24]| Vec3::new(c(&b[..8]), c(&b[8..16]), c(&b[16..])))
    }
    /// Reads a length-prefixed `u32` slice.
    pub(crate) fn u32s(&mut self, expect: Option<usize>, what: &str) -> Result<Vec<u32>> {
        let n = self.len(expect, what)?;
        self.array(n, u32::from_le_bytes)
    }
    /// Reads a length-prefixed `i32` slice.
    pub(crate) fn i32s(&mut self, expect: Option<usize>, what: &str) -> Result<Vec<i32>> {
        let n = self.len(expect, what)?;
        self.array(n, i32::from_le_bytes)
    }
    /// Reads a length-prefixed byte string.
    pub(crate) fn bytes(&mut self) -> Result<Vec<u8>> {
        let n = self.len(None, "bytes")?;
        self.array(n, |b: [u8; 1]| b[0])
    }
    /// Fails unless the whole payload was read (and, from a file, unless the bytes read are
    /// those whose hash was checked when it was opened).
    pub(crate) fn done(&self) -> Result<()> {
        if self.at != self.len {
            return Err(bad("payload has trailing data"));
        }
        match &self.src {
            Source::File { hash, running, .. } if hash != running => {
                Err(bad("the file changed while it was being read"))
            }
            _ => Ok(()),
        }
    }
}

/// Where an [`crate::Integrator`] writes its per-particle history in a checkpoint
/// ([`crate::Integrator::save`]): numbers and arrays, in the order its `load` reads them.
#[derive(Debug)]
pub struct StateWriter<'a>(pub(crate) &'a mut Writer);

impl StateWriter<'_> {
    /// Writes one unsigned integer.
    pub fn u64(&mut self, v: u64) {
        self.0.u64(v)
    }
    /// Writes one number.
    pub fn f64(&mut self, v: f64) {
        self.0.f64(v)
    }
    /// Writes an array of numbers (with its length).
    pub fn f64s(&mut self, v: &[f64]) {
        self.0.f64s(v)
    }
    /// Writes an array of vectors (with its length).
    pub fn vecs(&mut self, v: &[Vec3]) {
        self.0.vecs(v)
    }
}

/// Where an [`crate::Integrator`] reads back what its [`crate::Integrator::save`] wrote
/// ([`crate::Integrator::load`]). Every read fails with [`crate::Error::Checkpoint`] past
/// the end of the data or on a length other than the one expected.
#[derive(Debug)]
pub struct StateReader<'a, 'b>(pub(crate) &'a mut Reader<'b>);

impl StateReader<'_, '_> {
    /// Reads one unsigned integer.
    pub fn u64(&mut self) -> Result<u64> {
        self.0.u64()
    }
    /// Reads one number.
    pub fn f64(&mut self) -> Result<f64> {
        self.0.f64()
    }
    /// Reads an array of numbers, of `expect` values when given; `what` names it in errors.
    pub fn f64s(&mut self, expect: Option<usize>, what: &str) -> Result<Vec<f64>> {
        self.0.f64s(expect, what)
    }
    /// Reads an array of vectors, of `expect` values when given; `what` names it in errors.
    pub fn vecs(&mut self, expect: Option<usize>, what: &str) -> Result<Vec<Vec3>> {
        self.0.vecs(expect, what)
    }
}

/// Per-contact history that can be stored in a checkpoint as a fixed number of `f64`.
///
/// A pair's history belongs to the pair's first particle i (the engine evaluates the pair
/// with d = x_i − x_j, and a tangential spring is the integral of i's velocity relative to
/// j); [`reversed`](Self::reversed) gives the same contact's history seen from j, which the
/// neighbour list stores when a rebuild puts j first.
pub trait HistoryData: Sized {
    /// Number of `f64` per contact.
    const LEN: usize;
    /// Appends the history's values.
    fn store(&self, out: &mut Vec<f64>);
    /// Rebuilds a history from `LEN` values.
    fn load(values: &[f64]) -> Self;
    /// The same contact's history seen from the other particle: a spring or any other
    /// vector that is odd under the exchange of i and j changes sign; a scalar that is
    /// not (an accumulated normal work, say) stays.
    fn reversed(&self) -> Self;
}

impl HistoryData for Vec3 {
    const LEN: usize = 3;
    fn store(&self, out: &mut Vec<f64>) {
        out.extend_from_slice(&[self.x, self.y, self.z]);
    }
    fn load(v: &[f64]) -> Self {
        Vec3::new(v[0], v[1], v[2])
    }
    /// A spring: −s.
    fn reversed(&self) -> Self {
        -*self
    }
}

/// A pair of histories (a law wrapped by another, as rolling resistance wraps its law): the
/// first one's values, then the second's.
impl<A: HistoryData, B: HistoryData> HistoryData for (A, B) {
    const LEN: usize = A::LEN + B::LEN;
    fn store(&self, out: &mut Vec<f64>) {
        self.0.store(out);
        self.1.store(out);
    }
    fn load(v: &[f64]) -> Self {
        (A::load(&v[..A::LEN]), B::load(&v[A::LEN..A::LEN + B::LEN]))
    }
    fn reversed(&self) -> Self {
        (self.0.reversed(), self.1.reversed())
    }
}

/// Three histories (a composed law: spring, rolling part, adhesion part), in order.
impl<A: HistoryData, B: HistoryData, C: HistoryData> HistoryData for (A, B, C) {
    const LEN: usize = A::LEN + B::LEN + C::LEN;
    fn store(&self, out: &mut Vec<f64>) {
        self.0.store(out);
        self.1.store(out);
        self.2.store(out);
    }
    fn load(v: &[f64]) -> Self {
        let (a, b) = (A::LEN, A::LEN + B::LEN);
        (A::load(&v[..a]), B::load(&v[a..b]), C::load(&v[b..b + C::LEN]))
    }
    fn reversed(&self) -> Self {
        (self.0.reversed(), self.1.reversed(), self.2.reversed())
    }
}

impl HistoryData for () {
    const LEN: usize = 0;
    fn store(&self, _: &mut Vec<f64>) {}
    fn load(_: &[f64]) -> Self {}
    fn reversed(&self) -> Self {}
}

#[cfg(test)]
mod tests;
