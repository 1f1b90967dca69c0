//! The formation as the law sees it: neighbour lists (from the graph), offsets delta_i and
//! per-UAV targets x_g,i, converted to the float type of the run; and point obstacles.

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
        Self {
            nbr_start,
            nbr_idx,
            offsets: offsets.iter().map(|&o| V2::of(o)).collect(),
            targets: targets.iter().map(|&t| V2::of(t)).collect(),
            desired,
        }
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
