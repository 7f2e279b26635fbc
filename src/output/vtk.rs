//! ParaView output: the sheet and the projectiles as VTK PolyData series
//! (`.vtp` files and a `.pvd` collection for each).

use crate::error::{MailleError, Result};
use crate::material::{GreenLagrange, Hookean, LinkLaw, LinkLawKind};
use crate::sheet::Sheet;
use glam::DVec3;
use std::io::Write;
use std::path::{Path, PathBuf};
use vtkio::model::{
    Attribute, Attributes, ByteOrder, DataSet, IOBuffer, PolyDataPiece, Version, VertexNumbers, Vtk,
};

/// One entry of a `.pvd` collection: a time and the file holding it.
#[derive(Clone, Debug, PartialEq)]
struct Entry {
    time: f64,
    file: String,
}

/// A time series of the sheet and the projectiles in a folder:
/// `sheet_NNNNNN.vtp` and `projectiles_NNNNNN.vtp`, collected by
/// `sheet.pvd` and `projectiles.pvd` (open either in ParaView).
#[derive(Clone, Debug)]
pub struct VtkSeries {
    dir: PathBuf,
    sheet: Vec<Entry>,
    projectiles: Vec<Entry>,
}

fn vtk_error(path: &Path, e: impl std::fmt::Display) -> MailleError {
    MailleError::Io {
        path: path.to_path_buf(),
        source: std::io::Error::other(e.to_string()),
    }
}

/// `[(x, y, z), …]` as one flat buffer.
fn flat(points: impl IntoIterator<Item = DVec3>) -> Vec<f64> {
    points.into_iter().flat_map(|p| p.to_array()).collect()
}

fn export(vtk: Vtk, path: &Path) -> Result<()> {
    vtk.export(path).map_err(|e| vtk_error(path, e))
}

impl VtkSeries {
    /// A series in `dir` (created).
    ///
    /// # Errors
    /// [`MailleError::Io`] if the folder cannot be created.
    pub fn new(dir: &Path) -> Result<Self> {
        std::fs::create_dir_all(dir).map_err(|source| MailleError::Io {
            path: dir.to_path_buf(),
            source,
        })?;
        Ok(Self {
            dir: dir.to_path_buf(),
            sheet: Vec::new(),
            projectiles: Vec::new(),
        })
    }

    /// Writes the sheet now: nodes as points (`temperature` K, `velocity`
    /// m/s), links as lines (`strain` at the last link update,
    /// `plastic_strain`, Cauchy `stress` Pa, `intact` 0/1); and the
    /// projectiles as points (velocity, radius) at their centres; then the
    /// collections.
    ///
    /// # Errors
    /// [`MailleError::Io`] if a frame or the series index cannot be written.
    pub fn write(&mut self, sheet: &Sheet, projectiles: &[(DVec3, DVec3, f64)]) -> Result<()> {
        let k = self.sheet.len();
        let time = sheet.time();
        let name = format!("sheet_{k:06}.vtp");
        let path = self.dir.join(&name);
        export(sheet_polydata(sheet), &path)?;
        self.sheet.push(Entry { time, file: name });

        let name = format!("projectiles_{k:06}.vtp");
        let path = self.dir.join(&name);
        let centres: Vec<DVec3> = projectiles.iter().map(|p| p.0).collect();
        let velocities: Vec<DVec3> = projectiles.iter().map(|p| p.1).collect();
        let radii: Vec<f64> = projectiles.iter().map(|p| p.2).collect();
        let n = projectiles.len() as u64;
        let piece = PolyDataPiece {
            points: IOBuffer::F64(flat(centres)),
            verts: Some(VertexNumbers::XML {
                connectivity: (0..n).collect(),
                offsets: (1..=n).collect(),
            }),
            lines: None,
            polys: None,
            strips: None,
            data: Attributes {
                point: vec![
                    Attribute::vectors("velocity").with_data(flat(velocities)),
                    Attribute::scalars("radius", 1).with_data(radii),
                ],
                cell: Vec::new(),
            },
        };
        export(vtk_of(piece), &path)?;
        self.projectiles.push(Entry { time, file: name });
        self.write_collections()
    }

