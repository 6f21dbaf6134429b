//! The traversal stack every tree walk uses: fixed capacity on the stack, spilling to the heap
//! only for very deep trees.

/// A fixed-capacity stack that falls back to the heap only for very deep trees.
pub(crate) struct Stack<T: Copy + Default> {
    inline: [T; 64],
    len: usize,
    spill: Vec<T>,
}

impl<T: Copy + Default> Stack<T> {
    #[inline(always)]
    pub(crate) fn new() -> Self {
        Stack { inline: [T::default(); 64], len: 0, spill: Vec::new() }
    }
    #[inline(always)]
    pub(crate) fn push(&mut self, v: T) {
        if self.len < 64 {
            self.inline[self.len] = v;
            self.len += 1;
        } else {
            self.spill.push(v);
        }
    }
    #[inline(always)]
    pub(crate) fn pop(&mut self) -> Option<T> {
        if let Some(v) = self.spill.pop() {
            return Some(v);
        }
        if self.len == 0 {
            return None;
        }
        self.len -= 1;
        Some(self.inline[self.len])
    }
}

/// A stack of node indices.
pub(crate) type NodeStack = Stack<u32>;
