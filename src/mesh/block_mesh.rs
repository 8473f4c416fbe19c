//! OpenFOAM's blockMesh for straight-edged hex blocks with `simpleGrading`, numbered as Debian's
//! blockMesh (v1912) numbers them: points block by block (i fastest, then j, then k), a point
//! on a face two blocks share kept at its first label (the later block's position); cells block
//! by block in the same order; internal faces upper-triangular; boundary faces patch by patch in
//! the listed order, each listed block face's cell faces as `block::createBoundary` visits them,
//! then, in the default patch (present only when it has faces), the boundary block faces no patch
//! lists, block by block in [`HEX_FACES`] order, their cell faces visited the same way.
use super::hex_builder::{build_hex_mesh, graded_nodes, HEX_FACES};
use super::poly_mesh::{face_centre_area, PatchKind, PolyMesh};
use crate::error::{GritError, Result};
use crate::vec3::*;
use rustc_hash::{FxHashMap, FxHashSet};

/// What a blockMeshDict describes (straight edges, simpleGrading), already read.
#[derive(Clone, Debug)]
pub struct BlockMeshSpec {
    /// `scale` / `convertToMeters`.
    pub scale: f64,
    pub vertices: Vec<Vec3>,
    pub blocks: Vec<HexBlock>,
    /// The `boundary` entries in order.
    pub patches: Vec<BlockPatch>,
    /// Where block faces listed in no patch go (blockMesh's defaultPatch: "defaultFaces", empty).
    pub default_patch: (String, PatchKind),
}

#[derive(Clone, Debug)]
pub struct HexBlock {
    /// Vertex numbers in OpenFOAM's hex order.
    pub vertices: [usize; 8],
    /// Cells along the block's local x1 (v0→v1), x2 (v0→v3), x3 (v0→v4).
    pub cells: [usize; 3],
    /// simpleGrading expansion ratios (last cell / first cell) per direction.
    pub grading: [f64; 3],
}

#[derive(Clone, Debug)]
pub struct BlockPatch {
    pub name: String,
    pub kind: PatchKind,
    pub faces: Vec<[usize; 4]>,
}

/// A block face: (block, local face in [`HEX_FACES`] order).
type BlockFace = (usize, usize);

