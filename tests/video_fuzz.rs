//! Fuzzing every reader with mutated files: real samples (when `../shared/data/cine` exists),
//! files made by the project's writers, and random bytes. Each input must give an error or
//! frames of the announced size and depth, never a panic, and the .cine reader must never ask
//! for more memory than the file could justify. Seeded, so every run tries the same inputs.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use splashlab::video::{self, Frame, VideoFormat, VideoInfo};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

/// Records the largest single allocation made on each thread.
struct Tracking;

thread_local! {
    static LARGEST: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Tracking {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = LARGEST.try_with(|m| m.set(m.get().max(layout.size())));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = LARGEST.try_with(|m| m.set(m.get().max(new_size)));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Tracking = Tracking;

/// Frames read per input at most (the first few and the last).
const FRAMES_PER_INPUT: usize = 4;

#[derive(Default)]
struct Tally {
    inputs: usize,
    rejected: usize,
    accepted: usize,
    frames: usize,
    largest_ratio: f64,
}

/// Open `path` with `video::open`, read a few frames, check what comes back. Returns the
/// largest allocation made.
fn exercise(path: &Path, tally: &mut Tally) -> usize {
    LARGEST.with(|m| m.set(0));
    let result = catch_unwind(AssertUnwindSafe(|| -> splashlab::Result<usize> {
        let mut src = video::open(path)?;
        let info = src.info().clone();
        let n = src.len();
        let mut picks: Vec<usize> = (0..n.min(FRAMES_PER_INPUT - 1)).collect();
        if n > 0 {
            picks.push(n - 1);
        }
        let mut frames = 0;
        for k in picks {
            let f: Frame = src.read_frame(k)?;
            assert_eq!(f.dimensions(), (info.width, info.height), "{}: frame {k} size", path.display());
            let max = info.max_value();
            assert!(f.as_raw().iter().all(|&v| v as u32 <= max), "{}: frame {k} above {max}", path.display());
            assert!(src.frame_time_s(k).is_finite());
            frames += 1;
        }
        Ok(frames)
    }));
    tally.inputs += 1;
    match result {
        Err(_) => panic!("reader panicked on {}", path.display()),
        Ok(Err(e)) => {
            let msg = e.to_string();
            assert!(!msg.is_empty());
            tally.rejected += 1;
        }
        Ok(Ok(frames)) => {
            tally.accepted += 1;
            tally.frames += frames;
        }
    }
    LARGEST.with(|m| m.get())
}

/// A mutated copy of `base`: byte flips, extreme 32-bit values at header positions, or a cut.
fn mutate(base: &[u8], rng: &mut ChaCha8Rng, header_bytes: usize) -> Vec<u8> {
    let mut b = base.to_vec();
    match rng.random_range(0..4) {
        0 => {
            for _ in 0..rng.random_range(1..8) {
                let i = rng.random_range(0..b.len().min(header_bytes).max(1));
                b[i] ^= 1 << rng.random_range(0..8);
            }
        }
        1 => {
            let i = rng.random_range(0..b.len().min(header_bytes).saturating_sub(4).max(1));
            let v = match rng.random_range(0..5) {
                0 => 0,
                1 => u32::MAX,
                2 => base.len() as u32,
                3 => i32::MAX as u32 + 1,
                _ => rng.random(),
            };
            if i + 4 <= b.len() {
                b[i..i + 4].copy_from_slice(&v.to_le_bytes());
            }
        }
        2 => {
            let cut = rng.random_range(0..b.len());
            b.truncate(cut);
        }
        _ => {
            for _ in 0..rng.random_range(1..64) {
                let i = rng.random_range(0..b.len());
                b[i] = rng.random();
            }
        }
    }
    b
}

fn shared_samples() -> Vec<PathBuf> {
    let d = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data/cine");
    let names = ["8bpp.cine", "12bpp.cine", "packed_10.cine", "dt_test.cine"];
    let found: Vec<PathBuf> = names.iter().map(|n| d.join(n)).filter(|p| p.is_file()).collect();
    if found.is_empty() {
        eprintln!("note: {} is absent; fuzzing project-made files and random bytes only", d.display());
    }
    found
}

fn project_video(dir: &Path, name: &str, format: VideoFormat, bits: u32, seed: u64) -> PathBuf {
    let mut info = VideoInfo::new("fuzz", "memory", 19, 11, bits);
    info.frame_count = 3;
    info.fps = Some(500.0);
    info.first_frame_number = -1;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let max = info.max_value() as u16;
    let frames: Vec<Frame> =
        (0..3).map(|_| Frame::from_fn(19, 11, |_, _| image::Luma([rng.random_range(0..=max)]))).collect();
    let p = dir.join(name);
    video::write_video(&p, format, &info, frames).unwrap();
    p
}

fn report(reader: &str, t: &Tally, allocation_note: &str) {
    eprintln!(
        "{reader}: tried {} inputs: {} rejected with an error, {} accepted ({} frames read){allocation_note}",
        t.inputs, t.rejected, t.accepted, t.frames
    );
}

#[test]
fn cine_reader_survives_mutated_and_random_files() {
    let dir = tempfile::tempdir().unwrap();
    let mut bases = shared_samples();
    bases.push(project_video(dir.path(), "p16.cine", VideoFormat::Cine16, 12, 1));
    bases.push(project_video(dir.path(), "p8.cine", VideoFormat::Cine8, 8, 2));
    bases.push(project_video(dir.path(), "p10.cine", VideoFormat::CinePacked10, 12, 3));
    bases.push(project_video(dir.path(), "p12.cine", VideoFormat::CinePacked12, 12, 4));
    let mut rng = ChaCha8Rng::seed_from_u64(2026);
    let mut t = Tally::default();
    let input = dir.path().join("input.cine");
    // At least 400 mutations in all, whether or not the real samples in ../shared are there.
    let mutations_per_base = 80.max(400usize.div_ceil(bases.len()));
    for base in &bases {
        let bytes = std::fs::read(base).unwrap();
        // Headers, SETUP, tagged blocks and the offsets table sit in the first ~15 kB.
        let header = u32::from_le_bytes(bytes[32..36].try_into().unwrap()) as usize + 64;
        for _ in 0..mutations_per_base {
            let m = mutate(&bytes, &mut rng, header.min(bytes.len()));
            std::fs::write(&input, &m).unwrap();
            let largest = exercise(&input, &mut t);
            // Besides a fixed few kilobytes, nothing may exceed what the file could justify:
            // a frame of u16 is at most twice the bytes it came from (8-bit), offsets and
            // times at most the file's size.
            let ratio = largest as f64 / m.len().max(1) as f64;
            assert!(
                largest <= 2 * m.len() + 64 * 1024,
                "{}: a mutated input of {} bytes made an allocation of {largest} bytes",
                base.display(),
                m.len()
            );
            if m.len() > 64 * 1024 {
                t.largest_ratio = t.largest_ratio.max(ratio);
            }
        }
    }
    for k in 0..100 {
        let len = rng.random_range(0..20_000);
        let mut m: Vec<u8> = (0..len).map(|_| rng.random()).collect();
        if k % 2 == 0 && m.len() >= 2 {
            m[..2].copy_from_slice(b"CI"); // get past the magic
        }
        std::fs::write(&input, &m).unwrap();
        let largest = exercise(&input, &mut t);
        assert!(largest <= 2 * m.len() + 64 * 1024, "random input of {len} bytes allocated {largest}");
    }
    report(
        ".cine reader",
        &t,
        &format!("; largest allocation {:.2}× the input size (inputs over 64 kB)", t.largest_ratio),
    );
    assert!(t.inputs >= 500 && t.accepted > 0 && t.rejected > 0);
}

#[test]
fn tiff_reader_survives_mutated_and_random_files() {
    let dir = tempfile::tempdir().unwrap();
    let bases = [
        project_video(dir.path(), "a.tif", VideoFormat::Tiff, 16, 5),
        project_video(dir.path(), "b.tif", VideoFormat::Tiff, 12, 6),
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let mut t = Tally::default();
    let input = dir.path().join("input.tif");
    for base in &bases {
        let bytes = std::fs::read(base).unwrap();
        for _ in 0..150 {
            let m = mutate(&bytes, &mut rng, bytes.len());
            std::fs::write(&input, &m).unwrap();
            let largest = exercise(&input, &mut t);
            // The decoding limits scale with the file, with a 16 MB floor for compressed frames.
            assert!(
                largest <= 64 * m.len() + (17 << 20),
                "a mutated TIFF of {} bytes made an allocation of {largest} bytes",
                m.len()
            );
            t.largest_ratio = t.largest_ratio.max(largest as f64 / m.len().max(1) as f64);
        }
    }
    for k in 0..100 {
        let len = rng.random_range(0..4_000);
        let mut m: Vec<u8> = (0..len).map(|_| rng.random()).collect();
        if k % 2 == 0 && m.len() >= 4 {
            m[..4].copy_from_slice(if k % 4 == 0 { b"II*\0" } else { b"MM\0*" });
        }
        std::fs::write(&input, &m).unwrap();
        exercise(&input, &mut t);
    }
    report("TIFF reader", &t, &format!("; largest allocation {:.2}× the input size", t.largest_ratio));
    assert!(t.inputs >= 400 && t.accepted > 0 && t.rejected > 0);
}

/// A small GIF made with the `image` crate's encoder: 19×11, 3 frames of random grey.
fn project_gif(dir: &Path, seed: u64) -> PathBuf {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let frames: Vec<image::Frame> = (0..3)
        .map(|_| {
            image::Frame::new(image::RgbaImage::from_fn(19, 11, |_, _| {
                let v: u8 = rng.random();
                image::Rgba([v, v, v, 255])
            }))
        })
        .collect();
    let mut bytes = Vec::new();
    image::codecs::gif::GifEncoder::new(&mut bytes).encode_frames(frames).unwrap();
    let p = dir.join(format!("g{seed}.gif"));
    std::fs::write(&p, bytes).unwrap();
    p
}

#[test]
fn gif_reader_survives_mutated_and_random_files() {
    let dir = tempfile::tempdir().unwrap();
    let mut bases = vec![project_gif(dir.path(), 8), project_gif(dir.path(), 9)];
    let real =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data/real/low-weber-rebound/movie5.gif");
    if real.is_file() {
        bases.push(real);
    } else {
        eprintln!("note: {} is absent; fuzzing project-made GIFs and random bytes only", real.display());
    }
    let mut rng = ChaCha8Rng::seed_from_u64(89);
    let mut t = Tally::default();
    let input = dir.path().join("input.gif");
    for base in &bases {
        let bytes = std::fs::read(base).unwrap();
        // The header, the screen descriptor, the palette and the first blocks; the whole of the
        // small files.
        let header = bytes.len().min(2048);
        // Each mutation of the published movie decodes up to 71 frames: fewer of them.
        let mutations = if bytes.len() > 100_000 { 30 } else { 200 };
        for _ in 0..mutations {
            let m = mutate(&bytes, &mut rng, header);
            std::fs::write(&input, &m).unwrap();
            let largest = exercise(&input, &mut t);
            // The composited screen may take 64 times the file's size (16 MB at least) and the
            // decoder holds at most three of them; the grey frames are smaller.
            let screen = (64 * m.len()).clamp(16 << 20, 256 << 20);
            assert!(
                largest <= 3 * screen,
                "a mutated GIF of {} bytes made an allocation of {largest} bytes",
                m.len()
            );
        }
    }
    for k in 0..100 {
        let len = rng.random_range(0..4_000);
        let mut m: Vec<u8> = (0..len).map(|_| rng.random()).collect();
        if k % 2 == 0 && m.len() >= 13 {
            m[..6].copy_from_slice(b"GIF89a"); // get past the signature
            m[6..10].copy_from_slice(&[19, 0, 11, 0]); // and a plausible screen
        }
        std::fs::write(&input, &m).unwrap();
        exercise(&input, &mut t);
    }
    report("GIF reader", &t, "");
    assert!(t.inputs >= 500 && t.accepted > 0 && t.rejected > 0);
}

#[test]
fn camera_files_beside_a_folder_survive_mutation() {
    let dir = tempfile::tempdir().unwrap();
    let seq = project_video(dir.path(), "cam", VideoFormat::PngFolder, 16, 10);
    std::fs::remove_file(seq.join("video.json")).unwrap();
    let originals: [(&str, &[u8]); 4] = [
        ("cam.cih", b"#Camera Information\r\nCamera Type : FASTCAM SA-Z\r\nRecord Rate(fps) : 20000\r\nShutter Speed(s) : 1/40000\r\nStart Frame : -10\r\n"),
        ("cam.cihx", b"<cih><deviceInfo><deviceName>Nova</deviceName></deviceInfo><recordInfo><recordRate>12500</recordRate></recordInfo></cih>"),
        ("_config.xsv", b"[Acquisition]\r\nRate=7000\r\nExposureNs=62000\r\n[Voltage 1]\r\nRate=100000\r\n"),
        ("_config.mii", b"Film speed 1 : 5000\r\nShutter time 1 : 0.000127\r\n"),
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut t = Tally::default();
    for k in 0..200 {
        let (name, base) = originals[k % originals.len()];
        let m = if k % 10 == 9 {
            (0..rng.random_range(0..500)).map(|_| rng.random()).collect()
        } else {
            mutate(base, &mut rng, base.len())
        };
        // Inside the folder, or beside it named like it (`cam.cih`, `cam_config.xsv`).
        let beside = if name.starts_with('_') { format!("cam{name}") } else { name.to_string() };
        let p = if k % 2 == 0 { seq.join(name) } else { dir.path().join(beside) };
        std::fs::write(&p, &m).unwrap();
        exercise(&seq, &mut t);
        let fps = video::open(&seq).ok().and_then(|s| s.info().fps);
        assert!(fps.is_none_or(|f| f.is_finite() && f > 0.0), "{name} mutated gave the rate {fps:?}");
        std::fs::remove_file(&p).unwrap();
    }
    report("camera files beside a folder", &t, "");
    assert!(t.inputs >= 200 && t.accepted > 0);
}

#[test]
fn folder_reader_survives_mutated_images() {
    let dir = tempfile::tempdir().unwrap();
    let seq = project_video(dir.path(), "seq", VideoFormat::PngFolder, 16, 7);
    let files: Vec<PathBuf> = {
        let mut f: Vec<PathBuf> = std::fs::read_dir(&seq)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "png"))
            .collect();
        f.sort();
        f
    };
    let originals: Vec<Vec<u8>> = files.iter().map(|f| std::fs::read(f).unwrap()).collect();
    let meta = seq.join("video.json");
    let meta_original = std::fs::read(&meta).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut t = Tally::default();
    for k in 0..150 {
        let which = rng.random_range(0..files.len());
        if k % 3 == 0 {
            // A valid image of another size or depth in place of one frame.
            let (w, h) = if rng.random_bool(0.5) {
                (19, 11)
            } else {
                (rng.random_range(1..40), rng.random_range(1..40))
            };
            if rng.random_bool(0.5) {
                image::GrayImage::from_fn(w, h, |_, _| image::Luma([rng.random()]))
                    .save(&files[which])
                    .unwrap();
            } else {
                Frame::from_fn(w, h, |_, _| image::Luma([rng.random()])).save(&files[which]).unwrap();
            }
        } else {
            let m: Vec<u8> = if k % 10 == 9 {
                (0..rng.random_range(0..2000)).map(|_| rng.random()).collect()
            } else {
                mutate(&originals[which], &mut rng, originals[which].len())
            };
            std::fs::write(&files[which], &m).unwrap();
        }
        if k % 15 == 0 {
            let mm = mutate(&meta_original, &mut rng, meta_original.len());
            std::fs::write(&meta, mm).unwrap();
        }
        exercise(&seq, &mut t);
        std::fs::write(&files[which], &originals[which]).unwrap();
        std::fs::write(&meta, &meta_original).unwrap();
    }
    report("image-folder reader", &t, "");
    assert!(t.inputs >= 150 && t.accepted > 0 && t.rejected > 0);
}
