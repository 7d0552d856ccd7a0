//! The search structure behind [`LookupMap::project`](crate::LookupMap::project): a map's
//! cells in a tree of blocks (32 × 32 bins), tiles (8 × 8) and quads (4 × 2), each node bounded
//! by the swing and twist bound of the module docs, searched depth first, the bins of a quad
//! evaluated exactly, 8 at a time.
//!
//! The tables are kept small because a query is bound by memory more than by arithmetic: a
//! node is 40 bytes (its centre swing, radius and twist hull), a bin 32 (its rectangle and first
//! interval), both in structures of arrays of 8; a tile's quads and a quad's bins fill one
//! chunk of 8 each, and the children of the nodes that pass are prefetched together. A node's
//! children are bounded only against the best candidate found so far, which only improves, so a
//! node that fails once is dropped at once; the lanes that pass are picked from one comparison
//! mask, not lane by lane.

use super::{PROJECTION_EDGE as EDGE, PROJECTION_MIN_WIDTH as MIN_WIDTH, PROJECTION_RIM as RIM};
use crate::lookup_map::LookupMap;
use crate::swing_twist::{Composition, SwingTwist};
use glam::Quat;
use std::f32::consts::PI;

/// Bins per side `(s1, s2)` of the nodes of each level of the tree, top first: blocks, tiles,
/// quads. A tile holds 8 quads and a quad 8 bins: one chunk each.
const SIDES: [(u32, u32); 3] = [(32, 32), (8, 8), (4, 2)];
/// Nodes and bins per chunk: one SIMD register of `f32` with AVX2.
const LANES: usize = 8;
const _: () = assert!(SIDES[2].0 * SIDES[2].1 <= LANES as u32, "a quad's bins fill one chunk");
/// Added to every node's radius so that `f32` rounding in the bound cannot prune the best cell.
const SLACK: f64 = 1e-5;

/// One twist interval, clipped to `[−π, π]` and shrunk by [`EDGE`].
#[derive(Clone, Copy, Debug)]
struct Interval {
    lo: f32,
    hi: f32,
    /// `cos(lo/2), sin(lo/2), cos(hi/2), sin(hi/2)`.
    half: [f32; 4],
}

impl Interval {
    fn new(lo: f32, hi: f32) -> Self {
        let (sl, cl) = (0.5 * lo).sin_cos();
        let (sh, ch) = (0.5 * hi).sin_cos();
        Self { lo, hi, half: [cl, sl, ch, sh] }
    }
}

/// One bin that allows a twist.
#[derive(Clone, Copy, Debug)]
struct Cell {
    /// `[lo1, hi1, lo2, hi2]`: the bin's rectangle, radians, shrunk by [`EDGE`].
    rect: [f32; 4],
    /// The point of the shrunk rectangle nearest the origin (within `π − RIM` of it).
    inner: [f32; 2],
    /// Whether part of the rectangle lies beyond `π − RIM` from the origin.
    rim: bool,
    /// The bin's first interval, kept here so that the answer's cell is read once.
    first: Interval,
    /// The bin's other intervals, `intervals[start..end]` (most bins have none).
    start: u32,
    end: u32,
}

/// [`LANES`] nodes as a structure of arrays: each node's centre swing `S`, the swing quaternion
/// `(x, 0, z, w)` of the centre of the rectangle holding its bins, the half-diagonal `ρ` of that
/// rectangle, and the hull `[lo, hi]` of its bins' twist intervals. Padding lanes have a zero
/// centre and `sin(ρ/2) = −1`: their bound is −1, below every candidate's `|q·r| ≥ 0`, so they
/// are never visited. (A NaN centre would not do: `f32::min` drops the NaN and the bound
/// becomes 1.)
#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
struct NodeChunk {
    sx: [f32; LANES],
    sz: [f32; LANES],
    sw: [f32; LANES],
    /// `cos(ρ/2)`, `sin(ρ/2)`, `2·sin(ρ/4)` of the radius `ρ`.
    cos_r: [f32; LANES],
    sin_r: [f32; LANES],
    chord: [f32; LANES],
    /// `cos(lo/2), sin(lo/2), cos(hi/2), sin(hi/2)` of the twist hull.
    cl: [f32; LANES],
    sl: [f32; LANES],
    ch: [f32; LANES],
    sh: [f32; LANES],
}

impl NodeChunk {
    const PADDING: Self = Self {
        sx: [0.0; LANES],
        sz: [0.0; LANES],
        sw: [0.0; LANES],
        cos_r: [1.0; LANES],
        sin_r: [-1.0; LANES],
        chord: [0.0; LANES],
        cl: [1.0; LANES],
        sl: [0.0; LANES],
        ch: [1.0; LANES],
        sh: [0.0; LANES],
    };
}

/// [`LANES`] bins as a structure of arrays: the shrunk rectangle and the first interval's
/// half-angle cosines and sines.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
struct BinChunk {
    lo1: [f32; LANES],
    hi1: [f32; LANES],
    lo2: [f32; LANES],
    hi2: [f32; LANES],
    cl: [f32; LANES],
    sl: [f32; LANES],
    ch: [f32; LANES],
    sh: [f32; LANES],
}

impl BinChunk {
    const PADDING: Self = Self {
        lo1: [0.0; LANES],
        hi1: [0.0; LANES],
        lo2: [0.0; LANES],
        hi2: [0.0; LANES],
        cl: [1.0; LANES],
        sl: [0.0; LANES],
        ch: [1.0; LANES],
        sh: [0.0; LANES],
    };
}

/// One level of the tree: nodes in chunks, and each node's children (a chunk-aligned range of
/// the next level).
#[derive(Debug, Default)]
struct Level {
    chunks: Vec<NodeChunk>,
    children: Vec<(u32, u32)>,
    /// Each node's rectangle and twist hull `(lo, hi)`, for the level above (while building;
    /// emptied once the tables are built).
    extents: Vec<Extent>,
}

