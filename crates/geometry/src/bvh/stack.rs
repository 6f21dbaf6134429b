//! The traversal stack every tree walk uses: fixed capacity on the stack, spilling to the heap
//! only for very deep trees.

use std::mem::MaybeUninit;

/// A fixed-capacity stack that falls back to the heap only for very deep trees. Its inline
/// slots are left unwritten until pushed: a walk starts with nothing to clear, which for the
/// packet walks' wide entries would otherwise be kilobytes a walk.
pub(crate) struct Stack<T: Copy> {
    inline: [MaybeUninit<T>; 64],
    len: usize,
    spill: Vec<T>,
}

impl<T: Copy> Stack<T> {
    #[inline(always)]
    pub(crate) fn new() -> Self {
        Stack { inline: [const { MaybeUninit::uninit() }; 64], len: 0, spill: Vec::new() }
    }
    #[inline(always)]
    pub(crate) fn push(&mut self, v: T) {
        if self.len < 64 {
            self.inline[self.len].write(v);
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
        // SAFETY: every slot below `len` was written by `push` (and `T: Copy` reads it out
        // without moving).
        Some(unsafe { self.inline[self.len].assume_init() })
    }
}

/// A stack of node indices.
pub(crate) type NodeStack = Stack<u32>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pops_in_reverse_past_the_inline_slots() {
        let mut s: Stack<u32> = Stack::new();
        for i in 0..200 {
            s.push(i);
        }
        for i in (0..200).rev() {
            assert_eq!(s.pop(), Some(i));
        }
        assert_eq!(s.pop(), None);
        s.push(7);
        assert_eq!(s.pop(), Some(7));
        assert_eq!(s.pop(), None);
    }
}
