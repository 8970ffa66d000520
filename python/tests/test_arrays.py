"""The metrics on arrays against closed forms (protocol 2 and 3), and the array handling: dtypes,
strides and thread counts change no bit."""

import numpy as np
import pytest

import ssme

W, H = 64, 48
F, N_H = 12, 5
FOCAL, DEPTH = 100.0, 1000.0


def grid_plane(n, half, z):
    """An n x n vertex grid on [-half, half]^2 at depth z, and its triangles."""
    xs = np.linspace(-half, half, n)
    x, y = np.meshgrid(xs, xs)
    vertices = np.stack([x.ravel(), y.ravel(), np.full(n * n, z)], axis=1)
    triangles = []
    for j in range(n - 1):
        for i in range(n - 1):
            a = j * n + i
            triangles += [(a, a + 1, a + n + 1), (a, a + n + 1, a + n)]
    return vertices, np.array(triangles, dtype=np.int64)


def translating(vertices, velocity, frames=F):
    """(frames, V, 3): the vertices moved by t * velocity at frame t."""
    t = np.arange(frames, dtype=float)[:, None, None]
    return vertices[None] + t * np.asarray(velocity, dtype=float)[None, None]


def camera():
    return ssme.PinholeCamera(K=[[FOCAL, 0, (W - 1) / 2], [0, FOCAL, (H - 1) / 2], [0, 0, 1]],
                              image_size=(W, H))


@pytest.fixture(scope="module")
def planes():
    # Two triangulations, grid steps of 250 and 125 mm (exact in float32): the planes cover the
    # image in every frame.
    gt_vertices, gt_triangles = grid_plane(9, 1000.0, DEPTH)
    pred_vertices, pred_triangles = grid_plane(17, 1000.0, DEPTH)
    return gt_vertices, gt_triangles, pred_vertices, pred_triangles


def plane_ssme(planes, gt_velocity, pred_velocity, dtype=np.float32, **options):
    gt_vertices, gt_triangles, pred_vertices, pred_triangles = planes
    gt = translating(gt_vertices, gt_velocity).astype(dtype)
    pred = translating(pred_vertices, pred_velocity).astype(dtype)
    return ssme.compute_ssme(gt, gt_triangles, camera(), pred, pred_triangles, camera(),
                             windows=N_H, **options)


def test_plane_translation_closed_form(planes):
    """Both planes at depth Z translate along x at vx and vx': the flows are h f vx / Z and
    h f vx' / Z px, so EPE_h = h f |vx' - vx| / Z at every pixel, SSME_h = that, SSME-bar = its
    mean over h = 1..N_H, coverage 1."""
    result = plane_ssme(planes, (2, 0, 0), (3, 0, 0))
    face = result["regions"]["face"]
    per_h = FOCAL * 1.0 / DEPTH
    expected = per_h * np.arange(1, N_H + 1)
    np.testing.assert_allclose(face["ssme_h"], expected, rtol=1e-9)
    assert face["ssme"] == pytest.approx(per_h * (N_H + 1) / 2, rel=1e-9)
    assert face["coverage"] == 1.0
    assert face["gt_pixels"] == face["both_pixels"] == W * H * F
    assert face["windows_used"] == N_H
    assert list(face["frames_per_h"]) == [F - h for h in range(1, N_H + 1)]
    assert face["null_reason"] is None
    assert result["missing_frames"] == []


def test_plane_moving_camera_closed_form(planes):
    """A static GT and a static prediction whose camera moves by tx per frame: predicted flow
    -h f tx / Z, GT flow 0 (protocol 2.2: each frame's own camera)."""
    gt_vertices, gt_triangles, pred_vertices, pred_triangles = planes
    gt = translating(gt_vertices, (0, 0, 0))
    cameras = [ssme.PinholeCamera(K=camera().K, t=(0.5 * t, 0, 0), image_size=(W, H))
               for t in range(F)]
    result = ssme.compute_ssme(gt, gt_triangles, camera(), translating(pred_vertices, (0, 0, 0)),
                               pred_triangles, cameras, windows=N_H)
    np.testing.assert_allclose(result["regions"]["face"]["ssme_h"],
                               FOCAL * 0.5 / DEPTH * np.arange(1, N_H + 1), rtol=1e-9)


def distort(x, y, k):
    """OpenCV's distortion of normalized points (protocol 1.3), k = (k1, k2, p1, p2, k3)."""
    k1, k2, p1, p2, k3 = k
    r2 = x * x + y * y
    radial = 1 + k1 * r2 + k2 * r2**2 + k3 * r2**3
    return (x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x),
            y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y)