/// What a node covers: a rectangle of swing `[lo1, hi1, lo2, hi2]` and a twist hull.
#[derive(Clone, Copy, Debug)]
struct Extent {
    rect: [f64; 4],
    twist: (f32, f32),
}

impl Extent {
    const EMPTY: Self =
        Self { rect: [f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY], twist: (PI, -PI) };

    fn union(self, o: Self) -> Self {
        let (a, b) = (self.rect, o.rect);
        Self {
            rect: [a[0].min(b[0]), a[1].max(b[1]), a[2].min(b[2]), a[3].max(b[3])],
            twist: (self.twist.0.min(o.twist.0), self.twist.1.max(o.twist.1)),
        }
    }
}

impl Level {
    /// Appends nodes `(extent, children)`, padded to whole chunks; returns their range.
    fn push_group(&mut self, nodes: &[(Extent, (u32, u32))]) -> (u32, u32) {
        let start = self.children.len() as u32;
        for group in nodes.chunks(LANES) {
            let mut chunk = NodeChunk::PADDING;
            for (l, &(e, kids)) in group.iter().enumerate() {
                let [a1, b1, a2, b2] = e.rect;
                let [sx, _, sz, sw] = swing_quat_exact(0.5 * (a1 + b1), 0.5 * (a2 + b2));
                let rho = (0.5 * (b1 - a1).hypot(b2 - a2) + SLACK) as f32;
                (chunk.sx[l], chunk.sz[l], chunk.sw[l]) = (sx, sz, sw);
                (chunk.cos_r[l], chunk.sin_r[l], chunk.chord[l]) =
                    ((0.5 * rho).cos(), (0.5 * rho).sin(), 2.0 * (0.25 * rho).sin());
                [chunk.cl[l], chunk.sl[l], chunk.ch[l], chunk.sh[l]] = Interval::new(e.twist.0, e.twist.1).half;
                self.children.push(kids);
                self.extents.push(e);
            }
            self.children.resize((self.chunks.len() + 1) * LANES, (0, 0));
            self.extents.resize((self.chunks.len() + 1) * LANES, Extent::EMPTY);
            self.chunks.push(chunk);
        }
        (start, self.children.len() as u32)
    }

    /// The union of the extents of the nodes in `range`.
    fn extent(&self, range: (u32, u32)) -> Extent {
        self.extents[range.0 as usize..range.1 as usize].iter().fold(Extent::EMPTY, |a, &b| a.union(b))
    }
}

/// The sort key of bin `(i1, i2)`: its block, tile and quad, then itself.
fn key(i1: u32, i2: u32) -> [u32; 8] {
    let [(a1, a2), (b1, b2), (c1, c2)] = SIDES;
    [i2 / a2, i1 / a1, i2 / b2, i1 / b1, i2 / c2, i1 / c1, i2, i1]
}

/// What a bin chunk's lanes hold beyond their geometry (one 8-byte look-up per chunk).
#[derive(Clone, Copy, Debug)]
struct ChunkInfo {
    /// The cell of lane 0: a chunk holds the bins of one quad, whose cells are numbered
    /// consecutively, so lane `l` holds cell `cell + l`.
    cell: u32,
    /// The lanes that hold a bin, one bit each (the rest are padding).
    used: u8,
    /// The lanes that the 8-lane pass cannot judge alone, one bit each: rim bins (the candidate
    /// must be pulled into the disk) and bins with more than one interval.
    special: u8,
}

/// The search structure of one map.
#[derive(Debug)]
pub(crate) struct Tables {
    /// One level per entry of [`SIDES`].
    levels: Vec<Level>,
    /// The bins of every quad, one chunk per quad; a quad's children are `(chunk, chunk + 1)`.
    bins: Vec<BinChunk>,
    /// Per chunk of [`Self::bins`], its first cell, its used lanes and its special lanes.
    chunk_info: Vec<ChunkInfo>,
    cells: Vec<Cell>,
    /// The intervals of the bins that have more than one, but for each one's first.
    intervals: Vec<Interval>,
    /// The grid; the box `(x0, y0, w, h)` of bins `[x0, x0 + w) × [y0, y0 + h)` that holds
    /// every cell; and per bin of the box, row by row, the chunk of its cell (`u32::MAX` for
    /// none): the query's own quad is tried first, found with one look-up.
    grid: crate::bins::Grid,
    own_box: (u32, u32, u32, u32),
    own: Vec<u32>,
    /// Likewise per tile (`SIDES[1]` bins a side) of the box `(x0, y0, w, h)` of tiles that
    /// holds every cell, its node in the tile level (`u32::MAX` for none): a query whose first
    /// candidate is close searches only the tiles around it.
    tile_box: (u32, u32, u32, u32),
    tiles: Vec<u32>,
}

/// `S(s)` in f64, rounded: for the nodes' centres, built once.
fn swing_quat_exact(s1: f64, s2: f64) -> [f32; 4] {
    let theta = s1.hypot(s2);
    let k = if theta < 1e-12 { 0.5 } else { (0.5 * theta).sin() / theta };
    [(k * s1) as f32, 0.0, (k * s2) as f32, (0.5 * theta).cos() as f32]
}

