//! The projection trees over a block of rays: Eq. 1 (or the other RPC
//! operators) level by level, merging rows into running roots, and the
//! streaming tree that stops at an exactly opaque subtree.

use super::*;

/// Reduce one block's tree level by level (node `k` of a level combines
/// positions `2k` and `2k + 1`); returns the root row handle (`None`: the
/// block's rays are all transparent). `leaves` lists the stored rows as
/// `(position, row handle)` in increasing position; an absent position is a
/// row transparent in every ray of the block, an identity child (the other
/// child passes through unchanged, exactly), so only present pairs cost
/// anything. With `skip`, identity nodes within a row are not evaluated
/// either (bit-identical). Every one of the `npad − 1` node positions
/// counts as evaluated or skipped per ray.
#[inline(always)]
pub(super) fn reduce_block(
    store: &mut [[u32; 4]],
    leaves: &mut Vec<(usize, usize)>,
    npad: usize,
    n: NodeArgs,
    skip: bool,
    tree: &mut TreeOps,
) -> Option<usize> {
    let mut width = npad;
    let (mut positions, mut pairs) = (0u64, 0u64);
    while width > 1 {
        let (mut w, mut i) = (0, 0);
        while i < leaves.len() {
            let (p, l) = leaves[i];
            match leaves.get(i + 1) {
                Some(&(q, r)) if p % 2 == 0 && q == p + 1 => {
                    merge_rows(store, l, r, n, skip, tree);
                    pairs += 1;
                    i += 2;
                }
                _ => i += 1,
            }
            leaves[w] = (p / 2, l);
            w += 1;
        }
        leaves.truncate(w);
        positions += (width / 2) as u64;
        width /= 2;
    }
    tree.skipped += (positions - pairs) * n.bw as u64;
    leaves.first().map(|&(_, l)| l)
}

/// One tree node per ray of a block: row `l` (front) ← node(row `l`, row
/// `r`), `l < r`. With `skip`, a node whose left child is opaque or whose
/// right child is transparent keeps the left child, and a transparent left
/// child takes the right one, without evaluating Eq. 1 (bit-identical).
#[inline(always)]
pub(super) fn merge_rows(
    store: &mut [[u32; 4]],
    l: usize,
    r: usize,
    n: NodeArgs,
    skip: bool,
    tree: &mut TreeOps,
) {
    let NodeArgs {
        bw, one, a, quant, ..
    } = n;
    let (lo, hi) = store.split_at_mut(r * BLOCK);
    let (lrow, rrow) = (&mut lo[l * BLOCK..l * BLOCK + bw], &hi[..bw]);
    for (x, &y) in lrow.iter_mut().zip(rrow) {
        if skip && (x[0] == one || y == [0; 4]) {
            tree.skipped += 1;
        } else if skip && *x == [0; 4] {
            tree.skipped += 1;
            *x = y;
        } else {
            tree.nodes += 1;
            *x = rpc::composite_node(*x, y, a, quant);
        }
    }
}

/// [`merge_rows`] with skipping, answering [`opaque_rays`] of the merged
/// row: sixteen rays at once in vector lanes ([`crate::isa::x86::merge16`],
/// every ray's node computed, the same integers and counts) when the
/// instruction set has them, the block is whole and the nodes are narrow
/// (`A ≤ 15`).
#[inline(always)]
pub(super) fn merge_rows_opaque(
    store: &mut [[u32; 4]],
    l: usize,
    r: usize,
    n: NodeArgs,
    tree: &mut TreeOps,
) -> u32 {
    #[cfg(target_arch = "x86_64")]
    if let Some(tok) = n.tok.filter(|_| n.bw == BLOCK && n.a <= 15) {
        let (lo, hi) = store.split_at_mut(r * BLOCK);
        let lrow: &mut [[u32; 4]; BLOCK] =
            (&mut lo[l * BLOCK..(l + 1) * BLOCK]).try_into().unwrap();
        let rrow: &[[u32; 4]; BLOCK] = (&hi[..BLOCK]).try_into().unwrap();
        let (skipped, opaque) = crate::isa::x86::merge16(tok, lrow, rrow, n.a, n.quant);
        let s = skipped.count_ones() as u64;
        tree.skipped += s;
        tree.nodes += BLOCK as u64 - s;
        return opaque;
    }
    merge_rows(store, l, r, n, true, tree);
    opaque_rays(store, l, n.bw, n.one)
}

/// The rays (bit `k` for ray `k`) of row `h` of a block whose opacity is
/// exactly the fixed-point 1.0.
#[inline(always)]
pub(super) fn opaque_rays(store: &[[u32; 4]], h: usize, bw: usize, one: u32) -> u32 {
    store[h * BLOCK..h * BLOCK + bw]
        .iter()
        .enumerate()
        .fold(0, |m, (k, v)| m | (((v[0] == one) as u32) << k))
}

