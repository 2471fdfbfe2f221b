//! Sets of points reduced to their front ([`FrontSet`]) and fronts built
//! from streams of points in bounded memory ([`FrontBuilder`]), over the
//! exact non-dominated set of [`super::nondominated`].

use super::nondominated::{front_positions_with, FrontWorkspace};
use std::cell::RefCell;

thread_local! {
    /// Each thread's front buffers, kept between reductions: sorting and
    /// sweeping large sets again and again would otherwise allocate and
    /// fault in fresh memory each time.
    static WORKSPACE: RefCell<FrontWorkspace> = RefCell::default();
}

/// A set of points (minimisation form) with ids and payloads, reduced to
/// its front on demand.
#[derive(Debug, Clone)]
pub struct FrontSet<T> {
    k: usize,
    values: Vec<f64>,
    ids: Vec<u64>,
    items: Vec<T>,
}

impl<T> FrontSet<T> {
    /// An empty set of `k`-objective points.
    pub fn new(k: usize) -> FrontSet<T> {
        assert!(k >= 1, "at least one objective");
        FrontSet {
            k,
            values: Vec::new(),
            ids: Vec::new(),
            items: Vec::new(),
        }
    }

    /// The front of the given points (`values` row-major, minimisation form).
    pub fn from_points(k: usize, values: Vec<f64>, ids: Vec<u64>, items: Vec<T>) -> FrontSet<T> {
        assert_eq!(values.len(), ids.len() * k);
        assert_eq!(ids.len(), items.len());
        let mut s = FrontSet {
            k,
            values,
            ids,
            items,
        };
        s.reduce();
        s
    }

    pub fn objectives(&self) -> usize {
        self.k
    }

    pub fn len(&self) -> usize {
        self.ids.len()
    }

    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }

    /// Adds a point without filtering; false (and nothing added) if a value
    /// is not finite.
    pub fn push(&mut self, values: &[f64], id: u64, item: T) -> bool {
        assert_eq!(values.len(), self.k);
        if !values.iter().all(|v| v.is_finite()) {
            return false;
        }
        self.values.extend(values.iter().map(|v| v + 0.0));
        self.ids.push(id);
        self.items.push(item);
        true
    }

    /// Moves all points of `other` into this set, without filtering.
    pub fn append(&mut self, other: &mut FrontSet<T>) {
        assert_eq!(self.k, other.k);
        self.values.append(&mut other.values);
        self.ids.append(&mut other.ids);
        self.items.append(&mut other.items);
    }

    /// Keeps only the non-dominated points, in lexicographic order (with
    /// this thread's workspace).
    pub fn reduce(&mut self) {
        WORKSPACE.with(|ws| match ws.try_borrow_mut() {
            Ok(mut ws) => self.reduce_with(&mut ws),
            Err(_) => self.reduce_with(&mut FrontWorkspace::default()),
        })
    }

    /// [`FrontSet::reduce`] with the buffers of `ws`: the set is put in
    /// order in place, so neither it nor the workspace allocates once both
    /// have held a set this large.
    pub fn reduce_with(&mut self, ws: &mut FrontWorkspace) {
        let mut kept = std::mem::take(&mut ws.kept);
        let ids = &self.ids;
        front_positions_with(&self.values, self.k, |i| ids[i], ws, &mut kept);
        self.keep_in_order(&kept, &mut ws.place, &mut ws.destination);
        ws.kept = kept;
    }

    /// Keeps the points at the distinct positions `keep`, in that order:
    /// compacted first (in position order), then each cycle of the
    /// permutation to `keep`'s order swapped through.
    fn keep_in_order(
        &mut self,
        keep: &[usize],
        place: &mut Vec<u32>,
        destination: &mut Vec<usize>,
    ) {
        let (n, k) = (self.ids.len(), self.k);
        place.clear();
        place.resize(n, u32::MAX);
        for (j, &i) in keep.iter().enumerate() {
            place[i] = j as u32;
        }
        destination.clear();
        let mut w = 0;
        for (i, &at) in place.iter().enumerate() {
            if at != u32::MAX {
                destination.push(at as usize);
                self.ids[w] = self.ids[i];
                self.values.copy_within(i * k..(i + 1) * k, w * k);
                w += 1;
            }
        }
        self.ids.truncate(w);
        self.values.truncate(w * k);
        let mut i = 0;
        self.items.retain(|_| {
            i += 1;
            place[i - 1] != u32::MAX
        });
        for i in 0..w {
            while destination[i] != i {
                let t = destination[i];
                self.ids.swap(i, t);
                self.items.swap(i, t);
                for c in 0..k {
                    self.values.swap(i * k + c, t * k + c);
                }
                destination.swap(i, t);
            }
        }
    }

    /// The front of the union of two sets.
    pub fn merge(mut self, mut other: FrontSet<T>) -> FrontSet<T> {
        self.append(&mut other);
        self.reduce();
        self
    }

    /// Points in order: (objective values in minimisation form, id, item).
    pub fn iter(&self) -> impl Iterator<Item = (&[f64], u64, &T)> {
        self.values
            .chunks_exact(self.k)
            .zip(&self.ids)
            .zip(&self.items)
            .map(|((v, &id), t)| (v, id, t))
    }

    /// The same points with new ids and payloads, `f(id, item)` for each:
    /// `f`'s ids must be in the same order as the old ones (the set stays
    /// reduced and in order only then).
    pub fn map<U>(self, mut f: impl FnMut(u64, T) -> (u64, U)) -> FrontSet<U> {
        let (ids, items) = self
            .ids
            .into_iter()
            .zip(self.items)
            .map(|(id, item)| f(id, item))
            .unzip();
        FrontSet {
            k: self.k,
            values: self.values,
            ids,
            items,
        }
    }

    /// The ids in order.
    pub fn ids(&self) -> &[u64] {
        &self.ids
    }

    /// The payloads in order.
    pub fn into_items(self) -> Vec<T> {
        self.items
    }
}

