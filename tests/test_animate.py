"""Animations: decoded frame counts and sizes; pixels show seeds' true outlines and moving walls."""

import imageio.v2 as iio
import imageio.v3 as iio3
import numpy as np
import pytest

from reports import ReportError
from reports.animate import Animator, superellipse_outline, wall_polylines, write_animations
from reports.run_io import RunDir, RunWriter

VIEW = (-0.1, -0.1, 0.1, 0.1)
BG = np.array([255, 255, 255])


def _run(path, n_frames=6, theta=0.0):
    """One elongated seed (A = 20 mm, B = 5 mm, n = 2) moving right, one segment wall on a part
    that turns a quarter turn per frame about the origin, a sensor line near the top."""
    w = RunWriter(
        path,
        shape=np.array([[0.02, 0.005, 2.0, 2.0]]),
        kind=[0],
        kind_names=["bean"],
        wall_kind=[0],
        wall_params=np.array([[0.03, 0.0, 0.09, 0.0, 0, 0, 0, 0]]),
        wall_part=[0],
        part_center=np.zeros((1, 2)),
        part_names=["wheel"],
        sensor_line=np.array([[-0.09, 0.09, 0.09, 0.09]]),
        sensor_names=["s"],
        meta={},
    )
    for k in range(n_frames):
        w.append_frame(0.1 * k, [[-0.05 + 0.005 * k, -0.02]], [theta], [[0.05, 0.0]], [0.0],
                       [True], [0.5 * np.pi * k], [[0.0, 0.0]])
    w.finish("finished")
    return path


def _far_from_bg(img, col, row, r=1):
    """Largest distance from white in a (2r+1)² neighbourhood."""
    patch = img[int(row) - r:int(row) + r + 1, int(col) - r:int(col) + r + 1].astype(int)
    return np.abs(patch - BG).sum(axis=-1).max()


@pytest.mark.parametrize("fmt", ["mp4", "gif"])
def test_decodes_to_expected_frames_and_size(tmp_path, fmt):
    run = _run(tmp_path / "run", n_frames=7)
    res = write_animations(run, formats=[fmt], fps=5, size=(161, 121), view=VIEW)
    assert res["frames"] == 7
    path = res[fmt]
    assert path.exists() and path.name == f"animation.{fmt}"
    if fmt == "mp4":
        reader = iio.get_reader(path)
        frames = [f for f in reader]
        meta = reader.get_meta_data()
        reader.close()
        assert meta["codec"] == "h264" and meta["fps"] == pytest.approx(5.0)
    else:
        frames = list(iio3.imread(path, index=None))
    assert len(frames) == 7
    assert frames[0].shape[:2] == (122, 162)  # even size


def test_stride_and_max_frames(tmp_path):
    run = _run(tmp_path / "run", n_frames=10)
    res = write_animations(run, formats=["gif"], size=(64, 48), stride=3, max_frames=3, view=VIEW)
    assert res["frames"] == 3 == len(list(iio3.imread(res["gif"], index=None)))
    with pytest.raises(ReportError, match="unknown animation format"):
        write_animations(run, formats=["avi"])
    with pytest.raises(ReportError, match="stride"):
        write_animations(run, formats=["gif"], stride=0)


def test_pixels_show_the_true_outline(tmp_path):
    run = RunDir(_run(tmp_path / "run"))
    anim = Animator(run, size=(400, 400), view=VIEW)
    fr = run.frame(0)  # seed centre (-0.05, -0.02), theta 0: long axis along x
    img = anim.render(fr)
    assert img.shape == (400, 400, 3) and img.dtype == np.uint8
    c = np.array([-0.05, -0.02])
    (cc, cr), (ic, ir), (oc, orow), (fc, frow) = anim.world_to_pixel(
        [c, c + [0.016, 0.0], c + [0.0, 0.012], [0.06, -0.07]])
    assert _far_from_bg(img, cc, cr, 0) > 60  # the centre is painted
    assert _far_from_bg(img, ic, ir, 0) > 60  # inside the long axis (16 of 20 mm)
    assert _far_from_bg(img, oc, orow, 1) == 0  # outside the short axis (12 > 5 mm): not a disc
    assert _far_from_bg(img, fc, frow, 2) == 0  # far away: background
    # rotated a quarter turn the same point along x is outside and along y inside
    rot = fr._replace(theta=np.array([np.pi / 2]))
    img = anim.render(rot)
    assert _far_from_bg(img, ic, ir, 1) == 0
    (yc, yr), = anim.world_to_pixel([c + [0.0, 0.016]])
    assert _far_from_bg(img, yc, yr, 0) > 60


def test_walls_drawn_in_their_moving_positions(tmp_path):
    run = RunDir(_run(tmp_path / "run"))
    anim = Animator(run, size=(400, 400), view=VIEW)
    # frame 1: the wheel turned 90°, the segment (0.03..0.09, 0) is now at x = 0, y = 0.03..0.09
    img = anim.render(run.frame(1))
    (rc, rr), (uc, ur) = anim.world_to_pixel([[0.06, 0.0], [0.0, 0.06]])
    assert _far_from_bg(img, uc, ur, 1) > 100
    assert _far_from_bg(img, rc, rr, 1) == 0
    img = anim.render(run.frame(2))  # 180°: the segment is at x = -0.09..-0.03
    (lc, lr), = anim.world_to_pixel([[-0.06, 0.0]])
    assert _far_from_bg(img, lc, lr, 1) > 100
    assert _far_from_bg(img, uc, ur, 1) == 0


def test_gif_matches_rendered_frames(tmp_path):
    run = _run(tmp_path / "run", n_frames=3)
    res = write_animations(run, formats=["gif"], size=(200, 150), view=VIEW)
    gif = list(iio3.imread(res["gif"], index=None))
    anim = Animator(run, size=(200, 150), view=VIEW, vmax=None)
    for k, frame in enumerate(RunDir(run).frames()):
        ref = anim.render(frame).astype(int)
        assert np.abs(gif[k][..., :3].astype(int) - ref).mean() < 3.0


def test_outline_and_wall_geometry():
    out = superellipse_outline(np.array([[2.0, 1.0, 4.0, 2.5]]), 64)[0]
    # every vertex lies on |x/A|^n1 + |y/B|^n2 = 1
    np.testing.assert_allclose(np.abs(out[:, 0] / 2.0) ** 4 + np.abs(out[:, 1]) ** 2.5, 1.0,
                               rtol=1e-12)
    arc, ell = wall_polylines([1, 2], np.array([[1.0, 2.0, 0.5, 0.0, np.pi, 0, 0, 0],
                                                [0.0, 0.0, 2.0, 0.0, 0.5, 0.0, np.pi / 2, 0]]))
    np.testing.assert_allclose(np.hypot(arc[:, 0] - 1.0, arc[:, 1] - 2.0), 0.5)
    np.testing.assert_allclose(arc[[0, -1]], [[1.5, 2.0], [0.5, 2.0]], atol=1e-12)
    np.testing.assert_allclose((ell[:, 0] / 2.0) ** 2 + (ell[:, 1] / 1.0) ** 2, 1.0)
    np.testing.assert_allclose(ell[[0, -1]], [[2.0, 0.0], [0.0, 1.0]], atol=1e-12)
    with pytest.raises(ReportError, match="unknown kind 7"):
        wall_polylines([7], np.zeros((1, 8)))
