//! STL, ASCII and binary: the triangles' corners, nothing else (facet normals are recomputed
//! from the corners; an STL file's own normals are often wrong or zero).

use super::TriangleMesh;
use crate::error::{Error, Result};
use crate::math::{Vec3, vec3};

/// The corners of every facet of an STL file's bytes. Binary when the header's facet count
/// gives the file's length exactly (84 + 50 n bytes; many binary files begin with `solid`
/// too), ASCII when the text begins with `solid`.
pub(super) fn parse(name: &str, bytes: &[u8]) -> Result<Vec<[Vec3; 3]>> {
    let err = |triangle: Option<usize>, reason: String| Error::InvalidMesh { mesh: name.into(), triangle, reason };
    if bytes.len() >= 84 {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
        if 84 + 50 * n == bytes.len() as u64 {
            return Ok(binary_facets(&bytes[84..], n as usize));
        }
    }
    let text = std::str::from_utf8(bytes).map_err(|_| {
        err(
            None,
            format!("not an STL file: {} bytes, neither binary STL (84 + 50 n bytes) nor ASCII text", bytes.len()),
        )
    })?;
    if !text.trim_start().starts_with("solid") {
        return Err(err(
            None,
            "not an STL file: ASCII STL begins with `solid`, and the size is not binary STL's".into(),
        ));
    }
    ascii_facets(text).map_err(|(line, facet, what)| err(facet, format!("line {line}: {what}")))
}

fn binary_facets(body: &[u8], n: usize) -> Vec<[Vec3; 3]> {
    let f = |b: &[u8], k: usize| f64::from(f32::from_le_bytes([b[4 * k], b[4 * k + 1], b[4 * k + 2], b[4 * k + 3]]));
    (0..n)
        .map(|t| {
            let b = &body[50 * t..50 * t + 50];
            // Bytes 0–11: the facet normal (ignored); then three corners; 2 bytes attribute.
            [0, 1, 2].map(|c| vec3(f(b, 3 + 3 * c), f(b, 4 + 3 * c), f(b, 5 + 3 * c)))
        })
        .collect()
}

/// `facet … outer loop, vertex ×3, endloop, endfacet` blocks; an error is (line, facet, what).
fn ascii_facets(text: &str) -> std::result::Result<Vec<[Vec3; 3]>, (usize, Option<usize>, String)> {
    let mut facets = Vec::new();
    let mut corners: Vec<Vec3> = Vec::with_capacity(3);
    let mut open = false;
    let mut last = 0;
    for (k, line) in text.lines().enumerate() {
        let (line_no, mut words) = (k + 1, line.split_whitespace());
        last = line_no;
        let facet = Some(facets.len());
        match words.next() {
            Some("facet") => {
                if open {
                    return Err((line_no, facet, "`facet` before the previous facet's `endfacet`".into()));
                }
                open = true;
                corners.clear();
            }
            Some("vertex") => {
                if !open {
                    return Err((line_no, facet, "`vertex` outside a facet".into()));
                }
                let mut c = [0.0; 3];
                for v in &mut c {
                    let w = words.next().ok_or((line_no, facet, "a vertex needs three coordinates".to_string()))?;
                    *v = w.parse::<f64>().map_err(|_| (line_no, facet, format!("`{w}` is not a number")))?;
                }
                if corners.len() == 3 {
                    return Err((line_no, facet, "a facet with more than three vertices".into()));
                }
                corners.push(vec3(c[0], c[1], c[2]));
            }
            Some("endfacet") => {
                if corners.len() != 3 {
                    return Err((line_no, facet, format!("a facet with {} vertices, not 3", corners.len())));
                }
                facets.push([corners[0], corners[1], corners[2]]);
                open = false;
            }
            Some("solid" | "outer" | "endloop" | "endsolid") | None => {}
            Some(w) => return Err((line_no, facet, format!("unexpected `{w}`"))),
        }
    }
    if open {
        return Err((last, Some(facets.len()), "the file ends inside a facet".into()));
    }
    Ok(facets)
}

/// Binary STL: an 80-byte header, the count, then per facet its normal, three corners (f32)
/// and a zero attribute.
pub(super) fn binary(mesh: &TriangleMesh) -> Vec<u8> {
    let n = mesh.triangles().len();
    let mut out = Vec::with_capacity(84 + 50 * n);
    let mut header = [b' '; 80];
    let title = b"binary STL written by drumdem";
    header[..title.len()].copy_from_slice(title);
    out.extend_from_slice(&header);
    out.extend_from_slice(&(n as u32).to_le_bytes());
    for t in 0..n {
        let normal = mesh.normal(t);
        for p in std::iter::once(normal).chain(mesh.corners(t)) {
            for c in [p.x, p.y, p.z] {
                out.extend_from_slice(&(c as f32).to_le_bytes());
            }
        }
        out.extend_from_slice(&[0, 0]);
    }
    out
}

/// ASCII STL with every coordinate in full precision (a round trip through it is exact).
pub(super) fn ascii(mesh: &TriangleMesh) -> String {
    use std::fmt::Write;
    let mut s = String::with_capacity(256 * mesh.triangles().len() + 64);
    let title: String = mesh.name().chars().filter(|c| c.is_ascii_graphic()).collect();
    let _ = writeln!(s, "solid {title}");
    for t in 0..mesh.triangles().len() {
        let n = mesh.normal(t);
        let _ = writeln!(s, "  facet normal {:e} {:e} {:e}\n    outer loop", n.x, n.y, n.z);
        for p in mesh.corners(t) {
            let _ = writeln!(s, "      vertex {:e} {:e} {:e}", p.x, p.y, p.z);
        }
        let _ = writeln!(s, "    endloop\n  endfacet");
    }
    let _ = writeln!(s, "endsolid {title}");
    s
}
