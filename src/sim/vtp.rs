//! VTK PolyData (.vtp) snapshots for ParaView: one file per snapshot with the particle centres as
//! vertices, each particle's id, radius, velocity and vertical velocity as point data and the
//! snapshot's time as the `TimeValue` field, plus a `.pvd` collection that gives each file its
//! time, so ParaView plays the run.
//!
//! The arrays are raw little-endian binary in an appended section, each behind a UInt64 byte
//! count, as ParaView itself writes them: a tenth of ASCII's size, no decimal rounding, and read
//! without parsing. Written by hand because the format is a short XML header and a byte copy; the
//! VTK crates for Rust are unmaintained or pull in a full XML stack for this.

use crate::error::Result;
use crate::fsutil::write_atomic;
use crate::sim::particles::Particles;
use std::fmt::Write;
use std::path::Path;

/// The appended section: the XML names each array's offset into it.
struct Appended {
    xml: String,
    bytes: Vec<u8>,
}

impl Appended {
    /// One array: its `<DataArray>` element (referring to the current offset) and its bytes,
    /// a UInt64 byte count first.
    fn array(
        &mut self,
        vtk_type: &str,
        name: &str,
        components: usize,
        values: impl Iterator<Item = [u8; 8]>,
    ) {
        let _ = writeln!(
            self.xml,
            "<DataArray type=\"{vtk_type}\" Name=\"{name}\" NumberOfComponents=\"{components}\" format=\"appended\" offset=\"{}\"/>",
            self.bytes.len()
        );
        let count_at = self.bytes.len();
        self.bytes.extend_from_slice(&0u64.to_le_bytes());
        for v in values {
            self.bytes.extend_from_slice(&v);
        }
        let n = (self.bytes.len() - count_at - 8) as u64;
        self.bytes[count_at..count_at + 8].copy_from_slice(&n.to_le_bytes());
    }
}

/// The bytes of one snapshot at `time_s`.
pub fn snapshot_bytes(p: &Particles, time_s: f64) -> Vec<u8> {
    let n = p.len();
    let f = |x: f64| x.to_le_bytes();
    let mut a = Appended { xml: String::new(), bytes: Vec::with_capacity(n * 96 + 64) };
    let mut xml = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n<PolyData>\n<FieldData>\n",
    );
    a.array("Float64", "TimeValue", 1, std::iter::once(f(time_s)));
    // Field data carries no point count, so VTK reads its length from NumberOfTuples.
    xml.push_str(&a.xml.replace("/>", " NumberOfTuples=\"1\"/>"));
    a.xml.clear();
    xml.push_str("</FieldData>\n");
    let _ = writeln!(
        xml,
        "<Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{n}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">"
    );
    xml.push_str("<PointData Scalars=\"radius_m\" Vectors=\"velocity_m_s\">\n");
    a.array("Int64", "id", 1, (0..n as i64).map(i64::to_le_bytes));
    a.array("Float64", "radius_m", 1, p.radius_m.iter().map(|&r| f(r)));
    a.array("Float64", "velocity_m_s", 3, p.velocity_m_s.iter().flat_map(|v| [f(v.x), f(v.y), f(v.z)]));
    a.array("Float64", "vz_m_s", 1, p.velocity_m_s.iter().map(|v| f(v.z)));
    xml.push_str(&std::mem::take(&mut a.xml));
    xml.push_str("</PointData>\n<Points>\n");
    a.array("Float64", "position_m", 3, p.position_m.iter().flat_map(|x| [f(x.x), f(x.y), f(x.z)]));
    xml.push_str(&std::mem::take(&mut a.xml));
    xml.push_str("</Points>\n<Verts>\n");
    a.array("Int64", "connectivity", 1, (0..n as i64).map(i64::to_le_bytes));
    a.array("Int64", "offsets", 1, (1..=n as i64).map(i64::to_le_bytes));
    xml.push_str(&a.xml);
    xml.push_str("</Verts>\n</Piece>\n</PolyData>\n<AppendedData encoding=\"raw\">\n_");
    let mut out = xml.into_bytes();
    out.extend_from_slice(&a.bytes);
    out.extend_from_slice(b"\n</AppendedData>\n</VTKFile>\n");
    out
}

/// Write one snapshot at `time_s` to `path`.
pub fn write_snapshot(path: &Path, p: &Particles, time_s: f64) -> Result<()> {
    write_atomic(path, &snapshot_bytes(p, time_s))
}

/// Write the `.pvd` collection listing (time in s, file name relative to the .pvd) pairs.
pub fn write_collection(path: &Path, entries: &[(f64, String)]) -> Result<()> {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n",
    );
    for (t, f) in entries {
        let _ = writeln!(s, "<DataSet timestep=\"{t:e}\" part=\"0\" file=\"{f}\"/>");
    }
    s.push_str("</Collection>\n</VTKFile>\n");
    write_atomic(path, s.as_bytes())
}