/// The mesh blockMesh would write for `spec`.
pub fn block_mesh(spec: &BlockMeshSpec) -> Result<PolyMesh> {
    check_spec(spec)?;
    let blocks = &spec.blocks;
    // Block faces by their vertex set; two blocks on one set share that face.
    let mut by_vertices: FxHashMap<[usize; 4], Vec<BlockFace>> = FxHashMap::default();
    for b in 0..blocks.len() {
        for f in 0..6 {
            by_vertices
                .entry(sorted(block_face_vertices(&blocks[b], f)))
                .or_default()
                .push((b, f));
        }
    }
    let mut shared = Vec::new();
    for b in 0..blocks.len() {
        for f in 0..6 {
            match by_vertices[&sorted(block_face_vertices(&blocks[b], f))][..] {
                [_] => {}
                [first, second] if second == (b, f) => {
                    shared.push(face_match(blocks, first, second)?);
                }
                [_, _] => {}
                ref more => {
                    let list: Vec<String> = more.iter().map(|&(b, _)| b.to_string()).collect();
                    return Err(GritError::invalid(
                        format!("blockMeshDict blocks[{b}]"),
                        hex_text(&blocks[b]),
                        format!(
                            "its face {} is a face of blocks {}: a block face can join two blocks \
                             at most; remove the overlapping blocks",
                            face_text(&block_face_vertices(&blocks[b], f)),
                            list.join(", ")
                        ),
                    ));
                }
            }
        }
    }
    let mut listed = listed_faces(spec, &by_vertices)?;

    // Points of every block, unmerged, and their merge into blockMesh's numbering.
    let mut offsets = Vec::with_capacity(blocks.len());
    let mut raw: Vec<Vec3> = Vec::new();
    for blk in blocks {
        offsets.push(raw.len());
        let v = blk.vertices.map(|i| spec.vertices[i]);
        let t: [Vec<f64>; 3] = std::array::from_fn(|d| graded_nodes(blk.cells[d], blk.grading[d]));
        for &z in &t[2] {
            for &y in &t[1] {
                for &x in &t[0] {
                    raw.push(scale(trilinear(&v, x, y, z), spec.scale));
                }
            }
        }
    }
    let label = |b: usize, ijk: [usize; 3]| {
        let n = blocks[b].cells;
        offsets[b] + ijk[0] + (n[0] + 1) * (ijk[1] + (n[1] + 1) * ijk[2])
    };
    let mut root: Vec<usize> = (0..raw.len()).collect();
    for m in &shared {
        for p in 0..=m.cells[0] {
            for q in 0..=m.cells[1] {
                let a = m.in_first(p, q);
                let la = label(m.first.0, face_point(&blocks[m.first.0], m.first.1, a));
                let lb = label(
                    m.second.0,
                    face_point(&blocks[m.second.0], m.second.1, [p, q]),
                );
                let (ra, rb) = (find(&mut root, la), find(&mut root, lb));
                root[ra.max(rb)] = ra.min(rb);
            }
        }
    }
    let (lo, hi) = raw
        .iter()
        .fold(([f64::MAX; 3], [f64::MIN; 3]), |(lo, hi), p| {
            (
                std::array::from_fn(|d| lo[d].min(p[d])),
                std::array::from_fn(|d| hi[d].max(p[d])),
            )
        });
    let tol = 1e-10 * norm(sub(hi, lo));
    let mut merged = vec![0; raw.len()];
    let mut points: Vec<Vec3> = Vec::new();
    for g in 0..raw.len() {
        let r = find(&mut root, g);
        if r == g {
            merged[g] = points.len();
            points.push(raw[g]);
        } else {
            if norm(sub(raw[g], raw[r])) > tol {
                let block_of = |l: usize| offsets.partition_point(|&o| o <= l) - 1;
                let (bg, br) = (block_of(g), block_of(r));
                return Err(GritError::invalid(
                    format!("blockMeshDict blocks[{bg}]"),
                    hex_text(&blocks[bg]),
                    format!(
                        "its points on the face it shares with blocks[{br}] do not meet that \
                         block's ({:?} against {:?}): give both blocks the same grading along \
                         the shared face (a ratio r in one runs as 1/r in a block that numbers \
                         the face the other way)",
                        raw[g], raw[r]
                    ),
                ));
            }
            merged[g] = merged[r];
            // blockMesh writes the points block by block: the last block's position stays.
            points[merged[g]] = raw[g];
        }
    }

    let mut cells: Vec<[usize; 8]> = Vec::new();
    for (b, blk) in blocks.iter().enumerate() {
        let n = blk.cells;
        for k in 0..n[2] {
            for j in 0..n[1] {
                for i in 0..n[0] {
                    let hex = [
                        [i, j, k],
                        [i + 1, j, k],
                        [i + 1, j + 1, k],
                        [i, j + 1, k],
                        [i, j, k + 1],
                        [i + 1, j, k + 1],
                        [i + 1, j + 1, k + 1],
                        [i, j + 1, k + 1],
                    ]
                    .map(|ijk| merged[label(b, ijk)]);
                    if sorted(hex).windows(2).any(|w| w[0] == w[1]) {
                        return Err(GritError::invalid(
                            format!("blockMeshDict blocks[{b}]"),
                            hex_text(blk),
                            format!(
                                "its cell ({i} {j} {k}) collapses when the points of the faces \
                                 it shares with other blocks are merged: join the blocks face to \
                                 face without wrapping a block onto itself"
                            ),
                        ));
                    }
                    cells.push(hex);
                }
            }
        }
    }

    let mut patches: Vec<(&str, PatchKind)> = spec
        .patches
        .iter()
        .map(|p| (p.name.as_str(), p.kind.clone()))
        .collect();
    // The default patch: the boundary block faces no patch lists, block by block.
    let in_patch: FxHashSet<BlockFace> = listed.iter().flatten().copied().collect();
    let unlisted: Vec<BlockFace> = (0..blocks.len())
        .flat_map(|b| (0..6).map(move |f| (b, f)))
        .filter(|&(b, f)| {
            by_vertices[&sorted(block_face_vertices(&blocks[b], f))].len() == 1
                && !in_patch.contains(&(b, f))
        })
        .collect();
    if !unlisted.is_empty() {
        let (name, kind) = &spec.default_patch;
        if let Some(p) = spec.patches.iter().find(|p| &p.name == name) {
            return Err(GritError::invalid(
                "blockMeshDict defaultPatch name",
                name,
                format!(
                    "{} block faces are listed in no patch and go to the default patch, but \
                     boundary entry '{}' has this name already: rename the default patch or \
                     list those block faces",
                    unlisted.len(),
                    p.name
                ),
            ));
        }
        patches.push((name.as_str(), kind.clone()));
        listed.push(unlisted);
    }
    // (patch, rank) of every boundary cell face, keyed by its sorted points.
    let mut rank: FxHashMap<[usize; 4], (usize, usize)> = FxHashMap::default();
    for (p, faces) in listed.iter().enumerate() {
        let mut r = 0;
        for &(b, f) in faces {
            for [a, c] in boundary_cell_faces(blocks[b].cells, f) {
                let quad = [[a, c], [a + 1, c], [a + 1, c + 1], [a, c + 1]]
                    .map(|ac| merged[label(b, face_point(&blocks[b], f, ac))]);
                rank.insert(sorted(quad), (p, r));
                r += 1;
            }
        }
    }
    // Every boundary cell face has its rank; any other is out of range, which build_hex_mesh
    // refuses.
    let unranked = (patches.len(), 0);
    build_hex_mesh(points, &cells, &patches, |_, _, quad| {
        rank.get(&sorted(*quad)).copied().unwrap_or(unranked)
    })
}

