"""Rerun recording: what `vsredund run --rerun` writes, read back with rerun's own reader; replay and figure."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import rerun as rr
from rerun.chunk import RrdReader
from rrd_helpers import read_rrd

from vsredund.cli import main
from vsredund.config import scenarios_dir
from vsredund.plant import Applied, LinkMesh, Measurement, Plant, PlantInfo, PlantReport
from vsredund.record.files import read_trajectory_csv
from vsredund.record.rerun import RerunObserver, grpc_url
from vsredund.record.rerun import paths as rl
from vsredund.spatial import inverse

N_ITERATIONS = 40


def _short_scenario(tmp_path: Path, name: str = "paper-case2b", iterations: int = N_ITERATIONS) -> Path:
    text = (scenarios_dir() / f"{name}.toml").read_text()
    assert "max_iterations = 1500" in text
    path = tmp_path / f"{name}-short.toml"
    path.write_text(text.replace("max_iterations = 1500", f"max_iterations = {iterations}"))
    return path


def _column(batches: list, component: str) -> tuple[np.ndarray, list]:
    """The `iteration` index and the component's rows of one entity, sorted by iteration."""
    iterations, values = [], []
    for batch in batches:
        if component not in batch.schema.names:
            continue
        iterations += batch.column("iteration").to_pylist()
        values += batch.column(component).to_pylist()
    order = np.argsort(iterations, kind="stable")
    return np.asarray(iterations)[order], [values[i] for i in order]


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    tmp = tmp_path_factory.mktemp("rerun")
    scenario = _short_scenario(tmp)
    rrd, out = tmp / "run.rrd", tmp / "out"
    code = main(["run", str(scenario), "--rerun", str(rrd), "--out", str(out)])
    assert code == 1  # 40 iterations are not enough to converge: a run that stops short, still recorded
    return rrd, out / "trajectory.csv"


def test_recording_has_one_named_recording_and_a_blueprint(recorded: tuple[Path, Path]) -> None:
    reader = RrdReader(recorded[0])
    (recording,) = reader.recordings()
    assert recording.application_id == rl.APPLICATION_ID
    assert len(reader.blueprints()) == 1
    names = []
    for chunk in reader.stream():
        if chunk.entity_path == "/__properties":
            row = chunk.to_record_batch().to_pylist()[0]
            names += [value for column, value in row.items() if column.endswith(":name")]
    assert names == [["paper-case2b"]]


def test_entity_paths_exist(recorded: tuple[Path, Path]) -> None:
    temporal, static = read_rrd(recorded[0], record_batches=True)
    scalars = [
        rl.ERROR,
        rl.ERROR_NORM,
        rl.SWITCH_WEIGHT,
        rl.GAIN,
        rl.VELOCITY_TOTAL,
        rl.VELOCITY_MAIN,
        rl.VELOCITY_SECONDARY,
    ]
    for path in [*scalars, rl.CAMERA, rl.CURRENT, f"{rl.IMAGE_TRAJECTORY}/0000", f"{rl.CAMERA_PATH}/0000", rl.EVENTS]:
        assert "/" + path in temporal, path
    for path in [rl.WORLD, rl.TARGET, rl.IMAGE, rl.DESIRED, rl.SCENARIO_INFO, *scalars]:
        assert "/" + path in static, path
    assert "/" + rl.JOINT_POSITION not in temporal  # free camera: no joints
    assert "/" + rl.ROBOT not in temporal


def test_one_row_per_iteration_and_values_equal_the_csv(recorded: tuple[Path, Path]) -> None:
    rrd, csv = recorded
    header, data = read_trajectory_csv(csv)
    assert data.shape[0] == N_ITERATIONS
    col = {name: data[:, i] for i, name in enumerate(header)}
    temporal, _ = read_rrd(rrd, record_batches=True)
    expected = {
        rl.ERROR_NORM: np.column_stack([col["error_norm"]]),
        rl.SWITCH_WEIGHT: np.column_stack([col["switch_weight"]]),
        rl.GAIN: np.column_stack([col["gain"]]),
        rl.ERROR: np.column_stack([col[f"e_{i}"] for i in range(1, 9)]),
        rl.VELOCITY_TOTAL: np.column_stack([col[c] for c in ("vx", "vy", "vz", "wx", "wy", "wz")]),
        rl.VELOCITY_MAIN: np.column_stack([col[f"main_{c}"] for c in ("vx", "vy", "vz", "wx", "wy", "wz")]),
        rl.VELOCITY_SECONDARY: np.column_stack([col[f"sec_{c}"] for c in ("vx", "vy", "vz", "wx", "wy", "wz")]),
    }
    for path, values in expected.items():
        batches = temporal["/" + path]
        iterations, rows = _column(batches, "Scalars:scalars")
        np.testing.assert_array_equal(iterations, np.arange(N_ITERATIONS), err_msg=path)
        assert batches[0].schema.field("Scalars:scalars").type.value_type == "double"  # stored as float64
        np.testing.assert_array_equal(np.array(rows), values, err_msg=path)  # exact, not just close
    # The `time` timeline is k·dt seconds.
    times = np.concatenate([b.column("time").cast("int64").to_numpy() for b in temporal["/" + rl.ERROR_NORM]])
    np.testing.assert_allclose(np.sort(times) * 1e-9, col["time"], atol=1e-9)


