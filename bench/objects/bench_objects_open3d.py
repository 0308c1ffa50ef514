#!/usr/bin/python3
"""Open3D's ScalableTSDFVolume on the same object frames as bench_objects (one thread).

The masks follow bench_objects.cpp: the depth pixels whose back-projected point lies in an
instance's bounding box (expanded by 1 cm, structure excluded, first box in file order wins),
the largest --objects instances with at least --min-pixels pixels. Each instance gets its own
ScalableTSDFVolume (0.02 m voxels, 0.08 m truncation, as semexp's chair class) and integrates
its masked depth; ground-truth association, so Open3D does no matching at all.

    OMP_NUM_THREADS=1 /usr/bin/python3 bench/objects/bench_objects_open3d.py \
        [--cpp-bench build/bench/objects/bench_objects] [--frames N]

With --cpp-bench the C++ benchmark is run first and both figures and their ratio printed.
Needs Debian's python3-open3d (import with /usr/bin/python3).
"""
import argparse
import json
import os
import re
import subprocess
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

try:
    import numpy as np
    import open3d as o3d
except ImportError as e:  # pragma: no cover
    sys.exit(f"bench_objects_open3d.py: needs numpy and open3d (Debian python3-open3d, run "
             f"with /usr/bin/python3): {e}")


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser()
    ap.add_argument("--repo", default=os.path.normpath(os.path.join(here, "..", "..")))
    ap.add_argument("--frames", type=int, default=100)
    ap.add_argument("--objects", type=int, default=10)
    ap.add_argument("--min-pixels", type=int, default=200)
    ap.add_argument("--cpp-bench", default="")
    args = ap.parse_args()

    cpp_ms = None
    if args.cpp_bench:
        out = subprocess.run([args.cpp_bench, "--frames", str(args.frames), "--objects",
                              str(args.objects), "--min-pixels", str(args.min_pixels), "--repo",
                              args.repo], check=True, capture_output=True, text=True).stdout
        print(out, end="")
        m = re.search(r"RESULT ms_per_frame=([0-9.]+)", out)
        cpp_ms = float(m.group(1)) if m else None

    seq = os.path.join(args.repo, "data", "sequences", "aws_house_loop100")
    with open(os.path.join(args.repo, "data", "scenes", "aws_small_house",
                           "aws_small_house_instances.json")) as f:
        inst = [i for i in json.load(f)["instances"] if i["category"] != "structure"]
    lo = np.array([i["aabb_min"] for i in inst], dtype=np.float32) - 0.01
    hi = np.array([i["aabb_max"] for i in inst], dtype=np.float32) + 0.01

    poses = {}
    with open(os.path.join(seq, "groundtruth.txt")) as f:
        for line in f:
            if line.startswith("#") or not line.strip():
                continue
            t, tx, ty, tz, qx, qy, qz, qw = line.split()
            q = np.array([float(qw), float(qx), float(qy), float(qz)])
            q /= np.linalg.norm(q)
            w, x, y, z = q
            R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                          [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                          [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
            T = np.eye(4)
            T[:3, :3] = R
            T[:3, 3] = [float(tx), float(ty), float(tz)]
            poses[t] = T

    W, H, fx, fy, cx, cy = 320, 240, 262.5, 262.5, 159.5, 119.5
    intr = o3d.camera.PinholeCameraIntrinsic(W, H, fx, fy, cx, cy)
    us, vs = np.meshgrid(np.arange(W, dtype=np.float32), np.arange(H, dtype=np.float32))
    rays = np.stack([(us - cx) / fx, (vs - cy) / fy, np.ones_like(us)], axis=-1)
    grey = o3d.geometry.Image(np.full((H, W, 3), 128, dtype=np.uint8))

    volumes = {}
    times = []
    n_dets = []
    with open(os.path.join(seq, "depth.txt")) as f:
        lines = [l.split() for l in f if l.strip() and not l.startswith("#")]
    for t, fname in lines[:args.frames]:
        depth = np.asarray(o3d.io.read_image(os.path.join(seq, fname))).astype(np.float32) / 5000.0
        T_WC = poses[t]
        p_W = (rays * depth[..., None]) @ T_WC[:3, :3].T.astype(np.float32) + T_WC[:3, 3]
        valid = depth > 0
        owner = np.full((H, W), -1, dtype=np.int32)
        for k in range(len(inst)):
            inside = valid & (owner < 0) & np.all((p_W >= lo[k]) & (p_W <= hi[k]), axis=-1)
            owner[inside] = k
        counts = np.bincount(owner[owner >= 0], minlength=len(inst))
        chosen = [k for k in np.argsort(-counts, kind="stable") if counts[k] >= args.min_pixels]
        chosen = chosen[:args.objects]
        n_dets.append(len(chosen))
        extr = np.linalg.inv(T_WC)
        t0 = time.thread_time()
        for k in chosen:
            vol = volumes.get(k)
            if vol is None:
                vol = o3d.pipelines.integration.ScalableTSDFVolume(
                    voxel_length=0.02, sdf_trunc=0.08,
                    color_type=o3d.pipelines.integration.TSDFVolumeColorType.RGB8)
                volumes[k] = vol
            masked = np.where(owner == k, depth, 0.0).astype(np.float32)
            rgbd = o3d.geometry.RGBDImage.create_from_color_and_depth(
                grey, o3d.geometry.Image(masked), depth_scale=1.0, depth_trunc=10.0,
                convert_rgb_to_intensity=False)
            vol.integrate(rgbd, intr, extr)
        times.append((time.thread_time() - t0) * 1e3)

    o3d_ms = float(np.median(times))
    print(f"open3d ScalableTSDFVolume    median {o3d_ms:.2f} ms/frame (mean {np.mean(times):.2f}),"
          f" {len(volumes)} volumes, {np.mean(n_dets):.1f} objects per frame, one thread")
    if cpp_ms:
        print(f"ratio open3d / semexp: {o3d_ms / cpp_ms:.2f} (semexp {cpp_ms:.2f} ms/frame, "
              f"including matching and deltas)")


if __name__ == "__main__":
    main()
