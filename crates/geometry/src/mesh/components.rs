//! Connected components of a mesh's vertices.

use super::Mesh;
use super::union_find::UnionFind;

/// The connected components of a mesh's vertices, joined through its triangles: every vertex's
/// component label (0-based, in order of each component's first vertex) and each component's
/// vertex count. A vertex no triangle uses is a component of its own.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Components {
    label: Vec<u32>,
    size: Vec<u32>,
}

impl Components {
    /// One union–find pass over the triangles, O(F α(V) + V).
    pub fn of(mesh: &Mesh) -> Components {
        let mut uf = UnionFind::new(mesh.vertex_count());
        for t in &mesh.triangles {
            uf.union(t[0], t[1]);
            uf.union(t[1], t[2]);
        }
        let mut root_label = vec![u32::MAX; mesh.vertex_count()];
        let (mut label, mut size) = (Vec::with_capacity(mesh.vertex_count()), Vec::new());
        for v in 0..mesh.vertex_count() as u32 {
            let r = uf.find(v) as usize;
            if root_label[r] == u32::MAX {
                root_label[r] = size.len() as u32;
                size.push(0);
            }
            label.push(root_label[r]);
            size[root_label[r] as usize] += 1;
        }
        Components { label, size }
    }

    /// Number of components (isolated vertices included).
    pub fn count(&self) -> usize {
        self.size.len()
    }

    /// Vertex `v`'s component.
    pub fn label(&self, v: u32) -> u32 {
        self.label[v as usize]
    }

    /// Whether some component has some but not all of its vertices among `members` (distinct
    /// vertices); `counts` is scratch, reused across calls.
    pub fn partly(&self, members: &[u32], counts: &mut Vec<u32>) -> bool {
        if members.is_empty() {
            return false;
        }
        // One component (most meshes): partly when some but not all are members (`members`
        // are distinct vertices).
        if let [size] = self.size[..] {
            return (members.len() as u32) < size;
        }
        counts.clear();
        counts.resize(self.size.len(), 0);
        for &m in members {
            counts[self.label[m as usize] as usize] += 1;
        }
        counts.iter().zip(&self.size).any(|(&c, &s)| c > 0 && c < s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn two_triangles_apart_and_an_isolated_vertex() {
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z, Vec3::ONE, -Vec3::X, Vec3::splat(5.0)];
        let m = Mesh::new(p, vec![[0, 1, 2], [3, 4, 5]]).unwrap();
        let c = Components::of(&m);
        assert_eq!(c.count(), 3, "two triangles and vertex 6");
        assert_eq!((c.label(0), c.label(2), c.label(3), c.label(6)), (0, 0, 1, 2));
        let mut scratch = Vec::new();
        assert!(c.partly(&[0, 1], &mut scratch), "two of the first triangle's three");
        assert!(!c.partly(&[0, 1, 2], &mut scratch), "the whole first component");
        assert!(!c.partly(&[], &mut scratch));
    }
}