def test_distorted_pinhole_against_the_protocol_formulas(planes):
    """A distorted camera: the GT plane stands still, the predicted plane moves by vx per frame.
    The ray of pixel p (undistorted, protocol 1.3) meets the plane at X_p; the material point moves
    to X_p + h vx, so EPE_h(p) = |proj(X_p + h vx) - p| with the distorted projection, and SSME_h
    is its mean over the pixels (the same for every t). Reference: numpy from the formulas."""
    gt_vertices, gt_triangles, pred_vertices, pred_triangles = planes
    k = (-0.12, 0.05, 0.002, -0.001, 0.01)
    cx, cy = (W - 1) / 2, (H - 1) / 2
    distorted = ssme.PinholeCamera(K=[[FOCAL, 0, cx], [0, FOCAL, cy], [0, 0, 1]], dist=k,
                                   image_size=(W, H))
    velocity = 2.0
    result = ssme.compute_ssme(translating(gt_vertices, (0, 0, 0)), gt_triangles, distorted,
                               translating(pred_vertices, (velocity, 0, 0)), pred_triangles,
                               distorted, windows=N_H)
    u, v = np.meshgrid(np.arange(W, dtype=float), np.arange(H, dtype=float))
    xd, yd = (u - cx) / FOCAL, (v - cy) / FOCAL
    x, y = xd.copy(), yd.copy()
    for _ in range(100):  # fixed-point undistortion, run to convergence
        dx, dy = distort(x, y, k)
        x, y = x - (dx - xd), y - (dy - yd)
    expected = []
    for h in range(1, N_H + 1):
        moved_x = (DEPTH * x + h * velocity) / DEPTH
        pu, pv = distort(moved_x, y, k)
        expected.append(np.mean(np.hypot(FOCAL * pu + cx - u, FOCAL * pv + cy - v)))
    face = result["regions"]["face"]
    assert face["coverage"] == 1.0
    np.testing.assert_allclose(face["ssme_h"], expected, rtol=1e-6)
    # Not the undistorted answer: the distortion changes SSME_h by more than the tolerance.
    assert abs(face["ssme_h"][0] - FOCAL * velocity / DEPTH) > 1e-3 * face["ssme_h"][0]


def test_screen_camera_closed_form(planes):
    """A screen-space prediction (3DDFA-V2's y_flip "H"): the file's y grows by 0.25 px per frame,
    so the image moves up by 0.25 px per frame against a static GT."""
    gt_vertices, gt_triangles, _, _ = planes
    xs, tris = grid_plane(6, 200.0, 5.0)
    screen = xs + np.array([W / 2, H / 2, 0])
    result = ssme.compute_ssme(translating(gt_vertices, (0, 0, 0)), gt_triangles, camera(),
                               translating(screen, (0, 0.25, 0)), tris,
                               ssme.ScreenCamera("H", "larger-is-closer"), windows=N_H)
    np.testing.assert_allclose(result["regions"]["face"]["ssme_h"],
                               0.25 * np.arange(1, N_H + 1), rtol=1e-9)


def test_ortho_crop_camera_closed_form(planes):
    """DECA's camera (protocol 5.10) with tform scaling original pixels by 224 / 64: moving X by
    vx moves u by (crop_size / 2) s vx / (224 / 64) px."""
    gt_vertices, gt_triangles, _, _ = planes
    scale = 224 / W
    tform = np.diag([scale, scale, 1.0])
    cam = [4.0, 0.0, 0.0]
    xs, tris = grid_plane(5, 2.0, 0.0)
    velocity = 2.0**-10  # FLAME units per frame, exact in float32 like the grid
    pred_camera = ssme.ortho_crop_camera(cam, tform, crop_size=224)
    result = ssme.compute_ssme(translating(gt_vertices, (0, 0, 0)), gt_triangles, camera(),
                               translating(xs, (velocity, 0, 0)), tris, pred_camera, windows=N_H)
    per_frame = 112 * 4.0 * velocity / scale
    np.testing.assert_allclose(result["regions"]["face"]["ssme_h"],
                               per_frame * np.arange(1, N_H + 1), rtol=1e-9)
    # The camera is the adapter's: the pixel of a point is p' = inv(tform) c.
    pixel = pred_camera.project([[0.5, 0.25, 0.0]])[0]
    np.testing.assert_allclose(pixel, [112 * (4 * 0.5 + 1) / scale, 112 * (1 - 4 * 0.25) / scale])