def test_image_trajectory_grows_and_ends_at_the_current_points(recorded: tuple[Path, Path]) -> None:
    rrd, csv = recorded
    header, data = read_trajectory_csv(csv)
    temporal, _ = read_rrd(rrd, record_batches=True)
    iterations, strips = _column(temporal[f"/{rl.IMAGE_TRAJECTORY}/0000"], "LineStrips2D:strips")
    np.testing.assert_array_equal(iterations, np.arange(N_ITERATIONS))  # N < TRAJECTORY_BLOCK: one block
    _, current = _column(temporal["/" + rl.CURRENT], "Points2D:positions")
    for k in (0, N_ITERATIONS - 1):
        assert [len(strip) for strip in strips[k]] == [k + 1] * 4
        np.testing.assert_allclose([strip[-1] for strip in strips[k]], current[k], rtol=1e-6)
    # Current points are the features s through the virtual pinhole (defaults 60°, 320×240).
    s = data[-1, header.index("s_1") : header.index("s_1") + 8].reshape(4, 2)
    f = 120.0 / np.tan(np.radians(30.0))
    np.testing.assert_allclose(current[-1], s * f + [159.5, 119.5], rtol=1e-6)


def test_camera_transform_is_the_pose_of_each_measurement(recorded: tuple[Path, Path]) -> None:
    rrd, _ = recorded
    temporal, _ = read_rrd(rrd, record_batches=True)
    iterations, translations = _column(temporal["/" + rl.CAMERA], "Transform3D:translation")
    np.testing.assert_array_equal(iterations, np.arange(N_ITERATIONS))
    # paper-case2b starts with the target at (-0.1, 0.1, 1.0) in the camera, no rotation: camera at (0.1, -0.1, -1).
    np.testing.assert_allclose(translations[0][0], [0.1, -0.1, -1.0], atol=1e-6)


class _PoseSpy:
    """An observer of its own: the true target pose in the camera of every measurement."""

    def __init__(self) -> None:
        self.T_cam_target: list[np.ndarray] = []

    def on_start(self, info: PlantInfo, columns, task) -> None:
        pass

    def on_iteration(self, it, row) -> None:
        self.T_cam_target.append(it.measurement.T_cam_target.copy())

    def on_finish(self, trajectory) -> None:
        pass


def test_camera_path_through_the_api_is_the_pose_of_every_measurement(tmp_path: Path) -> None:
    import vsredund

    scenario = vsredund.load(_short_scenario(tmp_path, iterations=10))
    rrd, spy = tmp_path / "api.rrd", _PoseSpy()
    result = vsredund.run(scenario, observers=[RerunObserver.for_run(scenario, rrd_path=rrd), spy])
    assert len(result.trajectory) == 10
    temporal, _ = read_rrd(rrd, record_batches=True)
    iterations, translations = _column(temporal["/" + rl.CAMERA], "Transform3D:translation")
    np.testing.assert_array_equal(iterations, np.arange(10))
    # the camera centre in the target (= world) frame: −Rᵀ t of T_cam_target = (R, t)
    centres = np.array([-T[:3, :3].T @ T[:3, 3] for T in spy.T_cam_target])
    assert np.linalg.norm(centres[-1] - centres[0]) > 1e-3  # the camera moved
    np.testing.assert_allclose(np.concatenate(translations), centres, rtol=0, atol=1e-6)  # float32 in the file


class _ArmLike:
    """A free camera dressed as an arm plant: link geometry, a world pose, q, an image and corners."""

    def __init__(self, plant: Plant, image_shape: tuple[int, int]) -> None:
        self._plant = plant
        self._image = np.zeros((*image_shape, 3), dtype=np.uint8)
        self._image[:, :, 1] = 128

    def info(self) -> PlantInfo:
        return replace(self._plant.info(), links=_OneTriangle())

    def measure(self) -> Measurement:
        m = self._plant.measure()
        return m._replace(  # Measurement is a NamedTuple
            q=np.zeros(6),
            T_world_cam=inverse(m.T_cam_target),
            image=self._image,
            corners_px=np.full((4, 2), 10.0),
        )

    def apply(self, qdot: np.ndarray, dt_s: float) -> Applied:
        return self._plant.apply(qdot, dt_s)

    def halt(self) -> None:
        self._plant.halt()

    def report(self) -> PlantReport:
        return self._plant.report()


