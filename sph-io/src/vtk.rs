//! Particle snapshots for ParaView: VTK XML PolyData files (.vtp), one
//! vertex per particle with every particle field, and the collection file
//! (.pvd) that lists them with their times, so that ParaView opens the whole
//! series at once.
//!
//! Binary data are appended after the XML in base64 (`<AppendedData
//! encoding="base64">`), each array as a little-endian UInt32 byte count
//! and then its values, the two encoded separately as VTK's own writer does.
//! Base64 rather than raw bytes keeps the file valid XML, which any XML
//! parser can check; it costs a third more space than raw.
//!
//! Images of buffer particles ([`ParticleKind::Image`]) are left out: they
//! are copies of particles already written, placed only to give a buffer's
//! far end a full kernel support.

use crate::atomic::write_atomic;
use crate::base64::encode_into;
use sph_core::prelude::*;
use std::fmt::Write as _;
use std::io;
use std::path::{Path, PathBuf};

/// The number written in the `kind` array for each kind of particle.
pub fn kind_code(kind: ParticleKind) -> u8 {
    match kind {
        ParticleKind::Fluid => 0,
        ParticleKind::Wall => 1,
        ParticleKind::Inflow => 2,
        ParticleKind::Outflow => 3,
        ParticleKind::Image => 4,
    }
}

/// One appended data array: its VTK type, name, components and bytes.
struct Array {
    vtk_type: &'static str,
    name: &'static str,
    components: usize,
    bytes: Vec<u8>,
}

impl Array {
    fn new<T: ToLe>(vtk_type: &'static str, name: &'static str, components: usize, values: &[T]) -> Self {
        let mut bytes = Vec::with_capacity(std::mem::size_of_val(values));
        for v in values {
            v.extend_le(&mut bytes);
        }
        Self {
            vtk_type,
            name,
            components,
            bytes,
        }
    }
}

/// Little-endian bytes of the scalar types written.
trait ToLe {
    fn extend_le(&self, out: &mut Vec<u8>);
}

macro_rules! to_le {
    ($($t:ty),*) => {$(
        impl ToLe for $t {
            fn extend_le(&self, out: &mut Vec<u8>) {
                out.extend_from_slice(&self.to_le_bytes());
            }
        }
    )*};
}
to_le!(f64, u8, u32, u64, i64);

/// A vector field padded to three components (ParaView's vectors are 3D).
fn padded<const D: usize>(vectors: impl Iterator<Item = Vector<D>>) -> Vec<f64> {
    vectors
        .flat_map(|v| (0..3).map(move |k| if k < D { v[k] } else { 0.0 }))
        .collect()
}

/// The arrays of a snapshot: point data first, then points and vertices.
fn arrays<const D: usize>(particles: &Particles<D>, written: &[usize]) -> (Vec<Array>, Array, [Array; 2]) {
    let pick = |f: &dyn Fn(usize) -> f64| written.iter().map(|&i| f(i)).collect::<Vec<f64>>();
    let n = written.len() as i64;
    let point_data = vec![
        Array::new(
            "Float64",
            "velocity",
            3,
            &padded(written.iter().map(|&i| particles.velocity[i])),
        ),
        Array::new("Float64", "density", 1, &pick(&|i| particles.density[i])),
        Array::new("Float64", "pressure", 1, &pick(&|i| particles.pressure[i])),
        Array::new("Float64", "mass", 1, &pick(&|i| particles.mass[i])),
        Array::new(
            "UInt8",
            "kind",
            1,
            &written
                .iter()
                .map(|&i| kind_code(particles.kind[i]))
                .collect::<Vec<_>>(),
        ),
        Array::new(
            "UInt32",
            "group",
            1,
            &written.iter().map(|&i| particles.group[i]).collect::<Vec<_>>(),
        ),
        Array::new(
            "UInt64",
            "id",
            1,
            &written.iter().map(|&i| particles.id[i]).collect::<Vec<_>>(),
        ),
    ];
    let points = Array::new(
        "Float64",
        "position",
        3,
        &padded(written.iter().map(|&i| particles.position[i])),
    );
    let verts = [
        Array::new("Int64", "connectivity", 1, &(0..n).collect::<Vec<_>>()),
        Array::new("Int64", "offsets", 1, &(1..=n).collect::<Vec<_>>()),
    ];
    (point_data, points, verts)
}

/// Encodes the arrays into the appended block; returns each one's offset
/// (in characters after the leading underscore, as VTK counts them).
fn append(arrays: &[&Array], block: &mut String) -> io::Result<Vec<usize>> {
    let mut offsets = Vec::with_capacity(arrays.len());
    for a in arrays {
        offsets.push(block.len());
        let count = u32::try_from(a.bytes.len()).map_err(|_| {
            io::Error::new(
                io::ErrorKind::InvalidInput,
                format!(
                    "array {:?} has {} bytes; a VTK file with UInt32 headers holds at most {}",
                    a.name,
                    a.bytes.len(),
                    u32::MAX
                ),
            )
        })?;
        encode_into(&count.to_le_bytes(), block);
        encode_into(&a.bytes, block);
    }
    Ok(offsets)
}