def test_missing_frames_and_error_maps(planes):
    """A missing predicted frame drops every window that needs it (protocol 2.9); the error map of
    frame t averages |f - f'| over h = 1..min(N_H, F-1-t) (protocol 2.11)."""
    present = np.ones(F, dtype=bool)
    present[3] = False
    result = plane_ssme(planes, (2, 0, 0), (3, 0, 0), pred_present=present,
                        error_map_frames=[0, F - 3, F - 1])
    face = result["regions"]["face"]
    assert result["missing_frames"] == [3]
    # Windows (t, h) with t = 3 or t + h = 3 are gone: 2 fewer frames per h for h <= 3, 1 for
    # h > 3.
    assert list(face["frames_per_h"]) == [F - h - (2 if h <= 3 else 1) for h in range(1, N_H + 1)]
    assert face["coverage"] == pytest.approx((F - 1) / F)
    per_h = FOCAL * 1.0 / DEPTH
    maps = result["error_maps"]
    assert sorted(maps) == [0, F - 3, F - 1]
    assert maps[0]["mean_epe"].shape == (H, W)
    # t = 0 loses window h = 3 (frame 3 missing): mean of h in {1, 2, 4, 5}.
    np.testing.assert_allclose(maps[0]["mean_epe"], per_h * 3.0, rtol=1e-6)
    assert (maps[0]["windows"] == 4).all()
    np.testing.assert_allclose(maps[F - 3]["mean_epe"], per_h * 1.5, rtol=1e-6)
    assert np.isnan(maps[F - 1]["mean_epe"]).all() and (maps[F - 1]["windows"] == 0).all()


def test_regions_and_nulls(planes):
    """Regions by the GT vertex of largest weight (protocol 2.4); a region the prediction does not
    model is null with the protocol's reason (2.8)."""
    gt_vertices = planes[0]
    left = np.flatnonzero(gt_vertices[:, 0] < 0)
    regions = {"face": np.arange(len(gt_vertices)), "left": left, "unmodelled": left}
    result = plane_ssme(planes, (2, 0, 0), (3, 0, 0), gt_regions=regions,
                        pred_regions=["face", "left"])
    assert list(result["regions"]) == ["face", "left", "unmodelled"]
    assert result["regions"]["left"]["ssme"] == pytest.approx(result["regions"]["face"]["ssme"])
    assert 0 < result["regions"]["left"]["gt_pixels"] < result["regions"]["face"]["gt_pixels"]
    unmodelled = result["regions"]["unmodelled"]
    assert unmodelled["ssme"] is None and np.isnan(unmodelled["ssme_h"]).all()
    assert unmodelled["null_reason"] == "not modelled by the prediction"
    low = plane_ssme(planes, (2, 0, 0), (3, 0, 0), min_coverage=1.0, pred_present=np.arange(F) != 5)
    assert low["regions"]["face"]["null_reason"].startswith("coverage 0.9167 below min_coverage 1")


def test_dtypes_strides_and_threads_change_no_bit(planes):
    """float64 input equals its float32 rounding; a non-contiguous view (a slice of a bigger
    array, reversed frame order twice) equals the contiguous array; 1 and 2 threads agree."""
    gt_vertices, gt_triangles, pred_vertices, pred_triangles = planes
    gt = translating(gt_vertices, (2.1, -0.7, 0.3))
    pred = translating(pred_vertices, (2.9, 0.1, -0.2))
    reference = ssme.compute_ssme(gt.astype(np.float32), gt_triangles, camera(),
                                  pred.astype(np.float32), pred_triangles, camera(),
                                  windows=N_H, threads=1)
    padded = np.zeros((F, gt.shape[1], 5))
    padded[:, :, 1:4] = gt
    strided = padded[::-1][::-1, :, 1:4]
    assert not strided.flags.c_contiguous
    tri_view = np.asfortranarray(gt_triangles.astype(np.uint16))
    for gt_input, triangles, threads in [(gt, gt_triangles, 1), (strided, tri_view, 2),
                                         (gt.astype(np.float32), gt_triangles, 2)]:
        other = ssme.compute_ssme(gt_input, triangles, camera(), pred, pred_triangles.astype(
            np.int32), camera(), windows=N_H, threads=threads)
        face, expected = other["regions"]["face"], reference["regions"]["face"]
        assert face["ssme"] == expected["ssme"]
        assert face["ssme_h"].tolist() == expected["ssme_h"].tolist()
        assert face["both_pixels"] == expected["both_pixels"]