/// A block's compositing tree built as its stored rows arrive front to
/// back. Rows absent from the stream are transparent in every ray of the
/// block (identity children). The stack holds completed subtrees
/// `(first leaf, level, row)`; a subtree whose parent's range ends before
/// the next row's position is merged with its left sibling (when that is on
/// the stack) or passes up unchanged (its sibling is absent): the same
/// association as [`reduce_block`], the same nodes evaluated.
///
/// Once a completed subtree of a ray is opaque (opacity exactly the
/// fixed-point 1.0), nothing behind it changes the ray's root: every node
/// containing it is opaque (a node with an opaque right child has opacity
/// `αL + (1 − αL)·1`, exact) and a node with an opaque left child is that
/// child. `done` marks those rays; their later samples may be taken as
/// transparent.
pub(super) struct StreamTree {
    pub(super) stack: Vec<(usize, u32, usize)>,
    pub(super) top: u32,
    pub(super) pairs: u64,
    pub(super) done: u32,
}

impl StreamTree {
    pub(super) fn new(npad: usize) -> StreamTree {
        StreamTree {
            stack: Vec::with_capacity(64),
            top: npad.trailing_zeros(),
            pairs: 0,
            done: 0,
        }
    }

    pub(super) fn reset(&mut self) {
        self.stack.clear();
        self.pairs = 0;
        self.done = 0;
    }

    /// Close every subtree whose parent ends at or before leaf `p`.
    #[inline(always)]
    pub(super) fn collapse(
        &mut self,
        p: usize,
        store: &mut [[u32; 4]],
        n: NodeArgs,
        tree: &mut TreeOps,
    ) {
        while let Some(&(lo, l, h)) = self.stack.last() {
            if l == self.top {
                break;
            }
            let plo = lo & !((2usize << l) - 1);
            if plo + (2usize << l) > p {
                break;
            }
            self.stack.pop();
            let merged = match self.stack.last() {
                Some(&(llo, ll, lh)) if lo != plo && llo == plo && ll == l => {
                    self.stack.pop();
                    self.done |= merge_rows_opaque(store, lh, h, n, tree);
                    self.pairs += 1;
                    lh
                }
                _ => h,
            };
            self.stack.push((plo, l + 1, merged));
        }
    }

    /// Row `h` (stored) is leaf `p`.
    #[inline(always)]
    pub(super) fn push(
        &mut self,
        p: usize,
        h: usize,
        store: &mut [[u32; 4]],
        n: NodeArgs,
        tree: &mut TreeOps,
    ) {
        self.collapse(p, store, n, tree);
        self.done |= opaque_rays(store, h, n.bw, n.one);
        self.stack.push((p, 0, h));
        // The subtrees leaf `p` completes, now (so opacity is seen early).
        self.collapse(p + 1, store, n, tree);
    }

    /// The root row (`None`: transparent in every ray); counts the node
    /// positions not evaluated.
    #[inline(always)]
    pub(super) fn finish(
        &mut self,
        npad: usize,
        store: &mut [[u32; 4]],
        n: NodeArgs,
        tree: &mut TreeOps,
    ) -> Option<usize> {
        self.collapse(npad, store, n, tree);
        tree.skipped += ((npad - 1) as u64 - self.pairs) * n.bw as u64;
        self.stack.first().map(|&(_, _, h)| h)
    }
}

/// A block's width and the Eq. 1 node's parameters.
#[derive(Clone, Copy)]
pub(super) struct NodeArgs {
    pub(super) bw: usize,
    pub(super) one: u32,
    pub(super) a: u32,
    pub(super) quant: Quant,
    /// The instruction set's token: merges run in vector lanes
    /// ([`merge_rows_opaque`]).
    pub(super) tok: Option<Avx2>,
}

/// Row `s` of a block has been stored (`any`: not transparent in every
/// ray): with `skip` it streams into `stream` (when `any`), otherwise it
/// joins the level-by-level leaves.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn add_row(
    skip: bool,
    any: bool,
    s: usize,
    level: &mut Vec<(usize, usize)>,
    stream: &mut StreamTree,
    store: &mut [[u32; 4]],
    n: NodeArgs,
    tree: &mut TreeOps,
) {
    if !skip {
        level.push((s, s));
    } else if any {
        stream.push(s, s, store, n, tree);
    }
}

/// The root row of a block's tree (see [`add_row`]).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn block_root(
    skip: bool,
    level: &mut Vec<(usize, usize)>,
    stream: &mut StreamTree,
    npad: usize,
    store: &mut [[u32; 4]],
    n: NodeArgs,
    tree: &mut TreeOps,
) -> Option<usize> {
    if skip {
        stream.finish(npad, store, n, tree)
    } else {
        reduce_block(store, level, npad, n, skip, tree)
    }
}

/// Append a block's `bw` roots (row `root` of `store`; transparent when `None`).
#[inline(always)]
pub(super) fn emit_roots(
    out: &mut Vec<[u64; 4]>,
    store: &[[u32; 4]],
    root: Option<usize>,
    bw: usize,
) {
    match root {
        Some(l) => out.extend(
            store[l * BLOCK..l * BLOCK + bw]
                .iter()
                .map(|v| v.map(|x| x as u64)),
        ),
        None => out.extend(std::iter::repeat_n([0u64; 4], bw)),
    }
}