/// The rules on single items: scale, vertices, blocks, patch names.
fn check_spec(spec: &BlockMeshSpec) -> Result<()> {
    if !(spec.scale > 0.0 && spec.scale.is_finite()) {
        return Err(GritError::invalid(
            "blockMeshDict scale",
            spec.scale,
            "must be a positive number (the factor from the vertices' unit to metres)",
        ));
    }
    if let Some(i) = spec
        .vertices
        .iter()
        .position(|v| v.iter().any(|x| !x.is_finite()))
    {
        return Err(GritError::invalid(
            format!("blockMeshDict vertices[{i}]"),
            format!("{:?}", spec.vertices[i]),
            "coordinates must be finite numbers",
        ));
    }
    if spec.blocks.is_empty() {
        return Err(GritError::invalid(
            "blockMeshDict blocks",
            "()",
            "list at least one hex block",
        ));
    }
    for (b, blk) in spec.blocks.iter().enumerate() {
        let bad = |rule: String| {
            Err(GritError::invalid(
                format!("blockMeshDict blocks[{b}]"),
                hex_text(blk),
                rule,
            ))
        };
        if let Some(&v) = blk.vertices.iter().find(|&&v| v >= spec.vertices.len()) {
            return bad(format!(
                "vertex {v} is out of range: vertices lists {} points, numbered from 0",
                spec.vertices.len()
            ));
        }
        if sorted(blk.vertices).windows(2).any(|w| w[0] == w[1]) {
            return bad(
                "a vertex appears twice: collapsed (prism or wedge) blocks are not supported, \
                 give the block 8 distinct vertices"
                    .into(),
            );
        }
        if let Some(d) = blk.cells.iter().position(|&n| n == 0) {
            return bad(format!(
                "zero cells along x{}: give every direction at least one cell",
                d + 1
            ));
        }
        if let Some(d) = blk
            .grading
            .iter()
            .position(|&g| !(g > 0.0 && g.is_finite()))
        {
            return bad(format!(
                "simpleGrading ratio {} along x{} must be a positive number (last cell / first \
                 cell; 1 for uniform cells)",
                blk.grading[d],
                d + 1
            ));
        }
        let v = blk.vertices.map(|i| spec.vertices[i]);
        let volume: f64 = HEX_FACES
            .iter()
            .map(|f| {
                let (c, s) = face_centre_area(&v, f);
                dot(c, s) / 3.0
            })
            .sum();
        if !(volume > 0.0) {
            return bad(format!(
                "the block is inside-out (volume {volume:e}): its vertices must run \
                 counter-clockwise seen from v4 over v0..v3 (a right-handed x1, x2, x3); swap \
                 v0..v3 with v4..v7 or list v0..v3 the other way round"
            ));
        }
    }
    for (p, patch) in spec.patches.iter().enumerate() {
        if let Some(q) = spec.patches[..p].iter().position(|o| o.name == patch.name) {
            return Err(GritError::invalid(
                format!("blockMeshDict boundary {}", patch.name),
                &patch.name,
                format!("boundary entry {q} has this name already: give each patch its own name"),
            ));
        }
    }
    Ok(())
}

