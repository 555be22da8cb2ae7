//! VTP snapshots as ParaView reads them: appended raw binary arrays behind UInt64 byte counts, a
//! particle id, the snapshot's time as `TimeValue`, and a `.pvd` whose times match the files.
//! The files are parsed back here by a reader of the VTK XML layout written from the format's
//! description, and by VTK's own reader when Python has the vtk package.

use assert_cmd::Command;
use nalgebra::Vector3;
use splashlab::sim::particles::Particles;
use splashlab::sim::vtp;
use std::collections::HashMap;
use std::path::Path;

/// Every `<DataArray>` of a .vtp file by name: (type, components, raw little-endian bytes).
fn read_vtp(bytes: &[u8]) -> HashMap<String, (String, usize, Vec<u8>)> {
    let marker = b"<AppendedData encoding=\"raw\">";
    let at = bytes.windows(marker.len()).position(|w| w == marker).expect("an appended raw section");
    let header = std::str::from_utf8(&bytes[..at]).expect("the XML part is UTF-8");
    assert!(header.contains("header_type=\"UInt64\"") && header.contains("byte_order=\"LittleEndian\""));
    let underscore = at + bytes[at..].iter().position(|&b| b == b'_').expect("the '_' that starts the data");
    let data = &bytes[underscore + 1..];
    let attr = |tag: &str, key: &str| -> Option<String> {
        let k = format!(" {key}=\"");
        tag.find(&k).map(|i| tag[i + k.len()..].split('"').next().unwrap().to_string())
    };
    let mut arrays = HashMap::new();
    for tag in header.split("<DataArray").skip(1) {
        let tag = tag.split("/>").next().unwrap();
        assert_eq!(attr(tag, "format").as_deref(), Some("appended"), "{tag}");
        let name = attr(tag, "Name").expect("every array named");
        let offset: usize = attr(tag, "offset").unwrap().parse().unwrap();
        let count = u64::from_le_bytes(data[offset..offset + 8].try_into().unwrap()) as usize;
        let components = attr(tag, "NumberOfComponents").map_or(1, |c| c.parse().unwrap());
        arrays.insert(
            name,
            (attr(tag, "type").unwrap(), components, data[offset + 8..offset + 8 + count].to_vec()),
        );
    }
    arrays
}

fn f64s(b: &[u8]) -> Vec<f64> {
    b.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect()
}

fn i64s(b: &[u8]) -> Vec<i64> {
    b.chunks_exact(8).map(|c| i64::from_le_bytes(c.try_into().unwrap())).collect()
}

#[test]
fn a_snapshot_reads_back_bit_for_bit() {
    let mut p = Particles::default();
    for i in 0..5 {
        let x = i as f64;
        p.push(
            Vector3::new(1e-3 * x, -2e-4 * x + 1e-17, 0.1 / 3.0 + x),
            Vector3::new(0.5 - x, x * 1e-9, -1.0 / 7.0 * x),
            1.38e-4 * (1.0 + 0.01 * x),
            2.1e-8,
        );
    }
    let time_s = 1.0 / 6200.0;
    let arrays = read_vtp(&vtp::snapshot_bytes(&p, time_s));
    let (kind, _, time) = &arrays["TimeValue"];
    assert_eq!(kind, "Float64");
    assert_eq!(f64s(time), vec![time_s]);
    assert_eq!(i64s(&arrays["id"].2), (0..5).collect::<Vec<i64>>());
    assert_eq!(f64s(&arrays["radius_m"].2), p.radius_m);
    let (_, comps, pos) = &arrays["position_m"];
    assert_eq!(*comps, 3);
    let want: Vec<f64> = p.position_m.iter().flat_map(|x| [x.x, x.y, x.z]).collect();
    assert_eq!(f64s(pos), want);
    let want: Vec<f64> = p.velocity_m_s.iter().flat_map(|v| [v.x, v.y, v.z]).collect();
    assert_eq!(f64s(&arrays["velocity_m_s"].2), want);
    assert_eq!(i64s(&arrays["connectivity"].2), (0..5).collect::<Vec<i64>>());
    assert_eq!(i64s(&arrays["offsets"].2), (1..=5).collect::<Vec<i64>>());
}

