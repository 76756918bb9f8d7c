//! Tests of `checkpoint`.

use super::*;

#[test]
fn framing_rejects_damage() {
    let mut w = Writer::default();
    w.f64s(&[1.0, 2.0]);
    let file = w.finish();
    let mut r = Reader::open(&file).unwrap();
    assert_eq!(r.f64s(Some(2), "x").unwrap(), vec![1.0, 2.0]);
    r.done().unwrap();
    assert!(Reader::open(&file[..file.len() - 1]).is_err());
    let mut flipped = file.clone();
    flipped[25] ^= 1;
    assert!(Reader::open(&flipped).unwrap_err().to_string().contains("corrupted"));
    let mut version = file.clone();
    version[8] = 9;
    assert!(Reader::open(&version).unwrap_err().to_string().contains("version 9,"));
}

/// Writes the same mixed payload with `w` (several spill pieces' worth).
fn fill(w: &mut Writer) {
    let n = 70_000;
    w.bytes(b"fingerprint");
    w.u64(7);
    w.f64(-0.0);
    let v: Vec<Vec3> = (0..n).map(|k| Vec3::new(k as f64, -(k as f64) * 0.5, 1.0 / (k + 1) as f64)).collect();
    w.vecs(&v);
    w.vecs_from(2 * n, v.iter().flat_map(|x| [*x, -*x]));
    w.f64s(&(0..n).map(|k| (k as f64).sqrt()).collect::<Vec<_>>());
    w.u32s(&(0..n as u32).collect::<Vec<_>>());
    w.u32s_from(n, (0..n as u32).map(|k| k ^ 0x55));
    w.i32s(&(0..n as i32).map(|k| -k).collect::<Vec<_>>());
    w.histories(&v);
    w.histories(&[(); 5]);
    w.bytes(&vec![0xab; 3 * SPILL_AT + 17]);
}

#[test]
fn a_spilled_file_has_the_bytes_of_one_built_in_memory() {
    let mut mem = Writer::default();
    fill(&mut mem);
    let mem = mem.finish();
    assert!(mem.len() > 4 * SPILL_AT, "the payload spans several pieces");
    let path = std::env::temp_dir().join(format!("drumdem-spill-{}.bin", std::process::id()));
    let file = std::fs::OpenOptions::new().read(true).write(true).create(true).truncate(true).open(&path).unwrap();
    let mut w = Writer::spilling(file).unwrap();
    fill(&mut w);
    assert!(w.buf.len() < SPILL_AT, "the spilling writer holds less than a piece");
    w.finish_file().unwrap();
    let spilled = std::fs::read(&path).unwrap();
    std::fs::remove_file(&path).unwrap();
    assert!(spilled == mem, "spilled file differs from the in-memory one");
    Reader::open(&spilled).unwrap();
}

#[test]
fn histories_are_the_stored_values_in_order() {
    let h = [Vec3::new(1.0, 2.0, 3.0), Vec3::new(4.0, 5.0, 6.0)];
    let (mut a, mut b) = (Writer::default(), Writer::default());
    a.histories(&h);
    let mut flat = Vec::new();
    h.iter().for_each(|x| x.store(&mut flat));
    b.f64s(&flat);
    assert_eq!(a.finish(), b.finish());
}

#[test]
fn a_file_that_cannot_be_written_is_an_error_not_a_panic() {
    let path = std::env::temp_dir().join(format!("drumdem-spill-ro-{}.bin", std::process::id()));
    std::fs::write(&path, b"").unwrap();
    let read_only = std::fs::File::open(&path).unwrap();
    assert!(Writer::spilling(read_only).is_err());
    std::fs::remove_file(&path).unwrap();
}

/// Reads back what [`fill`] wrote, checking every value.
fn check(r: &mut Reader<'_>) {
    let n = 70_000;
    assert_eq!(r.bytes().unwrap(), b"fingerprint");
    assert_eq!(r.u64().unwrap(), 7);
    assert_eq!(r.f64().unwrap().to_bits(), (-0.0f64).to_bits());
    let v: Vec<Vec3> = (0..n).map(|k| Vec3::new(k as f64, -(k as f64) * 0.5, 1.0 / (k + 1) as f64)).collect();
    assert_eq!(r.vecs(Some(n), "v").unwrap(), v);
    let pm: Vec<Vec3> = v.iter().flat_map(|x| [*x, -*x]).collect();
    assert_eq!(r.vecs(None, "pm").unwrap(), pm);
    assert_eq!(r.f64s(Some(n), "f").unwrap(), (0..n).map(|k| (k as f64).sqrt()).collect::<Vec<_>>());
    assert_eq!(r.u32s(Some(n), "u").unwrap(), (0..n as u32).collect::<Vec<_>>());
    assert_eq!(r.u32s(Some(n), "u").unwrap(), (0..n as u32).map(|k| k ^ 0x55).collect::<Vec<_>>());
    assert_eq!(r.i32s(Some(n), "i").unwrap(), (0..n as i32).map(|k| -k).collect::<Vec<_>>());
    let flat: Vec<f64> = v.iter().flat_map(|x| [x.x, x.y, x.z]).collect();
    assert_eq!(r.f64s(Some(3 * n), "h").unwrap(), flat);
    assert_eq!(r.f64s(Some(0), "unit").unwrap(), Vec::<f64>::new());
    assert_eq!(r.bytes().unwrap(), vec![0xab; 3 * SPILL_AT + 17]);
    r.done().unwrap();
}

#[test]
fn a_file_read_as_a_stream_gives_the_values_written_and_refuses_damage() {
    let mut mem = Writer::default();
    fill(&mut mem);
    let mem = mem.finish();
    check(&mut Reader::open(&mem).unwrap());
    let path = std::env::temp_dir().join(format!("drumdem-stream-read-{}.bin", std::process::id()));
    std::fs::write(&path, &mem).unwrap();
    let mut r = Reader::open_file(&path).unwrap();
    check(&mut r);
    let damaged = |bytes: &[u8]| {
        std::fs::write(&path, bytes).unwrap();
        Reader::open_file(&path).unwrap_err().to_string()
    };
    let mut flipped = mem.clone();
    flipped[mem.len() / 2] ^= 1;
    assert!(damaged(&flipped).contains("corrupted"));
    assert!(damaged(&mem[..mem.len() - 1]).contains("truncated"));
    assert!(damaged(&mem[..10]).contains("bad magic"));
    let mut version = mem.clone();
    version[8] = 9;
    assert!(damaged(&version).contains("version 9,"));
    std::fs::remove_file(&path).unwrap();
    let missing = Reader::open_file(&path).unwrap_err();
    assert_eq!(missing.io_kind(), Some(std::io::ErrorKind::NotFound));
}