/// The block faces of each patch, in the listed order, each checked to be a boundary block face
/// listed once.
fn listed_faces(
    spec: &BlockMeshSpec,
    by_vertices: &FxHashMap<[usize; 4], Vec<BlockFace>>,
) -> Result<Vec<Vec<BlockFace>>> {
    let mut owner: FxHashMap<[usize; 4], (usize, usize)> = FxHashMap::default();
    let mut listed = Vec::with_capacity(spec.patches.len());
    for (p, patch) in spec.patches.iter().enumerate() {
        let mut faces = Vec::with_capacity(patch.faces.len());
        for (l, face) in patch.faces.iter().enumerate() {
            let bad = |rule: String| {
                Err(GritError::invalid(
                    format!("blockMeshDict boundary {} faces[{l}]", patch.name),
                    face_text(face),
                    rule,
                ))
            };
            if let Some(&v) = face.iter().find(|&&v| v >= spec.vertices.len()) {
                return bad(format!(
                    "vertex {v} is out of range: vertices lists {} points, numbered from 0",
                    spec.vertices.len()
                ));
            }
            let key = sorted(*face);
            match by_vertices.get(&key) {
                None => {
                    return bad(
                        "these 4 vertices are not the corners of any block's face: list a face \
                         of a block (its 4 vertices in any order)"
                            .into(),
                    )
                }
                Some(blocks) if blocks.len() > 1 => {
                    return bad(format!(
                        "this face is shared by blocks[{}] and blocks[{}], so it is internal: \
                         remove it from the patch (or split the blocks apart to make a baffle)",
                        blocks[0].0, blocks[1].0
                    ))
                }
                Some(blocks) => {
                    if let Some(&(q, m)) = owner.get(&key) {
                        return bad(format!(
                            "this block face is listed already in boundary {} faces[{m}]: a block \
                             face belongs to one patch, list it once",
                            spec.patches[q].name
                        ));
                    }
                    owner.insert(key, (p, l));
                    faces.push(blocks[0]);
                }
            }
        }
        listed.push(faces);
    }
    Ok(listed)
}

/// How the points of a shared block face seen from its second block map onto the first block's.
struct FaceMatch {
    first: BlockFace,
    second: BlockFace,
    /// Cells along the second block's in-face axes.
    cells: [usize; 2],
    /// The second block's face origin in the first block's face indices, and the steps its two
    /// in-face axes make there.
    origin: [usize; 2],
    steps: [[isize; 2]; 2],
}

impl FaceMatch {
    /// Face indices in the first block of point (p, q) of the second block's face.
    fn in_first(&self, p: usize, q: usize) -> [usize; 2] {
        std::array::from_fn(|c| {
            (self.origin[c] as isize
                + p as isize * self.steps[0][c]
                + q as isize * self.steps[1][c]) as usize
        })
    }
}

/// The point map of a face shared by blocks `first` and `second` (first < second), checked to
/// join the blocks from opposite sides with the same cells.
fn face_match(blocks: &[HexBlock], first: BlockFace, second: BlockFace) -> Result<FaceMatch> {
    let (fa, fb) = (
        block_face_vertices(&blocks[first.0], first.1),
        block_face_vertices(&blocks[second.0], second.1),
    );
    let bad = |rule: String| {
        Err(GritError::invalid(
            format!("blockMeshDict blocks[{}]", second.0),
            hex_text(&blocks[second.0]),
            rule,
        ))
    };
    let mut reversed = fb;
    reversed.reverse();
    if !is_rotation(&fa, &reversed) {
        let why = if is_rotation(&fa, &fb) {
            "both blocks lie on the same side of it, so they overlap"
        } else {
            "the two blocks order its corners differently, so they cross"
        };
        return bad(format!(
            "its face {} is also a face of blocks[{}], but {why}: join blocks face to face, \
             one on each side",
            face_text(&fb),
            first.0
        ));
    }
    // Corner (ca, cb) of a face, as the block's global vertex.
    let corner_vertex =
        |(b, f): BlockFace, ca: usize, cb: usize| blocks[b].vertices[face_corner(f, ca, cb)];
    let in_first = |v: usize| -> [isize; 2] {
        let mut at = [0, 0];
        for ca in 0..2 {
            for cb in 0..2 {
                if corner_vertex(first, ca, cb) == v {
                    at = [ca as isize, cb as isize];
                }
            }
        }
        at
    };
    let o = in_first(corner_vertex(second, 0, 0));
    let ea = in_first(corner_vertex(second, 1, 0));
    let eb = in_first(corner_vertex(second, 0, 1));
    let steps = [[ea[0] - o[0], ea[1] - o[1]], [eb[0] - o[0], eb[1] - o[1]]];
    let [ua, va] = face_axes(first.1).1;
    let n_first = [blocks[first.0].cells[ua], blocks[first.0].cells[va]];
    let [ub, vb] = face_axes(second.1).1;
    let cells = [blocks[second.0].cells[ub], blocks[second.0].cells[vb]];
    // The first block's face axis each of the second's in-face axes runs along.
    let along = steps.map(|s| usize::from(s[0] == 0));
    if cells[0] != n_first[along[0]] || cells[1] != n_first[along[1]] {
        return bad(format!(
            "its face {} is also a face of blocks[{}], which has {}×{} cells on it against this \
             block's {}×{} (same edges): give both blocks the same cells along the shared face",
            face_text(&fb),
            first.0,
            n_first[along[0]],
            n_first[along[1]],
            cells[0],
            cells[1]
        ));
    }
    Ok(FaceMatch {
        first,
        second,
        cells,
        origin: [o[0] as usize * n_first[0], o[1] as usize * n_first[1]],
        steps,
    })
}