def test_cd_plane_offset_closed_form():
    """A prediction 3 mm behind a GT plane with no alignment: every distance is 3 (protocol 3.4:
    mean, median 3, population std 0). A scaled, rotated and moved copy of a curved GT is brought
    back by the similarity fit on seven keypoints and ICP (protocol 3.2, 3.3): the distances
    vanish and the transform is the inverse motion."""
    vertices, triangles = grid_plane(9, 100.0, 0.0)
    regions = {"face": np.arange(len(vertices))}
    plane = translating(vertices, (0, 0, 0), frames=3)
    offset = ssme.compute_cd(plane, triangles, plane + np.array([0, 0, 3.0]), triangles,
                             gt_regions=regions, alignment="none")
    cd = offset["regions"]["face"]["cd"]
    assert cd == {"mean": 3.0, "median": 3.0, "std": 0.0, "count": 3 * len(vertices)}
    assert [f["iterations"] for f in offset["frames"]] == [0, 0, 0]
    vertices[:, 2] = 0.002 * (vertices[:, 0] ** 2 + 0.5 * vertices[:, 1] ** 2)  # a bowl
    gt = translating(vertices, (0, 0, 0), frames=3)
    keypoints = [0, 8, 20, 40, 60, 72, 80]
    angle = 0.3
    rotation = np.array([[np.cos(angle), -np.sin(angle), 0], [np.sin(angle), np.cos(angle), 0],
                         [0, 0, 1]])
    moved = 2.0 * gt @ rotation.T + np.array([10.0, -5.0, 40.0])
    aligned = ssme.compute_cd(gt, triangles, moved, triangles, gt_regions=regions,
                              gt_keypoints=keypoints, pred_keypoints=keypoints, frame_step=2,
                              export_frame=2, symmetric=True)
    assert aligned["regions"]["face"]["cd"]["mean"] < 1e-4
    assert [f["frame"] for f in aligned["frames"]] == [0, 2]
    frame = aligned["frames"][0]
    assert frame["scale"] == pytest.approx(0.5, rel=1e-6)
    np.testing.assert_allclose(frame["rotation"], rotation.T, atol=1e-6)
    assert aligned["frames"][1]["distances"].shape == (len(vertices),)
    assert aligned["frames"][0]["distances"] is None
    assert aligned["regions"]["face"]["symmetric_cd"] < 1e-4


def test_cd_missing_frames_and_topologies():
    vertices, triangles = grid_plane(5, 10.0, 0.0)
    vertices[:, 2] = 0.05 * vertices[:, 0] ** 2
    gt = translating(vertices, (0, 0, 0), frames=4)
    topology = ssme.Topology(len(vertices), {"face": list(range(len(vertices))), "eyes": [0, 1]},
                             keypoints7=[0, 4, 6, 12, 18, 20, 24])
    present = np.array([True, False, True, True])
    result = ssme.compute_cd(gt, triangles, gt + 1.0, triangles, gt_regions=topology,
                             pred_regions=["face"], pred_keypoints=topology.keypoints7,
                             pred_present=present)
    assert result["skipped_frames"] == [1]
    assert result["regions"]["eyes"]["cd"] is None
    assert result["regions"]["eyes"]["null_reason"] == "not modelled by the prediction"
    assert result["regions"]["face"]["cd"]["count"] == 3 * len(vertices)


def test_the_gil_is_released_while_the_engine_runs(planes):
    """Another Python thread keeps running during compute_ssme: with the GIL held through the
    call it would stall for the whole call; here its longest stall is a fraction of it."""
    import threading
    import time

    gt_vertices, gt_triangles, pred_vertices, pred_triangles = planes
    big = ssme.PinholeCamera(K=[[800, 0, 479.5], [0, 800, 359.5], [0, 0, 1]],
                             image_size=(960, 720))
    gt = translating(gt_vertices, (2, 0, 0), frames=40)
    pred = translating(pred_vertices, (3, 0, 0), frames=40)
    done = threading.Event()
    result = {}

    def work():
        start = time.perf_counter()
        result["ssme"] = ssme.compute_ssme(gt, gt_triangles, big, pred, pred_triangles, big,
                                           windows=30, threads=1)
        result["seconds"] = time.perf_counter() - start
        done.set()

    worker = threading.Thread(target=work)
    last = time.perf_counter()
    longest_stall = 0.0
    worker.start()
    while not done.is_set():
        now = time.perf_counter()
        longest_stall = max(longest_stall, now - last)
        last = now
    worker.join()
    assert result["ssme"]["regions"]["face"]["coverage"] == 1.0
    assert result["seconds"] > 0.1  # long enough for a stall to show
    assert longest_stall < 0.5 * result["seconds"]