fn data_array(xml: &mut String, a: &Array, offset: usize, indent: &str) {
    let _ = writeln!(
        xml,
        "{indent}<DataArray type=\"{}\" Name=\"{}\" NumberOfComponents=\"{}\" format=\"appended\" offset=\"{offset}\"/>",
        a.vtk_type, a.name, a.components
    );
}

/// The .vtp file of the particles at `time` (every kind but images).
pub fn vtp<const D: usize>(particles: &Particles<D>, time: f64) -> io::Result<Vec<u8>> {
    let written: Vec<usize> = (0..particles.len())
        .filter(|&i| particles.kind[i] != ParticleKind::Image)
        .collect();
    let n = written.len();
    let (point_data, points, verts) = arrays(particles, &written);
    let order: Vec<&Array> = point_data.iter().chain([&points]).chain(verts.iter()).collect();
    let mut block = String::new();
    let offsets = append(&order, &mut block)?;
    let mut xml = String::with_capacity(block.len() + 2048);
    xml.push_str("<?xml version=\"1.0\"?>\n");
    xml.push_str(
        "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt32\">\n",
    );
    xml.push_str("  <PolyData>\n    <FieldData>\n");
    let _ = writeln!(
        xml,
        "      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">{time:e}</DataArray>"
    );
    xml.push_str("    </FieldData>\n");
    let _ = writeln!(
        xml,
        "    <Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{n}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">"
    );
    xml.push_str("      <PointData Scalars=\"pressure\" Vectors=\"velocity\">\n");
    let mut next = offsets.iter();
    for a in &point_data {
        data_array(
            &mut xml,
            a,
            *next.next().expect("one offset per array"),
            "        ",
        );
    }
    xml.push_str("      </PointData>\n      <Points>\n");
    data_array(
        &mut xml,
        &points,
        *next.next().expect("points offset"),
        "        ",
    );
    xml.push_str("      </Points>\n      <Verts>\n");
    for a in &verts {
        data_array(&mut xml, a, *next.next().expect("verts offset"), "        ");
    }
    xml.push_str("      </Verts>\n    </Piece>\n  </PolyData>\n");
    xml.push_str("  <AppendedData encoding=\"base64\">\n   _");
    xml.push_str(&block);
    xml.push_str("\n  </AppendedData>\n</VTKFile>\n");
    Ok(xml.into_bytes())
}

/// Writes the .vtp file of the particles at `time` to `path`, atomically.
pub fn write_vtp<const D: usize>(path: &Path, particles: &Particles<D>, time: f64) -> io::Result<()> {
    write_atomic(path, &vtp(particles, time)?)
}

/// `s` with the five XML special characters escaped, for an attribute value.
fn escaped(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&apos;")
}

/// A time series of snapshots in one folder: `STEM_000000.vtp`,
/// `STEM_000001.vtp`, … and `STEM.pvd` listing them with their times,
/// rewritten (atomically) after every snapshot so that it is complete
/// whenever a run stops.
#[derive(Debug, Clone)]
pub struct SnapshotSeries {
    folder: PathBuf,
    stem: String,
    /// (time, file name) of each snapshot written.
    entries: Vec<(f64, String)>,
}

impl SnapshotSeries {
    /// An empty series writing into `folder` under the name `stem`.
    pub fn new(folder: &Path, stem: &str) -> Self {
        Self {
            folder: folder.to_path_buf(),
            stem: stem.to_string(),
            entries: Vec::new(),
        }
    }

    /// The series as it stood with `entries` (time, file name) written, to
    /// continue a resumed run.
    pub fn resume(folder: &Path, stem: &str, entries: Vec<(f64, String)>) -> Self {
        Self {
            folder: folder.to_path_buf(),
            stem: stem.to_string(),
            entries,
        }
    }

    /// (time, file name) of each snapshot written.
    pub fn entries(&self) -> &[(f64, String)] {
        &self.entries
    }

    /// Writes the next snapshot and the updated collection; returns the
    /// snapshot's path.
    pub fn write<const D: usize>(&mut self, particles: &Particles<D>, time: f64) -> io::Result<PathBuf> {
        let name = format!("{}_{:06}.vtp", self.stem, self.entries.len());
        let path = self.folder.join(&name);
        write_vtp(&path, particles, time)?;
        self.entries.push((time, name));
        write_atomic(&self.collection_path(), self.collection().as_bytes())?;
        Ok(path)
    }

    /// The path of the .pvd collection.
    pub fn collection_path(&self) -> PathBuf {
        self.folder.join(format!("{}.pvd", self.stem))
    }

    /// The .pvd collection of the snapshots written so far.
    pub fn collection(&self) -> String {
        let mut xml = String::from(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
        );
        for (time, file) in &self.entries {
            let _ = writeln!(
                xml,
                "    <DataSet timestep=\"{time:e}\" group=\"\" part=\"0\" file=\"{}\"/>",
                escaped(file)
            );
        }
        xml.push_str("  </Collection>\n</VTKFile>\n");
        xml
    }
}
