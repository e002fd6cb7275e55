"""Export a run for other tools: a ParaView time series (VTK XML) and a per-frame CSV table.

`export_vtk(run_dir)` writes `vtk/` with, per exported frame k,
    seeds_<k>.vtu   the live seeds as polygons (their superellipse outlines, M vertices each, z = 0)
                    with cell data velocity (3-vector [m/s], z = 0), omega [rad/s], theta [rad],
                    particle_id (index in the run), kind
    walls_<k>.vtu   the parts' walls at that frame's pose as line cells (segments; arcs and
                    elliptic arcs sampled as in the animation) with cell data wall_id, part
and `run.pvd`, a collection of both series with the frame times (part 0 seeds, part 1 walls).
The XML is written here (appended-free, inline base64 binary, UInt64 headers, little endian),
no vtk package needed. UnstructuredGrid (.vtu) rather than PolyData (.vtp): ParaView reads both,
and .vtu is also readable by meshio, which the tests use as an independent reader.

`export_csv(run_dir, path)` streams `frame,t,particle,alive,x,y,theta,vx,vy,omega` rows, one per
particle per frame (SI units, full float precision).
"""

from __future__ import annotations

import base64
from pathlib import Path

import numpy as np

from reports import ReportError
from reports.animate import _place_walls, superellipse_outline, wall_polylines
from reports.run_io import atomic_text, open_run

__all__ = ["export_vtk", "export_csv", "write_vtu", "CSV_HEADER", "VTK_POLYGON", "VTK_LINE"]

VTK_LINE = 3
VTK_POLYGON = 7
VTK_VERTICES = 32
CSV_HEADER = "frame,t,particle,alive,x,y,theta,vx,vy,omega"
_VTK_TYPES = {
    np.dtype("float64"): "Float64",
    np.dtype("float32"): "Float32",
    np.dtype("int64"): "Int64",
    np.dtype("int32"): "Int32",
    np.dtype("uint8"): "UInt8",
}


def _data_array(name: str, arr: np.ndarray, components: int = 1) -> str:
    arr = np.ascontiguousarray(arr)
    if arr.dtype.byteorder == ">":
        arr = arr.astype(arr.dtype.newbyteorder("<"))
    vtype = _VTK_TYPES[np.dtype(arr.dtype.str.lstrip("<=|"))]
    raw = arr.tobytes()
    # VTK convention for inline binary: the byte-count header is base64-encoded on its own.
    payload = (base64.b64encode(np.uint64(len(raw)).tobytes()).decode("ascii")
               + base64.b64encode(raw).decode("ascii"))
    comp = f' NumberOfComponents="{components}"' if components > 1 else ""
    return (f'<DataArray type="{vtype}" Name="{name}"{comp} format="binary">'
            f"{payload}</DataArray>")


def write_vtu(path, points: np.ndarray, connectivity: np.ndarray, offsets: np.ndarray,
              types: np.ndarray, cell_data: dict[str, np.ndarray]) -> Path:
    """Write one VTK XML UnstructuredGrid.

    Args:
        points: (V, 3) float64 [m]; connectivity: (C,) int64 point indices; offsets: (K,) int64
            end of each cell in connectivity; types: (K,) uint8 VTK cell types.
        cell_data: name → (K,) or (K, c) array.
    """
    path = Path(path)
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    k = int(np.asarray(types).shape[0])
    cd = []
    for name, arr in cell_data.items():
        a = np.asarray(arr)
        if a.shape[0] != k:
            raise ValueError(f"write_vtu: cell data {name} has {a.shape[0]} rows, expected {k}")
        cd.append(_data_array(name, a, a.shape[1] if a.ndim == 2 else 1))
    xml = (
        '<?xml version="1.0"?>\n'
        '<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" '
        'header_type="UInt64">\n<UnstructuredGrid>\n'
        f'<Piece NumberOfPoints="{pts.shape[0]}" NumberOfCells="{k}">\n'
        f"<Points>{_data_array('Points', pts, 3)}</Points>\n"
        "<Cells>"
        + _data_array("connectivity", np.asarray(connectivity, dtype=np.int64))
        + _data_array("offsets", np.asarray(offsets, dtype=np.int64))
        + _data_array("types", np.asarray(types, dtype=np.uint8))
        + "</Cells>\n"
        + "<CellData>" + "".join(cd) + "</CellData>\n"
        "</Piece>\n</UnstructuredGrid>\n</VTKFile>\n"
    )
    with atomic_text(path, encoding="ascii") as fh:  # an export cut off leaves whole files only
        fh.write(xml)
    return path


def _frames(run, stride: int, max_frames: int | None) -> list[int]:
    if stride < 1:
        raise ReportError(f"export: stride must be >= 1, got {stride}")
    idx = list(range(0, run.n_frames, stride))
    return idx[:max_frames] if max_frames is not None else idx


