//! The formation as the law sees it: neighbour lists (from the graph), offsets delta_i and
//! per-UAV targets x_g,i, converted to the float type of the run; and point obstacles.

use crate::model::disturbance::LinkLoss;
use crate::model::Graph;
use crate::real::{Real, V2};

/// Obstacle: centre (m) and physical radius (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Obstacle<T> {
    pub center: V2<T>,
    pub radius: T,
}

impl<T: Real> Obstacle<T> {
    pub fn of(center: [f64; 2], radius: f64) -> Self {
        Self {
            center: V2::of(center),
            radius: T::of(radius),
        }
    }
}

/// Graph, offsets and targets of one formation in float type `T`.
#[derive(Debug, Clone)]
pub struct Formation<T> {
    /// `nbr_start[i]..nbr_start[i+1]` indexes `nbr_idx` for UAV i's neighbours (ascending).
    pub nbr_start: Vec<u32>,
    pub nbr_idx: Vec<u32>,
    /// Formation offsets delta_i (m).
    pub offsets: Vec<V2<T>>,
    /// Targets x_g,i (m).
    pub targets: Vec<V2<T>>,
    /// Desired pair distances ||delta_i - delta_j|| for i < j in row order (m).
    pub desired: Vec<T>,
    /// The formation's spacing (m): the smallest distance between the slots of two linked
    /// UAVs (of any two without links), 1 m for a single UAV or coincident slots; the
    /// flocking law's lattice distance.
    pub spacing: T,
    /// Per directed edge, aligned with `nbr_idx`: the loss probability of its
    /// `[[disturbance.comm.link]]`, `None` for `comm.loss`. Empty when no link has its own.
    pub link_loss: Vec<Option<T>>,
}

impl<T: Real> Formation<T> {
    pub fn new(graph: &Graph, offsets: &[[f64; 2]], targets: &[[f64; 2]]) -> Self {
        let (nbr_start, nbr_idx) = graph.csr();
        let n = graph.n();
        let mut desired = Vec::with_capacity(n * (n.saturating_sub(1)) / 2);
        for i in 0..n {
            for j in (i + 1)..n {
                let dx = offsets[i][0] - offsets[j][0];
                let dy = offsets[i][1] - offsets[j][1];
                desired.push(T::of((dx * dx + dy * dy).sqrt()));
            }
        }
        let dist = |i: usize, j: usize| {
            let dx = offsets[i][0] - offsets[j][0];
            let dy = offsets[i][1] - offsets[j][1];
            (dx * dx + dy * dy).sqrt()
        };
        let smallest = |pairs: &mut dyn Iterator<Item = (usize, usize)>| {
            pairs
                .map(|(i, j)| dist(i, j))
                .filter(|&d| d > 0.0)
                .fold(f64::INFINITY, f64::min)
        };
        let mut links = (0..n).flat_map(|i| {
            let (a, b) = (nbr_start[i] as usize, nbr_start[i + 1] as usize);
            nbr_idx[a..b].iter().map(move |&j| (i, j as usize))
        });
        let mut spacing = smallest(&mut links);
        if !spacing.is_finite() {
            spacing = smallest(&mut (0..n).flat_map(|i| (i + 1..n).map(move |j| (i, j))));
        }
        if !spacing.is_finite() {
            spacing = 1.0;
        }
        Self {
            nbr_start,
            nbr_idx,
            offsets: offsets.iter().map(|&o| V2::of(o)).collect(),
            targets: targets.iter().map(|&t| V2::of(t)).collect(),
            desired,
            spacing: T::of(spacing),
            link_loss: Vec::new(),
        }
    }
}

impl<T: Real> Formation<T> {
    /// This formation with the per-edge losses of `links` (1-based UAV pairs, both
    /// directions; checked against the graph by the scenario).
    pub fn with_link_loss(mut self, links: &[LinkLoss]) -> Self {
        if links.is_empty() {
            return self;
        }
        self.link_loss = vec![None; self.nbr_idx.len()];
        for i in 0..self.nbr_start.len() - 1 {
            for e in self.nbr_start[i] as usize..self.nbr_start[i + 1] as usize {
                let j = self.nbr_idx[e] as usize;
                let own = links.iter().find(|l| {
                    let [a, b] = l.uavs.map(|u| u as usize);
                    (a, b) == (i + 1, j + 1) || (a, b) == (j + 1, i + 1)
                });
                self.link_loss[e] = own.map(|l| T::of(l.loss));
            }
        }
        self
    }
}

impl<T: Copy> Formation<T> {
    /// Loss probability of the message to UAV `i` from its `slot`-th neighbour (`None`: the
    /// common `comm.loss`).
    #[inline]
    pub fn link_loss(&self, i: usize, slot: usize) -> Option<T> {
        self.link_loss
            .get(self.nbr_start[i] as usize + slot)
            .copied()
            .flatten()
    }
}

impl<T> Formation<T> {
    pub fn n(&self) -> usize {
        self.offsets.len()
    }

    #[inline(always)]
    pub fn neighbours(&self, i: usize) -> &[u32] {
        &self.nbr_idx[self.nbr_start[i] as usize..self.nbr_start[i + 1] as usize]
    }
}