impl Tables {
    pub(crate) fn build(map: &LookupMap) -> Self {
        let grid = map.grid();
        let lim = f64::from(PI - RIM);
        let edge = f64::from(EDGE);
        // (sort key, cell, intervals) of every bin that can hold a candidate.
        let mut entries: Vec<([u32; 8], Cell, Vec<Interval>)> = Vec::with_capacity(map.occupied_bins());
        for (b, ivs) in map.valid_bins() {
            let intervals: Vec<Interval> = ivs
                .iter()
                .filter_map(|&[lo, hi]| {
                    let (lo, hi) = (lo.max(-PI), hi.min(PI));
                    // Narrower intervals hold no rotation sure to survive an f32 round trip (a
                    // single twist of a single sample, for example).
                    (hi - lo >= MIN_WIDTH).then(|| Interval::new(lo + EDGE, hi - EDGE))
                })
                .collect();
            if intervals.is_empty() {
                continue;
            }
            let (i1, i2) = grid.axes_of(b);
            let (c1, c2) = grid.corner_deg(i1, i2);
            let (w1, w2) = grid.size_deg(i1, i2);
            let (a1, a2) = (f64::from(c1).to_radians(), f64::from(c2).to_radians());
            let (b1, b2) = (a1 + f64::from(w1).to_radians(), a2 + f64::from(w2).to_radians());
            if b1 - a1 < f64::from(MIN_WIDTH) || b2 - a2 < f64::from(MIN_WIDTH) {
                continue;
            }
            let (lo1, hi1, lo2, hi2) = (a1 + edge, b1 - edge, a2 + edge, b2 - edge);
            let inner = [0f64.clamp(lo1, hi1), 0f64.clamp(lo2, hi2)];
            if inner[0].hypot(inner[1]) > lim {
                // The bin lies (almost) wholly beyond a swing of π − RIM: no candidate there.
                continue;
            }
            let far = lo1.abs().max(hi1.abs()).hypot(lo2.abs().max(hi2.abs()));
            let cell = Cell {
                rect: [lo1 as f32, hi1 as f32, lo2 as f32, hi2 as f32],
                inner: inner.map(|v| v as f32),
                rim: far > lim,
                start: 0,
                end: 0,
                first: intervals[0],
            };
            entries.push((key(i1, i2), cell, intervals));
        }
        entries.sort_by_key(|e| e.0);
        let mut t = Self {
            levels: SIDES.iter().map(|_| Level::default()).collect(),
            bins: Vec::new(),
            chunk_info: Vec::new(),
            cells: Vec::new(),
            intervals: Vec::new(),
            grid,
            own_box: (0, 0, 0, 0),
            own: Vec::new(),
            tile_box: (0, 0, 0, 0),
            tiles: Vec::new(),
        };
        let keys: Vec<[u32; 8]> = entries.iter().map(|e| e.0).collect();
        let mut bins: Vec<Option<(Cell, Vec<Interval>)>> = entries.into_iter().map(|e| Some((e.1, e.2))).collect();
        if !keys.is_empty() {
            t.build_children(&keys, 0, &mut bins);
        }
        // Cells are numbered in key order (the tree is built depth first over the sorted keys),
        // so cell `k` lies in the last chunk whose first cell is at most `k`.
        let chunk_of = |k: u32| t.chunk_info.partition_point(|i| i.cell <= k) as u32 - 1;
        if let (Some(x0), Some(y0)) = (keys.iter().map(|k| k[7]).min(), keys.iter().map(|k| k[6]).min()) {
            let w = keys.iter().map(|k| k[7]).max().unwrap_or(x0) - x0 + 1;
            let h = keys.iter().map(|k| k[6]).max().unwrap_or(y0) - y0 + 1;
            t.own_box = (x0, y0, w, h);
            let mut own = vec![u32::MAX; (w * h) as usize];
            for (k, key) in keys.iter().enumerate() {
                own[((key[6] - y0) * w + key[7] - x0) as usize] = chunk_of(k as u32);
            }
            t.own = own;
            let (tw, th) = SIDES[1];
            let (tx0, ty0) = (x0 / tw, y0 / th);
            let (tx1, ty1) = ((x0 + w - 1) / tw, (y0 + h - 1) / th);
            let (nw, nh) = (tx1 - tx0 + 1, ty1 - ty0 + 1);
            let mut tiles = vec![u32::MAX; (nw * nh) as usize];
            for (n, e) in t.levels[1].extents.iter().enumerate() {
                // A tile's extent lies inside it, so its centre names it (padding is empty).
                if e.rect[0].is_finite() {
                    let centre = |a: f64, b: f64| t.grid.axis_bin((0.5 * (a + b)) as f32);
                    let (tx, ty) = (centre(e.rect[0], e.rect[1]) / tw, centre(e.rect[2], e.rect[3]) / th);
                    tiles[((ty - ty0) * nw + tx - tx0) as usize] = n as u32;
                }
            }
            t.tile_box = (tx0, ty0, nw, nh);
            t.tiles = tiles;
        }
        // The extents served the build only; the tables are kept for the map's life.
        for level in &mut t.levels {
            level.extents = Vec::new();
            level.chunks.shrink_to_fit();
            level.children.shrink_to_fit();
        }
        t.bins.shrink_to_fit();
        t.chunk_info.shrink_to_fit();
        t.cells.shrink_to_fit();
        t.intervals.shrink_to_fit();
        t
    }

    /// Builds the nodes of level `depth` for the bins of `keys` (one group of the level above,
    /// or all bins for the top level), pushes them as one chunk-aligned group and returns its
    /// range; `bins` holds each bin's cell and intervals, taken as the bins are placed.
    fn build_children(
        &mut self,
        keys: &[[u32; 8]],
        depth: usize,
        bins: &mut [Option<(Cell, Vec<Interval>)>],
    ) -> (u32, u32) {
        let mut nodes = Vec::new();
        let mut a = 0;
        while a < keys.len() {
            let group = &keys[a][..2 * depth + 2];
            let b = a + keys[a..].iter().take_while(|k| &k[..2 * depth + 2] == group).count();
            let (children, extent) = if depth + 1 < SIDES.len() {
                let range = self.build_children(&keys[a..b], depth + 1, &mut bins[a..b]);
                (range, self.levels[depth + 1].extent(range))
            } else {
                self.place_bins(&mut bins[a..b])
            };
            nodes.push((extent, children));
            a = b;
        }
        self.levels[depth].push_group(&nodes)
    }

