"""The issue-11 peer: a batched numpy scorer of SPEC §4 (regions, collisions, extremes,
contact patches) without any culling, timed on the same cloud and poses as a graspmap map,
and checked against it (statuses, widths and contacts).

    python python/benches/numpy_peer.py MAP_DIR [--sample S] [--poses N] [--batch B]

MAP_DIR holds a `map.csv` and `map.json` written by `graspmap map CLOUD [--sample S]` (no
obstacles, no cameras); the cloud is loaded again with `graspmap.load(CLOUD, sample=S)`,
which samples the same points. Prints one JSON object: the peer's poses/s and pairs/s,
graspmap's (from `map.json`), their ratio per pose, and the mismatches.
"""

import argparse
import csv
import json
import pathlib
import time

import numpy as np

import graspmap


def rotations(rows):
    """(P, 3, 3) matrices whose columns are c, b, a, from map.csv's quaternions."""
    x, y, z, w = (np.array([float(r[k]) for r in rows]) for k in ("qx", "qy", "qz", "qw"))
    m = np.empty((len(rows), 3, 3))
    m[:, 0, 0] = 1 - 2 * (y * y + z * z)
    m[:, 0, 1] = 2 * (x * y - w * z)
    m[:, 0, 2] = 2 * (x * z + w * y)
    m[:, 1, 0] = 2 * (x * y + w * z)
    m[:, 1, 1] = 1 - 2 * (x * x + z * z)
    m[:, 1, 2] = 2 * (y * z - w * x)
    m[:, 2, 0] = 2 * (x * z - w * y)
    m[:, 2, 1] = 2 * (y * z + w * x)
    m[:, 2, 2] = 1 - 2 * (x * x + y * y)
    return m.astype(np.float32)


def score(points, normals, origins, rot, g, depth):
    """Statuses ("ok", "collision", "empty", "degenerate"), widths and contacts of a batch."""
    h = g["opening"] / 2
    outer = h + g["finger_thickness"]
    hfw, hpw = g["finger_width"] / 2, g["palm_width"] / 2
    length, palm = g["finger_length"], g["palm_depth"]
    q = np.einsum("nk,bkj->bnj", points, rot) - np.einsum("bk,bkj->bj", origins, rot)[:, None, :]
    qx, qy, qz = q[..., 0], q[..., 1], q[..., 2]
    ax, ay = np.abs(qx), np.abs(qy)
    along = (qz >= 0) & (qz <= length) & (ay <= hfw)
    closing = along & (ax < h)
    finger = along & (ax >= h) & (ax <= outer)
    palm_hit = (qz >= -palm) & (qz < 0) & (ay <= hpw) & (ax <= outer)
    collision = (finger | palm_hit).any(axis=1)
    x_max = np.where(closing, qx, -np.inf).max(axis=1)
    x_min = np.where(closing, qx, np.inf).min(axis=1)
    plus = closing & (qx >= (x_max - depth)[:, None])
    minus = closing & (qx <= (x_min + depth)[:, None])
    nx = np.einsum("nk,bk->bn", normals, rot[:, :, 0])
    flip1 = np.where(nx >= 0, 1.0, -1.0).astype(np.float32)
    flip2 = -flip1
    c1, c2 = plus.sum(axis=1), minus.sum(axis=1)
    p1 = (plus[..., None] * points[None]).sum(axis=1) / np.maximum(c1, 1)[:, None]
    p2 = (minus[..., None] * points[None]).sum(axis=1) / np.maximum(c2, 1)[:, None]
    n1 = ((plus * flip1)[..., None] * normals[None]).sum(axis=1)
    n2 = ((minus * flip2)[..., None] * normals[None]).sum(axis=1)
    l1, l2 = np.linalg.norm(n1, axis=1), np.linalg.norm(n2, axis=1)
    empty = ~closing.any(axis=1) | (c1 == 0) | (c2 == 0)
    degenerate = (np.linalg.norm(p1 - p2, axis=1) < 1e-6) | (l1 < 1e-12) | (l2 < 1e-12)
    status = np.where(collision, "collision", np.where(empty, "empty", np.where(degenerate, "degenerate", "ok")))
    return status, x_max - x_min, p1, p2


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("map_dir", type=pathlib.Path)
    parser.add_argument("--poses", type=int, default=0, help="score only the first N poses (0: all)")
    parser.add_argument("--batch", type=int, default=32, help="poses per numpy batch")
    parser.add_argument("--sample", type=int, default=None, help="the map's --sample")
    args = parser.parse_args()
    info = json.loads((args.map_dir / "map.json").read_text())
    with open(args.map_dir / "map.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    if args.poses:
        rows = rows[: args.poses]
    cloud = graspmap.load(info["cloud"], sample=args.sample)
    points, normals = cloud.points.astype(np.float32), cloud.normals.astype(np.float32)
    assert len(points) == info["points"], "the same sampled cloud"
    origins = np.array([[float(r[k]) for k in ("px", "py", "pz")] for r in rows], dtype=np.float32)
    rot = rotations(rows)
    start = time.perf_counter()
    statuses, widths, p1s = [], [], []
    for b in range(0, len(rows), args.batch):
        s, w, p1, _ = score(points, normals, origins[b : b + args.batch], rot[b : b + args.batch], info["gripper"], info["contact_depth"])
        statuses.append(s)
        widths.append(w)
        p1s.append(p1)
    seconds = time.perf_counter() - start
    status = np.concatenate(statuses)
    width = np.concatenate(widths)
    p1 = np.concatenate(p1s)
    ours = np.array([r["status"] for r in rows])
    ok = (status == "ok") & (ours == "ok")
    our_width = np.array([float(r["width"]) for r in rows])
    our_p1 = np.array([[float(r[k]) for k in ("p1x", "p1y", "p1z")] for r in rows])
    poses_per_s = len(rows) / seconds
    graspmap_poses_per_s = info["poses"] / info["timings_s"]["score"]
    print(json.dumps({
        "poses": len(rows),
        "points": len(points),
        "peer_seconds": seconds,
        "peer_poses_per_s": poses_per_s,
        "peer_pairs_per_s": poses_per_s * len(points),
        "graspmap_score_s": info["timings_s"]["score"],
        "graspmap_poses_per_s": graspmap_poses_per_s,
        "graspmap_per_pose_speedup": graspmap_poses_per_s / poses_per_s,
        "status_mismatches": int((status != ours).sum()),
        "max_width_difference": float(np.abs(width[ok] - our_width[ok]).max()) if ok.any() else 0.0,
        "max_contact_difference": float(np.abs(p1[ok] - our_p1[ok]).max()) if ok.any() else 0.0,
    }, indent=1))


if __name__ == "__main__":
    main()
