//! Snapshot pictures: colours by vertical velocity clipped at ±0.1 U₀, a colour bar, PNG files.

use splashlab::sim::render::{
    diverging_colour, parse_snapshot_times, render_snapshot, write_png, SnapshotInput, SnapshotStyle,
};

fn colour_at(img: &image::RgbImage, x: f64, y: f64, view: [f64; 4], bar: u32) -> [u8; 3] {
    let plot_w = img.width() - bar;
    let scale = plot_w as f64 / (view[1] - view[0]);
    let px = ((x - view[0]) * scale) as u32;
    let py = (img.height() as f64 - (y - view[2]) * scale) as u32;
    img.get_pixel(px, py).0
}

#[test]
fn particles_take_the_colour_of_their_vertical_velocity() {
    let u0 = 2.0;
    // 2D (the x–z plane, as the simulator's 2D runs): four discs in a row moving down fast, down
    // slowly, still, up.
    let positions = [[0.0, 0.0, 0.0], [3.0, 0.0, 0.0], [6.0, 0.0, 0.0], [9.0, 0.0, 0.0]];
    let velocities = [[0.0, 0.0, -u0], [0.0, 0.0, -0.05 * u0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.5 * u0]];
    let radii = [1.0; 4];
    let view = [-2.0, 11.0, -3.0, 3.0];
    let style = SnapshotStyle { width_px: 690, view_box_m: Some(view), ..SnapshotStyle::default() };
    let input = SnapshotInput {
        positions: &positions,
        radii: &radii,
        velocities: &velocities,
        dimensions: 2,
        impact_speed_m_s: u0,
        wall_height_m: Some(-1.0),
        label: "t/t0 = 2.50",
    };
    let img = render_snapshot(&input, &style);
    let c: Vec<[u8; 3]> = positions.iter().map(|p| colour_at(&img, p[0], p[2], view, 90)).collect();
    // Clipped: −U₀ is the darkest blue, +0.5 U₀ the darkest red; −0.05 U₀ is half-way to blue.
    assert_eq!(c[0], diverging_colour(-1.0).0);
    assert_eq!(c[0], [0x21, 0x66, 0xac]);
    assert_eq!(c[3], [0xb2, 0x18, 0x2b]);
    assert_eq!(c[2], [0xf7, 0xf7, 0xf7]);
    assert_eq!(c[1], diverging_colour(-0.5).0);
    assert!(c[1][2] > c[1][0], "slow downward is bluish: {:?}", c[1]);
    // The colour bar runs from red at the top to blue at the bottom.
    let bx = img.width() - 90 + 20;
    let top = img.get_pixel(bx, 41).0;
    let bottom = img.get_pixel(bx, img.height() - 41).0;
    assert!(top[0] > 150 && top[2] < 80, "bar top {top:?}");
    assert!(bottom[2] > 150 && bottom[0] < 80, "bar bottom {bottom:?}");
    // The wall line is drawn.
    let wall = colour_at(&img, 1.5, -1.0, view, 90);
    assert_eq!(wall, [90, 90, 90]);

    // And it writes a PNG that reads back the same.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("snap.png");
    write_png(&path, &img).unwrap();
    let back = image::open(&path).unwrap().to_rgb8();
    assert_eq!(back, img);
}

#[test]
fn a_3d_side_view_paints_near_over_far() {
    // Two spheres at the same x, z; the near one (smaller y) moves up, the far one down.
    let positions = [[0.0, 5.0, 0.0], [0.0, -5.0, 0.0]];
    let velocities = [[0.0, 0.0, -1.0], [0.0, 0.0, 1.0]];
    let radii = [1.0, 1.0];
    let view = [-3.0, 3.0, -3.0, 3.0];
    let style = SnapshotStyle { width_px: 690, view_box_m: Some(view), ..SnapshotStyle::default() };
    let input = SnapshotInput {
        positions: &positions,
        radii: &radii,
        velocities: &velocities,
        dimensions: 3,
        impact_speed_m_s: 1.0,
        wall_height_m: None,
        label: "",
    };
    let img = render_snapshot(&input, &style);
    let c = colour_at(&img, 0.0, 0.0, view, 90);
    assert_eq!(c, diverging_colour(1.0).0, "the near (upward, red, undarkened) sphere is in front");
}

#[test]
fn snapshot_times_parse_in_t0_or_seconds_and_reject_nonsense() {
    let t0 = 1e-4;
    let t = parse_snapshot_times("2.5, 0.5,1e-5s", t0).unwrap();
    assert_eq!(t, vec![1e-5, 0.5 * t0, 2.5 * t0]);
    for bad in ["", "abc", "1,-2", "2.5ms", "nan"] {
        let e = parse_snapshot_times(bad, t0).unwrap_err();
        assert!(e.to_string().contains("snapshot_times"), "{bad}: {e}");
    }
}
