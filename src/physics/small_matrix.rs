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

/// Solves `m x = b` for the leading `n × n` block (`n` ≤ 4) by Gaussian elimination with
/// partial pivoting, and gives the block's determinant with it: `(x, det)`. When a pivot
/// vanishes (below 1e-300 in magnitude) the determinant is 0 and `x` is all zeros.
pub fn solve_leading(m: &[[f64; 4]; 4], b: &[f64; 4], n: usize) -> ([f64; 4], f64) {
    assert!(n <= 4, "solve_leading: n ≤ 4");
    let (mut a, mut y) = (*m, *b);
    let mut det = 1.0;
    for col in 0..n {
        let piv = (col..n)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .unwrap_or(col);
        if a[piv][col].abs() < 1e-300 {
            return ([0.0; 4], 0.0);
        }
        if piv != col {
            a.swap(col, piv);
            y.swap(col, piv);
            det = -det;
        }
        det *= a[col][col];
        for r in col + 1..n {
            let f = a[r][col] / a[col][col];
            for j in col..n {
                a[r][j] -= f * a[col][j];
            }
            y[r] -= f * y[col];
        }
    }
    let mut x = [0.0; 4];
    for r in (0..n).rev() {
        let mut s = y[r];
        for j in r + 1..n {
            s -= a[r][j] * x[j];
        }
        x[r] = s / a[r][r];
    }
    (x, det)
}

/// The largest eigenvalue of a symmetric positive semi-definite `D × D` matrix (cyclic
/// Jacobi rotations).
pub fn largest_eigenvalue<const D: usize>(mut a: [[f64; D]; D]) -> f64 {
    for _ in 0..50 {
        let mut off = 0.0;
        for p in 0..D {
            for q in p + 1..D {
                off += a[p][q] * a[p][q];
            }
        }
        let scale: f64 = (0..D).map(|i| a[i][i].abs()).sum::<f64>().max(f64::MIN_POSITIVE);
        if off.sqrt() <= 1e-15 * scale {
            break;
        }
        for p in 0..D {
            for q in p + 1..D {
                if a[p][q] == 0.0 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..D {
                    let (akp, akq) = (a[k][p], a[k][q]);
                    a[k][p] = c * akp - s * akq;
                    a[k][q] = s * akp + c * akq;
                }
                for k in 0..D {
                    let (apk, aqk) = (a[p][k], a[q][k]);
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
            }
        }
    }
    (0..D).map(|i| a[i][i]).fold(f64::NEG_INFINITY, f64::max)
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

    #[test]
    fn solve_leading_solves_and_gives_the_determinant() {
        // a 3 × 3 block inside the 4 × 4 array, with a zero first pivot to force a swap
        let m = [
            [0.0, 2.0, 1.0, 9.0],
            [1.0, 1.0, 0.0, 9.0],
            [3.0, 0.0, 2.0, 9.0],
            [9.0; 4],
        ];
        let x_true = [1.5, -2.0, 0.25, 0.0];
        let mut b = [0.0; 4];
        for i in 0..3 {
            b[i] = (0..3).map(|j| m[i][j] * x_true[j]).sum();
        }
        let (x, det) = solve_leading(&m, &b, 3);
        for i in 0..3 {
            assert!((x[i] - x_true[i]).abs() < 1e-12, "x[{i}] = {}", x[i]);
        }
        // det by cofactors along the first row: 0·(2) − 2·(2 − 0) + 1·(0 − 3) = −7
        assert!((det + 7.0).abs() < 1e-12, "det = {det}");
        let singular = [[1.0, 2.0, 0.0, 0.0], [2.0, 4.0, 0.0, 0.0], [0.0; 4], [0.0; 4]];
        assert_eq!(solve_leading(&singular, &[1.0, 2.0, 0.0, 0.0], 2).1, 0.0);
    }

    #[test]
    fn jacobi_finds_the_largest_eigenvalue() {
        let a = [[2.0, 1.0, 0.0], [1.0, 2.0, 0.0], [0.0, 0.0, 1.0]];
        assert!((largest_eigenvalue(a) - 3.0).abs() < 1e-12);
        assert!((largest_eigenvalue([[4.0]]) - 4.0).abs() < 1e-15);
        assert!((largest_eigenvalue([[1.0, 0.0], [0.0, 5.0]]) - 5.0).abs() < 1e-15);
    }
}
