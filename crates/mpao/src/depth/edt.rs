//! The exact Euclidean distance transform of the voxel grid (Felzenszwalb–Huttenlocher, on
//! voxel centres) and the per-block minima that screen its reads.

use super::FAR;

/// Edge of the blocks of `DepthObstacles::coarse`, in voxels.
pub(super) const BLOCK: usize = 4;

/// The least of `dist` (x fastest, `dims`) in each block of `BLOCK`³ voxels (the last ones per
/// axis partial), with the blocks per axis.
pub(super) fn block_minima(dist: &[f32], dims: [usize; 3]) -> (Vec<f32>, [usize; 3]) {
    use rayon::prelude::*;
    let blocks = dims.map(|d| d.div_ceil(BLOCK));
    let mut coarse = vec![f32::INFINITY; blocks[0] * blocks[1] * blocks[2]];
    // One layer of blocks per task: its voxel layers are BLOCK consecutive ones of `dist`.
    coarse.par_chunks_mut(blocks[0] * blocks[1]).enumerate().for_each(|(bz, layer)| {
        for z in bz * BLOCK..((bz + 1) * BLOCK).min(dims[2]) {
            for y in 0..dims[1] {
                let row = y / BLOCK * blocks[0];
                let cells = &dist[(z * dims[1] + y) * dims[0]..][..dims[0]];
                for (x, &d) in cells.iter().enumerate() {
                    let m = &mut layer[row + x / BLOCK];
                    *m = m.min(d);
                }
            }
        }
    });
    (coarse, blocks)
}

/// Squared Euclidean distance transform in place (voxel units): `f` holds 0 at occupied cells
/// and `FAR` elsewhere; afterwards every cell holds its squared distance to the nearest
/// occupied cell centre. Separable: one exact 1D pass per axis, the lines of each pass in
/// parallel (each line's arithmetic is its own, so the bits do not depend on the threads).
/// Along x the input is still 0 or `FAR`: the distance to the nearest 0 on either side.
pub(super) fn edt_3d(f: &mut [f64], dims: [usize; 3]) {
    use rayon::prelude::*;
    let [nx, ny, nz] = dims;
    f.par_chunks_mut(nx).for_each(nearest_zero_1d);
    // Along y: the lines of each z layer.
    f.par_chunks_mut(nx * ny).for_each(|layer| {
        let (mut line, mut out) = (vec![0.0; ny], vec![0.0; ny]);
        for x in 0..nx {
            for (y, v) in line.iter_mut().enumerate() {
                *v = layer[x + y * nx];
            }
            edt_1d(&line, &mut out);
            for (y, v) in out.iter().enumerate() {
                layer[x + y * nx] = *v;
            }
        }
    });
    // Along z the lines cross every layer: a few rows (fixed y) at a time are transformed in
    // parallel from the grid as it is, then written back.
    let rows = 16;
    for y0 in (0..ny).step_by(rows) {
        let done: Vec<Vec<f64>> = (y0..(y0 + rows).min(ny))
            .into_par_iter()
            .map(|y| {
                let (mut line, mut out) = (vec![0.0; nz], vec![0.0; nx * nz]);
                for x in 0..nx {
                    for (z, v) in line.iter_mut().enumerate() {
                        *v = f[(z * ny + y) * nx + x];
                    }
                    edt_1d(&line, &mut out[x * nz..][..nz]);
                }
                out
            })
            .collect();
        for (dy, out) in done.iter().enumerate() {
            for x in 0..nx {
                for z in 0..nz {
                    f[(z * ny + y0 + dy) * nx + x] = out[x * nz + z];
                }
            }
        }
    }
}

/// `edt_1d` of a line of 0 and `FAR` samples: the squared distance to the nearest 0 (the same
/// integers, exact in f64), all `FAR` when there is none.
pub(super) fn nearest_zero_1d(f: &mut [f64]) {
    let n = f.len();
    let mut gap = vec![usize::MAX; n];
    let mut last = None;
    for q in 0..n {
        if f[q] < FAR {
            last = Some(q);
        }
        if let Some(p) = last {
            gap[q] = q - p;
        }
    }
    last = None;
    for q in (0..n).rev() {
        if f[q] < FAR {
            last = Some(q);
        }
        if let Some(p) = last {
            gap[q] = gap[q].min(p - q);
        }
        f[q] = if gap[q] == usize::MAX { FAR } else { (gap[q] as f64).powi(2) };
    }
}

