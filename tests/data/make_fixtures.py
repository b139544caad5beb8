# Made once with Open3D 0.20.0 (pip install open3d-cpu) to produce tests/data/open3d_*.pcd.
import open3d as o3d, numpy as np
i = np.arange(300, dtype=np.float64)
pts = np.stack([0.001*i, 0.05*np.sin(i*0.1), 0.05*np.cos(i*0.1)], axis=1)
nrm = np.stack([np.cos(i*0.2), np.sin(i*0.2), np.zeros_like(i)], axis=1)
col = np.stack([i/300, 1-i/300, np.full_like(i, 0.5)], axis=1)
p = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
p.normals = o3d.utility.Vector3dVector(nrm)
o3d.io.write_point_cloud("open3d_normals_compressed.pcd", p, write_ascii=False, compressed=True)
q = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
q.colors = o3d.utility.Vector3dVector(col)
o3d.io.write_point_cloud("open3d_colors_compressed.pcd", q, write_ascii=False, compressed=True)