    /// Places the bins of one quad (at most [`LANES`]) in one chunk: its range and extent.
    fn place_bins(&mut self, bins: &mut [Option<(Cell, Vec<Interval>)>]) -> ((u32, u32), Extent) {
        let c = self.bins.len();
        self.bins.push(BinChunk::PADDING);
        self.chunk_info.push(ChunkInfo { cell: self.cells.len() as u32, used: 0, special: 0 });
        let mut extent = Extent::EMPTY;
        for (l, entry) in bins.iter_mut().enumerate() {
            let (mut cell, ivs) = entry.take().expect("each bin is placed once");
            let chunk = &mut self.bins[c];
            [chunk.lo1[l], chunk.hi1[l], chunk.lo2[l], chunk.hi2[l]] = cell.rect;
            [chunk.cl[l], chunk.sl[l], chunk.ch[l], chunk.sh[l]] = ivs[0].half;
            self.chunk_info[c].used |= 1 << l;
            if cell.rim || ivs.len() > 1 {
                self.chunk_info[c].special |= 1 << l;
            }
            for iv in &ivs {
                let rect = cell.rect.map(f64::from);
                extent = extent.union(Extent { rect, twist: (iv.lo, iv.hi) });
            }
            cell.start = self.intervals.len() as u32;
            self.intervals.extend(&ivs[1..]);
            cell.end = self.intervals.len() as u32;
            debug_assert_eq!(self.chunk_info[c].cell + l as u32, self.cells.len() as u32);
            self.cells.push(cell);
        }
        ((c as u32, c as u32 + 1), extent)
    }

