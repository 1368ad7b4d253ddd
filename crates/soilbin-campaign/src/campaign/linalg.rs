//! Small dense linear algebra for the analyses: least squares by the normal equations, and the
//! inverse of a small matrix.

/// Solves the least-squares problem min |X b − y| by the normal equations; returns b and
/// (XᵀX)⁻¹, or None when singular.
pub fn least_squares(x: &[Vec<f64>], y: &[f64]) -> Option<(Vec<f64>, Vec<Vec<f64>>)> {
    let p = x.first()?.len();
    let mut a = vec![vec![0.0; 2 * p]; p];
    let mut rhs = vec![0.0; p];
    for (row, &yi) in x.iter().zip(y) {
        for i in 0..p {
            rhs[i] += row[i] * yi;
            for j in 0..p {
                a[i][j] += row[i] * row[j];
            }
        }
    }
    for (i, r) in a.iter_mut().enumerate() {
        r[p + i] = 1.0;
    }
    // Gauss–Jordan with partial pivoting on [XᵀX | I]
    for c in 0..p {
        let piv = (c..p).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if a[piv][c].abs() < 1e-300 {
            return None;
        }
        a.swap(c, piv);
        let d = a[c][c];
        for v in a[c].iter_mut() {
            *v /= d;
        }
        for r in 0..p {
            if r != c {
                let f = a[r][c];
                if f != 0.0 {
                    let pivot_row = a[c].clone();
                    for (v, pv) in a[r].iter_mut().zip(pivot_row) {
                        *v -= f * pv;
                    }
                }
            }
        }
    }
    let inv: Vec<Vec<f64>> = a.iter().map(|r| r[p..].to_vec()).collect();
    let b = (0..p)
        .map(|i| (0..p).map(|j| inv[i][j] * rhs[j]).sum())
        .collect();
    Some((b, inv))
}

/// The inverse of a small square matrix, column by column: each column the least-squares solution
/// of A x = e_c, exact for a square regular A.
pub fn inverse(a: &[Vec<f64>]) -> Option<Vec<Vec<f64>>> {
    let n = a.len();
    let mut out = vec![vec![0.0; n]; n];
    for c in 0..n {
        let e: Vec<f64> = (0..n).map(|r| if r == c { 1.0 } else { 0.0 }).collect();
        let (col, _) = least_squares(a, &e)?;
        for (row, v) in out.iter_mut().zip(col) {
            row[c] = v;
        }
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn least_squares_recovers_a_plane() {
        let x: Vec<Vec<f64>> = (0..6)
            .map(|i| vec![1.0, i as f64, (i * i % 5) as f64])
            .collect();
        let y: Vec<f64> = x.iter().map(|r| 2.0 + 3.0 * r[1] - 0.5 * r[2]).collect();
        let (b, _) = least_squares(&x, &y).unwrap();
        for (got, want) in b.iter().zip([2.0, 3.0, -0.5]) {
            assert!((got - want).abs() < 1e-9, "{b:?}");
        }
    }

    #[test]
    fn inverse_times_matrix_is_the_identity() {
        let a = vec![
            vec![4.0, 1.0, 0.5],
            vec![1.0, 3.0, 0.2],
            vec![0.5, 0.2, 2.0],
        ];
        let inv = inverse(&a).unwrap();
        let (product, _) = least_squares(&inv, &[1.0, 0.0, 0.0]).unwrap();
        // inv⁻¹ e₀ is a's first column
        for (x, row) in product.iter().zip(&a) {
            assert!((x - row[0]).abs() < 1e-12);
        }
    }
}