class _OneTriangle:
    """Link geometry of one link holding one triangle, fixed 0.3 m above the world origin."""

    T_world_link = np.array([[1.0, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.3], [0, 0, 0, 1]])

    def meshes(self) -> list[LinkMesh]:
        vertices = np.array([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0]], dtype=float)
        return [LinkMesh("base/link", vertices, np.array([[0, 1, 2]]), np.eye(4), (10, 20, 30))]

    def poses(self, q: np.ndarray) -> dict[str, np.ndarray]:
        return {"base/link": self.T_world_link}


def test_arm_interface_images_and_links(tmp_path: Path) -> None:
    from vsredund.build import build_loop
    from vsredund.config import load_scenario

    scenario = load_scenario(_short_scenario(tmp_path, iterations=5))
    loop = build_loop(scenario)
    loop.plant = _ArmLike(loop.plant, (scenario.camera.height_px, scenario.camera.width_px))
    rrd = tmp_path / "arm.rrd"
    loop.observers.append(RerunObserver.for_run(scenario, rrd_path=rrd))
    loop.run()
    temporal, static = read_rrd(rrd, record_batches=True)
    link = "/" + rl.ROBOT + "/" + rr.escape_entity_path_part("base/link")
    assert link + "/mesh_0" in static
    iterations, translations = _column(temporal[link], "Transform3D:translation")
    np.testing.assert_array_equal(iterations, np.arange(5))
    np.testing.assert_allclose(np.concatenate(translations), np.tile([0.0, 0.0, 0.3], (5, 1)))
    iterations, blobs = _column(temporal["/" + rl.IMAGE], "EncodedImage:blob")
    np.testing.assert_array_equal(iterations, np.arange(5))
    assert bytes(blobs[0][0][:2]) == b"\xff\xd8"  # JPEG
    assert len(_column(temporal["/" + rl.DETECTED], "Points2D:positions")[0]) == 5


def test_replay_without_display_says_where_the_file_is(
    recorded: tuple[Path, Path], monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr("sys.platform", "linux")
    assert main(["replay", str(recorded[0])]) == 1
    err = capsys.readouterr().err
    assert str(recorded[0].resolve()) in err and f"rerun {recorded[0].name}" in err and "Traceback" not in err


def test_replay_missing_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["replay", str(tmp_path / "nope.rrd")]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_spawn_without_display_is_a_clear_error(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr("sys.platform", "linux")
    assert main(["run", str(_short_scenario(tmp_path, iterations=3)), "--spawn"]) == 2
    err = capsys.readouterr().err
    assert "no display" in err and "--rerun" in err and "Traceback" not in err


def test_connect_address_forms() -> None:
    assert grpc_url("10.0.0.2:9877") == "rerun+http://10.0.0.2:9877/proxy"
    assert grpc_url("9876") == "rerun+http://127.0.0.1:9876/proxy"
    assert grpc_url("rerun+http://h:1/proxy") == "rerun+http://h:1/proxy"


def test_figure_writes_a_png(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    a, b = _short_scenario(tmp_path, "paper-case2b"), _short_scenario(tmp_path, "paper-case2c")
    out = tmp_path / "fig" / "fig3.png"
    # the short copies stop after 40 iterations, unconverged: the figure is written, and the exit code says so
    assert main(["figure", str(a), str(b), "--out", str(out)]) == 1
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "paper-case2c" in capsys.readouterr().out


def test_figure_rejects_an_unknown_scenario_before_running(tmp_path: Path) -> None:
    assert main(["figure", "paper-case2b", "no-such-scenario", "--out", str(tmp_path / "f.png")]) == 2
    assert not (tmp_path / "f.png").exists()


def test_connect_to_no_viewer_is_an_error_before_the_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Rerun's gRPC sink drops a recording silently when nobody listens: the address is checked first."""
    import socket

    with socket.socket() as s:  # a port that was free a moment ago: nobody listens there
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    out = tmp_path / "out"
    assert main(["run", "paper-case2b", "--connect", f"127.0.0.1:{port}", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"no Rerun viewer listening at 127.0.0.1:{port}" in err and "--rerun FILE.rrd" in err
    assert not out.exists()
