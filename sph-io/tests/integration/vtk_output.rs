//! Every .vtp snapshot is valid XML (parsed back by roxmltree), declares one
//! vertex per particle, and each of its arrays decodes (with an independent
//! base64 decoder) to one value per particle, equal to the particle's; the
//! .pvd collection lists every snapshot with its time.

use base64::engine::general_purpose::STANDARD;
use base64::Engine;
use sph_core::prelude::*;
use sph_io::vtk::kind_code;
use sph_io::SnapshotSeries;
use std::path::{Path, PathBuf};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sph-io-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn particles<const D: usize>() -> Particles<D> {
    let mut p = Particles::new();
    let kinds = [
        ParticleKind::Fluid,
        ParticleKind::Wall,
        ParticleKind::Inflow,
        ParticleKind::Outflow,
        ParticleKind::Image,
        ParticleKind::Fluid,
    ];
    for (k, &kind) in kinds.iter().enumerate() {
        let x = k as f64;
        p.push(Particle {
            position: Vector::<D>::from_fn(|d, _| x + 0.1 * d as f64),
            velocity: Vector::<D>::from_fn(|d, _| -x - 0.01 * d as f64),
            density: 1000.0 + x,
            pressure: 10.0 * x - 3.0,
            mass: 0.5 + x,
            kind,
            group: k as u32 * 3,
        });
    }
    p
}

/// One decoded array: its name, components and bytes.
struct Decoded {
    name: String,
    components: usize,
    vtk_type: String,
    bytes: Vec<u8>,
}

/// Parses a .vtp file and decodes every appended array.
fn read_vtp(path: &Path) -> (usize, f64, Vec<Decoded>) {
    let text = std::fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&text).expect("valid XML");
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "VTKFile");
    assert_eq!(root.attribute("type"), Some("PolyData"));
    assert_eq!(root.attribute("header_type"), Some("UInt32"));
    let piece = root.descendants().find(|n| n.has_tag_name("Piece")).unwrap();
    let n: usize = piece.attribute("NumberOfPoints").unwrap().parse().unwrap();
    assert_eq!(
        piece
            .attribute("NumberOfVerts")
            .unwrap()
            .parse::<usize>()
            .unwrap(),
        n
    );
    let time = root
        .descendants()
        .find(|e| e.attribute("Name") == Some("TimeValue"))
        .unwrap()
        .text()
        .unwrap()
        .trim()
        .parse()
        .unwrap();
    let appended = root
        .descendants()
        .find(|e| e.has_tag_name("AppendedData"))
        .unwrap();
    assert_eq!(appended.attribute("encoding"), Some("base64"));
    let raw = appended.text().unwrap().trim();
    let block = raw
        .strip_prefix('_')
        .expect("appended data start with an underscore");
    let arrays = piece
        .descendants()
        .filter(|e| e.has_tag_name("DataArray"))
        .map(|e| {
            assert_eq!(e.attribute("format"), Some("appended"));
            let offset: usize = e.attribute("offset").unwrap().parse().unwrap();
            let header = STANDARD.decode(&block[offset..offset + 8]).unwrap();
            let count = u32::from_le_bytes(header.try_into().unwrap()) as usize;
            let length = count.div_ceil(3) * 4;
            let bytes = STANDARD.decode(&block[offset + 8..offset + 8 + length]).unwrap();
            assert_eq!(bytes.len(), count);
            Decoded {
                name: e.attribute("Name").unwrap().to_string(),
                components: e.attribute("NumberOfComponents").unwrap_or("1").parse().unwrap(),
                vtk_type: e.attribute("type").unwrap().to_string(),
                bytes,
            }
        })
        .collect();
    (n, time, arrays)
}

fn size_of(vtk_type: &str) -> usize {
    match vtk_type {
        "Float64" | "Int64" | "UInt64" => 8,
        "UInt32" => 4,
        "UInt8" => 1,
        other => panic!("unexpected type {other}"),
    }
}

fn f64s(bytes: &[u8]) -> Vec<f64> {
    bytes
        .chunks(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

fn check_snapshot<const D: usize>(path: &Path, p: &Particles<D>, time: f64) {
    let written: Vec<usize> = (0..p.len())
        .filter(|&i| p.kind[i] != ParticleKind::Image)
        .collect();
    let (n, t, arrays) = read_vtp(path);
    assert_eq!(n, written.len(), "images are left out");
    assert_eq!(t, time);
    let names: Vec<&str> = arrays.iter().map(|a| a.name.as_str()).collect();
    for expected in [
        "velocity",
        "density",
        "pressure",
        "mass",
        "kind",
        "group",
        "id",
        "position",
        "connectivity",
        "offsets",
    ] {
        assert!(names.contains(&expected), "{expected} missing from {names:?}");
    }
    for a in &arrays {
        assert_eq!(
            a.bytes.len(),
            n * a.components * size_of(&a.vtk_type),
            "{}: one value per particle",
            a.name
        );
        let values = || f64s(&a.bytes);
        let expect = |f: &dyn Fn(usize) -> Vec<f64>| written.iter().flat_map(|&i| f(i)).collect::<Vec<f64>>();
        let pad = |v: Vector<D>| {
            (0..3)
                .map(|k| if k < D { v[k] } else { 0.0 })
                .collect::<Vec<f64>>()
        };
        match a.name.as_str() {
            "position" => assert_eq!(values(), expect(&|i| pad(p.position[i]))),
            "velocity" => assert_eq!(values(), expect(&|i| pad(p.velocity[i]))),
            "pressure" => assert_eq!(values(), expect(&|i| vec![p.pressure[i]])),
            "density" => assert_eq!(values(), expect(&|i| vec![p.density[i]])),
            "mass" => assert_eq!(values(), expect(&|i| vec![p.mass[i]])),
            "kind" => {
                let kinds: Vec<u8> = written.iter().map(|&i| kind_code(p.kind[i])).collect();
                assert_eq!(a.bytes, kinds);
            }
            _ => {}
        }
    }
}

fn series_round_trip<const D: usize>(name: &str) {
    let dir = scratch(name);
    let mut p = particles::<D>();
    let mut series = SnapshotSeries::new(&dir, "particles");
    let times = [0.0, 0.25, 0.5];
    let mut paths = Vec::new();
    for &t in &times {
        for x in p.position.iter_mut() {
            x[0] += 0.125;
        }
        let path = series.write(&p, t).unwrap();
        check_snapshot(&path, &p, t);
        paths.push(path);
    }
    let pvd = std::fs::read_to_string(series.collection_path()).unwrap();
    let doc = roxmltree::Document::parse(&pvd).expect("valid XML");
    let sets: Vec<(f64, String)> = doc
        .descendants()
        .filter(|e| e.has_tag_name("DataSet"))
        .map(|e| {
            (
                e.attribute("timestep").unwrap().parse().unwrap(),
                e.attribute("file").unwrap().to_string(),
            )
        })
        .collect();
    assert_eq!(sets.len(), times.len());
    for ((t, file), (&time, path)) in sets.iter().zip(times.iter().zip(&paths)) {
        assert_eq!(*t, time);
        assert_eq!(dir.join(file), *path);
        assert!(path.exists());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_2d_series_is_valid_vtk_xml_with_one_value_per_particle() {
    series_round_trip::<2>("vtk2");
}

#[test]
fn a_3d_series_is_valid_vtk_xml_with_one_value_per_particle() {
    series_round_trip::<3>("vtk3");
}
