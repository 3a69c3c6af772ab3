//! Small dense `D × D` matrices (D ≤ 3) for the per-particle renormalisations: the
//! identity, the determinant, the inverse and the matrix–vector product.

/// The `D × D` identity.
pub fn identity<const D: usize>() -> [[f64; D]; D] {
    std::array::from_fn(|i| std::array::from_fn(|j| if i == j { 1.0 } else { 0.0 }))
}

/// The determinant of `m` (`D` ≤ 3; NaN otherwise).
pub fn determinant<const D: usize>(m: &[[f64; D]; D]) -> f64 {
    match D {
        1 => m[0][0],
        2 => m[0][0] * m[1][1] - m[0][1] * m[1][0],
        3 => {
            m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
                + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
        }
        _ => f64::NAN,
    }
}

/// Inverse of a small matrix by Gauss–Jordan elimination with partial pivoting; `None` when a
/// pivot vanishes (below 1e-300 in magnitude).
pub fn invert<const D: usize>(m: &[[f64; D]; D]) -> Option<[[f64; D]; D]> {
    let mut a = *m;
    let mut inv = [[0.0; D]; D];
    for (i, row) in inv.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for col in 0..D {
        let piv = (col..D).max_by(|&x, &y| a[x][col].abs().total_cmp(&a[y][col].abs()))?;
        if a[piv][col].abs() < 1e-300 {
            return None;
        }
        a.swap(col, piv);
        inv.swap(col, piv);
        let d = a[col][col];
        for j in 0..D {
            a[col][j] /= d;
            inv[col][j] /= d;
        }
        for r in 0..D {
            if r != col {
                let f = a[r][col];
                for j in 0..D {
                    a[r][j] -= f * a[col][j];
                    inv[r][j] -= f * inv[col][j];
                }
            }
        }
    }
    Some(inv)
}

/// `m v`.
#[inline(always)]
pub fn mat_vec<const D: usize>(m: &[[f64; D]; D], v: &[f64; D]) -> [f64; D] {
    std::array::from_fn(|i| (0..D).map(|j| m[i][j] * v[j]).sum())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn invert_gives_the_inverse() {
        let m = [[2.0, 1.0, 0.5], [1.0, 3.0, -0.2], [0.5, -0.2, 1.5]];
        let inv = invert(&m).unwrap();
        for i in 0..3 {
            for j in 0..3 {
                let p: f64 = (0..3).map(|k| m[i][k] * inv[k][j]).sum();
                assert!((p - if i == j { 1.0 } else { 0.0 }).abs() < 1e-14, "({i}, {j}): {p}");
            }
        }
        assert!((determinant(&m) - 6.47).abs() < 1e-12, "{}", determinant(&m));
        // a zero leading entry needs the pivot swap
        let inv = invert(&[[0.0, 2.0], [4.0, 1.0]]).unwrap();
        assert_eq!(inv, [[-0.125, 0.25], [0.5, 0.0]]);
        assert!(invert(&[[1.0, 2.0], [2.0, 4.0]]).is_none());
        assert_eq!(mat_vec(&[[1.0, 2.0], [3.0, 4.0]], &[1.0, -1.0]), [-1.0, -1.0]);
        assert_eq!(identity::<2>(), [[1.0, 0.0], [0.0, 1.0]]);
    }
}