/// The 1D squared distance transform of a sampled function (lower envelope of parabolas rooted
/// at the finite samples); all `FAR` when no sample is finite.
pub(super) fn edt_1d(f: &[f64], d: &mut [f64]) {
    let n = f.len();
    let mut v: Vec<usize> = Vec::with_capacity(n);
    let mut z: Vec<f64> = Vec::with_capacity(n + 1);
    for q in 0..n {
        if f[q] >= FAR {
            continue;
        }
        let qf = q as f64;
        loop {
            match v.last() {
                None => {
                    v.push(q);
                    z.clear();
                    z.push(f64::NEG_INFINITY);
                    break;
                }
                Some(&p) => {
                    let pf = p as f64;
                    let s = ((f[q] + qf * qf) - (f[p] + pf * pf)) / (2.0 * (qf - pf));
                    if s <= *z.last().expect("one boundary per parabola") {
                        v.pop();
                        z.pop();
                        continue;
                    }
                    v.push(q);
                    z.push(s);
                    break;
                }
            }
        }
    }
    if v.is_empty() {
        d.iter_mut().for_each(|x| *x = FAR);
        return;
    }
    let mut k = 0;
    for (q, dq) in d.iter_mut().enumerate() {
        let qf = q as f64;
        while k + 1 < v.len() && z[k + 1] < qf {
            k += 1;
        }
        let p = v[k];
        *dq = (qf - p as f64).powi(2) + f[p];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn edt_matches_brute_force_on_random_grids() {
        // Grids taller than a batch of the z pass's rows (16), sparse and dense, with empty
        // lines and layers (where lines stay `FAR` until a later pass).
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        for (dims, density) in [([13, 37, 11], 0.01), ([9, 20, 17], 0.3), ([31, 18, 5], 0.002), ([1, 1, 40], 0.05)] {
            let n = dims[0] * dims[1] * dims[2];
            let mut f: Vec<f64> = (0..n).map(|_| if rng.random_bool(density) { 0.0 } else { FAR }).collect();
            f[n / 2] = 0.0;
            let occ: Vec<[usize; 3]> = (0..n)
                .filter(|&i| f[i] == 0.0)
                .map(|i| [i % dims[0], (i / dims[0]) % dims[1], i / (dims[0] * dims[1])])
                .collect();
            edt_3d(&mut f, dims);
            for (i, &got) in f.iter().enumerate() {
                let c = [i % dims[0], (i / dims[0]) % dims[1], i / (dims[0] * dims[1])];
                let want = occ
                    .iter()
                    .map(|o| (0..3).map(|k| (c[k] as f64 - o[k] as f64).powi(2)).sum::<f64>())
                    .fold(f64::INFINITY, f64::min);
                assert_eq!(got, want, "{dims:?} cell {c:?}");
            }
        }
    }

    #[test]
    fn edt_matches_brute_force() {
        let dims = [7, 5, 6];
        let n = dims[0] * dims[1] * dims[2];
        let occ = [(1, 1, 1), (5, 3, 4), (0, 4, 5), (6, 0, 0)];
        let mut f = vec![FAR; n];
        for &(x, y, z) in &occ {
            f[(z * dims[1] + y) * dims[0] + x] = 0.0;
        }
        edt_3d(&mut f, dims);
        for z in 0..dims[2] {
            for y in 0..dims[1] {
                for x in 0..dims[0] {
                    let want = occ
                        .iter()
                        .map(|&(a, b, c)| {
                            (x as f64 - a as f64).powi(2)
                                + (y as f64 - b as f64).powi(2)
                                + (z as f64 - c as f64).powi(2)
                        })
                        .fold(f64::INFINITY, f64::min);
                    assert_eq!(f[(z * dims[1] + y) * dims[0] + x], want, "cell {x} {y} {z}");
                }
            }
        }
    }
}