    /// The best cell for the query `q` (unit, in the map's frame) with swing parameters
    /// `(s1, s2)`, or `None` for a map without cells.
    pub(crate) fn search(&self, q: Quat, s1: f32, s2: f32, composition: Composition) -> Option<Best> {
        let query = Query { q: [q.x, q.y, q.z, q.w], sign: composition.sign(), s1, s2 };
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
            // SAFETY: the CPU has been checked to support AVX2 and FMA.
            return unsafe { self.search_avx2(&query) };
        }
        self.search_with(&query)
    }

    /// [`Self::search_with`] compiled for AVX2 + FMA: a chunk is a few 8-lane instructions.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn search_avx2(&self, query: &Query) -> Option<Best> {
        self.search_with(query)
    }

    #[inline(always)]
    fn search_with(&self, query: &Query) -> Option<Best> {
        let mut best = self.seed(query);
        if !self.search_near(query, &mut best) {
            self.search_tree(query, &mut best);
        }
        (best.cell != u32::MAX).then_some(best)
    }

    /// The first candidate: the best of the query's own quad, or, if its bin holds no cell, of
    /// the quads of the nearest ring of bins around it that hold any (up to two bins away);
    /// none if there are none.
    #[inline(always)]
    fn seed(&self, query: &Query) -> Best {
        let mut best = Best { dot: -1.0, cell: u32::MAX, interval: FIRST };
        // The query's own bin first: a twist past its interval is usually best clamped there,
        // and a good first cell prunes most of the tree.
        let (x0, y0, w, h) = self.own_box;
        let (x, y) = (self.grid.axis_bin(query.s1).wrapping_sub(x0), self.grid.axis_bin(query.s2).wrapping_sub(y0));
        let chunk_at = |dx: i32, dy: i32| {
            let (x, y) = (x.wrapping_add_signed(dx), y.wrapping_add_signed(dy));
            if x < w && y < h { self.own.get((y * w + x) as usize).copied().filter(|&c| c != u32::MAX) } else { None }
        };
        if let Some(c) = chunk_at(0, 0) {
            self.scan_chunk(c as usize, query, &mut best);
        } else {
            // Not a cell: the quads of the cells of the nearest ring of bins around it that
            // holds any.
            let mut last = u32::MAX;
            for r in 1..=2i32 {
                for d in -r..r {
                    for (dx, dy) in [(d, -r), (r, d), (-d, r), (-r, -d)] {
                        if let Some(c) = chunk_at(dx, dy)
                            && c != last
                        {
                            self.scan_chunk(c as usize, query, &mut best);
                            last = c;
                        }
                    }
                }
                if best.cell != u32::MAX {
                    break;
                }
            }
        }
        best
    }

    /// The whole tree, pruned against `best` and improving it.
    #[inline(always)]
    fn search_tree(&self, query: &Query, best: &mut Best) {
        let blocks = &self.levels[0];
        // Depth first: in each group of nodes the one nearest by the score at its centre
        // first, so that the pruning soon works from a good cell; then the others whose bound
        // beats the best cell found, in table order (once the nearest has been searched the best
        // cell is seldom improved, so sorting the rest costs more than it prunes). The blocks are
        // taken in windows of 64 (all of them, for maps of up to 64 blocks).
        let all = blocks.children.len() as u32;
        for window in (0..all).step_by(MAX_TOP) {
            let mut top = Scored::<MAX_TOP>::new(blocks, (window, (window + MAX_TOP as u32).min(all)), query, best.dot);
            if let Some((b, u)) = top.take_first()
                && u > best.dot
            {
                self.visit_block(blocks.children[(window + b) as usize], query, best);
            }
            for (b, u) in top.order() {
                if u > best.dot {
                    self.visit_block(blocks.children[(window + b) as usize], query, best);
                }
            }
        }
    }

    /// Searches only the tiles within reach of the best candidate so far, `δ` away: those
    /// holding the bins of the square about the query's swing that bounds the disk of radius
    /// `δ·(θ + δ)/sin(θ + δ)`, outside which no cell can beat it (the projection module's docs
    /// say why), if they are at most 3 × 3. Returns whether it did, and so `best` is the answer.
    #[inline(always)]
    fn search_near(&self, query: &Query, best: &mut Best) -> bool {
        if best.cell == u32::MAX {
            return false;
        }
        // `δ` with room for `f32` rounding in the dot products (about 10⁻³ rad near 1).
        let delta = 2.0 * (best.dot - 4e-7).clamp(-1.0, 1.0).acos() + 2e-3;
        let reach = query.s1.hypot(query.s2) + delta;
        if reach >= NEAR_REACH {
            return false;
        }
        let r = 1.01 * delta * reach / reach.sin() + 1e-4;
        let (tw, th) = SIDES[1];
        let near = |s: f32, side: u32| (self.grid.axis_bin(s - r) / side, self.grid.axis_bin(s + r) / side);
        let ((a1, b1), (a2, b2)) = (near(query.s1, tw), near(query.s2, th));
        if b1 - a1 > 2 || b2 - a2 > 2 {
            return false;
        }
        let (x0, y0, w, h) = self.tile_box;
        for ty in a2..=b2 {
            for tx in a1..=b1 {
                let (x, y) = (tx.wrapping_sub(x0), ty.wrapping_sub(y0));
                if x < w
                    && y < h
                    && let Some(&n) = self.tiles.get((y * w + x) as usize)
                    && n != u32::MAX
                {
                    self.visit_tile(self.levels[1].children[n as usize], query, best);
                }
            }
        }
        true
    }

    /// The tiles of a block (`range`), as [`Self::search_tree`] takes blocks.
    #[inline(always)]
    fn visit_block(&self, range: (u32, u32), query: &Query, best: &mut Best) {
        let tiles = &self.levels[1];
        let mut ts = Scored::<MAX_CHILDREN>::new(tiles, range, query, best.dot);
        for t in ts.indices() {
            let (start, end) = tiles.children[range.0 as usize + t as usize];
            self.levels[2].chunks[start as usize / LANES..end as usize / LANES].iter().for_each(prefetch);
        }
        if let Some((t, u)) = ts.take_first()
            && u > best.dot
        {
            self.visit_tile(tiles.children[range.0 as usize + t as usize], query, best);
        }
        for (t, u) in ts.order() {
            if u > best.dot {
                self.visit_tile(tiles.children[range.0 as usize + t as usize], query, best);
            }
        }
    }

    /// The quads of a tile (`range`), each scanned bin by bin.
    #[inline(always)]
    fn visit_tile(&self, range: (u32, u32), query: &Query, best: &mut Best) {
        let quads = &self.levels[2];
        let mut qs = Scored::<MAX_CHILDREN>::new(quads, range, query, best.dot);
        let chunk = |k: u32| quads.children[range.0 as usize + k as usize].0 as usize;
        for k in qs.indices() {
            prefetch(&self.bins[chunk(k)]);
            prefetch(&self.chunk_info[chunk(k)]);
        }
        if let Some((k, u)) = qs.take_first()
            && u > best.dot
        {
            self.scan_chunk(chunk(k), query, best);
        }
        for (k, u) in qs.order() {
            if u > best.dot {
                self.scan_chunk(chunk(k), query, best);
            }
        }
    }

    /// Evaluates every bin of chunk `c` (one quad) exactly.
    #[inline(always)]
    fn scan_chunk(&self, c: usize, query: &Query, best: &mut Best) {
        let dots = candidates(&self.bins[c], query);
        let ChunkInfo { cell, used, special } = self.chunk_info[c];
        // The lanes that may win, in lane order: special ones, and those beating the best so
        // far (which only rises, so no other lane can win later in the chunk).
        let mut lanes = (above(&dots, best.dot) | u32::from(special)) & u32::from(used);
        while lanes != 0 {
            let l = lanes.trailing_zeros();
            lanes &= lanes - 1;
            if special >> l & 1 == 1 {
                self.scan_special(cell + l, query, best);
            } else if dots[l as usize] > best.dot {
                *best = Best { dot: dots[l as usize], cell: cell + l, interval: FIRST };
            }
        }
    }

    /// A rim bin, or one of several intervals: the candidate pulled into the disk, every
    /// interval tried.
    #[cold]
    fn scan_special(&self, k: u32, query: &Query, best: &mut Best) {
        let cell = &self.cells[k as usize];
        let (c1, c2) = clamp_swing(cell, query.s1, query.s2);
        let (pw, py) = half_twist_frame(query, c1, c2);
        let dot = interval_dot(&cell.first.half, pw, py);
        if dot > best.dot {
            *best = Best { dot, cell: k, interval: FIRST };
        }
        for i in cell.start..cell.end {
            let dot = interval_dot(&self.intervals[i as usize].half, pw, py);
            if dot > best.dot {
                *best = Best { dot, cell: k, interval: i };
            }
        }
    }

    /// The swing and twist of `best`'s candidate for the query, moved a fraction `t` of the way
    /// towards the middle of its cell (`t = 0`: the candidate itself).
    pub(crate) fn candidate(
        &self,
        best: &Best,
        q: Quat,
        s1: f32,
        s2: f32,
        composition: Composition,
        t: f32,
    ) -> SwingTwist {
        let cell = &self.cells[best.cell as usize];
        let iv = if best.interval == FIRST { &cell.first } else { &self.intervals[best.interval as usize] };
        let query = Query { q: [q.x, q.y, q.z, q.w], sign: composition.sign(), s1, s2 };
        let (c1, c2) = clamp_swing(cell, s1, s2);
        let (pw, py) = half_twist_frame(&query, c1, c2);
        let (pw, py) = if pw < 0.0 { (-pw, -py) } else { (pw, py) };
        let [cl, sl, ch, sh] = iv.half;
        let inside = py * cl - pw * sl >= 0.0 && pw * sh - py * ch >= 0.0;
        let tau = if inside {
            (2.0 * py.atan2(pw)).clamp(iv.lo, iv.hi)
        } else if (pw * cl + py * sl).abs() >= (pw * ch + py * sh).abs() {
            iv.lo
        } else {
            iv.hi
        };
        if t == 0.0 {
            return SwingTwist::new(c1, c2, tau);
        }
        // The middle of the cell: the rectangle's centre pulled into the disk, the interval's.
        let [lo1, hi1, lo2, hi2] = cell.rect;
        let (m1, m2) = pull_into_disk(cell, 0.5 * (lo1 + hi1), 0.5 * (lo2 + hi2));
        let mid = 0.5 * (iv.lo + iv.hi);
        SwingTwist::new(c1 + t * (m1 - c1), c2 + t * (m2 - c2), tau + t * (mid - tau))
    }
}