/// (time, file) of each `<DataSet>` in a .pvd.
fn read_pvd(path: &Path) -> Vec<(f64, String)> {
    let text = std::fs::read_to_string(path).unwrap();
    text.split("<DataSet")
        .skip(1)
        .map(|tag| {
            let get = |k: &str| {
                tag.split(&format!("{k}=\"")).nth(1).unwrap().split('"').next().unwrap().to_string()
            };
            (get("timestep").parse().unwrap(), get("file"))
        })
        .collect()
}

#[test]
fn a_run_writes_a_collection_paraview_can_play() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/bounce-2d.toml");
    Command::cargo_bin("splashlab")
        .unwrap()
        .args(["simulate", scene.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .args(["--set", "run.duration_t0=2", "--set", "run.snapshot_interval_t0=0.5"])
        .assert()
        .success();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let n = summary["particles"].as_u64().unwrap() as usize;
    let snaps = read_pvd(&out.join("snapshots/snapshots.pvd"));
    assert!(snaps.len() >= 4, "{snaps:?}");
    let mut last_time = -1.0;
    for (t, file) in &snaps {
        let arrays = read_vtp(&std::fs::read(out.join("snapshots").join(file)).unwrap());
        assert_eq!(f64s(&arrays["TimeValue"].2), vec![*t], "{file}: TimeValue against the .pvd");
        assert!(*t > last_time, "times increase");
        last_time = *t;
        assert_eq!(i64s(&arrays["id"].2), (0..n as i64).collect::<Vec<_>>(), "{file}");
        let z: Vec<f64> = f64s(&arrays["position_m"].2).chunks(3).map(|c| c[2]).collect();
        assert_eq!(z.len(), n);
        assert!(z.iter().all(|z| z.is_finite()));
    }
    vtk_reads(&out.join("snapshots"), &snaps, n);
}

/// VTK's own XML reader (the one ParaView uses) opens every snapshot with its arrays and time.
fn vtk_reads(dir: &Path, snaps: &[(f64, String)], n: usize) {
    let has_vtk = std::process::Command::new("python3")
        .args(["-c", "import vtk"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !has_vtk {
        eprintln!(
            "skipped the VTK reader check: python3 with the vtk package is not installed (pip install vtk)"
        );
        return;
    }
    let script = r#"
import sys, vtk
from vtk.util.numpy_support import vtk_to_numpy
for f in sys.argv[1:]:
    r = vtk.vtkXMLPolyDataReader()
    r.SetFileName(f)
    r.Update()
    if r.GetErrorCode() != 0:
        sys.exit(f"{f}: VTK error {r.GetErrorCode()}")
    d = r.GetOutput()
    pd = d.GetPointData()
    names = sorted(pd.GetArrayName(i) for i in range(pd.GetNumberOfArrays()))
    ids = vtk_to_numpy(pd.GetArray("id"))
    t = d.GetFieldData().GetArray("TimeValue").GetValue(0)
    print(d.GetNumberOfPoints(), d.GetNumberOfVerts(), ",".join(names), int(ids[-1]), repr(t))
"#;
    let files: Vec<String> = snaps.iter().map(|(_, f)| dir.join(f).to_string_lossy().into_owned()).collect();
    let o = std::process::Command::new("python3").arg("-c").arg(script).args(&files).output().unwrap();
    assert!(o.status.success(), "VTK's reader failed: {}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8(o.stdout).unwrap();
    assert_eq!(text.lines().count(), snaps.len(), "{text}");
    for (line, (t, file)) in text.lines().zip(snaps) {
        let want = format!("{n} {n} id,radius_m,velocity_m_s,vz_m_s {} ", n - 1);
        assert!(line.starts_with(&want), "{file}: {line}");
        let read: f64 = line.rsplit(' ').next().unwrap().parse().unwrap();
        assert_eq!(read, *t, "{file}: VTK's TimeValue");
    }
}
