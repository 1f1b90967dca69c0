//! Fixed undirected communication graph: adjacency, degree, Laplacian `L = D - A`, connectivity
//! and the spectrum of `L` (docs/model.md section 2).

use nalgebra::DMatrix;

/// Why a graph cannot drive the consensus protocol.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GraphError {
    #[error("adjacency must be {n}x{n} (one row per UAV), got {rows} rows")]
    WrongRows { n: usize, rows: usize },
    #[error("adjacency row {} has {len} entries, expected {n}", .row + 1)]
    WrongRowLen { row: usize, len: usize, n: usize },
    #[error("adjacency entries must be 0 or 1, got {value} at [{}][{}] (1-based)", .i + 1, .j + 1)]
    NotBinary { i: usize, j: usize, value: f64 },
    #[error("adjacency diagonal must be 0 (no self-loops), got {value} at [{}][{}] (1-based)", .i + 1, .i + 1)]
    SelfLoop { i: usize, value: f64 },
    #[error("adjacency is not symmetric: a[{}][{}] != a[{}][{}] (1-based; the protocol needs an undirected graph)", .i + 1, .j + 1, .j + 1, .i + 1)]
    Asymmetric { i: usize, j: usize },
    #[error("graph is disconnected: UAV {uav} (1-based) cannot be reached from UAV 1, so consensus cannot form")]
    Disconnected { uav: usize },
    #[error("unknown graph family `{0}`; allowed: paper, complete, ring, path, star")]
    UnknownFamily(String),
    #[error("graph family `paper` is defined for 4 UAVs, the scenario has {0}")]
    PaperNeedsFour(usize),
    #[error("a formation needs at least 1 UAV")]
    Empty,
}

/// Undirected, unweighted, connected graph on `n` UAVs (0-based indices in code).
#[derive(Debug, Clone, PartialEq)]
pub struct Graph {
    n: usize,
    /// Row-major `n*n` adjacency, entries 0 or 1.
    adj: Vec<u8>,
}

impl Graph {
    /// The graph of the paper's Figure 6: UAV2 and UAV3 do not communicate.
    pub fn paper() -> Self {
        Self::from_rows(&[
            vec![0.0, 1.0, 1.0, 1.0],
            vec![1.0, 0.0, 0.0, 1.0],
            vec![1.0, 0.0, 0.0, 1.0],
            vec![1.0, 1.0, 1.0, 0.0],
        ])
        .expect("paper graph is valid")
    }

    /// A named family on `n` nodes.
    pub fn family(name: &str, n: usize) -> Result<Self, GraphError> {
        if n == 0 {
            return Err(GraphError::Empty);
        }
        let mut adj = vec![0u8; n * n];
        let mut link = |i: usize, j: usize| {
            if i != j {
                adj[i * n + j] = 1;
                adj[j * n + i] = 1;
            }
        };
        match name {
            "paper" => {
                if n != 4 {
                    return Err(GraphError::PaperNeedsFour(n));
                }
                return Ok(Self::paper());
            }
            "complete" => {
                for i in 0..n {
                    for j in 0..n {
                        link(i, j);
                    }
                }
            }
            "ring" => {
                for i in 0..n {
                    link(i, (i + 1) % n);
                }
            }
            "path" => {
                for i in 1..n {
                    link(i - 1, i);
                }
            }
            "star" => {
                for i in 1..n {
                    link(0, i);
                }
            }
            other => return Err(GraphError::UnknownFamily(other.to_string())),
        }
        let g = Self { n, adj };
        g.check_connected()?;
        Ok(g)
    }

    /// An explicit adjacency matrix; rejects non-square, non-binary, self-loops, asymmetric
    /// and disconnected graphs.
    pub fn from_rows(rows: &[Vec<f64>]) -> Result<Self, GraphError> {
        let n = rows.len();
        if n == 0 {
            return Err(GraphError::Empty);
        }
        let mut adj = vec![0u8; n * n];
        for (i, row) in rows.iter().enumerate() {
            if row.len() != n {
                return Err(GraphError::WrongRowLen {
                    row: i,
                    len: row.len(),
                    n,
                });
            }
            for (j, &a) in row.iter().enumerate() {
                if a != 0.0 && a != 1.0 {
                    return Err(GraphError::NotBinary { i, j, value: a });
                }
                if i == j && a != 0.0 {
                    return Err(GraphError::SelfLoop { i, value: a });
                }
                adj[i * n + j] = a as u8;
            }
        }
        for i in 0..n {
            for j in (i + 1)..n {
                if adj[i * n + j] != adj[j * n + i] {
                    return Err(GraphError::Asymmetric { i, j });
                }
            }
        }
        let g = Self { n, adj };
        g.check_connected()?;
        Ok(g)
    }

    /// Whether every UAV is reachable from every other.
    pub fn is_connected(&self) -> bool {
        self.check_connected().is_ok()
    }

    /// Number of undirected edges.
    pub fn n_edges(&self) -> usize {
        self.adj.iter().filter(|&&a| a != 0).count() / 2
    }