    /// Rewrites the two `.pvd` collections (so that they are complete after
    /// every write, even if the run stops).
    fn write_collections(&self) -> Result<()> {
        for (name, entries) in [
            ("sheet.pvd", &self.sheet),
            ("projectiles.pvd", &self.projectiles),
        ] {
            let path = self.dir.join(name);
            let mut text = String::from(
                "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
            );
            for e in entries {
                text.push_str(&format!(
                    "    <DataSet timestep=\"{:e}\" group=\"\" part=\"0\" file=\"{}\"/>\n",
                    e.time, e.file
                ));
            }
            text.push_str("  </Collection>\n</VTKFile>\n");
            let mut f = std::fs::File::create(&path).map_err(|source| MailleError::Io {
                path: path.clone(),
                source,
            })?;
            f.write_all(text.as_bytes())
                .map_err(|source| MailleError::Io { path, source })?;
        }
        Ok(())
    }

    /// Files written so far.
    pub fn len(&self) -> usize {
        self.sheet.len()
    }

    /// True before the first write.
    pub fn is_empty(&self) -> bool {
        self.sheet.is_empty()
    }
}

fn vtk_of(piece: PolyDataPiece) -> Vtk {
    Vtk {
        version: Version { major: 1, minor: 0 },
        title: String::from("maille"),
        byte_order: ByteOrder::LittleEndian,
        data: DataSet::inline(piece),
        file_path: None,
    }
}

/// The Cauchy stress of each link at the current positions, Pa, by the
/// material's law (zero for a ruptured or slack link).
fn cauchy_stresses<L: LinkLaw>(sheet: &Sheet) -> Vec<f64> {
    let links = sheet.network().links();
    let x = sheet.network().nodes().positions();
    let youngs = sheet.material().youngs_modulus;
    links
        .ends()
        .iter()
        .enumerate()
        .map(|(l, &[a, b])| {
            let stretch_sq = x.get(b as usize).distance_squared(x.get(a as usize))
                / links.rest_lengths()[l].powi(2);
            let s = youngs * (L::strain(stretch_sq) - links.plastic_strains()[l]).max(0.0);
            if links.intact()[l] {
                L::cauchy_factor_sq(stretch_sq).sqrt() * s
            } else {
                0.0
            }
        })
        .collect()
}

/// The sheet as PolyData.
fn sheet_polydata(sheet: &Sheet) -> Vtk {
    let network = sheet.network();
    let nodes = network.nodes();
    let links = network.links();
    let x = nodes.positions();
    let connectivity: Vec<u64> = links
        .ends()
        .iter()
        .flat_map(|&[a, b]| [a as u64, b as u64])
        .collect();
    let stress = match sheet.material().law {
        LinkLawKind::GreenLagrange => cauchy_stresses::<GreenLagrange>(sheet),
        LinkLawKind::Hookean => cauchy_stresses::<Hookean>(sheet),
    };
    let piece = PolyDataPiece {
        points: IOBuffer::F64(flat(x.iter())),
        verts: None,
        lines: Some(VertexNumbers::XML {
            connectivity,
            offsets: (1..=links.len() as u64).map(|k| 2 * k).collect(),
        }),
        polys: None,
        strips: None,
        data: Attributes {
            point: vec![
                Attribute::scalars("temperature", 1).with_data(nodes.temperatures().to_vec()),
                Attribute::vectors("velocity").with_data(flat(nodes.velocities().iter())),
            ],
            cell: vec![
                Attribute::scalars("strain", 1).with_data(links.strains().to_vec()),
                Attribute::scalars("plastic_strain", 1).with_data(links.plastic_strains().to_vec()),
                Attribute::scalars("stress", 1).with_data(stress),
                Attribute::scalars("intact", 1)
                    .with_data(links.intact().iter().map(|&i| i as u8).collect::<Vec<u8>>()),
            ],
        },
    };
    vtk_of(piece)
}