/// Union-find root with path halving.
fn find(root: &mut [usize], mut l: usize) -> usize {
    while root[l] != l {
        root[l] = root[root[l]];
        l = root[l];
    }
    l
}

/// The point at local coordinates (x, y, z) ∈ [0, 1]³ of a hex by trilinear interpolation.
fn trilinear(v: &[Vec3; 8], x: f64, y: f64, z: f64) -> Vec3 {
    let lerp = |a: Vec3, b: Vec3, t: f64| add(scale(a, 1.0 - t), scale(b, t));
    let bottom = lerp(lerp(v[0], v[1], x), lerp(v[3], v[2], x), y);
    let top = lerp(lerp(v[4], v[5], x), lerp(v[7], v[6], x), y);
    lerp(bottom, top, z)
}

/// Local face `f`'s normal axis and its two in-face axes (a, b), lower first.
fn face_axes(f: usize) -> (usize, [usize; 2]) {
    match f / 2 {
        0 => (0, [1, 2]),
        1 => (1, [0, 2]),
        _ => (2, [0, 1]),
    }
}

/// Local hex vertex at corner (ca, cb) ∈ {0, 1}² of local face `f`.
fn face_corner(f: usize, ca: usize, cb: usize) -> usize {
    let (axis, [u, v]) = face_axes(f);
    let mut bits = [0; 3];
    bits[axis] = f % 2;
    bits[u] = ca;
    bits[v] = cb;
    // Hex order: (0 0), (1 0), (1 1), (0 1) in (i, j) at the bottom, then the same on top.
    [[0, 3], [1, 2]][bits[0]][bits[1]] + 4 * bits[2]
}

/// Block point (i, j, k) at index (a, b) of local face `f`.
fn face_point(blk: &HexBlock, f: usize, ab: [usize; 2]) -> [usize; 3] {
    let (axis, [u, v]) = face_axes(f);
    let mut ijk = [0; 3];
    ijk[axis] = (f % 2) * blk.cells[axis];
    ijk[u] = ab[0];
    ijk[v] = ab[1];
    ijk
}

/// The cell faces on local face `f` by the (a, b) of their first corner, in the order of
/// blockMesh's `block::createBoundary`: k then j on x faces, i then k on y faces, i then j on z
/// faces (outer loop first).
fn boundary_cell_faces(cells: [usize; 3], f: usize) -> impl Iterator<Item = [usize; 2]> {
    let [u, v] = face_axes(f).1;
    let (na, nb) = (cells[u], cells[v]);
    let a_outer = f >= 2;
    (0..na * nb).map(move |r| {
        if a_outer {
            [r / nb, r % nb]
        } else {
            [r % na, r / na]
        }
    })
}

/// Global vertices of local face `f` of a block, outward ([`HEX_FACES`] order).
fn block_face_vertices(blk: &HexBlock, f: usize) -> [usize; 4] {
    HEX_FACES[f].map(|l| blk.vertices[l])
}

fn sorted<const N: usize>(mut v: [usize; N]) -> [usize; N] {
    v.sort_unstable();
    v
}

fn is_rotation(a: &[usize; 4], b: &[usize; 4]) -> bool {
    (0..4).any(|s| (0..4).all(|i| a[i] == b[(i + s) % 4]))
}