    /// This graph without the edges `{i, j}` (0-based) for which `drop(i, j)` holds (asked
    /// once per edge, `i < j`); the result may be disconnected.
    pub fn without_edges(&self, mut drop: impl FnMut(usize, usize) -> bool) -> Self {
        let mut adj = self.adj.clone();
        for i in 0..self.n {
            for j in (i + 1)..self.n {
                if adj[i * self.n + j] != 0 && drop(i, j) {
                    adj[i * self.n + j] = 0;
                    adj[j * self.n + i] = 0;
                }
            }
        }
        Self { n: self.n, adj }
    }

    fn check_connected(&self) -> Result<(), GraphError> {
        let mut seen = vec![false; self.n];
        let mut stack = vec![0usize];
        seen[0] = true;
        while let Some(i) = stack.pop() {
            for j in self.neighbours(i) {
                if !seen[j] {
                    seen[j] = true;
                    stack.push(j);
                }
            }
        }
        match seen.iter().position(|s| !s) {
            Some(k) => Err(GraphError::Disconnected { uav: k + 1 }),
            None => Ok(()),
        }
    }

    /// Number of UAVs.
    pub fn n(&self) -> usize {
        self.n
    }

    /// `a_ij` (0 or 1).
    pub fn a(&self, i: usize, j: usize) -> u8 {
        self.adj[i * self.n + j]
    }

    /// Neighbours of `i` in ascending order (the fixed summation order of the protocol).
    pub fn neighbours(&self, i: usize) -> impl Iterator<Item = usize> + '_ {
        (0..self.n).filter(move |&j| self.a(i, j) == 1)
    }

    /// Degree of UAV `i`.
    pub fn degree(&self, i: usize) -> usize {
        self.neighbours(i).count()
    }

    /// Adjacency as rows of 0/1 (for output).
    pub fn rows(&self) -> Vec<Vec<u8>> {
        (0..self.n)
            .map(|i| (0..self.n).map(|j| self.a(i, j)).collect())
            .collect()
    }

    /// Graph Laplacian `L = D - A`.
    pub fn laplacian(&self) -> DMatrix<f64> {
        DMatrix::from_fn(self.n, self.n, |i, j| {
            if i == j {
                self.degree(i) as f64
            } else {
                -(self.a(i, j) as f64)
            }
        })
    }

    /// Eigenvalues of `L`, ascending.
    pub fn laplacian_eigenvalues(&self) -> Vec<f64> {
        let mut ev: Vec<f64> = self
            .laplacian()
            .symmetric_eigen()
            .eigenvalues
            .iter()
            .copied()
            .collect();
        ev.sort_by(|a, b| a.total_cmp(b));
        ev
    }

    /// Algebraic connectivity `lambda_2` (0 for a single UAV).
    pub fn algebraic_connectivity(&self) -> f64 {
        let ev = self.laplacian_eigenvalues();
        if ev.len() < 2 {
            0.0
        } else {
            ev[1].max(0.0)
        }
    }

    /// Neighbour lists in compressed form: `(start offsets, flat neighbour indices)`.
    pub fn csr(&self) -> (Vec<u32>, Vec<u32>) {
        let mut start = Vec::with_capacity(self.n + 1);
        let mut idx = Vec::new();
        start.push(0);
        for i in 0..self.n {
            idx.extend(self.neighbours(i).map(|j| j as u32));
            start.push(idx.len() as u32);
        }
        (start, idx)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_laplacian_matches_model() {
        let l = Graph::paper().laplacian();
        let want = [
            [3.0, -1.0, -1.0, -1.0],
            [-1.0, 2.0, 0.0, -1.0],
            [-1.0, 0.0, 2.0, -1.0],
            [-1.0, -1.0, -1.0, 3.0],
        ];
        for i in 0..4 {
            for j in 0..4 {
                assert_eq!(l[(i, j)], want[i][j], "L[{i}][{j}]");
            }
        }
    }

    #[test]
    fn paper_spectrum_is_0_2_4_4() {
        let ev = Graph::paper().laplacian_eigenvalues();
        for (got, want) in ev.iter().zip([0.0, 2.0, 4.0, 4.0]) {
            assert!((got - want).abs() < 1e-9, "{ev:?}");
        }
        assert!((Graph::paper().algebraic_connectivity() - 2.0).abs() < 1e-9);
    }

    #[test]
    fn rejects_asymmetric_and_disconnected() {
        let asym = vec![vec![0.0, 1.0], vec![0.0, 0.0]];
        assert!(matches!(
            Graph::from_rows(&asym),
            Err(GraphError::Asymmetric { .. })
        ));
        let disc = vec![
            vec![0.0, 1.0, 0.0],
            vec![1.0, 0.0, 0.0],
            vec![0.0, 0.0, 0.0],
        ];
        assert_eq!(
            Graph::from_rows(&disc),
            Err(GraphError::Disconnected { uav: 3 })
        );
    }

    #[test]
    fn ring_of_eight_has_known_connectivity() {
        // lambda_2 of a ring C_n is 2 - 2 cos(2 pi / n).
        let g = Graph::family("ring", 8).unwrap();
        let want = 2.0 - 2.0 * (2.0 * std::f64::consts::PI / 8.0).cos();
        assert!((g.algebraic_connectivity() - want).abs() < 1e-9);
    }
}
