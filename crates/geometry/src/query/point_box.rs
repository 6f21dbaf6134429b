//! The squared distance from a point to a tree node's bounds: the larger of the squared
//! distances to its axis-aligned box and to its oriented box (both lower bounds on the distance
//! to anything inside). Written once over lanes, so the four-wide nodes (a child a lane), the
//! sixteen-wide nodes (likewise) and the packet search (a point a lane) compute it with the same
//! operations in the same order: the same bits.

use crate::simd::lanes::Arith;

/// Squared distance from `p` to boxes given lane by lane: axis-aligned `min`..`max`, and the
/// oriented box with centre `centre`, axes `axes` (`axes[r][c]` is component c of axis r) and
/// half sizes `half` (+∞ half sizes make that box no bound). 0 inside both; +∞ in lanes whose
/// axis-aligned box is empty (min +∞, max −∞).
#[inline(always)]
pub(crate) fn box_distance_squared<S: Arith>(
    p: &[S; 3],
    min: &[S; 3],
    max: &[S; 3],
    centre: &[S; 3],
    axes: &[[S; 3]; 3],
    half: &[S; 3],
) -> S {
    S::max(aabb_distance_squared(p, min, max), obb_distance_squared(p, centre, axes, half))
}

/// The axis-aligned part of [`box_distance_squared`].
#[inline(always)]
pub(crate) fn aabb_distance_squared<S: Arith>(p: &[S; 3], min: &[S; 3], max: &[S; 3]) -> S {
    let zero = p[0].splat_like(0.0);
    let gap = |a: usize| S::max(S::max(S::sub(min[a], p[a]), S::sub(p[a], max[a])), zero);
    let (ax, ay, az) = (gap(0), gap(1), gap(2));
    S::add(S::add(S::mul(ax, ax), S::mul(ay, ay)), S::mul(az, az))
}

/// The oriented part of [`box_distance_squared`].
#[inline(always)]
pub(crate) fn obb_distance_squared<S: Arith>(p: &[S; 3], centre: &[S; 3], axes: &[[S; 3]; 3], half: &[S; 3]) -> S {
    let zero = p[0].splat_like(0.0);
    let d = [S::sub(p[0], centre[0]), S::sub(p[1], centre[1]), S::sub(p[2], centre[2])];
    let mut obb = zero;
    for (row, h) in axes.iter().zip(half) {
        let q = S::add(S::add(S::mul(row[0], d[0]), S::mul(row[1], d[1])), S::mul(row[2], d[2]));
        let q = S::max(S::sub(S::abs(q), *h), zero);
        obb = S::add(obb, S::mul(q, q));
    }
    obb
}
