//! Values grouped by a small integer key (a vertex, usually) with a counting sort, each group
//! then sorted on its own: the edge map of a mesh in O(F) plus many tiny sorts, where one
//! comparison sort of all 3F half-edges costs several times more on large meshes.

use rayon::prelude::*;

/// `u64` values grouped by a key in `0 .. keys`, each group sorted ascending.
pub(crate) struct Buckets {
    /// Group `k` is `entries[offsets[k] .. offsets[k + 1]]`.
    offsets: Vec<u32>,
    entries: Vec<u64>,
}

impl Buckets {
    /// Groups what `emit` emits as `(key, value)`. `emit` is called twice (once to count, once
    /// to place) and must emit the same pairs both times; every key must be below `keys`.
    pub(crate) fn build(keys: usize, emit: impl Fn(&mut dyn FnMut(u32, u64))) -> Buckets {
        let mut offsets = vec![0u32; keys + 1];
        emit(&mut |k, _| offsets[k as usize + 1] += 1);
        for k in 0..keys {
            offsets[k + 1] += offsets[k];
        }
        let mut next = offsets[..keys].to_vec();
        let mut entries = vec![0u64; offsets[keys] as usize];
        emit(&mut |k, v| {
            let at = &mut next[k as usize];
            entries[*at as usize] = v;
            *at += 1;
        });
        // Sort each group, in parallel over runs of whole groups.
        let pieces = (rayon::current_num_threads() * 8).max(1);
        let per = keys.div_ceil(pieces).max(1);
        let mut chunks = Vec::with_capacity(pieces);
        let mut rest: &mut [u64] = &mut entries;
        for k0 in (0..keys).step_by(per) {
            let k1 = (k0 + per).min(keys);
            let (chunk, tail) = rest.split_at_mut((offsets[k1] - offsets[k0]) as usize);
            chunks.push((k0, k1, chunk));
            rest = tail;
        }
        chunks.into_par_iter().for_each(|(k0, k1, chunk)| {
            let base = offsets[k0];
            for k in k0..k1 {
                chunk[(offsets[k] - base) as usize..(offsets[k + 1] - base) as usize].sort_unstable();
            }
        });
        Buckets { offsets, entries }
    }

    /// Number of keys.
    pub(crate) fn keys(&self) -> usize {
        self.offsets.len() - 1
    }

    /// Key `k`'s values, ascending.
    pub(crate) fn group(&self, k: usize) -> &[u64] {
        &self.entries[self.offsets[k] as usize..self.offsets[k + 1] as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groups_and_sorts_like_a_full_sort() {
        let pairs: Vec<(u32, u64)> = (0..10_000u64).map(|i| ((i * 7919 % 97) as u32, i * 104_729 % 1000)).collect();
        let b = Buckets::build(100, |emit| pairs.iter().for_each(|&(k, v)| emit(k, v)));
        let mut sorted = pairs.clone();
        sorted.sort_unstable();
        let mut got = Vec::new();
        for k in 0..b.keys() {
            got.extend(b.group(k).iter().map(|&v| (k as u32, v)));
        }
        assert_eq!(got, sorted);
    }
}
