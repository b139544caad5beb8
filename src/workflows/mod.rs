//! The paper's workflows on top of maps: physical validation (Eq. 5–6), map comparison,
//! best grasps, gripper design sweeps, many objects in a batch — and the small file and plot
//! writers they share.

pub mod batch;
pub mod bench;
pub mod best;
pub mod calibrate;
pub mod compare;
pub mod npy;
pub mod plan;
pub mod plot;
pub mod sweep;
pub mod validate;

/// Eq. 6's agreement: the share (in %) of pairs with `|a − b| ≤ tolerance`. A difference
/// of exactly the tolerance agrees (Eq. 6 says ≤); 1e-6 absorbs decimal rounding, so that
/// 0.8 against 0.7 counts as the tie it is.
pub fn correlated(a: &[f32], b: &[f32], tolerance: f32) -> f64 {
    if a.is_empty() {
        return 0.0;
    }
    let agree = a
        .iter()
        .zip(b)
        .filter(|(x, y)| (**x - **y).abs() <= tolerance + 1e-6)
        .count();
    100.0 * agree as f64 / a.len() as f64
}

/// Pearson's correlation coefficient; 0 when either side is constant.
pub fn pearson(a: &[f32], b: &[f32]) -> f64 {
    let n = a.len().min(b.len()) as f64;
    if n < 2.0 {
        return 0.0;
    }
    let (ma, mb) = (
        a.iter().map(|&v| v as f64).sum::<f64>() / n,
        b.iter().map(|&v| v as f64).sum::<f64>() / n,
    );
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        let (dx, dy) = (*x as f64 - ma, *y as f64 - mb);
        sab += dx * dy;
        saa += dx * dx;
        sbb += dy * dy;
    }
    if saa == 0.0 || sbb == 0.0 {
        return 0.0;
    }
    sab / (saa * sbb).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ties_at_the_tolerance_agree() {
        assert_eq!(
            correlated(&[0.8, 0.5, 0.0], &[0.7, 0.61, 0.1], 0.1),
            200.0 / 3.0
        );
    }

    #[test]
    fn pearson_of_a_line_is_one() {
        let a = [0.1, 0.4, 0.2, 0.9];
        let b: Vec<f32> = a.iter().map(|v| 2.0 * v + 1.0).collect();
        assert!((pearson(&a, &b) - 1.0).abs() < 1e-9);
        let c: Vec<f32> = a.iter().map(|v| -v).collect();
        assert!((pearson(&a, &c) + 1.0).abs() < 1e-9);
    }
}