/// The query: a unit quaternion in the map's frame, its composition's sign and its swing.
struct Query {
    q: [f32; 4],
    sign: f32,
    s1: f32,
    s2: f32,
}

/// The best candidate so far: `|q·candidate|` and where it lies.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Best {
    pub(crate) dot: f32,
    cell: u32,
    /// The index of the interval in [`Tables::intervals`], or [`FIRST`].
    interval: u32,
}

/// [`Best::interval`] for the cell's first interval.
const FIRST: u32 = u32::MAX;

/// The largest `θ + δ` (polar angle of the query's bone direction plus the distance to its
/// first candidate, radians) at which [`Tables::search_near`] is tried: the chart's stretch
/// `θ / sin θ` is 4.2 there.
const NEAR_REACH: f32 = 2.5;

/// Blocks ordered at once (a window of the top level).
const MAX_TOP: usize = 64;
/// Most children of a node: (32 / 8)² tiles of a block.
const MAX_CHILDREN: usize = 16;

/// The nodes of one group whose bound beats the best candidate found when the group was
/// bounded (the best only rises, so no other node can pass later), with their bounds: the
/// nearest is visited first, then the rest.
struct Scored<const N: usize> {
    /// `(!score bits) << 32 | index in the group`: smaller is nearer (scores are non-negative,
    /// so their bits order as they do).
    keys: [u64; N],
    /// Each key's bound.
    bounds: [f32; N],
    len: usize,
}

impl<const N: usize> Scored<N> {
    /// The nodes of `level` in the chunk-aligned `range` (at most `N`) whose bound beats
    /// `floor`.
    #[inline(always)]
    fn new(level: &Level, range: (u32, u32), query: &Query, floor: f32) -> Self {
        let mut out = Self { keys: [0; N], bounds: [0.0; N], len: 0 };
        let mut n = 0;
        for c in (range.0 as usize / LANES)..(range.1 as usize).div_ceil(LANES) {
            let (u, score) = bounds(&level.chunks[c], query);
            // Most lanes fail: one 8-lane comparison, then only the passing lanes.
            let mut pass = above(&u, floor);
            while pass != 0 {
                let l = pass.trailing_zeros() as usize;
                pass &= pass - 1;
                out.keys[out.len] = u64::from(!score[l].max(0.0).to_bits()) << 32 | (n + l) as u64;
                out.bounds[out.len] = u[l];
                out.len += 1;
            }
            n += LANES;
        }
        out
    }

    /// The indices of the nodes kept, in no particular order.
    #[inline(always)]
    fn indices(&self) -> impl Iterator<Item = u32> + '_ {
        self.keys[..self.len].iter().map(|&k| k as u32)
    }

    /// Takes the node nearest by its centre score out of the group: `(index, bound)`.
    #[inline(always)]
    fn take_first(&mut self) -> Option<(u32, f32)> {
        let (i, &key) = self.keys[..self.len].iter().enumerate().min_by_key(|(_, k)| **k)?;
        let bound = self.bounds[i];
        self.len -= 1;
        self.keys[i] = self.keys[self.len];
        self.bounds[i] = self.bounds[self.len];
        Some((key as u32, bound))
    }

    /// The nodes `(index in the group, bound)` not yet taken, in table order (but for the slot
    /// the nearest was taken from).
    #[inline(always)]
    fn order(&self) -> impl Iterator<Item = (u32, f32)> + '_ {
        self.keys[..self.len].iter().zip(&self.bounds[..self.len]).map(|(&k, &u)| (k as u32, u))
    }
}

/// The lanes of `v` greater than `floor`, one bit each (lane `l` in bit `l`).
#[inline(always)]
fn above(v: &[f32; LANES], floor: f32) -> u32 {
    #[cfg(target_arch = "x86_64")]
    {
        // Two 4-lane comparisons and sign-bit masks (SSE, which every x86-64 CPU has), where
        // the portable loop compiles lane by lane.
        use std::arch::x86_64::{_mm_cmpgt_ps, _mm_movemask_ps, _mm_set_ps, _mm_set1_ps};
        // SAFETY: SSE is part of the x86-64 baseline, so every x86-64 CPU runs these.
        let (lo, hi) = unsafe {
            let f = _mm_set1_ps(floor);
            (
                _mm_movemask_ps(_mm_cmpgt_ps(_mm_set_ps(v[3], v[2], v[1], v[0]), f)),
                _mm_movemask_ps(_mm_cmpgt_ps(_mm_set_ps(v[7], v[6], v[5], v[4]), f)),
            )
        };
        (lo | hi << 4) as u32
    }
    #[cfg(not(target_arch = "x86_64"))]
    v.iter().enumerate().fold(0, |m, (l, &x)| m | u32::from(x > floor) << l)
}