/// A block as blockMeshDict writes it.
fn hex_text(blk: &HexBlock) -> String {
    let v: Vec<String> = blk.vertices.iter().map(|v| v.to_string()).collect();
    let [n0, n1, n2] = blk.cells;
    let [g0, g1, g2] = blk.grading;
    format!(
        "hex ({}) ({n0} {n1} {n2}) simpleGrading ({g0} {g1} {g2})",
        v.join(" ")
    )
}

fn face_text(face: &[usize; 4]) -> String {
    format!("({} {} {} {})", face[0], face[1], face[2], face[3])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::box_mesh;

    /// The 8 corners of the box [lo, hi] in hex order.
    fn corners(lo: Vec3, hi: Vec3) -> Vec<Vec3> {
        [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]
            .iter()
            .chain(&[[0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]])
            .map(|b: &[usize; 3]| std::array::from_fn(|d| if b[d] == 0 { lo[d] } else { hi[d] }))
            .collect()
    }

    /// One block on the box [lo, hi] with `box_mesh`'s six patches.
    fn box_spec(lo: Vec3, hi: Vec3, cells: [usize; 3], grading: [f64; 3]) -> BlockMeshSpec {
        let sides = crate::mesh::hex_builder::BOX_PATCHES;
        BlockMeshSpec {
            scale: 1.0,
            vertices: corners(lo, hi),
            blocks: vec![HexBlock {
                vertices: [0, 1, 2, 3, 4, 5, 6, 7],
                cells,
                grading,
            }],
            patches: sides
                .iter()
                .zip(HEX_FACES)
                .map(|((name, kind), f)| BlockPatch {
                    name: name.to_string(),
                    kind: kind.clone(),
                    faces: vec![f],
                })
                .collect(),
            default_patch: ("defaultFaces".into(), PatchKind::Empty),
        }
    }

    /// The unit cube (cells 2×3×4) and beside it [1, 3]×[0, 1]×[0, 1], turned: its x1 runs
    /// along y, x2 along x, x3 down (cells 3×5×4). No patches: all boundary faces default.
    fn two_blocks() -> BlockMeshSpec {
        let mut vertices = corners([0.0; 3], [1.0; 3]);
        vertices.extend([
            [3.0, 0.0, 0.0],
            [3.0, 1.0, 0.0],
            [3.0, 0.0, 1.0],
            [3.0, 1.0, 1.0],
        ]);
        BlockMeshSpec {
            scale: 1.0,
            vertices,
            blocks: vec![
                HexBlock {
                    vertices: [0, 1, 2, 3, 4, 5, 6, 7],
                    cells: [2, 3, 4],
                    grading: [1.0; 3],
                },
                HexBlock {
                    vertices: [5, 6, 11, 10, 1, 2, 9, 8],
                    cells: [3, 5, 4],
                    grading: [1.0; 3],
                },
            ],
            patches: Vec::new(),
            default_patch: ("defaultFaces".into(), PatchKind::Empty),
        }
    }

    fn error(spec: &BlockMeshSpec) -> String {
        match block_mesh(spec) {
            Ok(m) => panic!("expected a refusal, got a mesh of {} cells", m.n_cells()),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn one_block_is_the_box_mesh() {
        let (lo, hi, n) = ([0.1, -0.2, 0.3], [1.1, 0.5, 0.8], [4, 3, 2]);
        let b = block_mesh(&box_spec(lo, hi, n, [1.0; 3])).unwrap();
        let m = box_mesh(lo, hi, n).unwrap();
        assert_eq!(b.n_cells(), m.n_cells());
        assert_eq!(b.points.len(), m.points.len());
        for c in 0..m.n_cells() {
            assert!(norm(sub(b.cell_centres[c], m.cell_centres[c])) < 1e-15);
            assert!((b.cell_volumes[c] / m.cell_volumes[c] - 1.0).abs() < 1e-12);
        }
        let nif = m.n_internal_faces();
        assert_eq!(b.faces[..nif], m.faces[..nif]);
        assert_eq!(b.owner[..nif], m.owner[..nif]);
        assert_eq!(b.neighbour, m.neighbour);
        assert_eq!(b.patches.len(), 6, "no default patch: every face is listed");
        for (pb, pm) in b.patches.iter().zip(&m.patches) {
            assert_eq!((&pb.name, &pb.kind, pb.size), (&pm.name, &pm.kind, pm.size));
            assert!((b.patch_area(&pb.name) / m.patch_area(&pm.name) - 1.0).abs() < 1e-14);
        }
    }

    #[test]
    fn patch_faces_follow_block_create_boundary_order() {
        let b = block_mesh(&box_spec([0.0; 3], [1.0; 3], [2, 3, 4], [1.0; 3])).unwrap();
        // x faces: k outer, j inner; y and z faces: i outer.
        let first_two = |name: &str| {
            let p = b.patch(name).unwrap();
            [p.start, p.start + 1].map(|f| b.face_centres[f])
        };
        let step = |name: &str| {
            let [a, c] = first_two(name);
            sub(c, a).map(|d| (d * 12.0).round() as i64)
        };
        assert_eq!(step("xmin"), [0, 4, 0], "xmin runs j first");
        assert_eq!(step("ymin"), [0, 0, 3], "ymin runs k first");
        assert_eq!(step("zmax"), [0, 4, 0], "zmax runs j first");
    }

    #[test]
    fn two_blocks_share_their_face_and_its_points() {
        let m = block_mesh(&two_blocks()).unwrap();
        assert_eq!(m.n_cells(), 24 + 60);
        // 3·4·5 + 4·6·5 points, less the 4·5 on the shared face.
        assert_eq!(m.points.len(), 60 + 120 - 20);
        // Internal faces of each block, and the 3·4 of the shared face.
        assert_eq!(m.n_internal_faces(), 46 + 133 + 12);
        assert_eq!(m.patches.len(), 1);
        assert_eq!(m.patches[0].name, "defaultFaces");
        assert_eq!(m.patches[0].kind, PatchKind::Empty);
        assert_eq!(m.patches[0].size, 6 * 84 - 2 * 191);
        assert!(m.cell_volumes.iter().all(|&v| v > 0.0));
        assert!((m.total_volume() - 3.0).abs() < 1e-14);
        assert!((m.patch_area("defaultFaces") - 14.0).abs() < 1e-13);
        // The merged points are the grid of the whole box: x at 0, 1/2, 1, 7/5, ..., 3.
        let mut pts: Vec<[i64; 3]> = m
            .points
            .iter()
            .map(|p| [p[0] * 10.0, p[1] * 3.0, p[2] * 4.0].map(|x| x.round() as i64))
            .collect();
        pts.sort_unstable();
        pts.dedup();
        assert_eq!(pts.len(), m.points.len(), "no two points coincide");
    }

    #[test]
    fn graded_block_points_lie_at_graded_nodes() {
        let (n, g) = ([5, 4, 3], [2.0, 0.5, 3.0]);
        let m = block_mesh(&box_spec([0.0; 3], [2.0, 1.0, 3.0], n, g)).unwrap();
        let row = n[0] + 1;
        let layer = row * (n[1] + 1);
        for (i, t) in graded_nodes(n[0], g[0]).into_iter().enumerate() {
            assert!((m.points[i][0] - 2.0 * t).abs() < 1e-15);
        }
        for (j, t) in graded_nodes(n[1], g[1]).into_iter().enumerate() {
            assert!((m.points[j * row][1] - t).abs() < 1e-15);
        }
        for (k, t) in graded_nodes(n[2], g[2]).into_iter().enumerate() {
            assert!((m.points[k * layer][2] - 3.0 * t).abs() < 1e-15);
        }
        let x = |i: usize| m.points[i][0];
        let ratio = (x(5) - x(4)) / (x(1) - x(0));
        assert!((ratio - 2.0).abs() < 1e-12, "last / first cell {ratio}");
    }

    #[test]
    fn default_patch_comes_last_with_the_unlisted_faces() {
        let mut spec = box_spec([0.0; 3], [1.0; 3], [2, 3, 4], [1.0; 3]);
        spec.patches.truncate(2);
        let m = block_mesh(&spec).unwrap();
        let names: Vec<&str> = m.patches.iter().map(|p| p.name.as_str()).collect();
        assert_eq!(names, ["xmin", "xmax", "defaultFaces"]);
        assert_eq!(m.patches[2].size, 2 * (2 * 4 + 2 * 3));
        spec.default_patch.0 = "xmax".into();
        let e = error(&spec);
        assert!(
            e.contains("blockMeshDict defaultPatch name") && e.contains("rename"),
            "{e}"
        );
    }

    #[test]
    fn bad_blocks_are_refused_in_words() {
        let base = box_spec([0.0; 3], [1.0; 3], [2, 3, 4], [1.0; 3]);
        let with = |edit: &dyn Fn(&mut BlockMeshSpec)| {
            let mut s = base.clone();
            edit(&mut s);
            error(&s)
        };
        let e = with(&|s| s.blocks[0].vertices[3] = 8);
        assert!(e.contains("blockMeshDict blocks[0]") && e.contains("vertex 8 is out of range"));
        let e = with(&|s| s.blocks[0].cells[1] = 0);
        assert!(e.contains("blockMeshDict blocks[0]") && e.contains("zero cells along x2"));
        for g in [0.0, -2.0, f64::NAN] {
            let e = with(&|s| s.blocks[0].grading[2] = g);
            assert!(
                e.contains("simpleGrading ratio") && e.contains("along x3"),
                "{e}"
            );
        }
        let e = with(&|s| s.blocks[0].vertices = [4, 5, 6, 7, 0, 1, 2, 3]);
        assert!(
            e.contains("blockMeshDict blocks[0]") && e.contains("inside-out"),
            "{e}"
        );
        let e = with(&|s| s.blocks[0].vertices[7] = 6);
        assert!(e.contains("appears twice"), "{e}");
        let e = with(&|s| s.scale = 0.0);
        assert!(e.contains("blockMeshDict scale"), "{e}");
        let e = with(&|s| s.blocks.clear());
        assert!(e.contains("at least one hex block"), "{e}");
    }

    #[test]
    fn bad_patch_faces_are_refused_in_words() {
        let base = box_spec([0.0; 3], [1.0; 3], [2, 3, 4], [1.0; 3]);
        let with = |edit: &dyn Fn(&mut BlockMeshSpec)| {
            let mut s = base.clone();
            edit(&mut s);
            error(&s)
        };
        let e = with(&|s| s.patches[2].faces.push([0, 1, 2, 4]));
        assert!(
            e.contains("blockMeshDict boundary ymin faces[1]")
                && e.contains("not the corners of any block's face"),
            "{e}"
        );
        let e = with(&|s| s.patches[2].faces.push([0, 1, 2, 9]));
        assert!(
            e.contains("faces[1]") && e.contains("vertex 9 is out of range"),
            "{e}"
        );
        let e = with(&|s| s.patches[1].faces.push([3, 0, 4, 7]));
        assert!(
            e.contains("blockMeshDict boundary xmax faces[1]")
                && e.contains("listed already in boundary xmin faces[0]"),
            "{e}"
        );
        let e = with(&|s| s.patches[1].faces.push([0, 4, 7, 3]));
        assert!(e.contains("listed already in boundary xmin"), "{e}");
        let e = with(&|s| s.patches[1].name = "xmin".into());
        assert!(
            e.contains("blockMeshDict boundary xmin") && e.contains("own name"),
            "{e}"
        );
        let mut spec = two_blocks();
        spec.patches.push(BlockPatch {
            name: "lowerWall".into(),
            kind: PatchKind::Wall,
            faces: vec![[0, 3, 2, 1], [6, 5, 1, 2]],
        });
        let e = error(&spec);
        assert!(
            e.contains("blockMeshDict boundary lowerWall faces[1]")
                && e.contains("shared by blocks[0] and blocks[1], so it is internal"),
            "{e}"
        );
    }

    #[test]
    fn blocks_that_do_not_fit_their_shared_face_are_refused() {
        let with = |edit: &dyn Fn(&mut BlockMeshSpec)| {
            let mut s = two_blocks();
            edit(&mut s);
            error(&s)
        };
        let e = with(&|s| s.blocks[1].cells[2] = 5);
        assert!(
            e.contains("blockMeshDict blocks[1]") && e.contains("same cells along the shared face"),
            "{e}"
        );
        let e = with(&|s| s.blocks[1].grading[0] = 2.0);
        assert!(
            e.contains("blockMeshDict blocks[1]") && e.contains("same grading"),
            "{e}"
        );
        // A grading reversed with the block's direction fits: x3 runs down in block 1.
        let mut s = two_blocks();
        s.blocks[0].grading[2] = 3.0;
        s.blocks[1].grading[2] = 1.0 / 3.0;
        assert!(block_mesh(&s).is_ok());
        // Block 1 mirrored onto block 0's side of the face (and turned right-handed).
        let e = with(&|s| {
            s.vertices[8..].iter_mut().for_each(|v| v[0] = -1.0);
            s.blocks[1].vertices = [5, 1, 8, 10, 6, 2, 9, 11];
        });
        assert!(e.contains("overlap"), "{e}");
        let e = with(&|s| s.blocks.push(s.blocks[1].clone()));
        assert!(e.contains("can join two blocks at most"), "{e}");
    }
}