/// Streams points into a front with memory proportional to the front plus
/// one chunk: each chunk is reduced to its front, and chunk fronts are
/// merged into the running front whenever they outnumber it (so the total
/// work stays `O(n log n)` for 2 and 3 objectives).
#[derive(Debug)]
pub struct FrontBuilder<T> {
    chunk: usize,
    front: FrontSet<T>,
    pending: FrontSet<T>,
    buffer: FrontSet<T>,
}

impl<T> FrontBuilder<T> {
    pub fn new(k: usize, chunk: usize) -> FrontBuilder<T> {
        FrontBuilder {
            chunk: chunk.max(1),
            front: FrontSet::new(k),
            pending: FrontSet::new(k),
            buffer: FrontSet::new(k),
        }
    }

    /// Adds a point (minimisation form); false if a value is not finite.
    pub fn push(&mut self, values: &[f64], id: u64, item: T) -> bool {
        let added = self.buffer.push(values, id, item);
        if self.buffer.len() >= self.chunk {
            self.flush();
        }
        added
    }

    fn flush(&mut self) {
        self.buffer.reduce();
        self.pending.append(&mut self.buffer);
        if self.pending.len() >= self.front.len().max(self.chunk) {
            self.pending.reduce();
            self.front.append(&mut self.pending);
            self.front.reduce();
        }
    }

    /// Points currently held (front, pending chunk fronts and buffer).
    pub fn held(&self) -> usize {
        self.front.len() + self.pending.len() + self.buffer.len()
    }

    pub fn finish(mut self) -> FrontSet<T> {
        self.take_front()
    }

    /// The front of the points pushed since the last call (or since the
    /// builder was made); the builder is left empty, its buffers kept for
    /// the next set of points.
    pub fn take_front(&mut self) -> FrontSet<T> {
        self.buffer.reduce();
        self.pending.append(&mut self.buffer);
        self.front.append(&mut self.pending);
        self.front.reduce();
        let k = self.front.k;
        std::mem::replace(&mut self.front, FrontSet::new(k))
    }
}