/// Asks the CPU to fetch `value`'s cache lines: the nodes that pass are fetched together
/// before the first is searched, rather than one after another as the search reaches them (a
/// query waits on memory more than on arithmetic).
#[inline(always)]
fn prefetch<T>(value: &T) {
    #[cfg(target_arch = "x86_64")]
    {
        let p = std::ptr::from_ref(value).cast::<i8>();
        for offset in (0..size_of::<T>()).step_by(64) {
            // SAFETY: a prefetch is a hint that never faults; the address lies inside `value`.
            unsafe { std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(p.add(offset)) };
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = value;
}

/// The upper bound on `|q·r|` over every rotation `r` of each node of a chunk (−1 for
/// padding): `cos(max(0, β − ρ)/2)·cos(max(0, Δ − κ)/2)`, where for `p = S⁻¹·q` (`q·S⁻¹` for the
/// literal composition) `cos(β/2) = |(p_w, p_y)|` gives the bone angle `β` between the query
/// and the node's centre, `Δ` is the circular distance from the best twist `2·atan2(p_y, p_w)`
/// there to the node's twist hull, and `κ = 2·asin(2·sin(ρ/4)/|(p_w, p_y)|)` bounds how far that
/// twist moves over the node (see the module docs).
#[inline(always)]
fn bounds(n: &NodeChunk, query: &Query) -> ([f32; LANES], [f32; LANES]) {
    let [qx, qy, qz, qw] = query.q;
    let (mut u, mut score) = ([0.0f32; LANES], [0.0f32; LANES]);
    // Branch-free, lane by lane (selects only), so that the loop is one 8-lane pass; the square
    // roots and the division all depend on `c²` alone, so that they run side by side (a search
    // waits on each chunk's result before it takes the next).
    for l in 0..LANES {
        let (sx, sz, sw) = (n.sx[l], n.sz[l], n.sw[l]);
        let pw0 = sw * qw + sx * qx + sz * qz;
        let py0 = sw * qy + query.sign * (sx * qz - sz * qx);
        let (pw, py) = (pw0.abs(), if pw0 < 0.0 { -py0 } else { py0 });
        let c2 = (pw * pw + py * py).min(1.0);
        let above = py * n.cl[l] - pw * n.sl[l] >= 0.0;
        let below = pw * n.sh[l] - py * n.ch[l] >= 0.0;
        // e = c·cos(Δ/2) at the nearer end of the hull; k = c·sin(κ/2).
        let e = (pw * n.cl[l] + py * n.sl[l]).abs().max((pw * n.ch[l] + py * n.sh[l]).abs()).min(c2.sqrt());
        let k = n.chord[l];
        let (c, s) = (c2.sqrt(), (1.0 - c2).sqrt());
        let (root_k, root_e) = ((c2 - k * k).max(0.0).sqrt(), (c2 - e * e).max(0.0).sqrt());
        let inv_c2 = 1.0 / c2.max(1e-24);
        let bone = if c >= n.cos_r[l] { 1.0 } else { c * n.cos_r[l] + s * n.sin_r[l] };
        // cos((Δ − κ)/2) = cos(Δ/2)·cos(κ/2) + sin(Δ/2)·sin(κ/2) = (e·√(c² − k²) + k·√(c² − e²))/c².
        // Inside the hull, within κ of it (e ≥ √(c² − k²)), or κ undefined (k ≥ c): free.
        let free = (above & below) | (k * k >= c2) | (e * e >= c2 - k * k);
        let twist = if free { 1.0 } else { (e * root_k + k * root_e) * inv_c2 };
        u[l] = bone * twist;
        score[l] = if above & below { c } else { e };
    }
    (u, score)
}

/// `|q·candidate|` of each bin of a chunk with its first interval (rim bins are not pulled
/// into the disk here): [`clamp_swing`], [`half_twist_frame`] and [`interval_dot`], lane by
/// lane.
#[inline(always)]
fn candidates(b: &BinChunk, query: &Query) -> [f32; LANES] {
    let mut out = [0.0f32; LANES];
    for (l, out) in out.iter_mut().enumerate() {
        let c1 = query.s1.max(b.lo1[l]).min(b.hi1[l]);
        let c2 = query.s2.max(b.lo2[l]).min(b.hi2[l]);
        let (pw, py) = half_twist_frame(query, c1, c2);
        *out = interval_dot(&[b.cl[l], b.sl[l], b.ch[l], b.sh[l]], pw, py);
    }
    out
}

/// The query's swing clamped into `cell`'s rectangle, pulled inside the disk for a rim bin.
#[inline(always)]
fn clamp_swing(cell: &Cell, s1: f32, s2: f32) -> (f32, f32) {
    let [lo1, hi1, lo2, hi2] = cell.rect;
    let (c1, c2) = (s1.max(lo1).min(hi1), s2.max(lo2).min(hi2));
    if cell.rim { pull_into_disk(cell, c1, c2) } else { (c1, c2) }
}

/// `(c1, c2)` if it lies within `π − RIM` of the origin, else the point where the segment from
/// the cell's inner point to it crosses that circle (inside the rectangle, which is convex).
#[inline]
fn pull_into_disk(cell: &Cell, c1: f32, c2: f32) -> (f32, f32) {
    let lim = PI - RIM;
    if c1 * c1 + c2 * c2 <= lim * lim {
        return (c1, c2);
    }
    let [p1, p2] = cell.inner;
    let (d1, d2) = (c1 - p1, c2 - p2);
    // |p + t·d|² = lim²: a t² + 2 b t + c = 0 with c < 0 (p is inside), one root in (0, 1].
    let (a, b, c) = (d1 * d1 + d2 * d2, p1 * d1 + p2 * d2, p1 * p1 + p2 * p2 - lim * lim);
    let t = if a > 0.0 { ((-b + (b * b - a * c).max(0.0).sqrt()) / a).clamp(0.0, 1.0) } else { 0.0 };
    (p1 + t * d1, p2 + t * d2)
}

/// The swing quaternion `S(s)` of the swing `(s1, 0, s2)`: `(sin(θ/2)·s/θ, cos(θ/2))` with
/// `θ = |s| ≤ π`, by Taylor series in `u = (θ/2)²` (no division, no square root): truncation
/// below 10⁻⁸ up to `θ = π`.
#[inline(always)]
fn swing_quat(s1: f32, s2: f32) -> [f32; 4] {
    let u = 0.25 * (s1 * s1 + s2 * s2);
    // sin(x)/x and cos(x), x = θ/2 ∈ [0, π/2], by Estrin's scheme (powers u², u⁴): half the
    // dependent multiply-adds of Horner's.
    let (u2, u4) = (u * u, u * u * (u * u));
    let sinc = (1.0 - u / 6.0) + u2 * (1.0 / 120.0 - u / 5040.0) + u4 * (1.0 / 362_880.0 - u / 39_916_800.0);
    let cos = (1.0 - 0.5 * u)
        + u2 * (1.0 / 24.0 - u / 720.0)
        + u4 * ((1.0 / 40320.0 - u / 3_628_800.0) + u2 * (1.0 / 479_001_600.0));
    let k = 0.5 * sinc;
    [k * s1, 0.0, k * s2, cos]
}

/// The `w` and `y` components of `S(c)⁻¹·q` (intrinsic, `sign = 1`) or `q·S(c)⁻¹` (literal,
/// `sign = −1`): the rotation left once the candidate swing is undone, whose twist part decides
/// the best twist.
#[inline(always)]
fn half_twist_frame(query: &Query, c1: f32, c2: f32) -> (f32, f32) {
    let [qx, qy, qz, qw] = query.q;
    let [sx, _, sz, sw] = swing_quat(c1, c2);
    let pw = sw * qw + sx * qx + sz * qz;
    let py = sw * qy + query.sign * (sx * qz - sz * qx);
    (pw, py)
}

/// `|q·candidate|` for an interval's best twist given `p` (see [`half_twist_frame`]) and the
/// interval's `[cos(lo/2), sin(lo/2), cos(hi/2), sin(hi/2)]`: `|(p_w, p_y)|` if
/// `τ* = 2·atan2(p_y, p_w)` lies in the interval, else the larger of the two endpoints'
/// `|p_w·cos(τ/2) + p_y·sin(τ/2)|` (the circularly nearer endpoint). Branch-free.
#[inline(always)]
fn interval_dot(half: &[f32; 4], pw: f32, py: f32) -> f32 {
    let (pw, py) = (pw.abs(), if pw < 0.0 { -py } else { py });
    let [cl, sl, ch, sh] = *half;
    // With p_w ≥ 0, τ*/2 ∈ [−π/2, π/2] like lo/2 and hi/2: τ* ≥ lo ⇔ sin(τ*/2 − lo/2) ≥ 0.
    let inside = (py * cl - pw * sl >= 0.0) & (pw * sh - py * ch >= 0.0);
    let centre = (pw * pw + py * py).sqrt();
    let ends = (pw * cl + py * sl).abs().max((pw * ch + py * sh).abs());
    if inside { centre } else { ends }
}

#[cfg(test)]
impl Tables {
    /// The bytes the tables hold on the heap (every allocation's capacity).
    fn bytes(&self) -> usize {
        fn heap<T>(v: &Vec<T>) -> usize {
            v.capacity() * size_of::<T>()
        }
        let levels: usize = self.levels.iter().map(|l| heap(&l.chunks) + heap(&l.children) + heap(&l.extents)).sum();
        heap(&self.levels)
            + levels
            + heap(&self.bins)
            + heap(&self.chunk_info)
            + heap(&self.cells)
            + heap(&self.intervals)
            + heap(&self.own)
            + heap(&self.tiles)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_maps_search_tables_take_under_128_bytes_a_bin() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/h36m/paper");
        let set = crate::LimitSet::load(dir).expect("the shipped limits");
        let (mut bytes, mut bins) = (0, 0);
        for m in set.models() {
            bytes += Tables::build(m.map()).bytes();
            bins += m.map().occupied_bins();
        }
        let per_bin = bytes as f64 / bins as f64;
        eprintln!("{bytes} bytes for {bins} bins: {per_bin:.1} a bin");
        assert!(per_bin < 128.0, "{per_bin}");
    }

    #[test]
    fn the_tiles_near_a_close_candidate_hold_the_answer_of_the_whole_tree() {
        use crate::sampling::{near_boundary, rng, uniform_so3};
        let mut rng = rng(5);
        // The paper maps (1° bins, one interval a bin) and the calibrated ones (2° bins, bins
        // of several intervals); rotations the maps reject, near their boundary or anywhere.
        for set in ["paper", "calibrated"] {
            let dir = format!("{}/../../assets/h36m/{set}", env!("CARGO_MANIFEST_DIR"));
            let set = crate::LimitSet::load(dir).expect("the shipped limits");
            let (mut queries, mut near) = (0, 0);
            for m in set.models() {
                let t = Tables::build(m.map());
                for comp in [Composition::Intrinsic, Composition::PaperLiteral] {
                    for k in 0..1500 {
                        let drawn = if k % 3 == 0 {
                            uniform_so3(&mut rng)
                        } else {
                            near_boundary(m.map(), &mut rng).expect("a map")
                        };
                        let q = drawn.to_quat(comp);
                        let st = SwingTwist::from_unit_quat(q, comp);
                        if m.map().is_valid(st) {
                            continue;
                        }
                        let query = Query { q: q.to_array(), sign: comp.sign(), s1: st.s1, s2: st.s2 };
                        let mut whole = t.seed(&query);
                        t.search_tree(&query, &mut whole);
                        let mut local = t.seed(&query);
                        queries += usize::from(k % 3 != 0);
                        if t.search_near(&query, &mut local) {
                            near += usize::from(k % 3 != 0);
                            // Equal but for ties within f32 rounding, decided by the visiting order.
                            assert!(
                                local.dot >= whole.dot - 2.5e-7,
                                "{} {q} {comp:?}: {} < {}",
                                m.joint(),
                                local.dot,
                                whole.dot
                            );
                        }
                    }
                }
            }
            assert!(near * 2 > queries, "{near} of {queries} rotations near the boundary searched near");
        }
    }

    #[test]
    fn the_swing_series_matches_libm() {
        let mut worst = 0.0f64;
        for i in 0..=2000 {
            for k in 0..8 {
                let theta = PI * i as f32 / 2000.0;
                let phi = k as f32 * 0.7;
                let (s1, s2) = (theta * phi.cos(), theta * phi.sin());
                let a = swing_quat(s1, s2);
                let b = swing_quat_exact(f64::from(s1), f64::from(s2));
                for j in 0..4 {
                    worst = worst.max(f64::from((a[j] - b[j]).abs()));
                }
            }
        }
        assert!(worst < 3e-7, "{worst}");
    }
}