def export_vtk(run_dir, out_dir=None, *, stride: int = 1, max_frames: int | None = None,
               vertices: int = VTK_VERTICES) -> Path:
    """Write a ParaView time series of a run (see the module docstring).

    Args:
        run_dir: path or RunDir; out_dir: default `<run>/vtk`.
        stride: every stride-th frame; max_frames: at most this many; vertices: per seed outline.
    Returns:
        the path of run.pvd.
    """
    run = open_run(run_dir)
    out = Path(out_dir) if out_dir is not None else Path(run.path) / "vtk"
    out.mkdir(parents=True, exist_ok=True)
    local = superellipse_outline(run.shape, vertices)  # (N, M, 2)
    kind = np.asarray(run.kind, dtype=np.int64)
    polys = wall_polylines(run.wall_kind, run.wall_params)
    counts = np.array([len(p) for p in polys], dtype=np.int64)
    wall_local = np.concatenate(polys, axis=0) if polys else np.zeros((0, 2))
    wall_part = np.asarray(run.wall_part, dtype=np.int64)
    vpart = np.repeat(wall_part, counts)
    centers = np.asarray(run.part_center, dtype=np.float64).reshape(-1, 2)
    # Line cells between consecutive vertices of each wall polyline.
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]]) if counts.size else np.zeros(0, int)
    seg_a = np.concatenate([s + np.arange(c - 1) for s, c in zip(starts, counts)]) \
        if counts.size else np.zeros(0, np.int64)
    seg_wall = np.repeat(np.arange(counts.size), np.maximum(counts - 1, 0))
    line_conn = np.stack([seg_a, seg_a + 1], axis=1).reshape(-1).astype(np.int64)
    n_lines = seg_a.size

    entries = []
    for k, i in enumerate(_frames(run, stride, max_frames)):
        fr = run.frame(i)
        idx = np.flatnonzero(fr.alive)
        loc = local[idx]
        c, s = np.cos(fr.theta[idx])[:, None], np.sin(fr.theta[idx])[:, None]
        pts = np.zeros((idx.size, vertices, 3))
        pts[..., 0] = fr.pos[idx, 0:1] + c * loc[..., 0] - s * loc[..., 1]
        pts[..., 1] = fr.pos[idx, 1:2] + s * loc[..., 0] + c * loc[..., 1]
        vel = np.zeros((idx.size, 3))
        vel[:, :2] = fr.vel[idx]
        seeds = write_vtu(
            out / f"seeds_{k:05d}.vtu",
            pts.reshape(-1, 3),
            np.arange(idx.size * vertices, dtype=np.int64),
            vertices * np.arange(1, idx.size + 1, dtype=np.int64),
            np.full(idx.size, VTK_POLYGON, dtype=np.uint8),
            {"velocity": vel, "omega": fr.omega[idx], "theta": fr.theta[idx],
             "particle_id": idx.astype(np.int64), "kind": kind[idx]},
        )
        wpts = np.zeros((wall_local.shape[0], 3))
        if wall_local.shape[0]:
            wpts[:, :2] = _place_walls(wall_local, vpart, centers, fr.part_angle,
                                       fr.part_offset.reshape(-1, 2))
        walls = write_vtu(
            out / f"walls_{k:05d}.vtu",
            wpts,
            line_conn,
            2 * np.arange(1, n_lines + 1, dtype=np.int64),
            np.full(n_lines, VTK_LINE, dtype=np.uint8),
            {"wall_id": seg_wall.astype(np.int64), "part": wall_part[seg_wall]},
        )
        entries.append((fr.t, seeds.name, walls.name))
    lines = ['<?xml version="1.0"?>',
             '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
             "<Collection>"]
    for t, seeds, walls in entries:
        lines.append(f'<DataSet timestep="{t!r}" group="" part="0" name="seeds" file="{seeds}"/>')
        lines.append(f'<DataSet timestep="{t!r}" group="" part="1" name="walls" file="{walls}"/>')
    lines += ["</Collection>", "</VTKFile>", ""]
    pvd = out / "run.pvd"
    with atomic_text(pvd, encoding="ascii") as fh:
        fh.write("\n".join(lines))
    return pvd


def export_csv(run_dir, path=None, *, stride: int = 1, alive_only: bool = False) -> Path:
    """Write the per-frame seed table `frame,t,particle,alive,x,y,theta,vx,vy,omega`.

    Args:
        run_dir: path or RunDir; path: output file (default `<run>/trajectory.csv`).
        stride: every stride-th frame; alive_only: skip rows of seeds not alive in that frame.
    Returns:
        the path written. Units: t [s], x, y [m], theta [rad], vx, vy [m/s], omega [rad/s].
    """
    run = open_run(run_dir)
    path = Path(path) if path is not None else Path(run.path) / "trajectory.csv"
    n = run.n_particles
    pid = np.arange(n)
    fmt = "%d,%.17g,%d,%d,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g"
    frames = _frames(run, stride, None)
    with atomic_text(path, encoding="ascii") as fh:  # whole or not at all, as the .vtu files
        fh.write(CSV_HEADER + "\n")
        for i in frames:
            fr = run.frame(i)
            table = np.column_stack([
                np.full(n, i), np.full(n, fr.t), pid, fr.alive.astype(np.int64),
                fr.pos[:, 0], fr.pos[:, 1], fr.theta, fr.vel[:, 0], fr.vel[:, 1], fr.omega,
            ])
            if alive_only:
                table = table[fr.alive]
            if table.shape[0]:
                np.savetxt(fh, table, fmt=fmt)
    return path
