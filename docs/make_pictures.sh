#!/usr/bin/env bash
# Regenerates every picture in the README from the assets with the levelsets binary.
set -euo pipefail
cd "$(dirname "$0")/.."
B=${LEVELSETS:-target/release/levelsets}
O=docs/img
T=$(mktemp -d)
mkdir -p "$O"
# Differential coordinates, |δ| white to blue.
$B diffcoords assets/armadillo.off -o "$T/arm_delta.ply" -q
$B render assets/armadillo.off --color delta --yaw 180 --size 420x420 -o "$O/armadillo_delta.png"
$B render assets/bunny.off --color delta --size 420x360 -o "$O/bunny_delta.png"
# Shrinking and inflation (the seed's λ, μ), then Taubin λ|μ.
$B render assets/spot.ply --yaw 60 --size 300x300 -o "$O/spot.png"
$B smooth assets/spot.ply -o "$T/spot_shrink.obj" --mode shrink --lambda 0.5 --iterations 50 --backend cpu -q
$B render "$T/spot_shrink.obj" --yaw 60 --size 300x300 -o "$O/spot_shrink50.png"
$B smooth assets/spot.ply -o "$T/spot_inflate.obj" --mode inflate --lambda 0.25 --mu 0.30 --iterations 50 --backend cpu -q
$B render "$T/spot_inflate.obj" --yaw 60 --size 300x300 -o "$O/spot_inflate50.png"
$B smooth assets/bunny.off -o "$T/bunny_taubin.obj" --mode taubin --iterations 30 --backend cpu -q
$B render "$T/bunny_taubin.obj" --color delta --size 420x360 -o "$O/bunny_taubin30_delta.png"
# SDF slices and the VFF.
$B sdf assets/armadillo.off -o "$T/arm.npy" --samples-x 128 --slice z=0.5 --png "$O/armadillo_slice_z.png" --backend cpu -q
$B sdf assets/bunny.off -o "$T/bunny.npy" --samples-x 128 --slice z=0.5 --png "$O/bunny_slice_z.png" --backend cpu -q
$B sdf assets/armadillo.off -o "$T/arm64.npy" --samples-x 64 --vff "$T/arm_vff.npy" --slice z=0.5 --png "$O/armadillo_vff_z.png" --backend cpu -q
$B sdf assets/armadillo.off -o "$T/arm_nv.npy" --samples-x 128 --method nearest-vertex --slice z=0.5 --png "$O/armadillo_slice_nearest_vertex.png" -q
rm -rf "$T"
echo "pictures written to $O"
